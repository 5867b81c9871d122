//! The uncertain inputs of a drilling configuration as a vector of slots: each slot holds one
//! numeric input, fixed or drawn from its distribution. Sample `i` of stream `s` fills the
//! uncertain slots from the counter-based generator: uncertain input `j` takes lane `j % 4` of
//! `philox4x32_10([i_lo, i_hi, j / 4, s], seed)` (sample/rng.rs), so it depends on nothing else.

use super::dist::Dist;
use super::rng::{sample_words, unit_open};
use crate::model::{Objective, Rig, StiffnessLaw};

/// Slot of each input (the order of `Rig`'s fields, then the stiffness law).
pub const HAMMER_MASS: usize = 0;
pub const IMPACT_VELOCITY: usize = 1;
pub const FREQUENCY: usize = 2;
pub const BIT_MODULUS: usize = 3;
pub const BIT_DENSITY: usize = 4;
pub const BIT_AREA: usize = 5;
pub const ROCK_MODULUS: usize = 6;
pub const ROCK_DENSITY: usize = 7;
pub const ROCK_AREA: usize = 8;
pub const SPECIFIC_ENERGY: usize = 9;
pub const THRESHOLD: usize = 10;
pub const HOLE_AREA: usize = 11;
/// Power law: K_ref, WOB_ref, exponent. Table law: WOB_ref (optional) then the K of each point.
pub const STIFFNESS_REF: usize = 12;
pub const WOB_REF: usize = 13;
pub const EXPONENT: usize = 14;
/// First K of a table law.
pub const TABLE_K: usize = 15;

/// One uncertain input: its slot, its law and the configuration key it came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct UncertainInput {
    pub slot: usize,
    pub dist: Dist,
    pub key: String,
}

/// The shape of the stiffness law; its numbers live in the slots.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum LawShape {
    Power,
    /// The WOB of each point (fixed); the K of point k is slot `TABLE_K + k`.
    Table {
        wob: Vec<f64>,
    },
}

/// Every input of a configuration as slots, with the uncertain ones listed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Space {
    /// Fixed values (uncertain slots hold their distribution's mean: the nominal case).
    pub base: Vec<f64>,
    pub uncertain: Vec<UncertainInput>,
    pub law: LawShape,
    /// The hole area follows the bit area (no `rock.hole_area` given).
    pub hole_from_bit: bool,
}

impl Space {
    pub fn slots(&self) -> usize {
        self.base.len()
    }

    /// Overwrites the uncertain slots of `v` with sample `i` of `stream`.
    #[inline(always)]
    pub fn draw(&self, key: [u32; 2], i: u64, stream: u32, v: &mut [f64]) {
        for (w, group) in self.uncertain.chunks(4).enumerate() {
            let words = sample_words(key, i, w as u32, stream);
            for (u, x) in group.iter().zip(words) {
                v[u.slot] = u.dist.quantile(unit_open(x));
            }
        }
    }

    /// The rig of a slot vector.
    #[inline(always)]
    pub fn rig(&self, v: &[f64]) -> Rig {
        Rig {
            hammer_mass: v[HAMMER_MASS],
            impact_velocity: v[IMPACT_VELOCITY],
            frequency: v[FREQUENCY],
            bit_modulus: v[BIT_MODULUS],
            bit_density: v[BIT_DENSITY],
            bit_area: v[BIT_AREA],
            rock_modulus: v[ROCK_MODULUS],
            rock_density: v[ROCK_DENSITY],
            rock_area: v[ROCK_AREA],
            specific_energy: v[SPECIFIC_ENERGY],
            threshold: v[THRESHOLD],
            hole_area: if self.hole_from_bit {
                v[BIT_AREA]
            } else {
                v[HOLE_AREA]
            },
        }
    }

    /// K at `wob` for a slot vector.
    #[inline(always)]
    pub fn stiffness(&self, v: &[f64], wob: f64) -> f64 {
        match &self.law {
            LawShape::Power => {
                // K = K_ref (wob/wob_ref)^p
                v[STIFFNESS_REF] * (wob / v[WOB_REF]).powf(v[EXPONENT])
            }
            LawShape::Table { wob: w } => {
                crate::model::drilling::table_interpolate(w, &v[TABLE_K..TABLE_K + w.len()], wob)
            }
        }
    }

    /// The stiffness law of a slot vector.
    pub fn law(&self, v: &[f64]) -> StiffnessLaw {
        match &self.law {
            LawShape::Power => StiffnessLaw::Power {
                stiffness_ref: v[STIFFNESS_REF],
                wob_ref: v[WOB_REF],
                exponent: v[EXPONENT],
            },
            LawShape::Table { wob } => StiffnessLaw::Table {
                wob: wob.clone(),
                stiffness: v[TABLE_K..TABLE_K + wob.len()].to_vec(),
            },
        }
    }

    /// The uncertain inputs' keys, in draw order.
    pub fn uncertain_keys(&self) -> Vec<String> {
        self.uncertain.iter().map(|u| u.key.clone()).collect()
    }
}

impl Space {
    /// Everything the `wob` command reports at `wob` for a slot vector (closed form), energy
    /// and ROP from `objective`.
    pub fn point(&self, v: &[f64], wob: f64, objective: Objective) -> crate::model::WobPoint {
        let rig = self.rig(v);
        let stiffness = self.stiffness(v, wob);
        crate::model::drilling::rig_point(&rig, stiffness, wob, objective)
    }

    /// Whether K depends on an uncertain input.
    pub fn law_uncertain(&self) -> bool {
        self.uncertain.iter().any(|u| u.slot >= STIFFNESS_REF)
    }
}

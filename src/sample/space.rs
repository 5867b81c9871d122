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
    /// What the closed form does not cover (another profile, an elastic hammer, finite gamma,
    /// a bit length): None for the paper's case, which the closed form evaluates.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics: Option<Physics>,
}

/// The slots of an elastic hammer (docs/model.md §2): its modulus and density are the bit's
/// slots where the configuration gives none.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HammerSlots {
    pub length: usize,
    pub area: usize,
    pub modulus: usize,
    pub density: usize,
}

/// How a configuration's blow goes beyond the closed form (docs/model.md §7, §8): a fixed
/// profile (`[pulse] spec`, `exp` by default) or an elastic hammer, and the slots of the
/// unloading slope gamma and of the bit length when they are given.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Physics {
    /// The incident profile when no elastic hammer is given.
    pub pulse: crate::model::Pulse,
    pub hammer: Option<HammerSlots>,
    pub gamma: Option<usize>,
    pub bit_length: Option<usize>,
    /// The step-doubling tables of `pulse`, built on first use and shared by every sample.
    #[serde(skip)]
    pub ladder: LadderCache,
}

/// A shared [`crate::model::Ladder`] that takes no part in comparisons (it is a cache of
/// `Physics::pulse`).
#[derive(Clone, Default)]
pub struct LadderCache(std::sync::Arc<std::sync::OnceLock<crate::model::Ladder>>);

impl PartialEq for LadderCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for LadderCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LadderCache")
    }
}

impl Physics {
    /// The elastic hammer of a slot vector.
    pub fn hammer(&self, v: &[f64]) -> Option<crate::model::drilling::ElasticHammer> {
        self.hammer.map(|h| crate::model::drilling::ElasticHammer {
            length: v[h.length],
            area: v[h.area],
            modulus: v[h.modulus],
            density: v[h.density],
        })
    }

    /// gamma of a slot vector (`inf` when not given: the paper's rigid unloading).
    pub fn gamma(&self, v: &[f64]) -> f64 {
        self.gamma.map_or(f64::INFINITY, |s| v[s])
    }

    /// Everything `wob` reports at `wob` for a slot vector whose rig is `rig` and stiffness
    /// `stiffness`: the blow on the solver it needs (model::drilling::Blow).
    fn point(
        &self,
        rig: &Rig,
        v: &[f64],
        stiffness: f64,
        wob: f64,
        objective: Objective,
    ) -> crate::model::WobPoint {
        use crate::model::drilling::{bit_round_trip, rig_point_blow, Blow};
        let gamma = self.gamma(v);
        if let Some(h) = self.hammer(v) {
            // The elastic hammer's stepped wave (docs/model.md §2), exact on the solver.
            let z = h.impedance_ratio(rig.bit_modulus, rig.bit_density, rig.bit_area);
            if !(crate::model::pulse::PARAMETER_RANGE.contains(&z)) {
                // Outside the range whose tables stay finite: a non-finite sample, counted.
                let mut p = rig_point_blow(rig, stiffness, wob, objective, &Blow::Closed);
                p.eta = f64::NAN;
                p.eta_frag = f64::NAN;
                p.energy = f64::NAN;
                p.rop = f64::NAN;
                return p;
            }
            if let Some(s) = self.bit_length {
                // The hammer, a bar, at the top of the bit (docs/model.md §8).
                let tau_b = bit_round_trip(rig, v[s]);
                let top = crate::model::Top::Bar { z };
                return rig_point_blow(
                    rig,
                    stiffness,
                    wob,
                    objective,
                    &Blow::Reflections { tau_b, gamma, top },
                );
            }
            // One sample is evaluated at many WOBs in a row (`wob`'s curve and sweet spot):
            // the table of the last z is kept per thread.
            thread_local! {
                static LAST: std::cell::RefCell<Option<(u64, crate::model::Incident)>> =
                    const { std::cell::RefCell::new(None) };
            }
            return LAST.with(|last| {
                let mut last = last.borrow_mut();
                if last.as_ref().is_none_or(|(bits, _)| *bits != z.to_bits()) {
                    let inc = crate::model::Pulse::Stepped { ratio: z }
                        .incident(crate::model::Steps::default());
                    *last = Some((z.to_bits(), inc));
                }
                let (_, inc) = last.as_ref().expect("just filled");
                rig_point_blow(
                    rig,
                    stiffness,
                    wob,
                    objective,
                    &Blow::Table {
                        incident: inc,
                        gamma,
                    },
                )
            });
        }
        if let Some(s) = self.bit_length {
            let tau_b = bit_round_trip(rig, v[s]);
            return rig_point_blow(
                rig,
                stiffness,
                wob,
                objective,
                &Blow::Reflections {
                    tau_b,
                    gamma,
                    top: match self.pulse {
                        crate::model::Pulse::Stepped { ratio } => {
                            crate::model::Top::Bar { z: ratio }
                        }
                        _ => crate::model::Top::Rigid,
                    },
                },
            );
        }
        if self.pulse.is_rigid_hammer() && gamma.is_infinite() {
            return rig_point_blow(rig, stiffness, wob, objective, &Blow::Closed);
        }
        let ladder = self.ladder.0.get_or_init(|| {
            crate::model::Ladder::new(&self.pulse, crate::model::pulse::DEFAULT_ACCURACY)
        });
        rig_point_blow(
            rig,
            stiffness,
            wob,
            objective,
            &Blow::Ladder { ladder, gamma },
        )
    }

    /// Why this blow has no GPU Monte Carlo kernel (shaders/monte_carlo.wgsl is the closed
    /// form), in words.
    pub fn why_cpu(&self) -> String {
        let mut parts = Vec::new();
        if self.hammer.is_some() {
            parts.push("an elastic hammer".to_string());
        } else if !self.pulse.is_rigid_hammer() {
            parts.push(format!("the pulse {}", self.pulse.spec()));
        }
        if self.gamma.is_some() {
            parts.push("interface.gamma".to_string());
        }
        if self.bit_length.is_some() {
            parts.push("bit.length".to_string());
        }
        parts.join(", ")
    }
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
        // An elastic hammer's mass is rho_h A_h L_h (docs/model.md §9.1).
        let hammer = self.physics.as_ref().and_then(|p| p.hammer(v));
        Rig {
            hammer_mass: hammer.map_or(v[HAMMER_MASS], |h| h.mass()),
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

    /// The least and the largest value slot `slot` takes over the draws: its distribution's
    /// support, or its fixed value twice.
    pub fn slot_range(&self, slot: usize) -> (f64, f64) {
        match self.uncertain.iter().find(|u| u.slot == slot) {
            Some(u) => u.dist.support(),
            None => (self.base[slot], self.base[slot]),
        }
    }

    /// The least and the largest K at `wob` over every draw of the law's inputs. The power law
    /// `K = K_ref (wob/wob_ref)^p` is monotone in each input with the others held, so both
    /// extremes lie at corners of the box of supports (ln K = ln K_ref + p ln(wob/wob_ref)); a
    /// table interpolates between its K, so its extremes are theirs.
    pub fn stiffness_range(&self, wob: f64) -> (f64, f64) {
        match &self.law {
            LawShape::Power => {
                let (k, w, p) = (
                    self.slot_range(STIFFNESS_REF),
                    self.slot_range(WOB_REF),
                    self.slot_range(EXPONENT),
                );
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for kr in [k.0, k.1] {
                    for wr in [w.0, w.1] {
                        for e in [p.0, p.1] {
                            let v = kr * (wob / wr).powf(e);
                            lo = lo.min(v);
                            hi = hi.max(v);
                        }
                    }
                }
                (lo, hi)
            }
            LawShape::Table { wob: w } => (0..w.len())
                .map(|k| self.slot_range(TABLE_K + k))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (l, h)| {
                    (a.min(l), b.max(h))
                }),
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
    /// Everything the `wob` command reports at `wob` for a slot vector (the closed form, or the
    /// solver `physics` needs), energy
    /// and ROP from `objective`.
    pub fn point(&self, v: &[f64], wob: f64, objective: Objective) -> crate::model::WobPoint {
        let rig = self.rig(v);
        let stiffness = self.stiffness(v, wob);
        match &self.physics {
            None => crate::model::drilling::rig_point(&rig, stiffness, wob, objective),
            Some(p) => p.point(&rig, v, stiffness, wob, objective),
        }
    }

    /// Whether K depends on an uncertain input.
    pub fn law_uncertain(&self) -> bool {
        self.uncertain.iter().any(|u| u.slot >= STIFFNESS_REF)
    }
}

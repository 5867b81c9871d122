//! A Saltelli design evaluated by an engine (docs/model.md §11): for each sample i, the input
//! vectors A_i (stream 0 of the generator), B_i (stream 1) and AB_i^j (A_i with uncertain
//! input j taken from B_i), each evaluated at one WOB or at its own sweet spot over a WOB
//! range. The kernel is `mc_sobol` (shaders/mc_sobol.wgsl, CPU twin engine::cpu::mc_sobol);
//! the indices are computed from its outputs by analysis::sobol.

use crate::model::Objective;
use crate::sample::space::Space;
use crate::sample::Axis;

pub use super::maximise::RangeEnd;

/// Which vectors of each sample a design evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vectors {
    /// A_i, B_i and every AB_i^j (`mc --sobol`): d + 2 vectors per sample.
    Saltelli,
    /// A_i alone (`mc --at sweet-spot`: the plain Monte Carlo sample i).
    A,
}

/// What `mc_sobol` evaluates.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolJob {
    pub space: Space,
    /// The WOB of every evaluation unless `at_spot`.
    pub wob: f64,
    /// Evaluate each vector at its own sweet spot over `range` (which must be given).
    pub at_spot: bool,
    /// The WOB range of the sweet-spot search; None: no search (no sweet-spot output).
    pub range: Option<Axis>,
    pub seed: u64,
    pub objective: Objective,
    pub vectors: Vectors,
    /// WOBs at which each vector's ROP is also returned (`wob --mc`'s bands; empty: none).
    pub curve: Vec<f64>,
}

impl SobolJob {
    /// Why the GPU kernel cannot evaluate this job, if it cannot: it is the closed form
    /// (shaders/mc_sobol.wgsl), with the power law or, at one WOB, any law.
    pub fn gpu_unsupported(&self) -> Option<String> {
        if !self.curve.is_empty() && self.range.is_none() {
            return Some("a ROP curve without a WOB range has no GPU kernel".into());
        }
        if let Some(ph) = &self.space.physics {
            return Some(format!(
                "{} needs the time-stepped solver, which has no GPU kernel",
                ph.why_cpu()
            ));
        }
        if self.range.is_some() && self.space.law != crate::sample::space::LawShape::Power {
            return Some(
                "the sweet-spot search with a table stiffness law has no GPU kernel".into(),
            );
        }
        None
    }

    /// Closed-form evaluations per vector: one, or the sweet-spot search's scan and
    /// refinement with a range (engine::maximise; about as many on the device).
    pub fn evaluations_per_vector(&self) -> u64 {
        match self.range {
            Some(_) => super::maximise::SCAN_POINTS as u64 + 64,
            None => 1,
        }
    }

    /// Vectors per sample: A, B and AB^j for every uncertain input, or A alone.
    pub fn per_sample(&self) -> usize {
        match self.vectors {
            Vectors::Saltelli => self.space.uncertain.len() + 2,
            Vectors::A => 1,
        }
    }
}

/// One evaluated vector: the five quantities of engine::mc (the objective's efficiency, kappa,
/// lambda, energy, ROP) at the vector's WOB, and with a range its sweet-spot WOB and where
/// that lies (None: inside the range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignPoint {
    pub q: [f64; 5],
    /// The sweet-spot WOB (NaN without a range).
    pub spot_wob: f64,
    pub end: Option<RangeEnd>,
}

/// The evaluated vectors of a range of samples: `points[(i - first) * per_sample + v]` with
/// v = 0 for A_i, 1 for B_i and 2 + j for AB_i^j.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolDesign {
    pub first: u64,
    pub per_sample: usize,
    pub points: Vec<DesignPoint>,
    /// Each vector's ROP at the job's `curve` WOBs, `curve.len()` per vector in vector order.
    pub curves: Vec<f64>,
    /// How closely the engine's maximiser places a flat maximum, relative: a spread of the
    /// sweet-spot WOB below this fraction of its mean is that error, not a dependence on the
    /// inputs (engine::maximise::SPOT_RESOLUTION on the CPU; the device's is coarser).
    pub spot_resolution: f64,
}

impl SobolDesign {
    /// The vectors of sample `i`.
    pub fn sample(&self, i: u64) -> &[DesignPoint] {
        let k = (i - self.first) as usize * self.per_sample;
        &self.points[k..k + self.per_sample]
    }

    /// The ROP curve of vector `t` (its index in `points`), `m` WOBs long.
    pub fn curve(&self, t: usize, m: usize) -> &[f64] {
        &self.curves[t * m..(t + 1) * m]
    }

    /// Samples held.
    pub fn samples(&self) -> u64 {
        (self.points.len() / self.per_sample.max(1)) as u64
    }
}

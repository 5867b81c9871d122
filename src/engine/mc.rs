//! Monte Carlo over the uncertain inputs of a configuration at one WOB: what to run (`McJob`)
//! and what comes back (`McSummary`), reduced where the samples are evaluated.
//!
//! Samples are processed in blocks of `MC_BLOCK` consecutive indices; block `b` holds samples
//! `[b B, min((b+1) B, n))`. Inside a block the shifted sums `sum (x - s)` and `sum (x - s)^2`
//! (shift `s` = the quantity at the nominal inputs, near the mean, so the variance formula
//! `(S2 - S1^2/n)/(n-1)` does not cancel catastrophically) are accumulated in f64 in eight
//! interleaved lanes (sample `k` of the block in lane `k mod 8`, each lane in index order, so
//! that the CPU sums a vector register at a time: engine::mc_block); each lane's sums then go
//! into exact accumulators (analysis::stats::ExactSum), and counts are integers. Every merge is therefore exact: the summary of a set of blocks is the same for any
//! thread count, chunking, device split or shard split.

use serde::{Deserialize, Serialize};

use crate::analysis::stats::{ExactSum, Histogram, Sketch};
use crate::model::Objective;
use crate::sample::rng::seed_key;
use crate::sample::space::Space;

/// Samples per block (the unit of work, of shards and of the per-block f64 sums).
pub const MC_BLOCK: u64 = 4096;
/// Bins of the fixed eta histogram over [0, 1] (eta is a fraction of the incident energy).
pub const ETA_BINS: usize = 1000;

/// The reduced quantities, in this order (the first is the objective's efficiency: "eta" or
/// "eta_frag", `mc_quantities`).
pub const MC_QUANTITIES: [&str; 5] = ["eta", "kappa", "lambda", "energy", "rop"];

/// The names of the reduced quantities of a run of `objective`.
pub fn mc_quantities(objective: Objective) -> [&'static str; 5] {
    let mut q = MC_QUANTITIES;
    q[0] = objective.name();
    q
}

/// A Monte Carlo run: the space of inputs, the WOB, the seed and the sample count.
#[derive(Debug, Clone, PartialEq)]
pub struct McJob {
    pub space: Space,
    pub wob: f64,
    pub seed: u64,
    pub n: u64,
    /// The efficiency reduced as the first quantity, and from which the energy and the ROP
    /// come (docs/model.md §6).
    pub objective: Objective,
    /// The quantities at the nominal inputs (the shifts of the sums).
    pub shift: [f64; 5],
}

impl McJob {
    /// A run of the paper's objective, eta.
    pub fn new(space: Space, wob: f64, seed: u64, n: u64) -> McJob {
        McJob::with_objective(space, wob, seed, n, Objective::Eta)
    }

    /// A run whose first quantity, energy and ROP come from `objective`.
    pub fn with_objective(
        space: Space,
        wob: f64,
        seed: u64,
        n: u64,
        objective: Objective,
    ) -> McJob {
        let p = space.point(&space.base, wob, objective);
        let shift = [
            objective.pick(p.eta, p.eta_frag),
            p.kappa,
            p.lambda,
            p.energy,
            p.rop,
        ];
        McJob {
            space,
            wob,
            seed,
            n,
            objective,
            shift,
        }
    }

    pub fn key(&self) -> [u32; 2] {
        seed_key(self.seed)
    }

    pub fn blocks(&self) -> u64 {
        self.n.div_ceil(MC_BLOCK)
    }

    /// The samples of block `b`.
    pub fn block_samples(&self, b: u64) -> std::ops::Range<u64> {
        b * MC_BLOCK..((b + 1) * MC_BLOCK).min(self.n)
    }

    /// Blocks of shard `i` (0-based) of `count`: contiguous, as even as whole blocks allow.
    pub fn shard_blocks(&self, i: u64, count: u64) -> std::ops::Range<u64> {
        let nb = self.blocks();
        (nb * i / count)..(nb * (i + 1) / count)
    }

    pub fn empty_summary(&self) -> McSummary {
        McSummary {
            n: 0,
            nonfinite: 0,
            shift: self.shift,
            quantities: Default::default(),
            eta_hist: Histogram::new(0.0, 1.0, ETA_BINS),
        }
    }
}

/// Mergeable statistics of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantityAcc {
    /// `sum (x - shift)` and `sum (x - shift)^2`, exact.
    pub s1: ExactSum,
    pub s2: ExactSum,
    pub min: f64,
    pub max: f64,
    pub sketch: Sketch,
}

impl Default for QuantityAcc {
    fn default() -> Self {
        QuantityAcc {
            s1: ExactSum::new(),
            s2: ExactSum::new(),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sketch: Sketch::default(),
        }
    }
}

impl QuantityAcc {
    pub fn merge(&mut self, o: &QuantityAcc) {
        self.s1.merge(&o.s1);
        self.s2.merge(&o.s2);
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        self.sketch.merge(&o.sketch);
    }
}

/// What a Monte Carlo run (or a part of one) returns.
#[derive(Debug, Clone, PartialEq)]
pub struct McSummary {
    /// Samples reduced (non-finite ones excluded).
    pub n: u64,
    /// Samples whose outputs were not finite (an input drawn at an extreme), left out.
    pub nonfinite: u64,
    pub shift: [f64; 5],
    pub quantities: [QuantityAcc; 5],
    pub eta_hist: Histogram,
}

/// The statistics of one quantity, as reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuantityStats {
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    pub p5: f64,
    pub p10: f64,
    pub p50: f64,
    pub p90: f64,
    pub p95: f64,
}

impl McSummary {
    /// Exact merge (see the module notes): the order does not matter.
    pub fn merge(&mut self, o: &McSummary) {
        self.n += o.n;
        self.nonfinite += o.nonfinite;
        for (a, b) in self.quantities.iter_mut().zip(&o.quantities) {
            a.merge(b);
        }
        self.eta_hist.merge(&o.eta_hist);
    }

    /// Mean, standard deviation (n - 1) and sketch percentiles of quantity `q`.
    pub fn stats(&self, q: usize) -> QuantityStats {
        let a = &self.quantities[q];
        let n = self.n as f64;
        let (s1, s2) = (a.s1.value(), a.s2.value());
        let mean = self.shift[q] + s1 / n;
        let var = if self.n > 1 {
            ((s2 - s1 * s1 / n) / (n - 1.0)).max(0.0)
        } else {
            0.0
        };
        let p = |x: f64| a.sketch.quantile(x, a.min, a.max);
        QuantityStats {
            mean,
            std: var.sqrt(),
            min: a.min,
            max: a.max,
            p5: p(0.05),
            p10: p(0.10),
            p50: p(0.50),
            p90: p(0.90),
            p95: p(0.95),
        }
    }

    /// The serialisable form (exact partial sums and sparse counts), for shards.
    pub fn to_parts(&self) -> SummaryParts {
        SummaryParts {
            n: self.n,
            nonfinite: self.nonfinite,
            shift: self.shift,
            quantities: self
                .quantities
                .iter()
                .map(|a| QuantityParts {
                    s1: a.s1.clone(),
                    s2: a.s2.clone(),
                    min: (a.min <= a.max).then_some(a.min),
                    max: (a.min <= a.max).then_some(a.max),
                    sketch: a.sketch.sparse(),
                })
                .collect(),
            eta_hist: self.eta_hist.clone(),
        }
    }

    pub fn from_parts(p: &SummaryParts) -> Option<McSummary> {
        if p.quantities.len() != 5 || p.eta_hist.counts.len() != ETA_BINS {
            return None;
        }
        let mut quantities: [QuantityAcc; 5] = Default::default();
        for (q, s) in quantities.iter_mut().zip(&p.quantities) {
            *q = QuantityAcc {
                s1: s.s1.clone(),
                s2: s.s2.clone(),
                min: s.min.unwrap_or(f64::INFINITY),
                max: s.max.unwrap_or(f64::NEG_INFINITY),
                sketch: Sketch::from_sparse(&s.sketch)?,
            };
        }
        Some(McSummary {
            n: p.n,
            nonfinite: p.nonfinite,
            shift: p.shift,
            quantities,
            eta_hist: p.eta_hist.clone(),
        })
    }
}

/// `McSummary` as JSON: the exact partial sums (f64 round-trips through JSON) and sparse counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryParts {
    pub n: u64,
    pub nonfinite: u64,
    pub shift: [f64; 5],
    pub quantities: Vec<QuantityParts>,
    pub eta_hist: Histogram,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuantityParts {
    pub s1: ExactSum,
    pub s2: ExactSum,
    /// None when the part holds no sample.
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub sketch: Vec<[u64; 2]>,
}

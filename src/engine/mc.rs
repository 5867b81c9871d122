//! Monte Carlo over the uncertain inputs of a configuration at one WOB: what to run (`McJob`)
//! and what comes back (`McSummary`), reduced where the samples are evaluated.
//!
//! Samples are processed in blocks of `MC_BLOCK` consecutive indices; block `b` holds samples
//! `[b B, min((b+1) B, n))`. Inside a block the shifted sums `sum (x - s)` and `sum (x - s)^2`
//! (shift `s` = the quantity at the nominal inputs, near the mean, so the variance formula
//! `(S2 - S1^2/n)/(n-1)` does not cancel catastrophically) are accumulated in f64 in eight
//! interleaved lanes (sample `k` of the block in lane `k mod 8`, each lane in index order, so
//! that the CPU sums a vector register at a time: engine::mc_block); each lane's sums then go
//! into exact accumulators (numeric::reduce::ExactSum), and counts are integers. Every merge is therefore exact: the summary of a set of blocks is the same for any
//! thread count, chunking, device split or shard split.

use serde::{Deserialize, Serialize};

use crate::model::Objective;
use crate::numeric::reduce::{ExactSum, Histogram, Sketch};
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

    /// Blocks of shard `i` (0-based) of `count`: contiguous, as even as whole blocks allow
    /// (in u128: `nb i` overflows u64 for the largest counts).
    pub fn shard_blocks(&self, i: u64, count: u64) -> std::ops::Range<u64> {
        let nb = self.blocks() as u128;
        let at = |k: u64| (nb * k as u128 / count as u128) as u64;
        at(i)..at(i + 1)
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

    /// Adds one sample's five quantities (the scalar path, for runs whose samples are not
    /// evaluated in blocks, e.g. each at its own sweet spot): the same sums, sketches and eta
    /// histogram as the block reduction; a sample with a non-finite quantity is counted apart.
    pub fn push(&mut self, x: [f64; 5]) {
        if !x.iter().all(|v| v.is_finite()) {
            self.nonfinite += 1;
            return;
        }
        self.n += 1;
        for ((a, &v), &shift) in self.quantities.iter_mut().zip(&x).zip(&self.shift) {
            let d = v - shift;
            a.s1.add(d);
            a.s2.add(d * d);
            a.min = a.min.min(v);
            a.max = a.max.max(v);
            a.sketch.counts[crate::numeric::reduce::sketch_bucket(v)] += 1;
        }
        let b = self.eta_hist.bin(x[0]);
        self.eta_hist.counts[b] += 1;
    }

    /// `merge` that refuses (naming the counter) when a count would overflow u64; `self` is
    /// unchanged then.
    pub fn checked_merge(&mut self, o: &McSummary) -> Result<(), &'static str> {
        fn add(a: &[u64], b: &[u64]) -> Option<Vec<u64>> {
            a.iter().zip(b).map(|(x, y)| x.checked_add(*y)).collect()
        }
        let n = self.n.checked_add(o.n).ok_or("the sample count")?;
        let nonfinite = self
            .nonfinite
            .checked_add(o.nonfinite)
            .ok_or("the non-finite count")?;
        let hist = add(&self.eta_hist.counts, &o.eta_hist.counts).ok_or("the eta histogram")?;
        let mut sketches = Vec::with_capacity(self.quantities.len());
        for (a, b) in self.quantities.iter().zip(&o.quantities) {
            sketches.push(add(&a.sketch.counts, &b.sketch.counts).ok_or("a sketch count")?);
        }
        self.n = n;
        self.nonfinite = nonfinite;
        self.eta_hist.counts = hist;
        for ((a, b), counts) in self.quantities.iter_mut().zip(&o.quantities).zip(sketches) {
            a.s1.merge(&b.s1);
            a.s2.merge(&b.s2);
            a.min = a.min.min(b.min);
            a.max = a.max.max(b.max);
            a.sketch.counts = counts;
        }
        Ok(())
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

/// The kind tag of a Monte Carlo shard file.
pub const MC_SHARD_KIND: &str = "sweetspot-mc-shard";

/// What defines the samples of a run, and so its identity (engine::shard): the program, the
/// seed, the sample count, the WOB and every value of the configuration (the slots and the
/// distributions of `Space`; the file's name is not part of it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McInputs {
    pub program: String,
    pub seed: u64,
    pub n: u64,
    pub wob: f64,
    pub space: serde_json::Value,
    /// The efficiency the run reduces (docs/model.md §6); left out of the file for eta, so the
    /// identity of a run of the paper's objective is what it was before the choice existed.
    #[serde(default, skip_serializing_if = "Objective::is_eta")]
    pub objective: Objective,
}

impl McInputs {
    pub fn of(job: &McJob) -> McInputs {
        McInputs {
            program: super::shard::PROGRAM.to_string(),
            seed: job.seed,
            n: job.n,
            wob: job.wob,
            space: serde_json::to_value(&job.space).expect("plain data serialises"),
            objective: job.objective,
        }
    }

    /// The first input in which `self` differs from the run's `run`, as a sentence.
    pub fn difference(&self, run: &McInputs) -> Option<String> {
        if self.program != run.program {
            return Some(format!(
                "written by {}, the run by {}",
                self.program, run.program
            ));
        }
        if self.seed != run.seed {
            return Some(format!(
                "seed {} differs from the run's {}",
                self.seed, run.seed
            ));
        }
        if self.n != run.n {
            return Some(format!("-n {} differs from the run's {}", self.n, run.n));
        }
        if self.wob.to_bits() != run.wob.to_bits() {
            return Some(format!(
                "WOB {} N differs from the run's {} N",
                self.wob, run.wob
            ));
        }
        if self.objective != run.objective {
            return Some(format!(
                "objective {} differs from the run's {}",
                self.objective.name(),
                run.objective.name()
            ));
        }
        if self.space != run.space {
            return Some("its configuration values differ from the run's".into());
        }
        None
    }
}

/// One shard of a Monte Carlo run as a file (`mc --shard I/N -o FILE.json`): the run's inputs
/// and identity, which blocks it holds, its mergeable summary, and a checksum over all of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McShard {
    pub kind: String,
    pub version: u32,
    /// `digest(inputs)` (engine::shard): equal for all shards of one run.
    pub run: String,
    pub inputs: McInputs,
    /// The configuration file and the uncertain keys, for the report, and the engine that
    /// evaluated the shard (none of them part of the identity).
    pub config: String,
    pub uncertain: Vec<String>,
    pub engine: String,
    /// `[I, N]`: shard I (1-based) of N.
    pub shard: [u64; 2],
    /// The blocks `[first, end)` of the shard (McJob::shard_blocks).
    pub blocks: [u64; 2],
    pub summary: SummaryParts,
    /// `digest` of this document with `checksum` empty.
    pub checksum: String,
}

impl McShard {
    /// The shard `[index, count]` of `job` holding `blocks`, sealed with its checksum.
    pub fn new(
        job: &McJob,
        config: &str,
        engine: &str,
        shard: [u64; 2],
        blocks: std::ops::Range<u64>,
        summary: &McSummary,
    ) -> McShard {
        let inputs = McInputs::of(job);
        McShard {
            kind: MC_SHARD_KIND.into(),
            version: super::shard::FORMAT_VERSION,
            run: super::shard::digest(&inputs),
            inputs,
            config: config.into(),
            uncertain: job.space.uncertain_keys(),
            engine: engine.into(),
            shard,
            blocks: [blocks.start, blocks.end],
            summary: summary.to_parts(),
            checksum: String::new(),
        }
        .sealed()
    }

    /// The checksum this document should carry.
    pub fn expected_checksum(&self) -> String {
        let mut copy = self.clone();
        copy.checksum.clear();
        super::shard::digest(&copy)
    }

    /// With its checksum (re)computed.
    pub fn sealed(mut self) -> McShard {
        self.checksum = self.expected_checksum();
        self
    }

    /// Checks a shard on its own: its format, its checksum, its identity against its inputs,
    /// its blocks against its shard index, and that its counts add up; returns its summary.
    pub fn verify(&self) -> Result<McSummary, String> {
        if self.kind != MC_SHARD_KIND {
            return Err(format!("is not an mc shard (kind {:?})", self.kind));
        }
        if self.version != super::shard::FORMAT_VERSION {
            return Err(format!(
                "has format version {}, this program reads {}",
                self.version,
                super::shard::FORMAT_VERSION
            ));
        }
        let sum = self.expected_checksum();
        if self.checksum != sum {
            return Err(format!(
                "checksum {} does not match its contents ({sum}): the file was changed after it was written",
                self.checksum
            ));
        }
        let id = super::shard::digest(&self.inputs);
        if self.run != id {
            return Err(format!(
                "run identity {} does not match its inputs ({id})",
                self.run
            ));
        }
        let [i, count] = self.shard;
        if i == 0 || i > count {
            return Err(format!("shard {i}/{count} is not in 1..={count}"));
        }
        let nb = self.inputs.n.div_ceil(MC_BLOCK) as u128;
        // McJob::shard_blocks (without the job).
        let at = |k: u64| (nb * k as u128 / count as u128) as u64;
        let (lo, hi) = (at(i - 1), at(i));
        if self.blocks != [lo, hi] {
            return Err(format!(
                "holds blocks {}..{}, shard {i}/{count} of -n {} is blocks {lo}..{hi}",
                self.blocks[0], self.blocks[1], self.inputs.n
            ));
        }
        let end = |b: u64| b.saturating_mul(MC_BLOCK).min(self.inputs.n);
        let samples = end(hi) - end(lo);
        let p = &self.summary;
        let counted = p.n.checked_add(p.nonfinite);
        if counted != Some(samples) {
            return Err(format!(
                "counts {} + {} non-finite samples, its blocks hold {samples}",
                p.n, p.nonfinite
            ));
        }
        match checked_total(p.eta_hist.counts.iter().copied()) {
            Some(t) if t == p.n => {}
            Some(t) => return Err(format!("eta histogram holds {t} samples, not {}", p.n)),
            None => return Err("eta histogram counts overflow".into()),
        }
        if p.quantities.len() != MC_QUANTITIES.len() {
            return Err(format!(
                "has {} quantities, not {}",
                p.quantities.len(),
                MC_QUANTITIES.len()
            ));
        }
        for (q, name) in p.quantities.iter().zip(MC_QUANTITIES) {
            match checked_total(q.sketch.iter().map(|&[_, c]| c)) {
                Some(t) if t == p.n => {}
                Some(t) => return Err(format!("{name} sketch holds {t} samples, not {}", p.n)),
                None => return Err(format!("{name} sketch counts overflow")),
            }
        }
        McSummary::from_parts(p).ok_or_else(|| "has a damaged summary".to_string())
    }

    /// The whole run as one shard (`merge -o FILE.json`): `parts`' inputs with `total`.
    pub fn whole(part: &McShard, total: &McSummary) -> McShard {
        McShard {
            shard: [1, 1],
            blocks: [0, part.inputs.n.div_ceil(MC_BLOCK)],
            summary: total.to_parts(),
            ..part.clone()
        }
        .sealed()
    }
}

/// Merges the shards of one run: every shard verified (McShard::verify), their inputs equal to
/// the run's (those most of them share), shards 1..=N each once; the merge is exact.
pub fn merge_shards(shards: &[McShard]) -> Result<McSummary, super::shard::MergeError> {
    use super::shard::{check_cover, reference, MergeError};
    let inputs: Vec<String> = shards
        .iter()
        .map(|s| super::shard::canonical(&s.inputs))
        .collect();
    let r = reference(&inputs);
    let mut summaries = Vec::with_capacity(shards.len());
    for (p, s) in shards.iter().enumerate() {
        if let Some(d) = s.inputs.difference(&shards[r].inputs) {
            return Err(MergeError::of(p, d));
        }
        summaries.push(s.verify().map_err(|e| MergeError::of(p, e))?);
    }
    let split: Vec<[u64; 2]> = shards.iter().map(|s| s.shard).collect();
    check_cover(&split, r)?;
    let mut total = summaries[0].clone();
    for (p, s) in summaries.iter().enumerate().skip(1) {
        total
            .checked_merge(s)
            .map_err(|what| MergeError::of(p, format!("merging it overflows {what}")))?;
    }
    Ok(total)
}

/// The sum of counts, None when it overflows u64.
fn checked_total(counts: impl IntoIterator<Item = u64>) -> Option<u64> {
    counts
        .into_iter()
        .try_fold(0u64, |acc, c| acc.checked_add(c))
}

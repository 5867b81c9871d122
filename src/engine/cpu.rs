//! The CPU engine: every kernel on all cores with rayon, in f64.
//! Each function here is the twin of the shader of the same name in shaders/.

use std::ops::Range;

use rayon::prelude::*;

use super::lanes::{closed_form_row, Lambdas};
use super::mc::{McJob, McSummary};
use super::transient_lanes::transient_cases;
use super::{Backend, Batch, Cases, Engine, EngineError};
use crate::analysis::stats::sketch_bucket;
use crate::model::drilling::rop_from_energy;
use crate::model::{self, Law};

/// Runs batches on the rayon thread pool.
#[derive(Debug, Default, Clone)]
pub struct CpuEngine;

impl Engine for CpuEngine {
    fn backend(&self) -> Backend {
        Backend::Cpu
    }

    fn describe(&self) -> String {
        format!("cpu ({} threads)", rayon::current_num_threads())
    }

    fn evaluate(&self, batch: &Batch) -> Result<Vec<f32>, EngineError> {
        let mut out = output_buffer(batch.len());
        if batch.model.uses_closed_form() {
            closed_form(batch, &mut out);
        } else {
            transient(batch, &mut out);
        }
        Ok(out)
    }

    fn monte_carlo(&self, job: &McJob, blocks: Range<u64>) -> Result<McSummary, EngineError> {
        Ok(monte_carlo(job, blocks))
    }
}

/// A zeroed buffer of `n` values for a result. Large ones are backed by transparent huge pages
/// where the kernel offers them on request (Linux `madvise`): a 64 MiB map then takes 32 page
/// faults instead of 16384, which is about a tenth of the closed form's time at 4096 x 4096.
pub fn output_buffer(n: usize) -> Vec<f32> {
    let mut v: Vec<f32> = Vec::with_capacity(n);
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = n * std::mem::size_of::<f32>();
        if bytes >= 2 * HUGE {
            // The whole huge pages inside the allocation (madvise needs an aligned start).
            let start = v.as_mut_ptr() as usize;
            let first = start.next_multiple_of(HUGE);
            let end = (start + bytes) / HUGE * HUGE;
            if end > first {
                // SAFETY: [first, end) lies inside the allocation just made and not yet
                // touched; MADV_HUGEPAGE is only advice and leaves its contents as they are.
                unsafe {
                    libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
                }
            }
        }
    }
    v.resize(n, 0.0);
    v
}

/// Twin of shaders/closed_form.wgsl: the closed form of `batch.quantity` for every case,
/// in f64 lanes (engine::lanes) rounded to f32.
pub fn closed_form(batch: &Batch, out: &mut [f32]) {
    let q = batch.quantity;
    match &batch.cases {
        Cases::Grid(g) => {
            // The kappa axis is shared by every row: compute its points once.
            let kappas = g.kappa.values();
            out.par_chunks_mut(g.kappa.n)
                .enumerate()
                .for_each(|(row, line)| {
                    closed_form_row(q, &kappas, Lambdas::Row(g.lambda.value(row)), line);
                });
        }
        Cases::List(list) => {
            out.par_chunks_mut(LIST_CHUNK)
                .zip(list.par_chunks(LIST_CHUNK))
                .for_each(|(o, cases)| {
                    let kappas: Vec<f64> = cases.iter().map(|c| c.kappa).collect();
                    let lambdas: Vec<f64> = cases.iter().map(|c| c.lambda).collect();
                    closed_form_row(q, &kappas, Lambdas::Each(&lambdas), o);
                });
        }
    }
}

/// Cases per task for lists.
const LIST_CHUNK: usize = 4096;
/// eta for each (kappa, lambda) pair: the batch closed-form kernel of the Monte Carlo path.
/// The vector-lane closed form (engine::lanes), in f64, on the best instruction set here.
#[inline]
pub fn closed_form_eta_batch(kappa: &[f64], lambda: &[f64], eta: &mut [f64]) {
    super::lanes::closed_form_eta_f64(kappa, lambda, eta);
}

/// Per-worker state of `monte_carlo`: the running summary and the block's scratch arrays,
/// structure-of-arrays (one column per input slot, one per quantity) so that each pass is a
/// loop over the block that the compiler can vectorise.
struct Worker {
    summary: McSummary,
    /// Per-sample slot vector, for the stiffness law when it is uncertain.
    slots: Vec<f64>,
    /// Column `s` holds slot `s` for every sample of the block (fixed slots filled once).
    cols: Vec<Vec<f64>>,
    /// The four Philox output words of each sample.
    words: [Vec<u32>; 4],
    kappa: Vec<f64>,
    lambda: Vec<f64>,
    energy: Vec<f64>,
    threshold: Vec<f64>,
    factor: Vec<f64>,
    eta: Vec<f64>,
    /// The five reduced quantities per sample and their sketch buckets.
    q: [Vec<f64>; 5],
    bucket: [Vec<u32>; 5],
    bin: Vec<u32>,
}

impl Worker {
    fn new(job: &McJob) -> Worker {
        let b = super::mc::MC_BLOCK as usize;
        let f = || vec![0.0; b];
        let u = || vec![0u32; b];
        Worker {
            summary: job.empty_summary(),
            slots: job.space.base.clone(),
            cols: job.space.base.iter().map(|&v| vec![v; b]).collect(),
            words: [u(), u(), u(), u()],
            kappa: f(),
            lambda: f(),
            energy: f(),
            threshold: f(),
            factor: f(),
            eta: f(),
            q: [f(), f(), f(), f(), f()],
            bucket: [u(), u(), u(), u(), u()],
            bin: u(),
        }
    }
}

/// Twin of shaders/monte_carlo.wgsl: the summary of blocks `blocks` of `job` (engine::mc).
/// Blocks run in parallel; each is generated, evaluated and reduced in three passes over
/// `MC_BLOCK` samples, so memory is flat in the sample count.
pub fn monte_carlo(job: &McJob, blocks: Range<u64>) -> McSummary {
    let blocks = blocks.start..blocks.end.min(job.blocks());
    let nb = blocks.end.saturating_sub(blocks.start);
    // Contiguous runs of blocks, a few per thread, each with one set of accumulators. How the
    // blocks are split does not change the result: every merge is exact (engine::mc).
    let parts = nb.min(4 * rayon::current_num_threads() as u64).max(1);
    let isa = super::lanes::best_isa();
    (0..parts)
        .into_par_iter()
        .map(|p| {
            let mut w = Worker::new(job);
            for b in blocks.start + nb * p / parts..blocks.start + nb * (p + 1) / parts {
                mc_block_dispatch(isa, job, b, &mut w);
            }
            w.summary
        })
        .reduce(
            || job.empty_summary(),
            |mut a, b| {
                a.merge(&b);
                a
            },
        )
}

/// `mc_block` compiled for each instruction set (so that its passes over the block vectorise
/// with the CPU's widest lanes; no fused multiply-add is introduced, so the numbers are the
/// same on every path), chosen at run time.
macro_rules! mc_block_for {
    ($name:ident, $($feature:literal),*) => {
        $(#[target_feature(enable = $feature)])*
        unsafe fn $name(job: &McJob, b: u64, w: &mut Worker) {
            mc_block(job, b, w)
        }
    };
}
mc_block_for!(mc_block_avx512, "avx512f", "avx512dq", "fma");
mc_block_for!(mc_block_avx2, "avx2", "fma");

fn mc_block_dispatch(isa: super::lanes::Isa, job: &McJob, b: u64, w: &mut Worker) {
    use super::lanes::Isa;
    // SAFETY: `isa` was detected on this CPU (lanes::best_isa).
    unsafe {
        match isa {
            Isa::Avx512 => mc_block_avx512(job, b, w),
            Isa::Avx2 => mc_block_avx2(job, b, w),
            Isa::Plain => mc_block(job, b, w),
        }
    }
}

#[inline(always)]
fn mc_block(job: &McJob, b: u64, w: &mut Worker) {
    use crate::sample::rng::sample_words;
    use crate::sample::space::{
        BIT_AREA, BIT_DENSITY, BIT_MODULUS, FREQUENCY, HAMMER_MASS, HOLE_AREA, IMPACT_VELOCITY,
        ROCK_AREA, ROCK_DENSITY, ROCK_MODULUS, SPECIFIC_ENERGY, THRESHOLD,
    };
    let space = &job.space;
    let key = job.key();
    let samples = job.block_samples(b);
    let len = (samples.end - samples.start) as usize;
    let i0 = samples.start;
    // 1. Draw the inputs (sample i depends only on (seed, i); space.rs describes the words):
    //    Philox words for the whole block, then each input's inverse CDF over its column.
    for (g, group) in space.uncertain.chunks(4).enumerate() {
        let [w0, w1, w2, w3] = &mut w.words;
        let (w0, w1, w2, w3) = (
            &mut w0[..len],
            &mut w1[..len],
            &mut w2[..len],
            &mut w3[..len],
        );
        for k in 0..len {
            let x = sample_words(key, i0 + k as u64, g as u32, 0);
            w0[k] = x[0];
            w1[k] = x[1];
            w2[k] = x[2];
            w3[k] = x[3];
        }
        for (lane, u) in group.iter().enumerate() {
            u.dist
                .quantiles_into(&w.words[lane][..len], &mut w.cols[u.slot][..len]);
        }
    }
    // The groups (P 11), energy and ROP factor per sample, from the columns (Rig's formulas).
    let c = &w.cols;
    let hole = if space.hole_from_bit {
        BIT_AREA
    } else {
        HOLE_AREA
    };
    let stiffness_fixed = (!space.law_uncertain()).then(|| space.stiffness(&space.base, job.wob));
    let col = |s: usize| &c[s][..len];
    let (hm, v0, fr) = (col(HAMMER_MASS), col(IMPACT_VELOCITY), col(FREQUENCY));
    let (eb, rb, ab) = (col(BIT_MODULUS), col(BIT_DENSITY), col(BIT_AREA));
    let (er, rr, ar) = (col(ROCK_MODULUS), col(ROCK_DENSITY), col(ROCK_AREA));
    let (se, th, ah) = (col(SPECIFIC_ENERGY), col(THRESHOLD), col(hole));
    let kappa = &mut w.kappa[..len];
    let lambda = &mut w.lambda[..len];
    let energy = &mut w.energy[..len];
    let threshold = &mut w.threshold[..len];
    let factor = &mut w.factor[..len];
    let stiffness = &mut w.eta[..len]; // scratch until the closed form overwrites it
    match stiffness_fixed {
        Some(s) => stiffness.fill(s),
        None => {
            for (k, st) in stiffness.iter_mut().enumerate() {
                for u in &space.uncertain {
                    w.slots[u.slot] = c[u.slot][k];
                }
                *st = space.stiffness(&w.slots, job.wob);
            }
        }
    }
    for k in 0..len {
        let rig = crate::model::Rig {
            hammer_mass: hm[k],
            impact_velocity: v0[k],
            frequency: fr[k],
            bit_modulus: eb[k],
            bit_density: rb[k],
            bit_area: ab[k],
            rock_modulus: er[k],
            rock_density: rr[k],
            rock_area: ar[k],
            specific_energy: se[k],
            threshold: th[k],
            hole_area: ah[k],
        };
        let g = rig.groups(stiffness[k]);
        kappa[k] = g.kappa;
        lambda[k] = g.lambda;
        energy[k] = rig.impact_energy();
        threshold[k] = rig.threshold;
        factor[k] = rig.rop_factor();
    }
    // 2. The closed form, batched.
    closed_form_eta_batch(&w.kappa[..len], &w.lambda[..len], &mut w.eta[..len]);
    // 3. Reduce. The quantities and their sketch buckets and histogram bins as columns, then
    //    shifted sums in index order, extremes and counts (non-finite samples left out).
    {
        let [qe, qk, ql, qn, qr] = &mut w.q;
        let (qe, qk, ql, qn, qr) = (
            &mut qe[..len],
            &mut qk[..len],
            &mut ql[..len],
            &mut qn[..len],
            &mut qr[..len],
        );
        let (eta, kappa, lambda) = (&w.eta[..len], &w.kappa[..len], &w.lambda[..len]);
        let (e0, th, fa) = (&w.energy[..len], &w.threshold[..len], &w.factor[..len]);
        for k in 0..len {
            let energy = eta[k] * e0[k];
            qe[k] = eta[k];
            qk[k] = kappa[k];
            ql[k] = lambda[k];
            qn[k] = energy;
            qr[k] = rop_from_energy(energy, th[k], fa[k]);
        }
    }
    for (q, bk) in w.q.iter().zip(w.bucket.iter_mut()) {
        for (b, &x) in bk[..len].iter_mut().zip(&q[..len]) {
            *b = sketch_bucket(x) as u32;
        }
    }
    let s = &mut w.summary;
    for (b, &x) in w.bin[..len].iter_mut().zip(&w.q[0][..len]) {
        *b = s.eta_hist.bin(x) as u32;
    }
    let sh = job.shift;
    let mut s1 = [0.0f64; 5];
    let mut s2 = [0.0f64; 5];
    let mut lo = [f64::INFINITY; 5];
    let mut hi = [f64::NEG_INFINITY; 5];
    let mut good = 0u64;
    for k in 0..len {
        let q = [w.q[0][k], w.q[1][k], w.q[2][k], w.q[3][k], w.q[4][k]];
        if !q.iter().all(|x| x.is_finite()) {
            s.nonfinite += 1;
            continue;
        }
        good += 1;
        for j in 0..5 {
            let d = q[j] - sh[j];
            s1[j] += d;
            s2[j] += d * d;
            lo[j] = lo[j].min(q[j]);
            hi[j] = hi[j].max(q[j]);
            s.quantities[j].sketch.counts[w.bucket[j][k] as usize] += 1;
        }
        s.eta_hist.counts[w.bin[k] as usize] += 1;
    }
    s.n += good;
    for j in 0..5 {
        let a = &mut s.quantities[j];
        a.s1.add(s1[j]);
        a.s2.add(s2[j]);
        a.min = a.min.min(lo[j]);
        a.max = a.max.max(hi[j]);
    }
}

/// Twin of shaders/transient.wgsl (one pass; multiple reflections and swept pulse parameters
/// have no GPU kernel): the time-stepped solver of `batch.model` for every case. The incident
/// wave's node table is built once per batch (once per row when the rows sweep the pulse
/// parameter) and shared by all cases. One pass: cases run `LANES` at a time in lock-step
/// (engine::transient_lanes, the same numbers as `model::transient` per case); with multiple
/// reflections one by one, with a per-thread ring buffer reused across cases.
pub fn transient(batch: &Batch, out: &mut [f32]) {
    let m = &batch.model;
    let q = batch.quantity;
    let law = |kappa: f64, lambda: f64| Law {
        kappa,
        lambda,
        gamma: m.gamma,
    };
    // Cases `kappa_lambda(j)` for j in 0..out.len(), all on `inc`.
    let run = |out: &mut [f32],
               kappa_lambda: &dyn Fn(usize) -> (f64, f64),
               inc: &model::Incident,
               ring: &mut model::BitRing| match m.bit {
        None => transient_cases(
            out.len(),
            |j| {
                let (k, l) = kappa_lambda(j);
                law(k, l)
            },
            inc,
            |j, t| out[j] = q.of_transient(t) as f32,
        ),
        Some(b) => {
            let d = model::reflections::steps_per_trip(b.tau_b, b.steps_per_trip);
            for (j, o) in out.iter_mut().enumerate() {
                let (k, l) = kappa_lambda(j);
                let r = model::reflections(&law(k, l), b.tau_b, d, b.stop, ring);
                *o = q.of_reflections(&r) as f32;
            }
        }
    };
    match &batch.cases {
        Cases::Grid(g) => {
            let kappas = g.kappa.values();
            // Rows: lambda values, or the pulse parameter (then lambda is fixed).
            let incidents: Vec<model::Incident> = match &m.pulse_axis {
                Some(_) => (0..g.lambda.n)
                    .into_par_iter()
                    .map(|r| m.pulse.with_parameter(g.lambda.value(r)).incident(m.steps))
                    .collect(),
                None => vec![m.pulse.incident(m.steps)],
            };
            out.par_chunks_mut(g.kappa.n).enumerate().for_each_init(
                model::BitRing::new,
                |ring, (row, line)| {
                    let (lambda, inc) = match &m.pulse_axis {
                        Some(_) => (m.lambda, &incidents[row]),
                        None => (g.lambda.value(row), &incidents[0]),
                    };
                    run(line, &|j| (kappas[j], lambda), inc, ring);
                },
            );
        }
        Cases::List(list) => {
            let inc = m.pulse.incident(m.steps);
            out.par_chunks_mut(LIST_CHUNK_TRANSIENT)
                .zip(list.par_chunks(LIST_CHUNK_TRANSIENT))
                .for_each_init(model::BitRing::new, |ring, (o, cases)| {
                    run(o, &|j| (cases[j].kappa, cases[j].lambda), &inc, ring);
                });
        }
    }
}

/// Cases per task for lists in the time-stepped solver (a few lane groups).
const LIST_CHUNK_TRANSIENT: usize = 4 * super::transient_lanes::LANES;

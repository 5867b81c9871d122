//! The CPU engine: every kernel on all cores with rayon, in f64.
//! Each function here is the twin of the shader of the same name in shaders/.

use std::ops::Range;

use rayon::prelude::*;

use super::lanes::{closed_form_row, Lambdas};
use super::mc::{McJob, McSummary};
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
        let mut out = vec![0f32; batch.len()];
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

/// Per-worker state of `monte_carlo`: the running summary and the block's scratch arrays.
struct Worker {
    summary: McSummary,
    slots: Vec<f64>,
    kappa: Vec<f64>,
    lambda: Vec<f64>,
    energy: Vec<f64>,
    threshold: Vec<f64>,
    factor: Vec<f64>,
    eta: Vec<f64>,
}

impl Worker {
    fn new(job: &McJob) -> Worker {
        let b = super::mc::MC_BLOCK as usize;
        Worker {
            summary: job.empty_summary(),
            slots: job.space.base.clone(),
            kappa: vec![0.0; b],
            lambda: vec![0.0; b],
            energy: vec![0.0; b],
            threshold: vec![0.0; b],
            factor: vec![0.0; b],
            eta: vec![0.0; b],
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
    (0..parts)
        .into_par_iter()
        .map(|p| {
            let mut w = Worker::new(job);
            for b in blocks.start + nb * p / parts..blocks.start + nb * (p + 1) / parts {
                mc_block(job, b, &mut w);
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

fn mc_block(job: &McJob, b: u64, w: &mut Worker) {
    let space = &job.space;
    let key = job.key();
    let samples = job.block_samples(b);
    let len = (samples.end - samples.start) as usize;
    let fixed_k = (!space.law_uncertain()).then(|| space.stiffness(&space.base, job.wob));
    // 1. Draw the inputs (sample i depends only on (seed, i)) and form the groups (P 11).
    for (k, i) in samples.enumerate() {
        space.draw(key, i, 0, &mut w.slots);
        let rig = space.rig(&w.slots);
        let stiffness = fixed_k.unwrap_or_else(|| space.stiffness(&w.slots, job.wob));
        let g = rig.groups(stiffness);
        w.kappa[k] = g.kappa;
        w.lambda[k] = g.lambda;
        w.energy[k] = rig.impact_energy();
        w.threshold[k] = rig.threshold;
        w.factor[k] = rig.rop_factor();
    }
    // 2. The closed form, batched.
    closed_form_eta_batch(&w.kappa[..len], &w.lambda[..len], &mut w.eta[..len]);
    // 3. Reduce: shifted sums in index order, extremes, sketch and histogram counts.
    let s = &mut w.summary;
    let sh = job.shift;
    let mut s1 = [0.0f64; 5];
    let mut s2 = [0.0f64; 5];
    let mut lo = [f64::INFINITY; 5];
    let mut hi = [f64::NEG_INFINITY; 5];
    let mut good = 0u64;
    for k in 0..len {
        let eta = w.eta[k];
        let energy = eta * w.energy[k];
        let q = [
            eta,
            w.kappa[k],
            w.lambda[k],
            energy,
            rop_from_energy(energy, w.threshold[k], w.factor[k]),
        ];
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
            s.quantities[j].sketch.counts[sketch_bucket(q[j])] += 1;
        }
        let bin = s.eta_hist.bin(eta);
        s.eta_hist.counts[bin] += 1;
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

/// Twin of shaders/transient.wgsl (to come): the time-stepped solver of `batch.model` for
/// every case. The incident wave's node table is built once per batch (once per row when the
/// rows sweep the pulse parameter) and shared by all cases; each case keeps only its fixed-size
/// solver state (plus, with multiple reflections, a per-thread ring buffer reused across cases).
pub fn transient(batch: &Batch, out: &mut [f32]) {
    let m = &batch.model;
    let q = batch.quantity;
    let eval = |kappa: f64, lambda: f64, inc: &model::Incident, ring: &mut Vec<f64>| -> f32 {
        let law = Law {
            kappa,
            lambda,
            gamma: m.gamma,
        };
        let v = match m.bit {
            None => q.of_transient(&model::transient(&law, inc, None)),
            Some(b) => {
                let d = model::reflections::steps_per_trip(b.tau_b, b.steps_per_trip);
                q.of_reflections(&model::reflections(&law, b.tau_b, d, b.stop, ring))
            }
        };
        v as f32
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
                Vec::new,
                |ring, (row, line)| {
                    let (lambda, inc) = match &m.pulse_axis {
                        Some(_) => (m.lambda, &incidents[row]),
                        None => (g.lambda.value(row), &incidents[0]),
                    };
                    for (o, &kappa) in line.iter_mut().zip(&kappas) {
                        *o = eval(kappa, lambda, inc, ring);
                    }
                },
            );
        }
        Cases::List(list) => {
            let inc = m.pulse.incident(m.steps);
            out.par_iter_mut()
                .zip(list.par_iter())
                .for_each_init(Vec::new, |ring, (o, c)| {
                    *o = eval(c.kappa, c.lambda, &inc, ring);
                });
        }
    }
}

//! The CPU engine: every kernel on all cores with rayon, in f64.
//! Each function here is the twin of the shader of the same name in shaders/.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::lanes::{closed_form_row, DetectedIsa, Lambdas};
use super::maximise::maximise;
use super::mc::{McJob, McSummary};
use super::mc_block::{mc_block_dispatch, Worker};
use super::sobol::{DesignPoint, SobolDesign, SobolJob, Vectors};
use super::transient_lanes::{transient_cases, transient_cases_to};
use super::{Backend, Batch, Cases, Counts, Engine, EngineError};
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
        self.evaluate_until(batch, &AtomicBool::new(false))
    }

    fn evaluate_until(&self, batch: &Batch, cancel: &AtomicBool) -> Result<Vec<f32>, EngineError> {
        self.evaluate_counted(batch, cancel, &Counts::default())
    }

    fn evaluate_counted(
        &self,
        batch: &Batch,
        cancel: &AtomicBool,
        counts: &Counts,
    ) -> Result<Vec<f32>, EngineError> {
        let mut out = super::output_buffer(batch.len());
        if batch.model.uses_closed_form() {
            closed_form_until(batch, &mut out, cancel);
            counts.done.fetch_add(batch.len(), Ordering::Relaxed);
        } else {
            transient_counted(batch, &mut out, cancel, counts);
        }
        super::cancelled(cancel)?;
        Ok(out)
    }

    fn monte_carlo(&self, job: &McJob, blocks: Range<u64>) -> Result<McSummary, EngineError> {
        Ok(monte_carlo(job, blocks))
    }

    fn monte_carlo_until(
        &self,
        job: &McJob,
        blocks: Range<u64>,
        cancel: &AtomicBool,
    ) -> Result<McSummary, EngineError> {
        let s = monte_carlo_until(DetectedIsa::best(), job, blocks, cancel);
        super::cancelled(cancel)?;
        Ok(s)
    }

    fn mc_sobol(&self, job: &SobolJob, samples: Range<u64>) -> Result<SobolDesign, EngineError> {
        Ok(mc_sobol(job, samples))
    }
}

/// Twin of shaders/closed_form.wgsl: the closed form of `batch.quantity` for every case,
/// in f64 lanes (engine::lanes) rounded to f32.
pub fn closed_form(batch: &Batch, out: &mut [f32]) {
    closed_form_until(batch, out, &AtomicBool::new(false));
}

/// As `closed_form`, leaving the rows and chunks not yet begun untouched once `cancel` is set.
pub fn closed_form_until(batch: &Batch, out: &mut [f32], cancel: &AtomicBool) {
    let q = batch.quantity;
    let go = || !cancel.load(Ordering::Relaxed);
    match &batch.cases {
        Cases::Grid(g) => {
            // The kappa axis is shared by every row: compute its points once.
            let kappas = g.kappa.values();
            let (klo, khi) = (g.kappa.lo.min(g.kappa.hi), g.kappa.hi.max(g.kappa.lo));
            out.par_chunks_mut(g.kappa.n)
                .enumerate()
                .for_each(|(row, line)| {
                    if go() {
                        let l = g.lambda.value(row);
                        closed_form_row(q, &kappas, Lambdas::Row(l), line);
                        if !in_lanes_range(klo, l) || !in_lanes_range(khi, l) {
                            beyond_lanes(q, kappas.iter().map(|&k| (k, l)), line);
                        }
                    }
                });
        }
        Cases::List(list) => {
            out.par_chunks_mut(LIST_CHUNK)
                .zip(list.par_chunks(LIST_CHUNK))
                .for_each(|(o, cases)| {
                    if !go() {
                        return;
                    }
                    let kappas: Vec<f64> = cases.iter().map(|c| c.kappa).collect();
                    let lambdas: Vec<f64> = cases.iter().map(|c| c.lambda).collect();
                    closed_form_row(q, &kappas, Lambdas::Each(&lambdas), o);
                    beyond_lanes(q, cases.iter().map(|c| (c.kappa, c.lambda)), o);
                });
        }
    }
}

use super::lanes::in_lanes_range;

/// Recomputes, with the scalar model::closed_form (its kappa -> 0 and kappa -> inf forms),
/// the cases the lanes cannot hold.
fn beyond_lanes(q: super::Quantity, cases: impl Iterator<Item = (f64, f64)>, out: &mut [f32]) {
    for (o, (k, l)) in out.iter_mut().zip(cases) {
        if !in_lanes_range(k, l) {
            *o = q.of(&model::closed_form(k, l)) as f32;
        }
    }
}

/// Cases per task for lists.
const LIST_CHUNK: usize = 4096;
/// eta for each (kappa, lambda) pair: the batch closed-form kernel of the Monte Carlo path.
/// The vector-lane closed form (engine::lanes), in f64, on the best instruction set here.
#[inline]
pub fn closed_form_eta_batch(kappa: &[f64], lambda: &[f64], eta: &mut [f64]) {
    closed_form_objective_batch(crate::model::Objective::Eta, kappa, lambda, eta);
}

/// The objective's efficiency (eta or eta_frag, docs/model.md §6) for each (kappa, lambda)
/// pair, as `closed_form_eta_batch`: the vector lanes, and the scalar closed form (its
/// kappa -> 0 and kappa -> inf forms, docs/model.md §4.1) for the pairs the lanes cannot hold,
/// so that a Monte Carlo draw of kappa 1e-200 or 1e300 gets the value of `model::closed_form`.
#[inline]
pub fn closed_form_objective_batch(
    objective: crate::model::Objective,
    kappa: &[f64],
    lambda: &[f64],
    out: &mut [f64],
) {
    super::lanes::closed_form_objective_any_range(objective, kappa, lambda, out);
}

/// Twin of shaders/monte_carlo.wgsl: the summary of blocks `blocks` of `job` (engine::mc).
/// Blocks run in parallel; each is generated, evaluated and reduced in vector passes over tiles
/// of its samples (engine::mc_block), so memory is flat in the sample count.
pub fn monte_carlo(job: &McJob, blocks: Range<u64>) -> McSummary {
    monte_carlo_on(DetectedIsa::best(), job, blocks)
}

/// As `monte_carlo` on a given instruction set (one of `DetectedIsa::available()`), for the
/// tests that every path gives the same bits.
pub fn monte_carlo_on(isa: DetectedIsa, job: &McJob, blocks: Range<u64>) -> McSummary {
    monte_carlo_until(isa, job, blocks, &AtomicBool::new(false))
}

/// As `monte_carlo_on`, skipping the blocks not yet begun once `cancel` is set (the summary is
/// then partial: the caller discards it).
pub fn monte_carlo_until(
    isa: DetectedIsa,
    job: &McJob,
    blocks: Range<u64>,
    cancel: &AtomicBool,
) -> McSummary {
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
                if cancel.load(Ordering::Relaxed) {
                    break;
                }
                mc_block_dispatch(isa, job, b, &mut w);
            }
            w.finish()
        })
        .reduce(
            || job.empty_summary(),
            |mut a, b| {
                a.merge(&b);
                a
            },
        )
}

/// Twin of shaders/mc_sobol.wgsl: the vectors of samples `samples` of a Saltelli design
/// (engine::sobol), each at `job.wob` or at its own sweet spot over `job.range` (the f64
/// maximiser of engine::maximise), in parallel over the samples, in f64.
pub fn mc_sobol(job: &SobolJob, samples: Range<u64>) -> SobolDesign {
    let space = &job.space;
    let key = crate::sample::rng::seed_key(job.seed);
    let objective = job.objective;
    // One vector: its point at the WOB or at its sweet spot, and the sweet spot's WOB.
    let eval = |v: &[f64]| -> DesignPoint {
        let f = |w: f64| space.point(v, w, objective);
        let spot = job.range.map(|r| (maximise(f, r.lo, r.hi), r));
        let p = match (&spot, job.at_spot) {
            (Some((s, _)), true) => s.point,
            _ => f(job.wob),
        };
        DesignPoint {
            q: [
                objective.pick(p.eta, p.eta_frag),
                p.kappa,
                p.lambda,
                p.energy,
                p.rop,
            ],
            spot_wob: spot.map_or(f64::NAN, |(s, _)| s.point.wob),
            end: spot.and_then(|(s, r)| s.end(r.lo, r.hi)),
        }
    };
    let per_sample = job.per_sample();
    // Each vector's ROP at the curve's WOBs (`wob --mc`).
    let curve = |v: &[f64]| -> Vec<f64> {
        job.curve
            .iter()
            .map(|&w| space.point(v, w, objective).rop)
            .collect()
    };
    let (points, curves): (Vec<DesignPoint>, Vec<Vec<f64>>) = samples
        .clone()
        .into_par_iter()
        .flat_map_iter(|i| {
            // A_i from stream 0, B_i from stream 1; AB_i^j is A_i with input j of B_i.
            let mut a = space.base.clone();
            space.draw(key, i, 0, &mut a);
            let mut out = Vec::with_capacity(per_sample);
            out.push((eval(&a), curve(&a)));
            if job.vectors == Vectors::Saltelli {
                let mut b = space.base.clone();
                space.draw(key, i, 1, &mut b);
                out.push((eval(&b), curve(&b)));
                for u in &space.uncertain {
                    let mut x = a.clone();
                    x[u.slot] = b[u.slot];
                    out.push((eval(&x), curve(&x)));
                }
            }
            out
        })
        .unzip();
    SobolDesign {
        first: samples.start,
        per_sample,
        points,
        curves: curves.concat(),
        spot_resolution: super::maximise::SPOT_RESOLUTION,
    }
}

/// Twin of shaders/transient.wgsl (one pass; multiple reflections have no GPU kernel): the
/// time-stepped solver of `batch.model` for every case. The incident wave's node table is
/// built once per batch (once per row, from `Model::row_pulse`, when the rows sweep the pulse
/// parameter: the GPU runs such a grid on the same rows' pulses, one table per row) and shared
/// by all cases. One pass: cases run `LANES` at a time in lock-step
/// (engine::transient_lanes, the same numbers as `model::transient` per case); with multiple
/// reflections one by one, with a per-thread ring buffer reused across cases.
pub fn transient(batch: &Batch, out: &mut [f32]) {
    transient_until(batch, out, &AtomicBool::new(false));
}

/// As `transient`, leaving the rows and chunks not yet begun untouched once `cancel` is set.
pub fn transient_until(batch: &Batch, out: &mut [f32], cancel: &AtomicBool) {
    transient_counted(batch, out, cancel, &Counts::default());
}

/// As `transient_until`, keeping `counts`: each chunk's cases as it ends, and the stops and
/// accuracies of multiple reflections.
pub fn transient_counted(batch: &Batch, out: &mut [f32], cancel: &AtomicBool, counts: &Counts) {
    let go = || !cancel.load(Ordering::Relaxed);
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
               table: &Table,
               top: model::Top,
               ring: &mut model::BitRing| match (m.bit, table) {
        (None, Table::One(inc)) => transient_cases(
            out.len(),
            |j| {
                let (k, l) = kappa_lambda(j);
                law(k, l)
            },
            inc,
            |j, t| out[j] = q.of_transient(t) as f32,
        ),
        (None, Table::Ladder(ladder)) => transient_cases_to(
            out.len(),
            |j| {
                let (k, l) = kappa_lambda(j);
                law(k, l)
            },
            ladder,
            |j, a| out[j] = q.of_transient(&a.t) as f32,
        ),
        (Some(b), _) => {
            // Default: per-case step halving to the accuracy (docs/model.md §8).
            let d = model::reflections::steps_per_trip(b.tau_b, b.steps_per_trip);
            for (j, o) in out.iter_mut().enumerate() {
                let (k, l) = kappa_lambda(j);
                let r = match b.steps_per_trip {
                    Some(_) => model::reflections_with(&law(k, l), top, b.tau_b, d, b.stop, ring),
                    None => {
                        let rel = model::pulse::DEFAULT_ACCURACY;
                        let a = model::reflections::reflections_to_with(
                            &law(k, l),
                            top,
                            b.tau_b,
                            b.stop,
                            ring,
                            rel,
                        );
                        counts.note_accuracy(a.accuracy, rel);
                        a.r
                    }
                };
                if matches!(
                    r.stop,
                    model::reflections::StopReason::Cap | model::reflections::StopReason::Defect
                ) {
                    counts.capped.fetch_add(1, Ordering::Relaxed);
                }
                *o = q.of_reflections(&r) as f32;
            }
        }
    };
    match &batch.cases {
        Cases::Grid(g) => {
            let kappas = g.kappa.values();
            // Rows: lambda values, or the pulse parameter (then lambda is fixed).
            let incidents: Vec<Table> = match &m.pulse_axis {
                Some(_) => (0..g.lambda.n)
                    .into_par_iter()
                    .map(|r| Table::new(&m.row_pulse(&g.lambda, r), m))
                    .collect(),
                None => vec![Table::new(&m.pulse, m)],
            };
            out.par_chunks_mut(g.kappa.n).enumerate().for_each_init(
                model::BitRing::new,
                |ring, (row, line)| {
                    let (lambda, inc, top) = match &m.pulse_axis {
                        Some(_) => (
                            m.lambda,
                            &incidents[row],
                            model::Top::of_pulse(&m.row_pulse(&g.lambda, row))
                                .unwrap_or(model::Top::Rigid),
                        ),
                        None => (g.lambda.value(row), &incidents[0], m.top()),
                    };
                    // A row in chunks of a few lane groups, so that a cancel is seen within
                    // a fraction of a row's time (each case's numbers do not depend on its
                    // neighbours, so the chunks give the same values).
                    for (c, part) in line.chunks_mut(LIST_CHUNK_TRANSIENT).enumerate() {
                        if !go() {
                            return;
                        }
                        let base = c * LIST_CHUNK_TRANSIENT;
                        run(part, &|j| (kappas[base + j], lambda), inc, top, ring);
                        counts.done.fetch_add(part.len(), Ordering::Relaxed);
                    }
                },
            );
        }
        Cases::List(list) => {
            let inc = Table::new(&m.pulse, m);
            out.par_chunks_mut(LIST_CHUNK_TRANSIENT)
                .zip(list.par_chunks(LIST_CHUNK_TRANSIENT))
                .for_each_init(model::BitRing::new, |ring, (o, cases)| {
                    if !go() {
                        return;
                    }
                    run(
                        o,
                        &|j| (cases[j].kappa, cases[j].lambda),
                        &inc,
                        m.top(),
                        ring,
                    );
                    counts.done.fetch_add(o.len(), Ordering::Relaxed);
                });
        }
    }
}

/// The incident wave of a batch: one node table for every case, or the nested tables of the
/// per-case step doubling (`Steps::Accuracy`, one pass).
enum Table {
    One(model::Incident),
    Ladder(model::Ladder),
}

impl Table {
    fn new(pulse: &model::Pulse, m: &super::Model) -> Table {
        match (m.steps, m.bit) {
            (model::Steps::Accuracy { rel }, None) => Table::Ladder(model::Ladder::new(pulse, rel)),
            // (Multiple reflections do not read the table.)
            (_, Some(_)) => Table::One(model::Incident {
                t: Vec::new(),
                f: Vec::new(),
            }),
            (steps, None) => Table::One(pulse.incident(steps)),
        }
    }
}

/// Cases per task for lists in the time-stepped solver (a few lane groups).
const LIST_CHUNK_TRANSIENT: usize = 4 * super::transient_lanes::LANES;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Model, Quantity};
    use crate::model::pulse::Pulse;
    use crate::sample::Axis;

    fn transient_batch() -> Batch {
        // 200 columns: more than one chunk of a row (LIST_CHUNK_TRANSIENT).
        Batch::grid(
            Axis::new(0.1, 10.0, 200, true),
            Axis::new(0.0, 1.0, 3, false),
            Quantity::Eta,
        )
        .with_model(Model {
            pulse: Pulse::Rect { duration: 1.0 },
            gamma: 2.0,
            ..Model::default()
        })
    }

    #[test]
    fn an_unset_cancel_flag_changes_nothing() {
        let closed = Batch::grid(
            Axis::new(1e-2, 1e2, 300, true),
            Axis::new(0.0, 1.0, 7, false),
            Quantity::EtaRad,
        );
        let flag = AtomicBool::new(false);
        for batch in [closed, transient_batch()] {
            let a = CpuEngine.evaluate(&batch).unwrap();
            let b = CpuEngine.evaluate_until(&batch, &flag).unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn transient_rows_in_chunks_are_the_single_case_solver() {
        // The default per-case step doubling, and one fixed table for every case.
        for steps in [model::Steps::default(), model::Steps::Fixed(200)] {
            let mut batch = transient_batch();
            batch.model.steps = steps;
            let values = CpuEngine.evaluate(&batch).unwrap();
            let pulse = &batch.model.pulse;
            for (i, &v) in values.iter().enumerate() {
                let c = batch.cases.case(i);
                let law = Law {
                    kappa: c.kappa,
                    lambda: c.lambda,
                    gamma: 2.0,
                };
                let want = match steps {
                    model::Steps::Accuracy { rel } => {
                        model::transient_to(&law, &model::Ladder::new(pulse, rel))
                            .t
                            .eta
                    }
                    _ => model::transient(&law, &pulse.incident(steps), None).eta,
                };
                assert_eq!(v, want as f32, "case {i}, {steps:?}");
            }
        }
    }

    /// Every case is counted once, chunk by chunk: the count ends at the batch's size, and
    /// the values are those of `evaluate`.
    #[test]
    fn the_counted_evaluation_counts_every_case_once() {
        let closed = Batch::grid(
            Axis::new(1e-2, 1e2, 300, true),
            Axis::new(0.0, 1.0, 7, false),
            Quantity::Eta,
        );
        let list = Batch::list(
            (0..150)
                .map(|i| crate::engine::CasePoint {
                    kappa: 0.1 + i as f64,
                    lambda: 0.3,
                })
                .collect(),
            Quantity::Eta,
        )
        .with_model(transient_batch().model);
        for batch in [closed, transient_batch(), list] {
            let counts = Counts::default();
            let v = CpuEngine
                .evaluate_counted(&batch, &AtomicBool::new(false), &counts)
                .unwrap();
            assert_eq!(counts.done.load(Ordering::Relaxed), batch.len());
            assert_eq!(v, CpuEngine.evaluate(&batch).unwrap());
        }
    }

    #[test]
    fn a_set_cancel_flag_stops_before_any_row() {
        let flag = AtomicBool::new(true);
        let closed = Batch::grid(
            Axis::new(1e-2, 1e2, 64, true),
            Axis::new(0.0, 1.0, 8, false),
            Quantity::Eta,
        );
        for batch in [closed, transient_batch()] {
            assert!(matches!(
                CpuEngine.evaluate_until(&batch, &flag),
                Err(EngineError::Cancelled)
            ));
            // Nothing was computed: the buffer is as allocated.
            let mut out = vec![0.0f32; batch.len()];
            if batch.model.uses_closed_form() {
                closed_form_until(&batch, &mut out, &flag);
            } else {
                transient_until(&batch, &mut out, &flag);
            }
            assert!(out.iter().all(|&v| v == 0.0));
        }
    }
}

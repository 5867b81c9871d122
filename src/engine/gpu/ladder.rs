//! The default step control of the one-pass time-stepped solver on the GPU (docs/model.md §7):
//! the CPU's per-case step doubling (`model::Ladder`), its levels run on the transient kernel.
//!
//! Every case runs levels 0 and 1; then each level `j >= 2` runs only the cases whose estimate
//! has not met the accuracy yet, as a list whose case `i` reads its own row's table
//! (`dispatch::transient_tables`), in one dispatch that writes every quantity of a case
//! (`layout::Q_ALL`: the estimate and the bound of the peak's phase term read eta, `f_tmax`
//! and `tau_p`). The extrapolation, the estimate and the stop are `model::Ladder`'s own
//! (`start`, `advance`, `give_up`), in f64 on the f32 results.
//!
//! The kernel's f32 rounding (a few 1e-7 relative per case on hundreds of steps, up to some
//! 1e-6 on thousands: BENCHMARKS.md) enters the differences of the levels, so an estimate
//! cannot resolve 1e-6: the GPU's step doubling asks at least [`GPU_ACCURACY`].

use rayon::prelude::*;

use super::dispatch;
use super::layout::Q_ALL_WIDTH;
use super::GpuEngine;
use crate::engine::{Batch, CasePoint, Cases, EngineError};
use crate::model::transient::{Advance, Ladder, Refining, Transient};
use crate::model::Law;

/// The least accuracy the GPU's step doubling asks of eta and `f_tmax` (relative above 1e-2,
/// as on the CPU): above the f32 kernel's rounding, up to 4e-6 measured on tables of 1600
/// steps (BENCHMARKS.md).
pub const GPU_ACCURACY: f64 = 1e-5;

/// Cases that go through their levels together (the host holds each one's last results).
pub const LADDER_BLOCK: usize = 1 << 18;

/// The accuracy the GPU runs for `rel` asked.
pub fn gpu_accuracy(rel: f64) -> f64 {
    rel.max(GPU_ACCURACY)
}

/// Where a case stands between levels.
#[derive(Clone, Copy)]
enum Case {
    /// Level 0 run.
    First(Transient),
    /// Levels 0 and 1 (or more) run, the estimate not yet met.
    Refining(Refining),
    Done(f64),
}

/// The f32 results of one level as a `Transient`: the six quantities of `layout::Q_ALL`, in
/// the order of `Quantity::id` (the incident energy and the interface's work are not read).
fn result(v: &[f32]) -> Transient {
    Transient {
        eta: v[0] as f64,
        eta_frag: v[1] as f64,
        eta_rad: v[2] as f64,
        eta_refl: v[3] as f64,
        incident: 0.0,
        interface_work: 0.0,
        ft_max: v[4] as f64,
        tau_p: v[5] as f64,
        steps: 0,
    }
}

impl GpuEngine {
    /// `batch` (a grid or a list) at the accuracy of `ladders`: one ladder for every case, or
    /// one per grid row (`rows`: the rows sweep the pulse parameter, every case at the
    /// model's lambda). Writes the quantity of each case into `out` when given; returns the
    /// kernel time summed over the levels when `timed`.
    pub(super) fn transient_ladder(
        &self,
        batch: &Batch,
        ladders: &[Ladder],
        rows: bool,
        mut out: Option<&mut [f32]>,
        timed: bool,
    ) -> Result<Option<f64>, EngineError> {
        let n = batch.len();
        let mut total: Option<f64> = None;
        // Blocks of cases, each through all its levels: the host keeps a few hundred bytes
        // per case of a block.
        let block = self.opts.ladder_block.max(1);
        for b0 in (0..n).step_by(block) {
            let b1 = (b0 + block).min(n);
            let o = out.as_deref_mut().map(|o| &mut o[b0..b1]);
            if let Some(t) = self.ladder_block(batch, ladders, rows, b0..b1, o, timed)? {
                *total.get_or_insert(0.0) += t;
            }
        }
        Ok(total)
    }

    /// The cases `range` of `batch` through all their levels ([`GpuEngine::transient_ladder`]).
    fn ladder_block(
        &self,
        batch: &Batch,
        ladders: &[Ladder],
        rows: bool,
        range: std::ops::Range<usize>,
        out: Option<&mut [f32]>,
        timed: bool,
    ) -> Result<Option<f64>, EngineError> {
        let m = &batch.model;
        let n = range.len();
        // Case `i` of the block is case `range.start + i` of the batch; `row_of[i]` its
        // ladder (a row of the grid where the rows sweep the pulse parameter, else the one).
        let (points, row_of): (Vec<CasePoint>, Vec<usize>) = range
            .into_par_iter()
            .map(|i| {
                let c = batch.cases.case(i);
                match (&batch.cases, rows) {
                    (Cases::Grid(g), true) => (
                        CasePoint {
                            kappa: c.kappa,
                            lambda: m.lambda,
                        },
                        (i / g.kappa.n).min(ladders.len() - 1),
                    ),
                    _ => (c, 0),
                }
            })
            .unzip();
        let law = |i: usize| Law {
            kappa: points[i].kappa,
            lambda: points[i].lambda,
            gamma: m.gamma,
        };
        let q = batch.quantity;
        let levels = ladders.iter().map(Ladder::len).min().unwrap_or(1);
        let mut state: Vec<Option<Case>> = (0..n).map(|_| None).collect();
        let mut active: Vec<usize> = (0..n).collect();
        let mut total: Option<f64> = None;
        // Cases per level dispatch: their table entries fit one binding.
        let per_group = dispatch::table_capacity(&self.limits).max(1);
        for j in 0..levels {
            if active.is_empty() {
                break;
            }
            let mut next = Vec::new();
            for group in active.chunks(per_group) {
                let (values, seconds) =
                    self.ladder_level(batch, ladders, j, group, &points, &row_of, timed)?;
                if let Some(t) = seconds {
                    *total.get_or_insert(0.0) += t;
                }
                // Each case's next state, in parallel (the host's share of a large map).
                let updated: Vec<(usize, Case)> = group
                    .par_iter()
                    .zip(values.par_chunks_exact(Q_ALL_WIDTH as usize))
                    .map(|(&i, v)| {
                        let t = result(v);
                        let ladder = &ladders[row_of[i]];
                        let next = match state[i] {
                            // A piecewise-linear profile: one level, exact.
                            None if levels == 1 => Case::Done(q.of_transient(&t)),
                            None => Case::First(t),
                            Some(Case::First(t0)) => Case::Refining(Ladder::start(&t0, &t)),
                            Some(Case::Refining(s)) => {
                                match ladder.advance(&law(i), s, t, j as u32) {
                                    Advance::Done(a) => Case::Done(q.of_transient(&a.t)),
                                    Advance::More(s) => Case::Refining(s),
                                }
                            }
                            Some(done) => done,
                        };
                        (i, next)
                    })
                    .collect();
                for (i, c) in updated {
                    if !matches!(c, Case::Done(_)) {
                        next.push(i);
                    }
                    state[i] = Some(c);
                }
            }
            active = next;
        }
        if let Some(out) = out {
            for (o, s) in out.iter_mut().zip(state) {
                *o = match s {
                    Some(Case::Done(v)) => v,
                    // The levels ran out: the last extrapolation.
                    Some(Case::Refining(s)) => q.of_transient(&s.give_up(levels as u32 - 1).t),
                    Some(Case::First(t)) => q.of_transient(&t),
                    None => f64::NAN,
                } as f32;
            }
        }
        Ok(total)
    }

    /// Level `j` of the cases `group` (indices into `points`, `row_of`): the kernel on each
    /// case's row table of that level. Returns every quantity of each case
    /// (`layout::Q_ALL_WIDTH` values per case) and the kernel time.
    #[allow(clippy::too_many_arguments)]
    fn ladder_level(
        &self,
        batch: &Batch,
        ladders: &[Ladder],
        j: usize,
        group: &[usize],
        points: &[CasePoint],
        row_of: &[usize],
        timed: bool,
    ) -> Result<(Vec<f32>, Option<f64>), EngineError> {
        // The distinct tables of this level's rows, and each case's.
        let mut table_of_row = vec![u32::MAX; ladders.len()];
        let mut incs = Vec::new();
        let mut case_table = Vec::with_capacity(group.len());
        for &i in group {
            let r = row_of[i];
            if table_of_row[r] == u32::MAX {
                table_of_row[r] = incs.len() as u32;
                incs.push(ladders[r].level(j).clone());
            }
            case_table.push(table_of_row[r]);
        }
        let level = Batch {
            cases: Cases::List(group.iter().map(|&i| points[i]).collect()),
            quantity: batch.quantity,
            model: crate::engine::Model {
                pulse_axis: None,
                ..batch.model.clone()
            },
        };
        let mut values = vec![0.0f32; group.len() * Q_ALL_WIDTH as usize];
        let t = dispatch::transient_tables(
            &self.ctx,
            &self.transient,
            &self.limits,
            self.opts.chunk_cases,
            self.transient_segment(),
            &level,
            &incs,
            Some(&case_table),
            true,
            Some(&mut values),
            timed,
        )?;
        Ok((values, t))
    }
}

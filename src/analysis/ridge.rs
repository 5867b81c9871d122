//! The optimum ridge kappa*(lambda) of eta (or of eta_frag, docs/model.md §6), and the critical
//! impedance ratio above which eta has no interior maximum in kappa (docs/model.md §5; eta_frag
//! has none: its maximum is interior for every lambda).
//!
//! A coarse log scan in kappa runs on the engine; each row is then refined in f64 on the model
//! by golden-section search in ln(kappa) on the bracket around the scan's maximum, groups of
//! rows in lock-step so that the time-stepped solver runs them in its vector lanes.

use crate::engine::{Batch, CasePoint, Engine, EngineError, Model, Quantity};
use crate::model::{closed_form, Incident, Law, Objective, Steps};
use crate::sample::Axis;

/// Points of the coarse scan in kappa.
pub const COARSE_POINTS: usize = 256;
/// Relative accuracy of kappa_opt.
pub const KAPPA_RTOL: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RidgeRow {
    pub lambda: f64,
    /// The maximiser of the objective (eta unless asked otherwise) on [kappa_min, kappa_max]
    /// (kappa_max when not interior).
    pub kappa_opt: f64,
    /// The objective's maximum.
    pub eta_max: f64,
    /// Whether the maximum lies strictly inside the range (false: eta still rises at kappa_max).
    pub interior: bool,
}

fn eta(kappa: f64, lambda: f64) -> f64 {
    closed_form(kappa, lambda).eta
}

/// Interpolation tolerance of the refinement's table, per unit of the model's accuracy.
/// The refinement needs eta smooth in kappa more than exact: one table for every kappa of a row
/// makes its error a smooth function of kappa, which moves the maximiser by about (error
/// slope)/(curvature), far less than the error itself (per-case step doubling switches levels
/// between neighbouring kappas, and golden-section search on such steps misplaces the peak).
pub const REFINE_TABLE_TOL: f64 = 0.1;

/// How one case is stepped in f64 by the refinement: on one table for every case, the model's
/// own (`--steps N`, `--tol`) or, where the model asks for an accuracy, a table at
/// `REFINE_TABLE_TOL` times it. Multiple reflections build their own.
pub struct Stepping(Incident);

impl Stepping {
    pub fn of(model: &Model) -> Stepping {
        let steps = match model.steps {
            Steps::Accuracy { rel } => Steps::Auto {
                tol: REFINE_TABLE_TOL * rel,
            },
            s => s,
        };
        Stepping(model.pulse.incident(steps))
    }

    fn transient(&self, law: &Law) -> crate::model::Transient {
        crate::model::transient(law, &self.0, None)
    }
}

/// The objective at many cases `(kappa, lambda)` under `model`: `model_objective` of each, the
/// single-pass time-stepped cases in lock-step lanes (engine::transient_lanes, the same numbers
/// to the bit).
pub fn model_objectives(
    model: &Model,
    stepping: &Stepping,
    objective: Objective,
    cases: &[(f64, f64)],
) -> Vec<f64> {
    if model.uses_closed_form() || model.bit.is_some() {
        return cases
            .iter()
            .map(|&(k, l)| model_objective(model, stepping, objective, k, l))
            .collect();
    }
    let mut out = vec![f64::NAN; cases.len()];
    crate::engine::transient_lanes::transient_cases(
        cases.len(),
        |i| Law {
            kappa: cases[i].0,
            lambda: cases[i].1,
            gamma: model.gamma,
        },
        &stepping.0,
        |i, t| out[i] = objective.pick(t.eta, t.eta_frag),
    );
    out
}

/// eta of one case under `model`, in f64 (the refinement's objective).
pub fn model_eta(model: &Model, stepping: &Stepping, kappa: f64, lambda: f64) -> f64 {
    model_objective(model, stepping, Objective::Eta, kappa, lambda)
}

/// The objective's efficiency (eta or eta_frag) of one case under `model`, in f64.
pub fn model_objective(
    model: &Model,
    stepping: &Stepping,
    objective: Objective,
    kappa: f64,
    lambda: f64,
) -> f64 {
    if model.uses_closed_form() {
        return objective.of(&closed_form(kappa, lambda));
    }
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
    match model.bit {
        None => {
            let t = stepping.transient(&law);
            objective.pick(t.eta, t.eta_frag)
        }
        Some(b) => {
            let d = crate::model::reflections::steps_per_trip(b.tau_b, b.steps_per_trip);
            let r = crate::model::reflections_with(
                &law,
                model.top(),
                b.tau_b,
                d,
                b.stop,
                &mut crate::model::BitRing::new(),
            );
            objective.pick(r.eta_total, r.eta_frag)
        }
    }
}

/// Slope of eta in ln(kappa) at `kappa` (central difference, f64).
fn slope(kappa: f64, lambda: f64) -> f64 {
    let h: f64 = 1e-3;
    eta(kappa * h.exp(), lambda) - eta(kappa * (-h).exp(), lambda)
}

/// The objective at many cases `(kappa, lambda)`, in their order.
type EvalMany<'a> = dyn Fn(&[(f64, f64)]) -> Vec<f64> + Sync + 'a;

/// Golden-section search in ln(kappa) for the maximum of each row `(lambda, lo, hi)`, all
/// rows in lock-step: each iteration evaluates the one new point of every row still open in
/// one call of `eval` (the cases `(kappa, lambda)`, in row order). Per row the arithmetic is
/// the textbook search's: the same points, comparisons and end test.
fn golden_max_rows(eval: &EvalMany<'_>, rows: &[(f64, f64, f64)]) -> Vec<f64> {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    struct Bracket {
        lambda: f64,
        a: f64,
        b: f64,
        c: f64,
        d: f64,
        fc: f64,
        fd: f64,
    }
    let mut br: Vec<Bracket> = rows
        .iter()
        .map(|&(lambda, lo, hi)| {
            let (a, b) = (lo.ln(), hi.ln());
            Bracket {
                lambda,
                a,
                b,
                c: b - g * (b - a),
                d: a + g * (b - a),
                fc: 0.0,
                fd: 0.0,
            }
        })
        .collect();
    let first: Vec<(f64, f64)> = br
        .iter()
        .flat_map(|r| [(r.c.exp(), r.lambda), (r.d.exp(), r.lambda)])
        .collect();
    let f = eval(&first);
    for (i, r) in br.iter_mut().enumerate() {
        (r.fc, r.fd) = (f[2 * i], f[2 * i + 1]);
    }
    loop {
        // |ln(b) - ln(a)| < rtol/4 puts the midpoint within rtol of the maximiser.
        let open: Vec<usize> = (0..br.len())
            .filter(|&i| br[i].b - br[i].a > KAPPA_RTOL / 4.0)
            .collect();
        if open.is_empty() {
            break;
        }
        let mut cases = Vec::with_capacity(open.len());
        // Per open row: whether its new point is c (else d).
        let mut new_c = Vec::with_capacity(open.len());
        for &i in &open {
            let r = &mut br[i];
            new_c.push(r.fc > r.fd);
            if r.fc > r.fd {
                r.b = r.d;
                r.d = r.c;
                r.fd = r.fc;
                r.c = r.b - g * (r.b - r.a);
                cases.push((r.c.exp(), r.lambda));
            } else {
                r.a = r.c;
                r.c = r.d;
                r.fc = r.fd;
                r.d = r.a + g * (r.b - r.a);
                cases.push((r.d.exp(), r.lambda));
            }
        }
        let f = eval(&cases);
        for ((&i, v), is_c) in open.iter().zip(f).zip(new_c) {
            if is_c {
                br[i].fc = v;
            } else {
                br[i].fd = v;
            }
        }
    }
    br.iter().map(|r| (0.5 * (r.a + r.b)).exp()).collect()
}

/// A row before its golden-section search: the answer already (the maximum at the range's
/// upper end), or the bracket `[kappas[j - 1], kappas[j + 1]]` around the scan's maximum, with
/// the end's row to compare the interior maximum with.
enum Bracketed {
    Done(RidgeRow),
    Search { j: usize, edge: RidgeRow },
}

/// Brackets one row from its coarse scan `scan` over `kappas`.
fn bracket(eta: &dyn Fn(f64, f64) -> f64, lambda: f64, kappas: &[f64], scan: &[f32]) -> Bracketed {
    let n = kappas.len();
    let kappa_max = kappas[n - 1];
    let edge = RidgeRow {
        lambda,
        kappa_opt: kappa_max,
        eta_max: eta(kappa_max, lambda),
        interior: false,
    };
    let h: f64 = 1e-3;
    if eta(kappa_max * h.exp(), lambda) - eta(kappa_max * (-h).exp(), lambda) >= 0.0 {
        return Bracketed::Done(edge);
    }
    // The f32 scan can misplace a very flat peak; an f64 rescan of the row is cheap.
    let mut j = argmax(scan.iter().map(|&v| v as f64));
    let bracketed = |j: usize| {
        j > 0 && j + 1 < n && {
            let m = eta(kappas[j], lambda);
            eta(kappas[j - 1], lambda) <= m && eta(kappas[j + 1], lambda) <= m
        }
    };
    if !bracketed(j) {
        j = argmax(kappas.iter().map(|&k| eta(k, lambda)));
    }
    Bracketed::Search {
        j: j.clamp(1, n - 2),
        edge,
    }
}

/// Rows searched together by the lock-step golden section (a lane group).
const SEARCH_ROWS: usize = crate::engine::transient_lanes::TAIL_LANES;

/// Refines every row from its coarse scan (rows of `COARSE_POINTS` values of `scan` over
/// `kappas`): brackets row by row, then golden-section search in ln(kappa) on groups of rows
/// in lock-step (`eval_many`), then the interior maximum against the range's end.
fn refine_rows(
    eta: &(dyn Fn(f64, f64) -> f64 + Sync),
    eval_many: &EvalMany<'_>,
    lambdas: Axis,
    kappas: &[f64],
    scan: &[f32],
) -> Vec<RidgeRow> {
    use rayon::prelude::*;
    let brackets: Vec<Bracketed> = scan
        .par_chunks(COARSE_POINTS)
        .enumerate()
        .map(|(i, row)| bracket(eta, lambdas.value(i), kappas, row))
        .collect();
    // The rows to search, as (row, lambda, lo, hi).
    let open: Vec<(usize, f64, f64, f64)> = brackets
        .iter()
        .enumerate()
        .filter_map(|(i, b)| match b {
            Bracketed::Search { j, edge } => Some((i, edge.lambda, kappas[j - 1], kappas[j + 1])),
            Bracketed::Done(_) => None,
        })
        .collect();
    let found: Vec<f64> = open
        .par_chunks(SEARCH_ROWS)
        .flat_map_iter(|group| {
            let rows: Vec<(f64, f64, f64)> =
                group.iter().map(|&(_, l, lo, hi)| (l, lo, hi)).collect();
            golden_max_rows(eval_many, &rows)
        })
        .collect();
    let mut kappa_of = vec![f64::NAN; brackets.len()];
    for (&(i, ..), k) in open.iter().zip(found) {
        kappa_of[i] = k;
    }
    brackets
        .into_par_iter()
        .zip(kappa_of)
        .map(|(b, kappa_opt)| match b {
            Bracketed::Done(row) => row,
            Bracketed::Search { edge, .. } => {
                let eta_max = eta(kappa_opt, edge.lambda);
                if eta_max < edge.eta_max {
                    return edge;
                }
                RidgeRow {
                    lambda: edge.lambda,
                    kappa_opt,
                    eta_max,
                    interior: true,
                }
            }
        })
        .collect()
}

fn argmax(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, v) in values.enumerate() {
        if v > best.1 {
            best = (i, v);
        }
    }
    best.0
}

/// The ridge for every lambda of `lambdas`, over kappa in [kappa_min, kappa_max].
pub fn ridge(
    engine: &dyn Engine,
    lambdas: Axis,
    kappa_min: f64,
    kappa_max: f64,
) -> Result<Vec<RidgeRow>, EngineError> {
    ridge_with(engine, lambdas, kappa_min, kappa_max, &Model::default())
}

/// The ridge under any model: the coarse scan runs on the engine with `model`, the
/// refinement in f64 on the same model (closed form or time-stepped solver).
pub fn ridge_with(
    engine: &dyn Engine,
    lambdas: Axis,
    kappa_min: f64,
    kappa_max: f64,
    model: &Model,
) -> Result<Vec<RidgeRow>, EngineError> {
    ridge_of(engine, lambdas, kappa_min, kappa_max, model, Objective::Eta)
}

/// The ridge of `objective` (eta or eta_frag, docs/model.md §6) under any model: `eta_max` of
/// each row is then the objective's maximum.
pub fn ridge_of(
    engine: &dyn Engine,
    lambdas: Axis,
    kappa_min: f64,
    kappa_max: f64,
    model: &Model,
    objective: Objective,
) -> Result<Vec<RidgeRow>, EngineError> {
    let kappa_axis = Axis::new(kappa_min, kappa_max, COARSE_POINTS, true);
    let quantity = Quantity::of_objective(objective);
    let batch = Batch::grid(kappa_axis, lambdas, quantity).with_model(model.clone());
    let scan = engine.evaluate(&batch)?;
    let kappas = kappa_axis.values();
    let stepping = Stepping::of(model);
    let one = |k: f64, l: f64| model_objective(model, &stepping, objective, k, l);
    let many = |cases: &[(f64, f64)]| model_objectives(model, &stepping, objective, cases);
    Ok(refine_rows(&one, &many, lambdas, &kappas, &scan))
}

/// The optimum of one curve: where it is, its value, and whether it lies inside the range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Optimum {
    pub kappa: f64,
    pub value: f64,
    pub interior: bool,
}

/// The optimum marked on a curve of `q`. With an objective (or when `q` is eta or eta_frag,
/// its own objective), the objective's maximiser refined in f64 by `ridge_of`, and the
/// value of `q` there; other quantities take the sampled maximum, interior when it is not at
/// either end.
pub fn optimum(
    engine: &dyn Engine,
    q: Quantity,
    objective: Option<Objective>,
    kappa: &Axis,
    lambda: f64,
    values: &[f32],
) -> Result<Optimum, crate::engine::EngineError> {
    let objective = objective.or(match q {
        Quantity::Eta => Some(Objective::Eta),
        Quantity::EtaFrag => Some(Objective::EtaFrag),
        _ => None,
    });
    if let Some(objective) = objective.filter(|_| kappa.n >= 3 && kappa.hi > kappa.lo) {
        let r = ridge_of(
            engine,
            Axis::new(lambda, lambda, 1, false),
            kappa.lo,
            kappa.hi,
            &Default::default(),
            objective,
        )?[0];
        let value = if Quantity::of_objective(objective) == q {
            r.eta_max
        } else {
            let case = CasePoint {
                kappa: r.kappa_opt,
                lambda,
            };
            engine.evaluate(&Batch::list(vec![case], q))?[0] as f64
        };
        return Ok(Optimum {
            kappa: r.kappa_opt,
            value,
            interior: r.interior && r.kappa_opt > kappa.lo,
        });
    }
    let (mut j, mut best) = (0, f32::NEG_INFINITY);
    for (i, &v) in values.iter().enumerate() {
        if v > best {
            (j, best) = (i, v);
        }
    }
    Ok(Optimum {
        kappa: kappa.value(j),
        value: best as f64,
        interior: j > 0 && j + 1 < values.len(),
    })
}

/// The impedance ratio above which eta has no interior maximum below `kappa_max`: bisection on
/// the sign of d eta/d ln(kappa) at kappa_max (negative: the maximum is interior), to `tol`.
///
/// As kappa_max grows this tends to 1/2: for large a = kappa(1+lambda),
/// `eta = 4 lambda/(1+lambda)^2 + 4 (1 - 2 lambda)/((1+lambda)^2 a) + O(ln(a)^2/a^2)`,
/// so eta approaches its stiff limit from above exactly when lambda < 1/2.
pub fn lambda_critical(kappa_max: f64, tol: f64) -> f64 {
    let interior = |l: f64| slope(kappa_max, l) < 0.0;
    let (mut lo, mut hi) = (0.0, 1.0);
    debug_assert!(interior(lo) && !interior(hi));
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if interior(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pulse;

    #[test]
    fn lock_step_golden_search_finds_each_row_s_maximiser() {
        // f(kappa) = -(ln kappa - ln k0)^2 with k0 = 1 + lambda: the maximiser is k0 exactly,
        // and rows whose brackets differ run different numbers of iterations together.
        let f = |k: f64, l: f64| -(k.ln() - (1.0 + l).ln()).powi(2);
        let many = |cases: &[(f64, f64)]| cases.iter().map(|&(k, l)| f(k, l)).collect();
        let rows: Vec<(f64, f64, f64)> = (0..11)
            .map(|i| {
                let l = 0.1 * i as f64;
                (l, (1.0 + l) / (1.5 + 0.2 * i as f64), (1.0 + l) * 1.3)
            })
            .collect();
        let got = golden_max_rows(&many, &rows);
        for (&(l, ..), k) in rows.iter().zip(got) {
            assert!((k / (1.0 + l) - 1.0).abs() < KAPPA_RTOL, "lambda {l}: {k}");
        }
    }

    #[test]
    fn lanes_evaluate_the_refinement_s_objective_to_the_bit() {
        for (pulse, gamma) in [
            (Pulse::HalfSine { duration: 2.0 }, f64::INFINITY),
            (Pulse::Texp, 3.0),
        ] {
            let model = Model {
                pulse: pulse.clone(),
                gamma,
                solver: crate::engine::SolverChoice::Transient,
                ..Model::default()
            };
            let stepping = Stepping::of(&model);
            let cases: Vec<(f64, f64)> = (0..13)
                .map(|i| (1e-2 * 10f64.powf(0.4 * i as f64), 0.08 * i as f64))
                .collect();
            for objective in [Objective::Eta, Objective::EtaFrag] {
                let many = model_objectives(&model, &stepping, objective, &cases);
                for (&(k, l), v) in cases.iter().zip(many) {
                    let one = model_objective(&model, &stepping, objective, k, l);
                    assert_eq!(v.to_bits(), one.to_bits(), "{pulse:?} kappa {k} lambda {l}");
                }
            }
        }
    }
}

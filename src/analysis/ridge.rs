//! The optimum ridge kappa*(lambda) of eta (or of eta_frag, docs/model.md §6), and the critical
//! impedance ratio above which eta has no interior maximum in kappa (docs/model.md §5; eta_frag
//! has none: its maximum is interior for every lambda).
//!
//! A coarse log scan in kappa runs on the engine; each row is then refined in f64 on the model
//! by golden-section search in ln(kappa) on the bracket around the scan's maximum.

use crate::engine::{Batch, Engine, EngineError, Model, Quantity};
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

/// Golden-section search for the maximum of eta(lambda) on [lo, hi] in ln(kappa).
fn golden_max(eta: &dyn Fn(f64, f64) -> f64, lambda: f64, lo: f64, hi: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (eta(c.exp(), lambda), eta(d.exp(), lambda));
    // |ln(b) - ln(a)| < rtol/4 puts the midpoint within rtol of the maximiser.
    while b - a > KAPPA_RTOL / 4.0 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = eta(c.exp(), lambda);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = eta(d.exp(), lambda);
        }
    }
    (0.5 * (a + b)).exp()
}

/// Refines one row from its coarse scan `scan` over `kappas`.
fn refine(eta: &dyn Fn(f64, f64) -> f64, lambda: f64, kappas: &[f64], scan: &[f32]) -> RidgeRow {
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
        return edge;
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
    let j = j.clamp(1, n - 2);
    let kappa_opt = golden_max(eta, lambda, kappas[j - 1], kappas[j + 1]);
    let eta_max = eta(kappa_opt, lambda);
    if eta_max < edge.eta_max {
        return edge;
    }
    RidgeRow {
        lambda,
        kappa_opt,
        eta_max,
        interior: true,
    }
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
    let objective = |k: f64, l: f64| model_objective(model, &stepping, objective, k, l);
    // Rows are independent: refined in parallel, collected in order.
    use rayon::prelude::*;
    Ok(scan
        .par_chunks(COARSE_POINTS)
        .enumerate()
        .map(|(i, row)| refine(&objective, lambdas.value(i), &kappas, row))
        .collect())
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

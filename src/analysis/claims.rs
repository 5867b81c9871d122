//! The claims of docs/model.md §5, each computed from the engine's own numbers (and, where a claim
//! is about the model's integrals, by quadrature of the force history of src/model), with
//! the criterion that decides whether it holds.

use crate::engine::{Batch, CasePoint, Engine, EngineError, Quantity};
use crate::model::closed_form::transmitted_force;
use crate::sample::Axis;

use super::{lambda_critical, ridge, RidgeRow};

/// One claim: what docs/model.md says, what the numbers give, and whether they agree.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Claim {
    pub id: &'static str,
    pub statement: &'static str,
    pub computed: String,
    /// The test applied to the computed numbers.
    pub criterion: String,
    pub holds: bool,
}

fn eval(engine: &dyn Engine, q: Quantity, pts: &[(f64, f64)]) -> Result<Vec<f64>, EngineError> {
    let cases = pts
        .iter()
        .map(|&(kappa, lambda)| CasePoint { kappa, lambda })
        .collect();
    Ok(engine
        .evaluate(&Batch::list(cases, q))?
        .into_iter()
        .map(|v| v as f64)
        .collect())
}

/// Composite Simpson rule of `f` on [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// The reflected fraction `2 int f_r^2 dtau` of one case by quadrature of the force history:
/// `f_r = f_t - f_i`, `f_i = -exp(-tau)`, split at the peak time where f_t has a kink and
/// cut at tau_p + 60 (the tail is below e^-120).
pub fn reflected_by_quadrature(kappa: f64, lambda: f64) -> f64 {
    let tau_p = crate::model::closed_form::peak_time(kappa * (1.0 + lambda));
    let fr2 = |tau: f64| {
        let fr = transmitted_force(kappa, lambda, tau) + (-tau).exp();
        fr * fr
    };
    2.0 * (simpson(fr2, 0.0, tau_p, 4000) + simpson(fr2, tau_p, tau_p + 60.0, 20000))
}

/// `int f_i^2 = int f_r^2 + W`: the engine's eta against 1 - 2 int f_r^2 by quadrature.
pub fn energy_balance(engine: &dyn Engine) -> Result<Claim, EngineError> {
    let pts = [
        (0.1, 0.0),
        (1.0, 0.0),
        (3.0, 0.05),
        (1.0, 0.3),
        (10.0, 1.0),
        (0.5, 2.0),
    ];
    let eta = eval(engine, Quantity::Eta, &pts)?;
    let worst = pts
        .iter()
        .zip(&eta)
        .map(|(&(k, l), &e)| (e + reflected_by_quadrature(k, l) - 1.0).abs())
        .fold(0.0, f64::max);
    // The engine returns f32: its eta is good to a few units in 1e-7.
    let tol = 1e-6;
    Ok(Claim {
        id: "energy-balance",
        statement: "int f_i^2 = int f_r^2 + W holds exactly (the model's first self-check)",
        computed: format!(
            "max |eta + 2 int f_r^2 - 1| = {worst:.2e} over {} cases (quadrature of f_r from the force history)",
            pts.len()
        ),
        criterion: format!("below {tol:e} (f32 results)"),
        holds: worst < tol,
    })
}

/// At lambda = 0 the maximum of eta is 4 e^-2 at kappa = 1.
///
/// Derivation: at lambda = 0, a = kappa, eta = f_tmax^2/kappa with f_tmax = 2 kappa^(-1/(kappa-1)),
/// so eta = 4 kappa^(-(kappa+1)/(kappa-1)) = 4 exp(-g) with, for kappa = e^s,
/// g = s (e^s + 1)/(e^s - 1) = s coth(s/2): even in s, smallest (2) at s = 0, i.e. kappa = 1.
pub fn optimum_at_lambda_zero(row: &RidgeRow) -> Claim {
    let expected = 4.0 * (-2.0f64).exp();
    let holds =
        row.interior && (row.kappa_opt - 1.0).abs() < 1e-5 && (row.eta_max - expected).abs() < 1e-9;
    Claim {
        id: "lambda0-optimum",
        statement: "at lambda = 0 the maximum of eta is 4 e^-2 ~ 0.5413 at kappa = 1 (P 15)",
        computed: format!(
            "kappa_opt = {:.7}, eta_max = {:.10} (4 e^-2 = {expected:.10})",
            row.kappa_opt, row.eta_max
        ),
        criterion: "|kappa_opt - 1| < 1e-5 and |eta_max - 4 e^-2| < 1e-9".into(),
        holds,
    }
}

/// f_tmax -> 2 as lambda -> 0, kappa -> inf. At lambda = 0, f_tmax = 2 exp(-ln(kappa)/(kappa-1))
/// = 2 (1 - ln(kappa)/kappa + ...): the gap to 2 shrinks like 2 ln(kappa)/kappa.
pub fn fixed_end_force(engine: &dyn Engine) -> Result<Claim, EngineError> {
    let pts = [(1e2, 1e-6), (1e4, 1e-6), (1e6, 1e-6), (1e6, 0.0)];
    let f = eval(engine, Quantity::FtMax, &pts)?;
    let rising = f[0] < f[1] && f[1] < f[2];
    let holds = rising && (2.0 - f[3]).abs() < 1e-4 && (2.0 - f[2]).abs() < 1e-4;
    Ok(Claim {
        id: "fixed-end-force",
        statement: "f_tmax -> 2 as lambda -> 0 and kappa -> inf (a fixed end)",
        computed: format!(
            "f_tmax at lambda = 1e-6: {:.6} (kappa 1e2), {:.6} (1e4), {:.6} (1e6); at lambda = 0, kappa = 1e6: {:.6}",
            f[0], f[1], f[2], f[3]
        ),
        criterion: "rising in kappa and within 1e-4 of 2 at kappa = 1e6".into(),
        holds,
    })
}

/// At lambda = 1 eta rises monotonically with kappa towards 1 (its stiff limit
/// 4 lambda/(1+lambda)^2 = 1 at lambda = 1).
pub fn monotone_at_lambda_one(
    engine: &dyn Engine,
    kappa: Axis,
) -> Result<(Claim, Vec<f64>), EngineError> {
    let ks = kappa.values();
    let pts: Vec<(f64, f64)> = ks.iter().map(|&k| (k, 1.0)).collect();
    let eta = eval(engine, Quantity::Eta, &pts)?;
    // One f32 unit at 1 of slack for rounding in the engine.
    let ulp = f32::EPSILON as f64;
    let worst_drop = eta
        .windows(2)
        .map(|w| w[0] - w[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let last = *eta.last().unwrap_or(&0.0);
    let holds = worst_drop <= ulp && last > 1.0 - 1e-4 && last <= 1.0 + ulp;
    Ok((
        Claim {
            id: "lambda1-monotone",
            statement: "at lambda = 1, eta rises monotonically with kappa towards 1",
            computed: format!(
                "{} points, kappa {:e}..{:e}: largest step down {:.1e}, eta = {:.4} at kappa = {:e}, {:.7} at kappa = {:e}",
                ks.len(),
                kappa.lo,
                kappa.hi,
                worst_drop.max(0.0),
                eta[0],
                kappa.lo,
                last,
                kappa.hi
            ),
            criterion: "no step down beyond one f32 unit; eta(kappa_max) within 1e-4 of 1".into(),
            holds,
        },
        eta,
    ))
}

/// eta -> 0 as kappa -> 0. For small kappa, a = kappa(1+lambda) -> 0, tau_p ~ -ln(a) and
/// f_tmax ~ 2 kappa, so eta = O(kappa).
pub fn vanishing_at_small_kappa(engine: &dyn Engine) -> Result<Claim, EngineError> {
    let lambdas = [0.0, 0.3, 1.0];
    let kappas = [1e-2, 1e-4, 1e-6];
    let pts: Vec<(f64, f64)> = lambdas
        .iter()
        .flat_map(|&l| kappas.iter().map(move |&k| (k, l)))
        .collect();
    let eta = eval(engine, Quantity::Eta, &pts)?;
    let falling = eta.chunks(3).all(|c| c[0] > c[1] && c[1] > c[2]);
    let worst = eta.chunks(3).map(|c| c[2]).fold(0.0, f64::max);
    Ok(Claim {
        id: "small-kappa",
        statement: "eta -> 0 as kappa -> 0",
        computed: format!(
            "eta at kappa = 1e-2, 1e-4, 1e-6: {} ",
            eta.chunks(3)
                .zip(lambdas)
                .map(|(c, l)| format!("lambda = {l}: {:.2e}, {:.2e}, {:.2e}", c[0], c[1], c[2]))
                .collect::<Vec<_>>()
                .join("; ")
        ),
        criterion: "falling as kappa falls, below 1e-4 at kappa = 1e-6 for every lambda".into(),
        holds: falling && worst < 1e-4,
    })
}

/// For small lambda an interior optimum exists; above a critical ratio it does not.
/// Returns the ridge rows (over `lambdas`, kappa in [1e-6, kappa_max]) for the figures.
pub fn critical_ratio(
    engine: &dyn Engine,
    lambdas: Axis,
    kappa_max: f64,
) -> Result<(Claim, Claim, Vec<RidgeRow>, f64), EngineError> {
    let rows = ridge(engine, lambdas, 1e-6, kappa_max)?;
    let lc = lambda_critical(kappa_max, 1e-7);
    let small: Vec<&RidgeRow> = rows.iter().filter(|r| r.lambda <= 0.3).collect();
    let exists = !small.is_empty() && small.iter().all(|r| r.interior);
    let kmin = small
        .iter()
        .map(|r| r.kappa_opt)
        .fold(f64::INFINITY, f64::min);
    let kmax = small.iter().map(|r| r.kappa_opt).fold(0.0, f64::max);
    let first = Claim {
        id: "optimum-small-lambda",
        statement: "for small lambda an optimal kappa exists",
        computed: format!(
            "every lambda in [0, 0.3] of the scan ({} rows) has an interior maximum; kappa_opt from {kmin:.4} to {kmax:.4}",
            small.len()
        ),
        criterion: format!("interior maximum in kappa in [1e-6, {kappa_max:e}] for each row"),
        holds: exists,
    };
    // Independent checks of the bisection: the row scan must agree on either side of lc.
    let agree = rows
        .iter()
        .filter(|r| (r.lambda - lc).abs() > 1e-3)
        .all(|r| r.interior == (r.lambda < lc));
    // lambda_c grows with kappa_max towards 1/2. Beyond kappa_max ~ 1e9 the central difference
    // of lambda_critical (step 1e-3 in ln kappa, slope ~ (1 - 2 lambda)/a) sinks below f64
    // rounding of eta, so the sequence is checked up to 1e8.
    let far: Vec<f64> = [1e2, 1e4, 1e6, 1e8]
        .iter()
        .map(|&k| lambda_critical(k, 1e-9))
        .collect();
    let rising = far.windows(2).all(|w| w[0] < w[1]);
    let lc_far = far[3];
    let second = Claim {
        id: "critical-ratio",
        statement: "above a critical impedance ratio no optimal kappa exists (the paper estimated it by eye)",
        computed: format!(
            "lambda_c = {lc:.6} for kappa up to {kappa_max:e}; lambda_c(kappa_max = 1e2, 1e4, 1e6, 1e8) = {:.6}, {:.6}, {:.6}, {lc_far:.7}; the asymptote is 1/2 (eta - 4 lambda/(1+lambda)^2 ~ 4 (1 - 2 lambda)/((1+lambda)^2 a))",
            far[0], far[1], far[2]
        ),
        criterion: "the ridge scan is interior below lambda_c and not above it; lambda_c rises with kappa_max and lambda_c(1e8) is within 1e-5 of 1/2".into(),
        holds: agree && rising && (lc_far - 0.5).abs() < 1e-5,
    };
    Ok((first, second, rows, lc))
}

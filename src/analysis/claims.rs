//! The paper's quantitative claims, each set against the project's own numbers at report
//! time (docs/model.md §4-§6, §9, §12): the paper's value, ours, a verdict and what explains a
//! difference. Every number here is computed; none is typed in except the paper's own values
//! and the inputs of its Table 1.
//!
//! Most claims are about the closed form and use it in f64 (src/model); the ridge rows come
//! from the engine's coarse scan refined in f64 (analysis::ridge); the FE-load claims run the
//! time-stepped solver (model::transient) on the CPU.

use crate::engine::{Batch, CasePoint, CpuEngine, Engine, EngineError, Model, Quantity};
use crate::model::closed_form::{closed_form, eta_stiff_limit, transmitted_force};
use crate::model::{Law, Physical, Pulse, RockContact, Steps};
use crate::sample::Axis;

use super::eq16::{eq16, THRESHOLD};
use super::ridge::ridge_with;
use super::synth::{synth, SynthSpec};
use super::{lambda_critical, ridge, RidgeRow};

/// How a row of the claims table comes out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Our numbers agree with the paper's.
    Holds,
    /// Our numbers disagree with the paper's.
    Contradicted,
    /// The paper gives no number (or data) to compare with.
    NotCheckable,
}

impl Verdict {
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Contradicted => "contradicted",
            Verdict::NotCheckable => "not checkable here",
        }
    }
}

/// One row of the claims table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Claim {
    pub id: &'static str,
    /// What the paper claims, and where.
    pub claim: String,
    /// The paper's value.
    pub paper: String,
    /// Ours, computed now.
    pub ours: String,
    pub verdict: Verdict,
    /// What explains a difference (or how the agreement was judged).
    pub note: String,
    /// The numbers behind `ours`, by name (for tests and the JSON output).
    pub values: Vec<(&'static str, f64)>,
}

impl Claim {
    /// A named number of the row.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| *n == name).map(|v| v.1)
    }
}

/// A self-check of the model (not a claim of the paper): what was computed, the criterion,
/// and whether it is met.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    pub id: &'static str,
    pub statement: &'static str,
    pub computed: String,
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

/// `int f_i^2 = int f_r^2 + W` (docs/model.md §5): the engine's eta against
/// 1 - 2 int f_r^2 by quadrature.
pub fn energy_balance(engine: &dyn Engine) -> Result<Check, EngineError> {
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
    Ok(Check {
        id: "energy-balance",
        statement: "incident energy = reflected energy + work on the rock, case by case",
        computed: format!(
            "max |eta + 2 int f_r^2 - 1| = {worst:.2e} over {} cases (f_r by quadrature of the force history)",
            pts.len()
        ),
        criterion: format!("below {tol:e} (the engine's f32 results)"),
        holds: worst < tol,
    })
}

/// eta at lambda = 0 in closed form: `4 kappa^(-(kappa+1)/(kappa-1))` (docs/model.md §5).
///
/// Derivation: at lambda = 0, a = kappa, eta = f_tmax^2/kappa with
/// f_tmax = 2 kappa^(-1/(kappa-1)), so eta = 4 kappa^(-(kappa+1)/(kappa-1)) = 4 exp(-g) with,
/// for kappa = e^s, g = s coth(s/2): even in s, smallest (2) at s = 0, i.e. kappa = 1.
/// Small kappa: eta ~ 4 kappa; large kappa: eta ~ 4/kappa.
pub fn eta_lambda_zero(kappa: f64) -> f64 {
    if (kappa - 1.0).abs() < 1e-9 {
        return 4.0 * (-2.0f64).exp();
    }
    4.0 * kappa.powf(-(kappa + 1.0) / (kappa - 1.0))
}

/// The maximum at lambda = 0: eta(1, 0) = 4 e^-2 at kappa = 1 (Eq. 15, Fig. 14).
pub fn optimum_at_lambda_zero(row: &RidgeRow) -> Claim {
    let expected = 4.0 * (-2.0f64).exp();
    let at_one = closed_form(1.0, 0.0).eta;
    let holds = row.interior
        && (row.kappa_opt - 1.0).abs() < 1e-5
        && (at_one - expected).abs() < 1e-12
        && row.eta_max <= at_one + 1e-12;
    Claim {
        id: "lambda0-optimum",
        claim: "at lambda = 0 the efficiency peaks at kappa = 1 with eta = 4/e^2 (Eq. 15, Fig. 14)"
            .into(),
        paper: "kappa* = 1, eta_max = 4 e^-2 ~ 0.54".into(),
        ours: format!(
            "eta(1, 0) = {at_one:.12}; the ridge search finds kappa* = {:.7}, eta_max = {:.12}",
            row.kappa_opt, row.eta_max
        ),
        verdict: if holds {
            Verdict::Holds
        } else {
            Verdict::Contradicted
        },
        note: format!(
            "4 e^-2 = {expected:.12}; at lambda = 0, eta = 4 kappa^(-(kappa+1)/(kappa-1)) = 4 exp(-s coth(s/2)) with s = ln kappa, smallest exponent 2 at s = 0"
        ),
        values: vec![
            ("eta_1_0", at_one),
            ("kappa_opt", row.kappa_opt),
            ("eta_max", row.eta_max),
        ],
    }
}

/// At lambda = 0 no energy passes in either limit of the stiffness (Fig. 14).
pub fn lambda_zero_limits() -> Claim {
    let (small, large) = (1e-6, 1e6);
    let (es, el) = (closed_form(small, 0.0).eta, closed_form(large, 0.0).eta);
    // Leading orders of 4 kappa^(-(kappa+1)/(kappa-1)): 4 kappa (1 + O(kappa ln kappa)) and
    // 4/kappa (1 + O(ln kappa/kappa)).
    let holds = (es / (4.0 * small) - 1.0).abs() < 1e-4 && (el * large / 4.0 - 1.0).abs() < 1e-4;
    Claim {
        id: "lambda0-limits",
        claim: "at lambda = 0, eta -> 0 both for a soft (kappa -> 0) and a stiff (kappa -> inf) interface (Fig. 14)".into(),
        paper: "eta -> 0 in both limits".into(),
        ours: format!(
            "eta({small:e}, 0) = {es:.6e}, eta({large:e}, 0) = {el:.6e}"
        ),
        verdict: if holds { Verdict::Holds } else { Verdict::Contradicted },
        note: "from eta = 4 kappa^(-(kappa+1)/(kappa-1)): eta ~ 4 kappa for small kappa and ~ 4/kappa for large kappa (both matched to 1e-4)".into(),
        values: vec![("eta_small", es), ("eta_large", el)],
    }
}

/// f_tmax -> 2 as lambda -> 0 and kappa -> inf (Fig. 13): at lambda = 0,
/// f_tmax = 2 kappa^(-1/(kappa-1)) = 2 (1 - ln(kappa)/kappa + ...).
pub fn fixed_end_force() -> Claim {
    let ks = [1e2, 1e4, 1e6];
    let f: Vec<f64> = ks.iter().map(|&k| closed_form(k, 0.0).ft_max).collect();
    let gap_ratio = (2.0 - f[2]) / (2.0 * ks[2].ln() / ks[2]);
    let small_l = closed_form(1e6, 1e-6).ft_max;
    let holds = f[0] < f[1] && f[1] < f[2] && (gap_ratio - 1.0).abs() < 1e-4;
    Claim {
        id: "fixed-end-force",
        claim: "the peak transmitted force tends to twice the incident peak as lambda -> 0, kappa -> inf (a fixed end; Fig. 13)".into(),
        paper: "f_tmax -> 2".into(),
        ours: format!(
            "f_tmax at lambda = 0: {:.6} (kappa 1e2), {:.6} (1e4), {:.8} (1e6); at lambda = 1e-6, kappa = 1e6: {small_l:.8}",
            f[0], f[1], f[2]
        ),
        verdict: if holds { Verdict::Holds } else { Verdict::Contradicted },
        note: format!(
            "at lambda = 0, f_tmax = 2 kappa^(-1/(kappa-1)): the gap to 2 is 2 ln(kappa)/kappa to leading order (ratio {gap_ratio:.6} at kappa = 1e6); for lambda > 0 the limit is 2/(1+lambda)"
        ),
        values: vec![("ft_max_1e6", f[2]), ("gap_ratio", gap_ratio)],
    }
}

/// At lambda = 1, eta rises monotonically with kappa towards 1; the expansion gives
/// eta = 1 - 1/(2 kappa) + O(ln(kappa)^2/kappa^2) there.
pub fn monotone_at_lambda_one(kappa: Axis) -> Claim {
    let ks = kappa.values();
    let eta: Vec<f64> = ks.iter().map(|&k| closed_form(k, 1.0).eta).collect();
    let worst_drop = eta
        .windows(2)
        .map(|w| w[0] - w[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let last = *eta.last().unwrap_or(&0.0);
    let deficit = (1.0 - last) * 2.0 * kappa.hi;
    let holds = worst_drop <= 0.0 && (deficit - 1.0).abs() < 1e-2;
    Claim {
        id: "lambda1-monotone",
        claim: "at lambda = 1, eta rises monotonically with kappa from 0 to 1 (Fig. 15)".into(),
        paper: "monotone, eta -> 1".into(),
        ours: format!(
            "{} points, kappa {:e}..{:e}: largest step down {:.1e}; eta = {:.3e} at kappa = {:e}, 1 - {:.3e} at kappa = {:e}",
            ks.len(),
            kappa.lo,
            kappa.hi,
            worst_drop.max(0.0),
            eta[0],
            kappa.lo,
            1.0 - last,
            kappa.hi
        ),
        verdict: if holds { Verdict::Holds } else { Verdict::Contradicted },
        note: format!(
            "the stiff limit 4 lambda/(1+lambda)^2 is 1 at lambda = 1 and the first correction 4(1-2 lambda)/((1+lambda)^2 a) = -1/(2 kappa) is negative: eta approaches 1 from below (2 kappa (1 - eta) = {deficit:.5} at the last point)"
        ),
        values: vec![("worst_drop", worst_drop), ("deficit", deficit)],
    }
}

/// A ridge row at one lambda, kappa in [1e-6, kappa_max].
fn ridge_at(engine: &dyn Engine, lambda: f64, kappa_max: f64) -> Result<RidgeRow, EngineError> {
    Ok(ridge(engine, Axis::new(lambda, lambda, 1, false), 1e-6, kappa_max)?[0])
}

/// Height of the optimum above the stiff plateau, `eta_max - 4 lambda/(1+lambda)^2` (0 where
/// the maximum is not interior).
pub fn prominence(row: &RidgeRow) -> f64 {
    if row.interior {
        row.eta_max - eta_stiff_limit(row.lambda)
    } else {
        0.0
    }
}

/// Where `f`, positive at `lo` and not at `hi`, changes sign: bisection to `tol`.
fn crossing(
    mut f: impl FnMut(f64) -> Result<f64, EngineError>,
    mut lo: f64,
    mut hi: f64,
    tol: f64,
) -> Result<f64, EngineError> {
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if f(mid)? > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Where the ridge crosses the thresholds that explain a reading of the plot.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RidgeMarks {
    pub kappa_max: f64,
    /// lambda_c(kappa_max) and its limit 1/2.
    pub lambda_c: f64,
    /// lambda where the prominence falls below 0.01.
    pub prominence_abs: f64,
    /// lambda where the prominence falls below 1 % of eta_max.
    pub prominence_rel: f64,
    /// The prominence and eta_max at the paper's lambda* = 0.3.
    pub prominence_paper: f64,
    pub eta_max_paper: f64,
    /// lambda where kappa* reaches each of `kappa_edges`.
    pub kappa_edges: Vec<(f64, f64)>,
    /// lambda where eta_rad/eta_frag reaches 0.1 and 1 along the ridge.
    pub radiation_tenth: f64,
    pub radiation_equal: f64,
}

/// The critical ratio the paper reads off its Fig. 15.
pub const PAPER_LAMBDA_STAR: f64 = 0.3;

/// Stiffness axis ends assumed for the paper's Fig. 15 (its text gives none).
pub const FIG15_KAPPA_EDGES: [f64; 3] = [10.0, 100.0, 1000.0];

/// The marks of the ridge, for kappa up to `kappa_max`.
pub fn ridge_marks(engine: &dyn Engine, kappa_max: f64) -> Result<RidgeMarks, EngineError> {
    let lambda_c = lambda_critical(kappa_max, 1e-9);
    let top = lambda_c;
    let tol = 1e-6;
    let prominence_abs = crossing(
        |l| Ok(prominence(&ridge_at(engine, l, kappa_max)?) - 0.01),
        0.0,
        top,
        tol,
    )?;
    let prominence_rel = crossing(
        |l| {
            let r = ridge_at(engine, l, kappa_max)?;
            Ok(prominence(&r) - 0.01 * r.eta_max)
        },
        0.0,
        top,
        tol,
    )?;
    let at_paper = ridge_at(engine, PAPER_LAMBDA_STAR, kappa_max)?;
    let mut kappa_edges = Vec::new();
    for &k in FIG15_KAPPA_EDGES.iter().filter(|&&k| k < kappa_max) {
        let l = crossing(
            |l| Ok(k - ridge_at(engine, l, kappa_max)?.kappa_opt),
            0.0,
            top,
            tol,
        )?;
        kappa_edges.push((k, l));
    }
    let ratio = |l: f64| -> Result<f64, EngineError> {
        let r = ridge_at(engine, l, kappa_max)?;
        let c = closed_form(r.kappa_opt, l);
        Ok(c.eta_rad / c.eta_frag)
    };
    let radiation_tenth = crossing(|l| Ok(0.1 - ratio(l)?), 0.0, top, tol)?;
    let radiation_equal = crossing(|l| Ok(1.0 - ratio(l)?), 0.0, top, tol)?;
    Ok(RidgeMarks {
        kappa_max,
        lambda_c,
        prominence_abs,
        prominence_rel,
        prominence_paper: prominence(&at_paper),
        eta_max_paper: at_paper.eta_max,
        kappa_edges,
        radiation_tenth,
        radiation_equal,
    })
}

/// One row of the ridge table of the report.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RidgeLine {
    pub lambda: f64,
    pub kappa_opt: f64,
    pub eta_max: f64,
    /// The stiff plateau 4 lambda/(1+lambda)^2.
    pub plateau: f64,
    pub prominence: f64,
    pub eta_frag: f64,
    pub eta_rad: f64,
    pub interior: bool,
}

/// The ridge at `lambdas`, with the plateau, the prominence and the energy split.
pub fn ridge_table(
    engine: &dyn Engine,
    lambdas: &[f64],
    kappa_max: f64,
) -> Result<Vec<RidgeLine>, EngineError> {
    lambdas
        .iter()
        .map(|&l| {
            let r = ridge_at(engine, l, kappa_max)?;
            let c = closed_form(r.kappa_opt, l);
            Ok(RidgeLine {
                lambda: l,
                kappa_opt: r.kappa_opt,
                eta_max: r.eta_max,
                plateau: eta_stiff_limit(l),
                prominence: prominence(&r),
                eta_frag: c.eta_frag,
                eta_rad: c.eta_rad,
                interior: r.interior,
            })
        })
        .collect()
}

/// For small lambda an interior optimum exists (Fig. 15).
pub fn optimum_small_lambda(rows: &[RidgeRow], kappa_max: f64) -> Claim {
    let small: Vec<&RidgeRow> = rows.iter().filter(|r| r.lambda <= 0.3).collect();
    let exists = !small.is_empty() && small.iter().all(|r| r.interior);
    let kmin = small
        .iter()
        .map(|r| r.kappa_opt)
        .fold(f64::INFINITY, f64::min);
    let kmax = small.iter().map(|r| r.kappa_opt).fold(0.0, f64::max);
    Claim {
        id: "optimum-small-lambda",
        claim: "for a small impedance ratio an optimal stiffness exists (Sec. 3.4, Fig. 15)"
            .into(),
        paper: "an interior optimum for lambda below lambda*".into(),
        ours: format!(
            "every lambda in [0, 0.3] of the scan ({} rows) has an interior maximum; kappa* from {kmin:.4} to {kmax:.4}",
            small.len()
        ),
        verdict: if exists {
            Verdict::Holds
        } else {
            Verdict::Contradicted
        },
        note: format!("interior maximum of eta in kappa in [1e-6, {kappa_max:e}] for each row"),
        values: vec![("kappa_opt_min", kmin), ("kappa_opt_max", kmax)],
    }
}

/// The critical ratio: the paper's 0.3 read off Fig. 15 against the exact 1/2 (and
/// lambda_c(kappa_max) for the range used), with the prominence that explains the reading.
pub fn critical_ratio(rows: &[RidgeRow], m: &RidgeMarks) -> Claim {
    let lc = m.lambda_c;
    // The row scan must agree with the bisection on either side of lambda_c.
    let agree = rows
        .iter()
        .filter(|r| (r.lambda - lc).abs() > 1e-3)
        .all(|r| r.interior == (r.lambda < lc));
    let edges = m
        .kappa_edges
        .iter()
        .map(|(k, l)| format!("kappa* = {k} at lambda = {l:.4}"))
        .collect::<Vec<_>>()
        .join(", ");
    let paper = PAPER_LAMBDA_STAR;
    let verdict = if !agree {
        Verdict::Contradicted
    } else if (lc - paper).abs() < 0.05 {
        Verdict::Holds
    } else {
        Verdict::Contradicted
    };
    Claim {
        id: "critical-ratio",
        claim: "above a critical impedance ratio lambda* no optimal stiffness exists; estimated from Fig. 15".into(),
        paper: format!("lambda* ~ {paper}"),
        ours: format!(
            "lambda_c = {lc:.6} for kappa up to {:e} (--kappa-max); exactly 1/2 for unbounded kappa",
            m.kappa_max
        ),
        verdict,
        note: format!(
            "for large a = kappa(1+lambda), eta = 4 lambda/(1+lambda)^2 + 4(1-2 lambda)/((1+lambda)^2 a) + O(ln(a)^2/a^2): eta approaches its plateau from above, so an interior maximum exists, exactly when lambda < 1/2, and kappa* -> inf as lambda -> 1/2. Why a plot suggests about 0.3: the optimum's height over the plateau (its prominence) is only {:.3} at lambda = 0.3 ({:.1} % of eta_max) and falls below 0.01 at lambda = {:.4} and below 1 % of eta_max at lambda = {:.4}, a bump a surface plot hardly shows; and the ridge leaves a bounded kappa axis: {edges}. The paper's text gives no axis range for Fig. 15; these three ends are assumptions",
            m.prominence_paper,
            100.0 * m.prominence_paper / m.eta_max_paper,
            m.prominence_abs,
            m.prominence_rel
        ),
        values: vec![
            ("lambda_c", lc),
            ("prominence_abs", m.prominence_abs),
            ("prominence_rel", m.prominence_rel),
        ],
    }
}

/// "The radiated energy is small compared to the fragmentation energy" (Sec. 3.3), along the
/// ridge. Near lambda = 0 the ratio is (e^2 - 3)/2 lambda to first order: at kappa = 1,
/// lambda = 0, I1 + I2 = 1 - 3 e^-2 and eta_frag = 4 e^-2.
pub fn radiation_small(engine: &dyn Engine, m: &RidgeMarks) -> Result<Claim, EngineError> {
    let at = |l: f64| -> Result<f64, EngineError> {
        let r = ridge_at(engine, l, m.kappa_max)?;
        let c = closed_form(r.kappa_opt, l);
        Ok(c.eta_rad / c.eta_frag)
    };
    let (r01, r013, r03) = (at(0.1)?, at(0.13)?, at(0.3)?);
    let slope0 = ((2.0f64).exp() - 3.0) / 2.0;
    Ok(Claim {
        id: "radiation-small",
        claim: "the energy radiated into the rock is small next to the energy spent on fragmentation (Sec. 3.3, from the literature)".into(),
        paper: "eta_rad << eta_frag".into(),
        ours: format!(
            "eta_rad/eta_frag at the optimum: {r01:.3} (lambda = 0.1), {r013:.3} (0.13), {r03:.3} (0.3); below 0.1 for lambda < {:.4}, equal to 1 at lambda = {:.4}, unbounded as lambda -> 1/2",
            m.radiation_tenth, m.radiation_equal
        ),
        verdict: if r013 < 0.1 { Verdict::Holds } else { Verdict::Contradicted },
        note: format!(
            "in the model the ratio grows like (e^2-3)/2 lambda = {slope0:.4} lambda from lambda = 0; it is small (< 0.1) only for lambda < {:.4}, not at the paper's own estimate 0.13 (ratio {r013:.3}); near lambda = 1/2 the optimum moves to kappa -> inf where the interface locks and almost all transmitted energy is radiated",
            m.radiation_tenth
        ),
        values: vec![
            ("ratio_0_1", r01),
            ("ratio_0_13", r013),
            ("lambda_tenth", m.radiation_tenth),
            ("lambda_equal", m.radiation_equal),
        ],
    })
}

/// The FE model of the paper's Table 1 (SI units) and its applied load (Sec. 4.2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FeModel {
    pub bit_modulus: f64,
    pub bit_density: f64,
    /// Table 1's W of the bit, the button, the third body and the rock (m).
    pub bit_w: f64,
    pub button_w: f64,
    pub third_w: f64,
    pub third_h: f64,
    pub third_modulus: f64,
    pub rock_w: f64,
    pub rock_modulus: f64,
    pub rock_density: f64,
    pub rock_poisson: f64,
    /// The load F_i = F* (t/T*) exp(-t/T*).
    pub time_scale: f64,
    pub force_scale: f64,
}

/// Table 1 and the load of the paper's Sec. 4.2.
pub const TABLE1: FeModel = FeModel {
    bit_modulus: 200e9,
    bit_density: 7800.0,
    bit_w: 0.02,
    button_w: 0.006,
    third_w: 0.03,
    third_h: 0.01,
    third_modulus: 1000e9,
    rock_w: 1.0,
    rock_modulus: 60e9,
    rock_density: 2707.0,
    rock_poisson: 0.2,
    time_scale: 2e-5,
    force_scale: 2e5,
};

/// A way of reading the rock side of Table 1 as one impedance.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mapping {
    pub name: &'static str,
    pub contact: String,
    /// Effective radiating area (m^2).
    pub area: f64,
    pub lambda: f64,
}

impl FeModel {
    /// Radius from Table 1's W: W is taken as the radius of the axisymmetric model's
    /// rectangles (see `fe_lambda`); `as_radius = false` reads it as a diameter.
    fn radius(&self, w: f64, as_radius: bool) -> f64 {
        if as_radius {
            w
        } else {
            w / 2.0
        }
    }

    /// The bit as the project's physical case: the hammer mass and impact velocity that give
    /// the load's T* = m_h c/(E A) and F* = E A V0/c; `stiffness` K and rock `area`.
    pub fn physical(&self, as_radius: bool, rock_area: f64, stiffness: f64) -> Physical {
        let r = self.radius(self.bit_w, as_radius);
        let area = std::f64::consts::PI * r * r;
        let c = (self.bit_modulus / self.bit_density).sqrt();
        // Z = E A / c
        let z = self.bit_modulus * area / c;
        Physical {
            hammer_mass: self.time_scale * z,
            impact_velocity: self.force_scale / z,
            bit_modulus: self.bit_modulus,
            bit_density: self.bit_density,
            bit_area: area,
            rock_modulus: self.rock_modulus,
            rock_density: self.rock_density,
            rock: crate::model::RockContact::Column { area: rock_area },
            stiffness,
        }
    }

    /// The bit impedance `Z = E A/c`, c = sqrt(E/rho) (N s/m).
    pub fn bit_impedance(&self, as_radius: bool) -> f64 {
        let p = self.physical(as_radius, 1.0, 1.0);
        p.bit_modulus * p.bit_area / (p.bit_modulus / p.bit_density).sqrt()
    }

    /// The third body as a spring, `K = E A/H` (N/m).
    pub fn third_body_stiffness(&self, as_radius: bool) -> f64 {
        let r = self.radius(self.third_w, as_radius);
        self.third_modulus * std::f64::consts::PI * r * r / self.third_h
    }

    /// lambda through each reading of the rock side (docs/model.md §9.2).
    pub fn mappings(&self, as_radius: bool) -> Vec<Mapping> {
        let disc = |w: f64| {
            let r = self.radius(w, as_radius);
            std::f64::consts::PI * r * r
        };
        let a_button = self.radius(self.button_w, as_radius);
        let cases = [
            (
                "column, bit area",
                "rock column under the bit's cross-section",
                RockContact::Column {
                    area: disc(self.bit_w),
                },
            ),
            (
                "column, button area",
                "rock column under the button",
                RockContact::Column {
                    area: disc(self.button_w),
                },
            ),
            (
                "column, third-body area",
                "rock column under the third body",
                RockContact::Column {
                    area: disc(self.third_w),
                },
            ),
            (
                "half-space, one button",
                "one rigid button on a half-space (Lysmer's dashpot)",
                RockContact::HalfSpace {
                    buttons: 1.0,
                    button_radius: a_button,
                    poisson: self.rock_poisson,
                },
            ),
            (
                "column, whole rock block",
                "rock column as wide as the modelled block (W ~ 100 cm)",
                RockContact::Column {
                    area: disc(self.rock_w),
                },
            ),
        ];
        cases
            .iter()
            .map(|(name, contact, c)| {
                let area = c.effective_area();
                Mapping {
                    name,
                    contact: contact.to_string(),
                    area,
                    lambda: self.physical(as_radius, area, 1.0).scaled().lambda,
                }
            })
            .collect()
    }
}

/// The FE model's lambda < 0.1 (Sec. 4.2, Eq. 17) through the rock mappings of Table 1.
pub fn fe_lambda(fe: &FeModel) -> Claim {
    let maps = fe.mappings(true);
    let diam = fe.mappings(false);
    let z = fe.bit_impedance(true);
    let p = fe.physical(true, 1.0, 1.0);
    let pd = fe.physical(false, 1.0, 1.0);
    let needed = z / (0.1 * (fe.rock_modulus * fe.rock_density).sqrt());
    let needed_r = (needed / std::f64::consts::PI).sqrt();
    let under_bit = &maps[..4];
    let all_large = under_bit.iter().all(|m| m.lambda > 0.1);
    let min_under = under_bit
        .iter()
        .map(|m| m.lambda)
        .fold(f64::INFINITY, f64::min);
    let same = maps
        .iter()
        .zip(&diam)
        .take(4)
        .all(|(a, b)| (a.lambda - b.lambda).abs() <= 1e-12 * a.lambda);
    let list = |ms: &[Mapping]| {
        ms.iter()
            .map(|m| format!("{} {:.3}", m.name, m.lambda))
            .collect::<Vec<_>>()
            .join("; ")
    };
    Claim {
        id: "fe-lambda",
        claim: "the FE model of Table 1 has an average impedance ratio below 0.1 (Sec. 4.2, Eq. 17)".into(),
        paper: "lambda < 0.1".into(),
        ours: format!("lambda = {}", list(&maps)),
        verdict: if all_large { Verdict::Contradicted } else { Verdict::Holds },
        note: format!(
            "bit impedance Z = E A/c = {z:.4e} N s/m (c = {:.1} m/s). W is read as the radius of the axisymmetric model's rectangles: then the load's scales need V0 = F*/Z = {:.2} m/s and m_h = T* Z = {:.3} kg, in the paper's quoted 4-6 m/s; read as a diameter they need {:.1} m/s. The first four lambda are ratios of areas and do not depend on this reading ({}). The smallest lambda of a mapping under the bit is {min_under:.3}{}; lambda = 0.1 needs a radiating area of {needed:.4} m^2 (radius {:.1} cm), about the rock block's section, i.e. the FE rock radiates from far more than the contact",
            p.scaled().bar_speed,
            p.impact_velocity,
            p.hammer_mass,
            pd.impact_velocity,
            if same { "checked" } else { "NOT the same: a defect" },
            if min_under > 0.5 { ", above 1/2, where the model has no optimum at all" } else { "" },
            needed_r * 100.0
        ),
        values: maps
            .iter()
            .zip(["column_bit", "column_button", "column_third", "half_space", "column_rock"])
            .map(|(m, n)| (n, m.lambda))
            .chain([("bit_impedance", z), ("needed_area", needed)])
            .collect(),
    }
}

/// Eq. 16 on the model's own waves of one case: the FE load (texp) as incident wave, the
/// reflected wave from the time-stepped solver, without noise.
pub fn eq16_of_model(kappa: f64, lambda: f64) -> super::eq16::Eq16 {
    eq16_with_times(kappa, lambda).0
}

/// [`eq16_of_model`] and the record's sample times.
fn eq16_with_times(kappa: f64, lambda: f64) -> (super::eq16::Eq16, Vec<f64>) {
    let (clean, _) = synth(&SynthSpec {
        law: Law {
            kappa,
            lambda,
            gamma: f64::INFINITY,
        },
        pulse: Pulse::Texp,
        samples: 8000,
        duration: 8.0,
        pre: 0.5,
        noise: 0.0,
        seed: 0,
    });
    (eq16(&clean, THRESHOLD), clean.t)
}

/// Eq. 16 applied to the model's own waves at `lambda` for each stiffness (NaN where the
/// loading phase is empty).
pub fn eq16_estimates(lambda: f64, kappas: &[f64]) -> Vec<(f64, f64)> {
    kappas
        .iter()
        .map(|&kappa| {
            (
                kappa,
                eq16_of_model(kappa, lambda).lambda.unwrap_or(f64::NAN),
            )
        })
        .collect()
}

/// The first-order bias coefficient of Eq. 16 under the FE load at one case: the mean of
/// `f_i'/f_i = 1/tau - 1` over the samples of its loading phase (uniform weights on the
/// uniform record, as Eq. 16's mean), close to `(ln(t1/t0) - (t1 - t0))/(t1 - t0)` for the
/// phase `[t0, t1]`.
pub fn eq16_bias_coefficient(kappa: f64, lambda: f64) -> f64 {
    let (e, t) = eq16_with_times(kappa, lambda);
    let inside: Vec<f64> = e
        .pointwise
        .iter()
        .zip(&t)
        .filter(|(l, _)| l.is_finite())
        .map(|(_, &tau)| 1.0 / tau - 1.0)
        .collect();
    inside.iter().sum::<f64>() / inside.len().max(1) as f64
}

/// The bias of Eq. 16 at moderate stiffness (Sec. 4.1: lambda = 0.13 from measured waves).
///
/// While loading, `f_t = g - g'/a + O(1/a^2)` with `g = 2 f_i/(1+lambda)` (docs/model.md §3),
/// so the pointwise estimate `2 f_i/f_t - 1 = lambda + f_i'/(kappa f_i) + O(1/kappa^2)`: for
/// the FE load `f_i = -tau e^-tau`, `f_i'/f_i = 1/tau - 1 > 0` before the peak, and Eq. 16
/// overestimates lambda by about `<1/tau - 1>/kappa`.
pub fn eq16_bias(lambda: f64) -> Claim {
    let kappas = [1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0];
    let est = eq16_estimates(lambda, &kappas);
    // Smallest kappa with a bias under 10 % of lambda (bisection in ln kappa).
    let bias = |k: f64| eq16_estimates(lambda, &[k])[0].1 - lambda;
    let (mut lo, mut hi) = (0.0f64, 1e4f64.ln());
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if bias(mid.exp()) > 0.1 * lambda {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let k10 = (0.5 * (lo + hi)).exp();
    let list = est
        .iter()
        .map(|(k, l)| format!("{l:.4} (kappa {k})"))
        .collect::<Vec<_>>()
        .join(", ");
    let last = est[est.len() - 1];
    let stiff = eq16_of_model(last.0, lambda);
    let phase = stiff.phase.unwrap_or([f64::NAN; 2]);
    let coefficient = eq16_bias_coefficient(last.0, lambda);
    Claim {
        id: "eq16-bias",
        claim: "Eq. 16 applied to measured incident and reflected waves gives lambda = 0.13 (Sec. 4.1), valid when kappa is large".into(),
        paper: "lambda = 0.13".into(),
        ours: format!("Eq. 16 on the model's waves of lambda = {lambda}: {list}"),
        verdict: Verdict::NotCheckable,
        note: format!(
            "the measured waves of the paper's source are not available, so 0.13 itself cannot be checked. While loading, f_t = g - g'/a + O(1/a^2) with g = 2 f_i/(1+lambda), so Eq. 16 reads lambda + f_i'/(kappa f_i): under the FE load f_i'/f_i = 1/tau - 1 > 0 and it overestimates lambda by <1/tau - 1>/kappa, {coefficient:.3}/kappa over the loading phase tau = {:.3}..{:.3} (kappa x bias = {:.3} at kappa = {}). It is within 10 % of lambda = {lambda} only for kappa > {k10:.1}: the condition is kappa lambda >> <1/tau - 1>, an interface stiff against the load's rise, not merely kappa >> 1",
            phase[0],
            phase[1],
            last.0 * (last.1 - lambda),
            last.0
        ),
        values: est
            .iter()
            .zip(["kappa_1", "kappa_3", "kappa_10", "kappa_30", "kappa_100", "kappa_300", "kappa_1000"])
            .map(|(&(_, l), n)| (n, l))
            .chain([("kappa_10pc", k10), ("bias_coefficient", coefficient)])
            .collect(),
    }
}

/// The time-stepped model with the FE load (docs/model.md §2, §7).
fn texp_model() -> Model {
    Model {
        pulse: Pulse::Texp,
        steps: Steps::Auto { tol: 1e-6 },
        ..Model::default()
    }
}

/// Largest stiffness of the FE-load ridge searches.
pub const FE_KAPPA_MAX: f64 = 1e3;

/// The FE sweet spot of Fig. 18 against the model with the FE load and Table 1.
pub fn fe_sweet_spot(fe: &FeModel) -> Result<Claim, EngineError> {
    let model = texp_model();
    let row = |l: f64| -> Result<RidgeRow, EngineError> {
        Ok(ridge_with(
            &CpuEngine,
            Axis::new(l, l, 1, false),
            1e-2,
            FE_KAPPA_MAX,
            &model,
        )?[0])
    };
    let small = row(0.1)?;
    let maps = fe.mappings(true);
    let bit_col = row(maps[0].lambda)?;
    // lambda_c of the FE load on kappa <= FE_KAPPA_MAX: bisection on interior-ness.
    let lc = crossing(
        |l| Ok(if row(l)?.interior { 1.0 } else { -1.0 }),
        0.0,
        1.0,
        1e-4,
    )?;
    // K* = kappa*/(kappa per N/m) of the bit under the load's scales.
    let per_unit = fe.physical(true, maps[0].area, 1.0).scaled().kappa;
    let k_star = small.kappa_opt / per_unit;
    let k_third = fe.third_body_stiffness(true);
    let kappa_third = k_third * per_unit;
    let holds = small.interior;
    // Large-kappa expansion for a load that rises from zero (docs/model.md §5), energies in
    // units of the incident energy E_i = 1/2: while loading f_t = g - g'/a, which lowers the
    // radiated lambda int f_t^2 by (lambda/a) g_p^2/E_i (g_p the peak of g, where loading
    // stops); the interface keeps f_tmax^2/(2 kappa) = (1+lambda) g_p^2/(2a), i.e.
    // (1+lambda) g_p^2/a in units of E_i. Together (eta - plateau) a/g_p^2 -> 1 - lambda.
    // The lag term is really -(2 lambda/a)(g_p^2 - g_0^2) with g_0 the jump of g at the onset,
    // and a jump costs 3 lambda g_0^2/a in the first transient: lambda g_0^2/a net, hence the
    // rigid hammer's 1 - 2 lambda (g_p = g_0 there), the closed form's expansion.
    let (l_check, k_check) = (0.3, 1e3);
    let expansion = texp_expansion_coefficient(k_check, l_check);
    Ok(Claim {
        id: "fe-sweet-spot",
        claim: "the FE model, varying the third body's stiffness, has an optimal stiffness (Sec. 4.3, Fig. 18)".into(),
        paper: "an optimum exists (no values in the text)".into(),
        ours: format!(
            "FE load (texp, T* = {:e} s): at lambda = 0.1, kappa* = {:.4} (K* = {:.3e} N/m), eta_max = {:.4}; at Table 1's column lambda = {:.2}: {}; optimum only for lambda < {lc:.4} (kappa <= {FE_KAPPA_MAX:e})",
            fe.time_scale,
            small.kappa_opt,
            k_star,
            small.eta_max,
            maps[0].lambda,
            if bit_col.interior {
                format!("kappa* = {:.3}", bit_col.kappa_opt)
            } else {
                "no interior optimum".into()
            }
        ),
        verdict: if holds { Verdict::Holds } else { Verdict::Contradicted },
        note: format!(
            "with the paper's own lambda < 0.1 the model has a sweet spot under the FE load too; with the lambda that Table 1 gives through any mapping under the bit it has none. The FE load rises from zero, so for large a the efficiency is 4 lambda/(1+lambda)^2 + (1 - lambda) g_p^2/a (g_p the peak of g = 2 f_i/(1+lambda); measured coefficient {expansion:.4} against 1 - lambda = {:.1} at lambda = {l_check}, kappa = {k_check:e}): its critical ratio tends to 1, not 1/2, which the rigid hammer's jump at the onset sets. Table 1's third body as a spring, K = E A/H = {k_third:.3e} N/m, is kappa = {kappa_third:.1} (the same for W as radius or diameter), far above kappa*. Fig. 18's axes carry no numbers in the text, so where its optimum lies and how high it is cannot be compared",
            1.0 - l_check
        ),
        values: vec![
            ("kappa_opt", small.kappa_opt),
            ("eta_max", small.eta_max),
            ("k_star", k_star),
            ("lambda_c_texp", lc),
            ("kappa_third", kappa_third),
            ("expansion", expansion),
        ],
    })
}

/// `(eta - 4 lambda/(1+lambda)^2) a/g_p^2` of the FE load at one case (time-stepped solver):
/// tends to `1 - lambda` for large a = kappa(1+lambda) (see `fe_sweet_spot`).
pub fn texp_expansion_coefficient(kappa: f64, lambda: f64) -> f64 {
    let incident = Pulse::Texp.incident(Steps::Auto { tol: 1e-8 });
    let law = Law {
        kappa,
        lambda,
        gamma: f64::INFINITY,
    };
    let t = crate::model::transient(&law, &incident, None);
    let peak_i = incident.f.iter().fold(0.0f64, |m, v| m.max(-v));
    let g_p = 2.0 * peak_i / (1.0 + lambda);
    (t.eta - eta_stiff_limit(lambda)) * kappa * (1.0 + lambda) / (g_p * g_p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rock::{half_space_area, lysmer_dashpot};

    #[test]
    fn eta_at_lambda_zero_is_the_closed_form() {
        for k in [1e-4, 0.3, 0.999, 1.0, 1.001, 2.0, 50.0, 1e5] {
            let (a, b) = (eta_lambda_zero(k), closed_form(k, 0.0).eta);
            assert!((a - b).abs() <= 1e-12 * b.max(1e-300), "{k}: {a} {b}");
        }
    }

    #[test]
    fn table1_column_lambda_is_the_ratio_of_rock_impedances_per_area() {
        // Same area: lambda = sqrt(E rho)/sqrt(E_r rho_r); a button column is (W_bit/W_button)^2
        // times that; the half-space one is Z over one Lysmer dashpot.
        let fe = TABLE1;
        let m = fe.mappings(true);
        let base =
            (fe.bit_modulus * fe.bit_density).sqrt() / (fe.rock_modulus * fe.rock_density).sqrt();
        assert!((m[0].lambda - base).abs() < 1e-12 * base);
        let ratio = (fe.bit_w / fe.button_w).powi(2);
        assert!((m[1].lambda - base * ratio).abs() < 1e-12 * base * ratio);
        let c = lysmer_dashpot(
            fe.button_w,
            fe.rock_modulus,
            fe.rock_density,
            fe.rock_poisson,
        );
        let h = fe.bit_impedance(true) / c;
        assert!((m[3].lambda - h).abs() < 1e-12 * h, "{} {h}", m[3].lambda);
        let area = half_space_area(1.0, fe.button_w, fe.rock_poisson);
        assert!((m[3].area - area).abs() < 1e-15);
    }

    #[test]
    fn table1_scales_give_the_load() {
        let p = TABLE1.physical(true, 1.0, 1.0).scaled();
        assert!((p.time_scale - 2e-5).abs() < 1e-18);
        assert!((p.force_scale - 2e5).abs() < 1e-6);
    }

    #[test]
    fn eta_at_lambda_zero_is_symmetric_in_ln_kappa() {
        // eta(kappa, 0) = 4 exp(-s coth(s/2)), s = ln kappa: even in s.
        for k in [1e-3, 0.2, 0.7, 3.0, 40.0] {
            let (a, b) = (closed_form(k, 0.0).eta, closed_form(1.0 / k, 0.0).eta);
            assert!((a - b).abs() <= 1e-12 * a, "{k}: {a} {b}");
        }
    }

    #[test]
    fn radiation_over_fragmentation_starts_as_e2_minus_3_over_2_lambda() {
        // First order in lambda at kappa* = 1 (the shift of kappa* enters at second order).
        let l = 1e-4;
        let r = ridge_at(&CpuEngine, l, 1e6).unwrap();
        let c = closed_form(r.kappa_opt, l);
        let slope = c.eta_rad / c.eta_frag / l;
        let expected = ((2.0f64).exp() - 3.0) / 2.0;
        assert!(
            (slope / expected - 1.0).abs() < 1e-3,
            "{slope} vs {expected}"
        );
    }

    #[test]
    fn eq16_bias_is_the_first_order_lag_of_the_interface() {
        // kappa (estimate - lambda) -> <1/tau - 1> over the loading phase as kappa grows;
        // the next order is O(1/kappa) relative (variance of 1/tau over the phase, and the
        // second-order lag), a few percent at kappa = 1e3.
        let lambda = 0.13;
        let gap = |kappa: f64| {
            let e = eq16_of_model(kappa, lambda);
            let got = kappa * (e.lambda.unwrap() - lambda);
            let expected = eq16_bias_coefficient(kappa, lambda);
            // The phase's closed-form mean is close to the samples' one.
            let [t0, t1] = e.phase.unwrap();
            let analytic = ((t1 / t0).ln() - (t1 - t0)) / (t1 - t0);
            assert!(
                (analytic / expected - 1.0).abs() < 0.02,
                "{analytic} {expected}"
            );
            (got / expected - 1.0).abs()
        };
        let (g1, g3) = (gap(1e3), gap(3e3));
        assert!(g1 < 0.06, "{g1}");
        // O(1/kappa): a third of it at three times the stiffness (to 30 %).
        assert!(g3 < 0.43 * g1 && g3 > 0.23 * g1, "{g1} {g3}");
    }

    #[test]
    fn fe_load_approaches_its_plateau_with_coefficient_one_minus_lambda() {
        // (eta - 4 lambda/(1+lambda)^2) a/g_p^2 -> 1 - lambda for a load rising from zero
        // (fe_sweet_spot), with corrections O(1/a): above the plateau for lambda < 1, below it
        // beyond.
        for (kappa, lambda) in [(1e3, 0.3), (1e3, 0.8), (1e4, 3.1)] {
            let c = texp_expansion_coefficient(kappa, lambda);
            let a = kappa * (1.0 + lambda);
            assert!(
                (c - (1.0 - lambda)).abs() < 20.0 / a,
                "kappa {kappa}, lambda {lambda}: {c}"
            );
        }
    }

    #[test]
    fn every_row_of_the_claims_table_is_filled_and_its_numbers_match_their_derivations() {
        let e = &CpuEngine;
        let kappa_max = 1e6;
        let rows = ridge(e, Axis::new(0.0, 1.0, 101, false), 1e-6, kappa_max).unwrap();
        let marks = ridge_marks(e, kappa_max).unwrap();
        let r0 = ridge_at(e, 0.0, kappa_max).unwrap();
        let table = vec![
            optimum_at_lambda_zero(&r0),
            lambda_zero_limits(),
            fixed_end_force(),
            monotone_at_lambda_one(Axis::new(1e-3, 1e6, 301, true)),
            optimum_small_lambda(&rows, kappa_max),
            critical_ratio(&rows, &marks),
            radiation_small(e, &marks).unwrap(),
            fe_lambda(&TABLE1),
            eq16_bias(0.13),
            fe_sweet_spot(&TABLE1).unwrap(),
        ];
        for c in &table {
            for (what, text) in [("claim", &c.claim), ("paper", &c.paper), ("ours", &c.ours)] {
                assert!(!text.trim().is_empty(), "{}: empty {what}", c.id);
            }
            assert!(!c.note.trim().is_empty(), "{}: no explanation", c.id);
            assert!(!c.values.is_empty(), "{}: no numbers", c.id);
            assert!(
                c.values.iter().all(|v| v.1.is_finite()),
                "{}: {:?}",
                c.id,
                c.values
            );
        }
        let get = |id: &str, name: &str| {
            let c = table.iter().find(|c| c.id == id).unwrap();
            (c.verdict, c.value(name).unwrap())
        };
        // eta(1, 0) = 4 e^-2 (Eq. 15 at its maximum).
        let (v, eta) = get("lambda0-optimum", "eta_1_0");
        assert_eq!(v, Verdict::Holds);
        assert!((eta - 4.0 * (-2.0f64).exp()).abs() < 1e-12);
        assert!((get("lambda0-optimum", "kappa_opt").1 - 1.0).abs() < 1e-5);
        // 4 kappa and 4/kappa at the two ends, equal by the symmetry in ln kappa.
        let (v, small) = get("lambda0-limits", "eta_small");
        assert_eq!(v, Verdict::Holds);
        assert!((small / 4e-6 - 1.0).abs() < 1e-4);
        assert!((get("lambda0-limits", "eta_large").1 - small).abs() < 1e-15);
        // f_tmax(1e6, 0) = 2 kappa^(-1/(kappa-1)).
        let (v, f) = get("fixed-end-force", "ft_max_1e6");
        assert_eq!(v, Verdict::Holds);
        assert!((f - 2.0 * 1e6f64.powf(-1.0 / (1e6 - 1.0))).abs() < 1e-12);
        // 2 kappa (1 - eta) -> 1 at lambda = 1.
        assert_eq!(get("lambda1-monotone", "deficit").0, Verdict::Holds);
        // The critical ratio: 1/2 in the limit, contradicting 0.3; lambda_c(1e6) just below.
        let (v, lc) = get("critical-ratio", "lambda_c");
        assert_eq!(v, Verdict::Contradicted);
        assert!(lc < 0.5 && lc > 0.4999, "{lc}");
        // The prominence crosses 0.01 where the ridge row says so.
        let l = marks.prominence_abs;
        let p = prominence(&ridge_at(e, l, kappa_max).unwrap());
        assert!((p - 0.01).abs() < 1e-5, "{p}");
        // Along the ridge eta_rad/eta_frag crosses 0.1 and 1 where found, in order.
        assert!(marks.radiation_tenth < marks.radiation_equal && marks.radiation_equal < lc);
        // Table 1: the bit column is sqrt(E rho / (E_r rho_r)) (areas cancel).
        let (v, col) = get("fe-lambda", "column_bit");
        assert_eq!(v, Verdict::Contradicted);
        let base = (200e9f64 * 7800.0 / (60e9 * 2707.0)).sqrt();
        assert!((col - base).abs() < 1e-12 * base);
        // Eq. 16's value itself is not checkable; its bias falls like 1/kappa.
        assert_eq!(get("eq16-bias", "kappa_10pc").0, Verdict::NotCheckable);
        let (b100, b1000) = (
            get("eq16-bias", "kappa_100").1 - 0.13,
            get("eq16-bias", "kappa_1000").1 - 0.13,
        );
        let c = get("eq16-bias", "bias_coefficient").1;
        assert!(
            b100 > 0.0 && (1e3 * b1000 / c - 1.0).abs() < 0.06,
            "{b1000} {c}"
        );
        assert!(
            (1e2 * b100 - c).abs() > (1e3 * b1000 - c).abs(),
            "{b100} {b1000}"
        );
        // The FE load's sweet spot at lambda = 0.1, and the expansion coefficient 1 - lambda.
        let (v, k) = get("fe-sweet-spot", "kappa_opt");
        assert_eq!(v, Verdict::Holds);
        assert!(k > 0.1 && k < 10.0);
        assert!((get("fe-sweet-spot", "expansion").1 - 0.7).abs() < 0.02);
        // The third body: kappa = K T*/Z = (E_tb A_tb/H) T*/Z.
        let z = TABLE1.bit_impedance(true);
        let kt = 1000e9 * std::f64::consts::PI * 0.03f64.powi(2) / 0.01 * 2e-5 / z;
        assert!((get("fe-sweet-spot", "kappa_third").1 - kt).abs() < 1e-9 * kt);
    }
}

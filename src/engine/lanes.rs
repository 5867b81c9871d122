//! The closed form of model::closed_form, written for the CPU's vector lanes: the same
//! factored formula (docs/model.md §4-5), with ln and exp as branch-free polynomials and the
//! four reciprocals the formula needs taken from one division, so that the compiler turns
//! a row of cases into AVX2/AVX-512 code. Accuracy: a few ulps of f64 before the result is
//! rounded to f32 (tests/lanes.rs compares it with model::closed_form over the whole range).

use crate::model::Objective;
use crate::model::Quantity;
pub use crate::numeric::lane::{exp_lane, ln_lane};
use crate::numeric::lane::{exp_neg, ln_mantissa, LN2_HI, LN2_LO};

/// Every output of the closed form, in the order of `Quantity::ALL`. `FOLD`: 1/(1+lambda) is
/// taken from the case's one division too (for cases that each have their own lambda; a grid
/// row shares one, whose reciprocal the compiler hoists out of the row's loop).
#[inline(always)]
fn closed_form_lane<const FOLD: bool>(kappa: f64, lambda: f64) -> [f64; 6] {
    let one_l = 1.0 + lambda;
    let a = kappa * one_l;
    let d = a - 1.0;
    let near_one = d.abs() < 1e-4;
    let d_safe = if near_one { 1.0 } else { d };
    // a = 2^e m with m in [sqrt(1/2), sqrt(2)).
    let bits = a.to_bits();
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    // The biased exponent as f64 without an int->float conversion (2^52 + e - 2^52).
    let mut e =
        f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - 4_503_599_627_370_496.0 - 1023.0;
    let big = m > std::f64::consts::SQRT_2;
    m = if big { 0.5 * m } else { m };
    e = if big { e + 1.0 } else { e };
    // One division gives 1/(m+1), 1/d, 1/a and 1/(a+1) (and with FOLD 1/(1+lambda)).
    let (m1, a1) = (m + 1.0, a + 1.0);
    let (r, inv_one_l) = if FOLD {
        let p = m1 * d_safe * a * a1;
        let r = 1.0 / (p * one_l);
        (r * one_l, r * p)
    } else {
        (1.0 / (m1 * d_safe * a * a1), 1.0 / one_l)
    };
    let inv_m1 = d_safe * a * a1 * r;
    let inv_d = m1 * a * a1 * r;
    let inv_a = m1 * d_safe * a1 * r;
    let inv_a1 = m1 * d_safe * a * r;
    let ln_a = e * LN2_HI + (ln_mantissa((m - 1.0) * inv_m1) + e * LN2_LO);
    // tau_p = ln(a)/(a-1) (P 12); its series near a = 1 as in model::closed_form::peak_time.
    let tau_p = if near_one {
        1.0 - d * (0.5 - d * (1.0 / 3.0 - d * 0.25))
    } else {
        ln_a * inv_d
    };
    let x = exp_neg(tau_p);
    let x2 = x * x;
    let ft_max = 2.0 * x * inv_one_l; // P 12
    let eta_frag = ft_max * ft_max * one_l * inv_a; // f_tmax^2/kappa
    let l2 = inv_one_l * inv_one_l;
    // I1 = 2 kappa/((1+lambda)(a+1)) (1 - x^2 (1 + (3 + 1/a)/a)), I2 = 2 x^2/(1+lambda)^2.
    let i1 = 2.0 * a * l2 * inv_a1 * (1.0 - x2 * (1.0 + (3.0 + inv_a) * inv_a));
    let i2 = 2.0 * x2 * l2;
    let eta_rad = 2.0 * lambda * (i1 + i2);
    let eta = eta_frag + eta_rad;
    [eta, eta_frag, eta_rad, 1.0 - eta, ft_max, tau_p]
}

macro_rules! row_kernel {
    ($name:ident, $($feature:literal),*) => {
        #[allow(clippy::missing_safety_doc)]
        $(#[target_feature(enable = $feature)])*
        unsafe fn $name<const Q: usize>(kappas: &[f64], lambdas: Lambdas, out: &mut [f32]) {
            match lambdas {
                Lambdas::Row(l) => {
                    // Two independent halves of the row per iteration, so that their
                    // vectorised chains ln -> tau_p -> exp overlap (one alone is latency-bound;
                    // four spill registers).
                    let n = out.len().min(kappas.len());
                    let h = n / 2;
                    let (o1, o2) = out[..n].split_at_mut(h);
                    let (k1, k2) = kappas[..n].split_at(h);
                    for i in 0..h {
                        o1[i] = closed_form_lane::<false>(k1[i], l)[Q] as f32;
                        o2[i] = closed_form_lane::<false>(k2[i], l)[Q] as f32;
                    }
                    if n % 2 == 1 {
                        o2[h] = closed_form_lane::<false>(k2[h], l)[Q] as f32;
                    }
                }
                Lambdas::Each(ls) => {
                    for ((o, &k), &l) in out.iter_mut().zip(kappas).zip(ls) {
                        *o = closed_form_lane::<false>(k, l)[Q] as f32;
                    }
                }
            }
        }
    };
}

/// Quantity `Q` (0: eta, 1: eta_frag) in f64 for cases (kappas[i], lambdas[i]): the Monte
/// Carlo path's kernel.
macro_rules! eta_kernel {
    ($name:ident, $($feature:literal),*) => {
        #[allow(clippy::missing_safety_doc)]
        $(#[target_feature(enable = $feature)])*
        unsafe fn $name<const Q: usize>(kappas: &[f64], lambdas: &[f64], out: &mut [f64]) {
            for ((o, &k), &l) in out.iter_mut().zip(kappas).zip(lambdas) {
                *o = closed_form_lane::<true>(k, l)[Q];
            }
        }
    };
}

eta_kernel!(eta_avx512, "avx512f", "avx512dq", "fma");
eta_kernel!(eta_avx2, "avx2", "fma");
eta_kernel!(eta_plain,);

row_kernel!(row_avx512, "avx512f", "avx512dq", "fma");
row_kernel!(row_avx2, "avx2", "fma");
row_kernel!(row_plain,);

/// The lambda of each case: one for a whole grid row, or one per case.
#[derive(Clone, Copy)]
pub enum Lambdas<'a> {
    Row(f64),
    Each(&'a [f64]),
}

/// The instruction sets the kernels are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    Avx512,
    Avx2,
    Plain,
}

/// An instruction set that this CPU was found to run: the proof a dispatcher needs before it
/// calls code compiled with `#[target_feature]`. Its field is private, so safe code gets one
/// only from `detect` (through `best` or `available`) or as `plain` (which needs no feature):
///
/// ```compile_fail
/// use sweetspot::engine::lanes::{DetectedIsa, Isa};
/// let forged = DetectedIsa(Isa::Avx512); // error: the field is private
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DetectedIsa(Isa);

impl DetectedIsa {
    /// The best instruction set of this CPU (what the kernels dispatch to).
    pub fn best() -> DetectedIsa {
        detect()
    }

    /// Those this CPU can run, best first.
    pub fn available() -> Vec<DetectedIsa> {
        let best = detect().0;
        [Isa::Avx512, Isa::Avx2, Isa::Plain]
            .into_iter()
            .filter(|i| match (best, i) {
                (Isa::Avx512, _) => true,
                (Isa::Avx2, Isa::Avx512) => false,
                (Isa::Avx2, _) => true,
                (Isa::Plain, i) => *i == Isa::Plain,
            })
            .map(DetectedIsa)
            .collect()
    }

    /// The portable path, which every CPU runs.
    pub fn plain() -> DetectedIsa {
        DetectedIsa(Isa::Plain)
    }

    /// Which instruction set this is.
    pub fn isa(self) -> Isa {
        self.0
    }
}

/// The one place a `DetectedIsa` other than `plain` is made: after the CPU said it has the
/// features that the kernels of that instruction set are compiled with.
fn detect() -> DetectedIsa {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512dq")
            && is_x86_feature_detected!("fma")
        {
            return DetectedIsa(Isa::Avx512);
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            return DetectedIsa(Isa::Avx2);
        }
    }
    DetectedIsa(Isa::Plain)
}

/// `dispatch_isa!(isa, avx512: E1, avx2: E2, plain: E3)` evaluates the arm of the detected
/// instruction set `isa` (a `DetectedIsa`): the only place where code compiled with
/// `#[target_feature]` ("avx512f", "avx512dq", "fma" or "avx2", "fma" at most) is called.
macro_rules! dispatch_isa {
    ($isa:expr, avx512: $avx512:expr, avx2: $avx2:expr, plain: $plain:expr $(,)?) => {{
        let isa: $crate::engine::lanes::DetectedIsa = $isa;
        // SAFETY: a `DetectedIsa` other than `Plain` is made only by `lanes::detect`, after the
        // CPU reported every feature that the arm's kernels are compiled with.
        unsafe {
            match isa.isa() {
                $crate::engine::lanes::Isa::Avx512 => $avx512,
                $crate::engine::lanes::Isa::Avx2 => $avx2,
                $crate::engine::lanes::Isa::Plain => $plain,
            }
        }
    }};
}
pub(crate) use dispatch_isa;

fn run<const Q: usize>(isa: DetectedIsa, kappas: &[f64], lambdas: Lambdas, out: &mut [f32]) {
    dispatch_isa!(isa,
        avx512: row_avx512::<Q>(kappas, lambdas, out),
        avx2: row_avx2::<Q>(kappas, lambdas, out),
        plain: row_plain::<Q>(kappas, lambdas, out),
    )
}

/// `q` of the closed form for cases (kappas[i], lambda_i) into `out` (same length as kappas).
pub fn closed_form_row(q: Quantity, kappas: &[f64], lambdas: Lambdas, out: &mut [f32]) {
    closed_form_row_on(DetectedIsa::best(), q, kappas, lambdas, out)
}

/// As `closed_form_row`, on a given instruction set (one of `DetectedIsa::available()`), for
/// tests and benchmarks of each path.
pub fn closed_form_row_on(
    isa: DetectedIsa,
    q: Quantity,
    kappas: &[f64],
    lambdas: Lambdas,
    out: &mut [f32],
) {
    match q {
        Quantity::Eta => run::<0>(isa, kappas, lambdas, out),
        Quantity::EtaFrag => run::<1>(isa, kappas, lambdas, out),
        Quantity::EtaRad => run::<2>(isa, kappas, lambdas, out),
        Quantity::EtaRefl => run::<3>(isa, kappas, lambdas, out),
        Quantity::FtMax => run::<4>(isa, kappas, lambdas, out),
        Quantity::TauP => run::<5>(isa, kappas, lambdas, out),
    }
}

/// eta of the closed form, in f64, for the cases (kappas[i], lambdas[i]) into `out` (all three
/// of the same length): the batch kernel of the Monte Carlo path.
pub fn closed_form_eta_f64(kappas: &[f64], lambdas: &[f64], out: &mut [f64]) {
    closed_form_eta_f64_on(DetectedIsa::best(), kappas, lambdas, out)
}

/// The objective's efficiency for the cases, on the best instruction set here.
pub fn closed_form_objective_f64(
    objective: Objective,
    kappas: &[f64],
    lambdas: &[f64],
    out: &mut [f64],
) {
    closed_form_objective_f64_on(DetectedIsa::best(), objective, kappas, lambdas, out)
}

/// As `closed_form_eta_f64` on a given instruction set (one of `DetectedIsa::available()`).
pub fn closed_form_eta_f64_on(isa: DetectedIsa, kappas: &[f64], lambdas: &[f64], out: &mut [f64]) {
    closed_form_objective_f64_on(isa, Objective::Eta, kappas, lambdas, out)
}

/// The objective's efficiency (eta or eta_frag, docs/model.md §6) in f64 for the cases
/// (kappas[i], lambdas[i]), on a given instruction set (one of `DetectedIsa::available()`).
pub fn closed_form_objective_f64_on(
    isa: DetectedIsa,
    objective: Objective,
    kappas: &[f64],
    lambdas: &[f64],
    out: &mut [f64],
) {
    assert!(kappas.len() == out.len() && lambdas.len() == out.len());
    match objective {
        Objective::Eta => dispatch_isa!(isa,
            avx512: eta_avx512::<0>(kappas, lambdas, out),
            avx2: eta_avx2::<0>(kappas, lambdas, out),
            plain: eta_plain::<0>(kappas, lambdas, out),
        ),
        Objective::EtaFrag => dispatch_isa!(isa,
            avx512: eta_avx512::<1>(kappas, lambdas, out),
            avx2: eta_avx2::<1>(kappas, lambdas, out),
            plain: eta_plain::<1>(kappas, lambdas, out),
        ),
    }
}

/// The same lanes in f64, for tests: every quantity of one case.
pub fn closed_form_lanes_f64(kappa: f64, lambda: f64) -> [f64; 6] {
    closed_form_lane::<false>(kappa, lambda)
}

/// The same with 1/(1+lambda) folded into the case's one division (the Monte Carlo kernel's
/// form), for tests.
pub fn closed_form_lanes_folded_f64(kappa: f64, lambda: f64) -> [f64; 6] {
    closed_form_lane::<true>(kappa, lambda)
}

//! Distributions of an uncertain input, sampled by inversion: one uniform number `u` in (0, 1)
//! gives one value, so each uncertain input consumes exactly one u32 of the counter-based
//! generator (sample/rng.rs) and the GPU twin needs no rejection loop.
//!
//! Truncation where physics demands it: a normal input whose quantity must lie above a bound
//! (a modulus, a density, an area: above 0) is the normal conditioned on lying above it, drawn as
//! `x = mean + std * Phi^-1(Fa + u (1 - Fa))`, `Fa = Phi((bound - mean)/std)`: exact, no rejection.

/// The lower bound the physics puts on a quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub min: f64,
    /// Whether `min` itself is allowed (`>= min`) or not (`> min`).
    pub inclusive: bool,
}

impl Bound {
    pub const POSITIVE: Bound = Bound {
        min: 0.0,
        inclusive: false,
    };
    pub const NON_NEGATIVE: Bound = Bound {
        min: 0.0,
        inclusive: true,
    };
    pub const AT_LEAST_ONE: Bound = Bound {
        min: 1.0,
        inclusive: true,
    };

    pub fn admits(&self, v: f64) -> bool {
        v.is_finite() && (v > self.min || (self.inclusive && v == self.min))
    }

    /// "greater than 0", "at least 1".
    pub fn describe(&self) -> String {
        if self.inclusive {
            format!("at least {}", self.min)
        } else {
            format!("greater than {}", self.min)
        }
    }
}

/// A distribution of one input.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Dist {
    Uniform {
        lo: f64,
        hi: f64,
    },
    /// Normal, truncated below at a bound: `fa = Phi((bound - mean)/std)` (0 when untruncated) and
    /// `floor`, the least value returned (the bound, or just above it when the bound is excluded):
    /// the quantile's 1e-9 relative error could otherwise step below the bound at `u -> 0`.
    Normal {
        mean: f64,
        std: f64,
        fa: f64,
        floor: f64,
    },
    /// Lognormal: `ln x` is normal with mean `ln median` and standard deviation `sigma`.
    Lognormal {
        median: f64,
        sigma: f64,
    },
    Triangular {
        lo: f64,
        mode: f64,
        hi: f64,
    },
}

/// What is wrong with a distribution: the offending parameter and why.
#[derive(Debug, Clone, PartialEq)]
pub struct DistError {
    pub param: &'static str,
    pub reason: String,
}

fn bad(param: &'static str, reason: impl Into<String>) -> DistError {
    DistError {
        param,
        reason: reason.into(),
    }
}

/// The largest magnitude a draw may reach: the statistics sum squares of the outputs, which
/// stay finite (and the ROP's products with them) for inputs within 1e-150..1e150.
pub const DRAW_LIMIT: f64 = 1e150;

/// The largest |z| the generator gives: the normal quantile of the smallest uniform number
/// (rng::unit_open(0) = 2^-33), about 6.4.
pub fn z_max() -> f64 {
    -normal_quantile(crate::sample::rng::unit_open(0))
}

impl Dist {
    pub fn uniform(lo: f64, hi: f64, bound: Bound) -> Result<Dist, DistError> {
        if hi <= lo {
            return Err(bad("hi", format!("must be above lo = {lo}")));
        }
        if lo < bound.min {
            return Err(bad(
                "lo",
                format!(
                    "must be {}",
                    Bound {
                        inclusive: true,
                        ..bound
                    }
                    .describe()
                ),
            ));
        }
        Ok(Dist::Uniform { lo, hi })
    }

    pub fn normal(mean: f64, std: f64, bound: Option<Bound>) -> Result<Dist, DistError> {
        if std <= 0.0 {
            return Err(bad(
                "std",
                "must be greater than 0 (use a plain number for a fixed value)",
            ));
        }
        // Draws span mean +- z_max std: refuse what would overflow the statistics.
        if mean.abs() + z_max() * std > DRAW_LIMIT {
            return Err(bad(
                "std",
                format!(
                    "draws reach mean +- {:.1} std, beyond {:e} (the statistics would overflow)",
                    z_max(),
                    DRAW_LIMIT
                ),
            ));
        }
        let (fa, floor) = match bound {
            None => (0.0, f64::NEG_INFINITY),
            Some(b) => {
                if !b.admits(mean) || mean == b.min {
                    return Err(bad(
                        "mean",
                        format!(
                            "must be {}",
                            Bound {
                                inclusive: false,
                                ..b
                            }
                            .describe()
                        ),
                    ));
                }
                let floor = if b.inclusive {
                    b.min
                } else {
                    b.min + f64::EPSILON * std
                };
                (normal_cdf((b.min - mean) / std), floor)
            }
        };
        Ok(Dist::Normal {
            mean,
            std,
            fa,
            floor,
        })
    }

    pub fn lognormal(median: f64, sigma: f64, bound: Bound) -> Result<Dist, DistError> {
        if median <= 0.0 {
            return Err(bad("median", "must be greater than 0"));
        }
        if sigma <= 0.0 {
            return Err(bad(
                "sigma",
                "must be greater than 0 (use a plain number for a fixed value)",
            ));
        }
        // Draws span median exp(+-z_max sigma): refuse what would overflow the statistics.
        let reach = median.ln().abs() + z_max() * sigma;
        if reach > DRAW_LIMIT.ln() {
            let most = (DRAW_LIMIT.ln() - median.ln().abs()) / z_max();
            return Err(bad(
                "sigma",
                format!(
                    "draws reach median x exp(+-{:.1} sigma), beyond {:e} (the statistics would overflow): sigma must be at most {:.3} for this median",
                    z_max(),
                    DRAW_LIMIT,
                    most.max(0.0)
                ),
            ));
        }
        if bound.min > 0.0 {
            return Err(bad(
                "median",
                format!("a lognormal value can fall below {}", bound.min),
            ));
        }
        Ok(Dist::Lognormal { median, sigma })
    }

    pub fn triangular(lo: f64, mode: f64, hi: f64, bound: Bound) -> Result<Dist, DistError> {
        if hi <= lo {
            return Err(bad("hi", format!("must be above lo = {lo}")));
        }
        if !(lo..=hi).contains(&mode) {
            return Err(bad("mode", format!("must lie in [lo, hi] = [{lo}, {hi}]")));
        }
        if lo < bound.min {
            return Err(bad(
                "lo",
                format!(
                    "must be {}",
                    Bound {
                        inclusive: true,
                        ..bound
                    }
                    .describe()
                ),
            ));
        }
        Ok(Dist::Triangular { lo, mode, hi })
    }

    /// The least and the largest value a draw can take: the quantiles of the generator's
    /// smallest and largest uniform numbers (`rng::unit_open` of 0 and of `u32::MAX`; the
    /// quantile increases with `u`).
    pub fn support(&self) -> (f64, f64) {
        use crate::sample::rng::unit_open;
        (
            self.quantile(unit_open(0)),
            self.quantile(unit_open(u32::MAX)),
        )
    }

    /// The value at probability `u` in (0, 1) (the inverse CDF).
    #[inline(always)]
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Dist::Uniform { lo, hi } => lo + u * (hi - lo),
            Dist::Normal {
                mean,
                std,
                fa,
                floor,
            } => (mean + std * normal_quantile(fa + u * (1.0 - fa))).max(floor),
            Dist::Lognormal { median, sigma } => {
                median * crate::numeric::lane::exp_lane(sigma * normal_quantile(u))
            }
            Dist::Triangular { lo, mode, hi } => {
                let t = TriangularParts::of(lo, mode, hi);
                t.at(u)
            }
        }
    }

    /// `quantile` of `unit_open(w)` for each word of `words` into `out` (same lengths), bit for
    /// bit, as passes over columns that the compiler turns into vector loops: the distribution
    /// is matched once; for the normal laws Acklam's central rational runs over every sample,
    /// and only the samples in a tail (4.85% of them) are gathered, given the tail rational in
    /// a loop of their own and put back (`normal_quantiles_into`).
    #[inline(always)]
    pub fn quantiles_into(&self, words: &[u32], out: &mut [f64]) {
        self.quantiles_into_with(words, out, &mut QuantileScratch::new());
    }

    /// `quantiles_into` with the caller's scratch (kept across calls, so that a caller with
    /// many short columns does not clear it each time).
    #[inline(always)]
    pub fn quantiles_into_with(&self, words: &[u32], out: &mut [f64], s: &mut QuantileScratch) {
        use super::rng::unit_open;
        let n = out.len().min(words.len());
        let (out, words) = (&mut out[..n], &words[..n]);
        match *self {
            Dist::Normal {
                mean,
                std,
                fa,
                floor,
            } => {
                normal_quantiles_into(words, out, s, |u| fa + u * (1.0 - fa));
                for o in out.iter_mut() {
                    *o = (mean + std * *o).max(floor);
                }
            }
            Dist::Lognormal { median, sigma } => {
                normal_quantiles_into(words, out, s, |u| u);
                for o in out.iter_mut() {
                    *o = median * crate::numeric::lane::exp_lane(sigma * *o);
                }
            }
            Dist::Uniform { lo, hi } => {
                for (o, &w) in out.iter_mut().zip(words) {
                    *o = lo + unit_open(w) * (hi - lo);
                }
            }
            Dist::Triangular { lo, mode, hi } => {
                // As `quantile` (the same function of the same parts), a select per sample.
                let t = TriangularParts::of(lo, mode, hi);
                for (o, &w) in out.iter_mut().zip(words) {
                    *o = t.at(unit_open(w));
                }
            }
        }
    }

    /// The exact mean (for checks and reports).
    pub fn mean(&self) -> f64 {
        match *self {
            Dist::Uniform { lo, hi } => 0.5 * (lo + hi),
            Dist::Normal { mean, std, fa, .. } => {
                // E[x | x > b] = mean + std phi(a)/(1 - Phi(a)), a = Phi^-1(fa).
                if fa == 0.0 {
                    mean
                } else {
                    let a = normal_quantile_refined(fa);
                    mean + std * normal_pdf(a) / (1.0 - fa)
                }
            }
            Dist::Lognormal { median, sigma } => median * (0.5 * sigma * sigma).exp(),
            Dist::Triangular { lo, mode, hi } => (lo + mode + hi) / 3.0,
        }
    }

    /// The name used in configuration files.
    pub fn name(&self) -> &'static str {
        match self {
            Dist::Uniform { .. } => "uniform",
            Dist::Normal { .. } => "normal",
            Dist::Lognormal { .. } => "lognormal",
            Dist::Triangular { .. } => "triangular",
        }
    }
}

/// Standard normal density.
pub fn normal_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Standard normal CDF `Phi(x) = erfc(-x/sqrt 2)/2` to near f64 precision (set-up code, not hot).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Complementary error function: the Maclaurin series of erf for |z| < 2 (terms stay below 3, so
/// the absolute error is ~1e-16), the continued fraction
/// `erfc z = exp(-z^2)/sqrt(pi) * 1/(z + (1/2)/(z + 1/(z + (3/2)/(z + ...))))` for z >= 2.
pub fn erfc(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    if z < 0.0 {
        return 2.0 - erfc(-z);
    }
    if z < 2.0 {
        // erf z = 2/sqrt(pi) sum (-1)^n z^(2n+1)/(n! (2n+1))
        let (mut term, mut sum, z2) = (z, z, z * z);
        for n in 1..200 {
            term *= -z2 / n as f64;
            let t = term / (2 * n + 1) as f64;
            sum += t;
            if t.abs() < 1e-18 * sum.abs() {
                break;
            }
        }
        return 1.0 - 2.0 / std::f64::consts::PI.sqrt() * sum;
    }
    if z > 27.0 {
        return 0.0;
    }
    // Modified Lentz on the fraction z + a1/(z + a2/(z + ...)), a_k = k/2.
    let tiny = 1e-300;
    let mut f = z;
    let (mut c, mut d) = (z, 0.0);
    for k in 1..500 {
        let a = k as f64 / 2.0;
        d = z + a * d;
        d = if d.abs() < tiny { tiny } else { d };
        c = z + a / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-z * z).exp() / std::f64::consts::PI.sqrt() / f
}

/// Acklam's coefficients: central rational (A/B), tail rational (C/D), and the hand-over.
const ACKLAM_A: [f64; 6] = [
    -3.969683028665376e+01,
    2.209460984245205e+02,
    -2.759285104469687e+02,
    1.38357751867269e+02,
    -3.066479806614716e+01,
    2.506628277459239e+00,
];
const ACKLAM_B: [f64; 5] = [
    -5.447609879822406e+01,
    1.615858368580409e+02,
    -1.556989798598866e+02,
    6.680131188771972e+01,
    -1.328068155288572e+01,
];
const ACKLAM_C: [f64; 6] = [
    -7.784894002430293e-03,
    -3.223964580411365e-01,
    -2.400758277161838e+00,
    -2.549732539343734e+00,
    4.374664141464968e+00,
    2.938163982698783e+00,
];
const ACKLAM_D: [f64; 4] = [
    7.784695709041462e-03,
    3.224671290700398e-01,
    2.445134137142996e+00,
    3.754408661907416e+00,
];
const ACKLAM_P_LOW: f64 = 0.02425;

/// Whether `p` is in Acklam's central region [P_LOW, 1 - P_LOW].
#[inline(always)]
fn acklam_is_central(p: f64) -> bool {
    (ACKLAM_P_LOW..=1.0 - ACKLAM_P_LOW).contains(&p)
}

/// The triangular law's inverse CDF. Its CDF is (x-lo)^2/((hi-lo)(mode-lo)) below the mode and
/// 1 - (hi-x)^2/((hi-lo)(hi-mode)) above, so x = lo + sqrt(u) sqrt((hi-lo)(mode-lo)) below
/// (u < fc, the CDF at the mode) and x = hi - sqrt(1-u) sqrt((hi-lo)(hi-mode)) above. The
/// parameters' square roots are taken once in f64; the sample's, of u or 1-u in (2^-33, 1), in
/// f32 (relative error 2^-24, about 6e-8 of the sample's distance to the end: far below what
/// any Monte Carlo estimate can resolve, and a quarter of the cost of an f64 square root).
struct TriangularParts {
    lo: f64,
    hi: f64,
    fc: f64,
    below: f64,
    above: f64,
}

impl TriangularParts {
    #[inline(always)]
    fn of(lo: f64, mode: f64, hi: f64) -> TriangularParts {
        TriangularParts {
            lo,
            hi,
            fc: (mode - lo) / (hi - lo),
            below: ((hi - lo) * (mode - lo)).sqrt(),
            above: ((hi - lo) * (hi - mode)).sqrt(),
        }
    }

    /// The quantile at `u` (a select between the sides, so that lanes vectorise).
    #[inline(always)]
    fn at(&self, u: f64) -> f64 {
        let below = u < self.fc;
        let v = if below { u } else { 1.0 - u };
        let s = (v as f32).sqrt() as f64;
        if below {
            self.lo + s * self.below
        } else {
            self.hi - s * self.above
        }
    }
}

/// c[0] x^(N-1) + ... + c[N-1] by Horner's steps as fused multiply-adds.
#[inline(always)]
fn horner<const N: usize>(c: [f64; N], x: f64) -> f64 {
    c[1..].iter().fold(c[0], |acc, &k| acc.mul_add(x, k))
}

/// Acklam's central rational: x = q A(r)/B(r), q = p - 1/2, r = q^2. Horner's steps as fused
/// multiply-adds (half the vector instructions; `mul_add` rounds once on every instruction set,
/// in software where the CPU has no FMA, so every path gives the same bits).
#[inline(always)]
fn acklam_central(p: f64) -> f64 {
    let (a, b) = (ACKLAM_A, ACKLAM_B);
    let q = p - 0.5;
    let r = q * q;
    horner(a, r) * q / horner(b, r).mul_add(r, 1.0)
}

/// Acklam's tails: x = +-(rational in q), q = sqrt(-2 ln min(p, 1-p)), with fused multiply-adds
/// as the central rational. Branch-free (the side is a select, ln the polynomial of
/// engine::lanes), so a block of lanes vectorises.
#[inline(always)]
fn acklam_tail(p: f64) -> f64 {
    let (c, d) = (ACKLAM_C, ACKLAM_D);
    let lower = p < 0.5;
    let pt = if lower { p } else { 1.0 - p };
    let sign = if lower { 1.0 } else { -1.0 };
    let q = (-2.0 * crate::numeric::lane::ln_lane(pt)).sqrt();
    sign * horner(c, q) / horner(d, q).mul_add(q, 1.0)
}

/// Inverse standard normal CDF by Acklam's rational approximations (relative error below
/// 1.15e-9 over (0, 1)): branch-free apart from the tail test, so the f32 GPU twin is a port.
#[inline(always)]
pub fn normal_quantile(p: f64) -> f64 {
    if acklam_is_central(p) {
        acklam_central(p)
    } else {
        acklam_tail(p)
    }
}

/// The scratch of `normal_quantiles_into` for one chunk: the tail flags, the tails' indices
/// (with room for the fixed steps past the last) and their values. Every entry read is written
/// first in the same chunk, so the contents between calls do not matter.
pub struct QuantileScratch {
    tail: [u8; QUANTILE_CHUNK],
    at: [u32; QUANTILE_CHUNK + 8],
    pt: [f64; QUANTILE_CHUNK],
}

impl QuantileScratch {
    pub fn new() -> QuantileScratch {
        QuantileScratch {
            tail: [0; QUANTILE_CHUNK],
            at: [0; QUANTILE_CHUNK + 8],
            pt: [0.0; QUANTILE_CHUNK],
        }
    }
}

impl Default for QuantileScratch {
    fn default() -> Self {
        Self::new()
    }
}

/// Samples per pass of `normal_quantiles_into`.
const QUANTILE_CHUNK: usize = 256;
const _: () = assert!(QUANTILE_CHUNK.is_multiple_of(64));

/// `normal_quantile(prob(unit_open(w)))` for each word into `out`, bit for bit, in chunks of
/// `QUANTILE_CHUNK`: the central rational over the whole chunk (a vector loop; the tail test
/// kept as one byte per sample), then the samples in a tail, found 64 flags at a time, are
/// gathered, given the tail rational together in whole vectors and put back.
#[inline(always)]
fn normal_quantiles_into(
    words: &[u32],
    out: &mut [f64],
    scratch: &mut QuantileScratch,
    prob: impl Fn(f64) -> f64,
) {
    use super::rng::unit_open;
    const C: usize = QUANTILE_CHUNK;
    let QuantileScratch { tail, at, pt } = scratch;
    for (o, w) in out.chunks_mut(C).zip(words.chunks(C)) {
        let n = o.len();
        for k in 0..n {
            let p = prob(unit_open(w[k]));
            o[k] = acklam_central(p);
            tail[k] = !acklam_is_central(p) as u8;
        }
        // The flags as masks of 64 samples (past the chunk's end: none), so that the loop over
        // a mask's set bits ends (a mispredicted branch) once per 64 samples, not once per 8.
        let n64 = n.div_ceil(64) * 64;
        tail[n..n64].fill(0);
        let mut m = 0;
        for (c, flags) in tail[..n64].chunks_exact(64).enumerate() {
            let mut bits = 0u64;
            for (j, f8) in flags.chunks_exact(8).enumerate() {
                // Byte i of x is flag i (0 or 1); the product gathers flag i into bit 56 + i.
                let x = u64::from_le_bytes(f8.try_into().expect("eight flags"));
                bits |= (x.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * j);
            }
            // The set bits' indices: eight steps of fixed count (no mispredicted loop exit; a
            // step past the last bit stores an index that the next overwrites or that lies past
            // `m`), then one by one for the rare mask with more (P ~ 0.4% at 4.85% tails).
            let base = (c * 64) as u32;
            for _ in 0..8 {
                at[m] = base + bits.trailing_zeros().min(63);
                m += (bits != 0) as usize;
                bits &= bits.wrapping_sub(1);
            }
            while bits != 0 {
                at[m] = base + bits.trailing_zeros();
                m += 1;
                bits &= bits - 1;
            }
        }
        for j in 0..m {
            pt[j] = prob(unit_open(w[at[j] as usize]));
        }
        // Whole vectors of tails: the padding (any p; its results are not put back) spares a
        // one-by-one remainder loop of long latency.
        let m8 = m.div_ceil(8) * 8;
        pt[m..m8].fill(0.5);
        for p in pt[..m8].chunks_exact_mut(8) {
            for p in p {
                *p = acklam_tail(*p);
            }
        }
        for j in 0..m {
            o[at[j] as usize] = pt[j];
        }
    }
}

/// `normal_quantile` polished by Newton steps on `normal_cdf` (set-up code and tests).
pub fn normal_quantile_refined(p: f64) -> f64 {
    let mut x = normal_quantile(p);
    for _ in 0..3 {
        let pdf = normal_pdf(x);
        if pdf == 0.0 {
            break;
        }
        x -= (normal_cdf(x) - p) / pdf;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_that_would_overflow_are_refused_and_the_edge_is_kept() {
        // The largest sigma allowed keeps every draw within DRAW_LIMIT, even at z_max.
        let median: f64 = 2.5e8;
        let most = (DRAW_LIMIT.ln() - median.ln()) / z_max();
        let ok = Dist::lognormal(median, 0.999 * most, Bound::POSITIVE).unwrap();
        let Dist::Lognormal { sigma, .. } = ok else {
            unreachable!()
        };
        assert!(median * (z_max() * sigma).exp() < DRAW_LIMIT);
        let e = Dist::lognormal(median, 800.0, Bound::POSITIVE).unwrap_err();
        assert_eq!(e.param, "sigma");
        assert!(e.reason.contains("at most"), "{}", e.reason);
        assert!(Dist::lognormal(median, 1.001 * most, Bound::POSITIVE).is_err());
        assert_eq!(Dist::normal(0.0, 1e300, None).unwrap_err().param, "std");
        // z_max is the quantile of the smallest uniform the generator gives.
        assert!((6.0..7.0).contains(&z_max()), "{}", z_max());
    }

    #[test]
    fn normal_cdf_matches_tabulated_values() {
        // Phi(0) = 1/2 by symmetry; Phi(-1), Phi(-3), Phi(-6) from the standard tables
        // (Abramowitz & Stegun 26.2), and erfc(3) = 2.209049699858544e-5.
        assert_eq!(normal_cdf(0.0), 0.5);
        assert!((normal_cdf(-1.0) - 0.158_655_253_931_457_05).abs() < 1e-15);
        assert!((normal_cdf(-3.0) / 1.349_898_031_630_094_6e-3 - 1.0).abs() < 1e-12);
        assert!((normal_cdf(-6.0) / 9.865_876_450_376_98e-10 - 1.0).abs() < 1e-10);
        assert!((erfc(3.0) / 2.209_049_699_858_544e-5 - 1.0).abs() < 1e-12);
        // Continuity where the series hands over to the continued fraction.
        assert!((erfc(2.0 - 1e-12) - erfc(2.0 + 1e-12)).abs() < 1e-13);
    }

    #[test]
    fn lane_quantiles_are_the_scalar_ones_bit_for_bit() {
        // The batched inversions (eight lanes, tail blend, one-sqrt triangular) against
        // `quantile` one value at a time, on words spanning both tails, the hand-over points
        // of Acklam's regions and a Weyl sequence, with a length that leaves a remainder.
        let p_low = (ACKLAM_P_LOW * 4_294_967_296.0) as u32;
        let mut words = vec![
            0u32,
            1,
            2,
            u32::MAX,
            u32::MAX - 1,
            1 << 31,
            p_low,
            p_low + 1,
        ];
        words.extend([p_low.wrapping_neg(), p_low.wrapping_neg() - 1]);
        let mut x = 0x2545_f491u32;
        while words.len() < 4099 {
            x = x.wrapping_add(0x9e37_79b9);
            words.push(x);
        }
        let dists = [
            Dist::normal(1.0, 2.0, Some(Bound::POSITIVE)).unwrap(),
            Dist::normal(60e9, 6e9, None).unwrap(),
            Dist::lognormal(2.5e8, 0.25, Bound::POSITIVE).unwrap(),
            Dist::triangular(2600.0, 2650.0, 2700.0, Bound::POSITIVE).unwrap(),
            Dist::triangular(1.0, 1.0, 2.0, Bound::POSITIVE).unwrap(),
            Dist::uniform(40e9, 80e9, Bound::POSITIVE).unwrap(),
        ];
        for d in dists {
            let mut out = vec![0.0; words.len()];
            d.quantiles_into(&words, &mut out);
            for (&w, &o) in words.iter().zip(&out) {
                let want = d.quantile(super::super::rng::unit_open(w));
                assert_eq!(
                    o.to_bits(),
                    want.to_bits(),
                    "{d:?} word {w:#x}: {o} vs {want}"
                );
            }
        }
        // A chunk and more of samples all in the tails (every flag set, across chunk edges),
        // and the standard normal's own hand-over points.
        let mut tails: Vec<u32> = (0..300u32).map(|i| i * 1000).collect();
        tails.extend((0..300u32).map(|i| u32::MAX - i * 997));
        let d = Dist::normal(0.0, 1.0, None).unwrap();
        let mut out = vec![0.0; tails.len()];
        d.quantiles_into(&tails, &mut out);
        for (&w, &o) in tails.iter().zip(&out) {
            let u = super::super::rng::unit_open(w);
            assert!(!acklam_is_central(u));
            assert_eq!(o.to_bits(), normal_quantile(u).to_bits(), "word {w:#x}");
        }
        // One scratch kept across calls of other lengths and contents (as the Monte Carlo
        // worker keeps it): all tails, then short and long columns of mixed words.
        let mut scratch = QuantileScratch::new();
        let mut out = vec![0.0; tails.len()];
        d.quantiles_into_with(&tails, &mut out, &mut scratch);
        for len in [7, 64, 65, 300, 1] {
            let w = &words[..len];
            let mut out = vec![0.0; len];
            d.quantiles_into_with(w, &mut out, &mut scratch);
            for (&w, &o) in w.iter().zip(&out) {
                let want = d.quantile(super::super::rng::unit_open(w));
                assert_eq!(o.to_bits(), want.to_bits(), "length {len}, word {w:#x}");
            }
        }
    }

    #[test]
    fn acklam_quantile_inverts_the_cdf() {
        for i in 1..2000 {
            let p = i as f64 / 2000.0;
            for p in [p, p * 1e-6] {
                let x = normal_quantile(p);
                let exact = normal_quantile_refined(p);
                assert!(
                    (x - exact).abs() <= 1.2e-9 * exact.abs() + 1e-14,
                    "p={p} x={x} exact={exact}"
                );
                assert!((normal_cdf(exact) - p).abs() <= 1e-13 * p.clamp(1e-300, 1.0) + 1e-16);
            }
        }
    }

    #[test]
    fn quantiles_reproduce_each_cdf() {
        // F(Q(u)) = u for the closed-form CDFs of the uniform, triangular and lognormal laws.
        let t = Dist::triangular(1.0, 2.0, 5.0, Bound::POSITIVE).unwrap();
        let l = Dist::lognormal(3.0, 0.4, Bound::POSITIVE).unwrap();
        for i in 1..100 {
            let u = i as f64 / 100.0;
            let x = t.quantile(u);
            let f = if x < 2.0 {
                (x - 1.0).powi(2) / (4.0 * 1.0)
            } else {
                1.0 - (5.0 - x).powi(2) / (4.0 * 3.0)
            };
            // The sample's square root is f32's: u (or 1-u) rounded to f32 and its root, each
            // within 2^-24 relative, give F = u (1 + e)^2 with |e| <= 1.5 2^-24, so
            // |F - u| <= 3.1 2^-24 u on the lower side (1 - u on the upper).
            let side = if x < 2.0 { u } else { 1.0 - u };
            assert!(
                (f - u).abs() <= 3.1 * f64::from(f32::EPSILON) / 2.0 * side + 1e-15,
                "{u}: {f}"
            );
            let y = l.quantile(u);
            assert!((normal_cdf((y / 3.0).ln() / 0.4) - u).abs() < 1e-8);
        }
        assert_eq!(
            Dist::uniform(2.0, 4.0, Bound::POSITIVE)
                .unwrap()
                .quantile(0.25),
            2.5
        );
    }

    #[test]
    fn truncated_normal_stays_above_its_bound() {
        // mean/std = 0.5: Phi(-0.5) ~ 31% of the untruncated mass lies below 0 and is cut.
        let d = Dist::normal(1.0, 2.0, Some(Bound::POSITIVE)).unwrap();
        let lo = d.quantile(1e-10);
        assert!(lo > 0.0 && lo < 1e-8, "{lo}");
        assert!(d.quantile(0.0) > 0.0);
        assert!(d.quantile(0.5) > 1.0);
        // Median of the truncated law: Phi((x-1)/2) = Fa + (1-Fa)/2.
        let Dist::Normal { fa, .. } = d else {
            unreachable!()
        };
        let want = 1.0 + 2.0 * normal_quantile_refined(fa + 0.5 * (1.0 - fa));
        assert!((d.quantile(0.5) - want).abs() < 1e-8);
    }

    #[test]
    fn unphysical_parameters_are_named() {
        assert_eq!(
            Dist::uniform(1.0, 1.0, Bound::POSITIVE).unwrap_err().param,
            "hi"
        );
        assert_eq!(
            Dist::uniform(-1.0, 1.0, Bound::POSITIVE).unwrap_err().param,
            "lo"
        );
        assert_eq!(
            Dist::normal(-1.0, 1.0, Some(Bound::POSITIVE))
                .unwrap_err()
                .param,
            "mean"
        );
        assert_eq!(Dist::normal(1.0, 0.0, None).unwrap_err().param, "std");
        assert_eq!(
            Dist::lognormal(0.0, 1.0, Bound::POSITIVE)
                .unwrap_err()
                .param,
            "median"
        );
        assert_eq!(
            Dist::triangular(0.0, 3.0, 2.0, Bound::POSITIVE)
                .unwrap_err()
                .param,
            "mode"
        );
    }
}

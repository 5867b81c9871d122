//! Branch-free ln and exp for the CPU's vector lanes (they vectorise where the library's
//! calls do not): the closed form's lanes (engine::lanes) and the distributions' inverse
//! CDFs (sample::dist) use them. A leaf: it imports nothing of the crate.

// ln 2 split as in fdlibm: the high part has 32 trailing zero bits, so n * LN2_HI is exact.
pub const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
pub const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);

/// ln(m) for m in [sqrt(1/2), sqrt(2)] from s = (m-1)/(m+1) (given as `s`):
/// ln(m) = 2 atanh(s) = 2 (s + s^3/3 + ... + s^17/17); |s| <= 0.1716, the next term is < 2e-16.
#[inline(always)]
pub fn ln_mantissa(s: f64) -> f64 {
    let z = s * s;
    // Horner with fused multiply-adds; two halves in z^2 (Estrin) to shorten the chain.
    let z2 = z * z;
    let even = (1.0 / 17.0f64)
        .mul_add(z2, 1.0 / 13.0)
        .mul_add(z2, 1.0 / 9.0)
        .mul_add(z2, 1.0 / 5.0)
        .mul_add(z2, 1.0);
    let odd = (1.0 / 15.0f64)
        .mul_add(z2, 1.0 / 11.0)
        .mul_add(z2, 1.0 / 7.0)
        .mul_add(z2, 1.0 / 3.0);
    let p = odd.mul_add(z, even);
    2.0 * s * p
}

/// 2^(e - 1023) for an integer-valued biased exponent `e` in [1, 2046], built in the exponent
/// bits without a float-to-int conversion (those do not vectorise): `e + 2^52` holds `e` in its
/// low mantissa bits, which the shift moves into the exponent field (the rest shifts out).
#[inline(always)]
pub fn pow2_biased(e: f64) -> f64 {
    f64::from_bits((e + 4_503_599_627_370_496.0).to_bits() << 52)
}

/// exp(-t) for t in [0, 700]: -t = -n ln2 + r with |r| <= ln2/2, exp(r) by its Taylor series
/// to r^13 (remainder below 1e-17), times 2^-n built in the exponent bits.
#[inline(always)]
pub fn exp_neg(t: f64) -> f64 {
    let t = t.min(700.0);
    let n = (t * std::f64::consts::LOG2_E).round();
    let r = n.mul_add(LN2_HI, -t) + n * LN2_LO;
    // exp(r) = sum r^k/k!, k <= 13, as even and odd halves in r^2 (Estrin) with fused
    // multiply-adds, so the dependency chain is half as long.
    let r2 = r * r;
    let even = (1.0 / 479_001_600.0f64) // 1/12!
        .mul_add(r2, 1.0 / 3_628_800.0)
        .mul_add(r2, 1.0 / 40_320.0)
        .mul_add(r2, 1.0 / 720.0)
        .mul_add(r2, 1.0 / 24.0)
        .mul_add(r2, 0.5)
        .mul_add(r2, 1.0);
    let odd = (1.0 / 6_227_020_800.0f64) // 1/13!
        .mul_add(r2, 1.0 / 39_916_800.0)
        .mul_add(r2, 1.0 / 362_880.0)
        .mul_add(r2, 1.0 / 5_040.0)
        .mul_add(r2, 1.0 / 120.0)
        .mul_add(r2, 1.0 / 6.0)
        .mul_add(r2, 1.0);
    let p = odd.mul_add(r, even);
    // 2^-n: n in [0, 1010], so 1023 - n is a normal exponent.
    let scale = pow2_biased(1023.0 - n);
    p * scale
}

/// ln(x) for positive normal x, branch-free (vectorises): x = 2^e m with m in
/// [sqrt(1/2), sqrt(2)), ln x = e ln2 + 2 atanh((m-1)/(m+1)) (`ln_mantissa`). Within a few ulps
/// of the correctly rounded value (tests/lanes.rs).
#[inline(always)]
pub fn ln_lane(x: f64) -> f64 {
    let bits = x.to_bits();
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let mut e =
        f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - 4_503_599_627_370_496.0 - 1023.0;
    let big = m > std::f64::consts::SQRT_2;
    m = if big { 0.5 * m } else { m };
    e = if big { e + 1.0 } else { e };
    e * LN2_HI + (ln_mantissa((m - 1.0) / (m + 1.0)) + e * LN2_LO)
}

/// exp(x) for x in [-700, 700] (clamped), branch-free (vectorises): exp(x) = exp_neg(-x)
/// written for either sign, 2^n built in the exponent bits. Within a few ulps (tests/lanes.rs).
#[inline(always)]
pub fn exp_lane(x: f64) -> f64 {
    let x = x.clamp(-700.0, 700.0);
    let n = (x * std::f64::consts::LOG2_E).round();
    let r = n.mul_add(-LN2_HI, x) - n * LN2_LO;
    let r2 = r * r;
    let even = (1.0 / 479_001_600.0f64)
        .mul_add(r2, 1.0 / 3_628_800.0)
        .mul_add(r2, 1.0 / 40_320.0)
        .mul_add(r2, 1.0 / 720.0)
        .mul_add(r2, 1.0 / 24.0)
        .mul_add(r2, 0.5)
        .mul_add(r2, 1.0);
    let odd = (1.0 / 6_227_020_800.0f64)
        .mul_add(r2, 1.0 / 39_916_800.0)
        .mul_add(r2, 1.0 / 362_880.0)
        .mul_add(r2, 1.0 / 5_040.0)
        .mul_add(r2, 1.0 / 120.0)
        .mul_add(r2, 1.0 / 6.0)
        .mul_add(r2, 1.0);
    let p = odd.mul_add(r, even);
    // 2^n, n in [-1010, 1010]: split in two factors so each exponent stays normal.
    let h = (0.5 * n).trunc();
    let s1 = pow2_biased(1023.0 + h);
    let s2 = pow2_biased(1023.0 + (n - h));
    p * s1 * s2
}

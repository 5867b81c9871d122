//! Counter-based random numbers: Philox4x32-10 (Salmon, Moraes, Dror & Shaw, "Parallel random
//! numbers: as easy as 1, 2, 3", SC 2011), the generator of Random123.
//!
//! A draw is a pure function of (key, counter): sample `i` of a Monte Carlo run depends only on
//! `(seed, i)`, never on the thread, chunk or device that computes it. The code uses u32
//! arithmetic only (wrapping multiply, add, xor, shifts) so that the WGSL twin
//! (shaders/monte_carlo.wgsl, `philox4x32_10`) is a line-by-line port: WGSL has no 64-bit integers, so
//! the 32x32 -> 64 bit product is assembled from 16-bit halves here as it must be there.
//!
//! Layout of the counter for Monte Carlo (shared with the GPU): `ctr = [i_lo, i_hi, word, stream]`
//! where `i` is the sample index, `word = j / 4` for uncertain input `j` (output lane `j % 4`),
//! and `stream` separates independent matrices (Saltelli's A and B, bootstrap resamples).
//! The key is the 64-bit seed, `[seed_lo, seed_hi]`.

/// Philox multipliers and Weyl key increments (Random123, philox.h).
pub const PHILOX_M0: u32 = 0xD251_1F53;
pub const PHILOX_M1: u32 = 0xCD9E_8D57;
pub const PHILOX_W0: u32 = 0x9E37_79B9;
pub const PHILOX_W1: u32 = 0xBB67_AE85;

/// The high and low words of the 64-bit product `a * b`, from u32 operations only.
///
/// With `a = a1 2^16 + a0`, `b = b1 2^16 + b0`: `a b = p11 2^32 + (p01 + p10) 2^16 + p00`;
/// every partial product is below 2^32 and the carry sum `mid` below 3 * 2^16.
#[inline(always)]
pub fn mulhilo32(a: u32, b: u32) -> (u32, u32) {
    let (a0, a1) = (a & 0xffff, a >> 16);
    let (b0, b1) = (b & 0xffff, b >> 16);
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16) + (p01 & 0xffff) + (p10 & 0xffff);
    let hi = p11 + (p01 >> 16) + (p10 >> 16) + (mid >> 16);
    (hi, a.wrapping_mul(b))
}

/// One Philox round on the counter with the round key.
#[inline(always)]
fn philox_round(c: [u32; 4], k: [u32; 2]) -> [u32; 4] {
    let (hi0, lo0) = mulhilo32(PHILOX_M0, c[0]);
    let (hi1, lo1) = mulhilo32(PHILOX_M1, c[2]);
    [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0]
}

/// Philox4x32 with 10 rounds: four independent u32 words for (counter, key).
#[inline(always)]
pub fn philox4x32_10(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut c = ctr;
    let mut k = key;
    c = philox_round(c, k);
    for _ in 1..10 {
        k = [k[0].wrapping_add(PHILOX_W0), k[1].wrapping_add(PHILOX_W1)];
        c = philox_round(c, k);
    }
    c
}

/// The same function as `philox4x32_10` with the 32x32 -> 64 bit product taken natively (one
/// multiply instead of four half-products): bit-identical (tested), used on the CPU hot path.
#[inline(always)]
pub fn philox4x32_10_native(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    #[inline(always)]
    fn mul(a: u32, b: u32) -> (u32, u32) {
        let p = a as u64 * b as u64;
        ((p >> 32) as u32, p as u32)
    }
    let mut c = ctr;
    let mut k = key;
    for r in 0..10 {
        if r > 0 {
            k = [k[0].wrapping_add(PHILOX_W0), k[1].wrapping_add(PHILOX_W1)];
        }
        let (hi0, lo0) = mul(PHILOX_M0, c[0]);
        let (hi1, lo1) = mul(PHILOX_M1, c[2]);
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0];
    }
    c
}

/// The key of a 64-bit seed.
pub fn seed_key(seed: u64) -> [u32; 2] {
    [seed as u32, (seed >> 32) as u32]
}

/// The four words for sample `i`, word `word` of stream `stream` (layout in the module docs).
#[inline(always)]
pub fn sample_words(key: [u32; 2], i: u64, word: u32, stream: u32) -> [u32; 4] {
    philox4x32_10_native([i as u32, (i >> 32) as u32, word, stream], key)
}

/// A u32 as a uniform number strictly inside (0, 1): `(x + 1/2) 2^-32`.
/// (The f32 twin, shaders/monte_carlo.wgsl `quantile`, takes `(f32(x) + 1/2) 2^-32` and the
/// complement `(f32(!x) + 1/2) 2^-32` = 1 - u, each within 2^-24 relative, for both tails.)
#[inline(always)]
pub fn unit_open(x: u32) -> f64 {
    (x as f64 + 0.5) * (1.0 / 4_294_967_296.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Known-answer vectors of Random123 (tests/kat_vectors, "philox4x32 10" lines):
    /// counter words, key words, expected output words.
    #[test]
    fn philox_matches_random123_known_answers() {
        let kat: [([u32; 4], [u32; 2], [u32; 4]); 3] = [
            (
                [0; 4],
                [0; 2],
                [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8],
            ),
            (
                [0xffffffff; 4],
                [0xffffffff; 2],
                [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd],
            ),
            (
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0],
                [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1],
            ),
        ];
        for (ctr, key, want) in kat {
            assert_eq!(
                philox4x32_10(ctr, key),
                want,
                "ctr {ctr:08x?} key {key:08x?}"
            );
        }
    }

    #[test]
    fn mulhilo_from_16_bit_halves_is_the_64_bit_product() {
        // Against the native 64-bit product on edge values and a Weyl sequence of operands.
        let mut vals = vec![
            0u32,
            1,
            0xffff,
            0x10000,
            0xffff_ffff,
            0x8000_0000,
            PHILOX_M0,
            PHILOX_M1,
        ];
        let mut x = 0x1234_5678u32;
        for _ in 0..2000 {
            x = x.wrapping_add(PHILOX_W0).rotate_left(7) ^ 0x5bd1_e995;
            vals.push(x);
        }
        for &a in &vals {
            for &b in vals.iter().step_by(37) {
                let p = a as u64 * b as u64;
                assert_eq!(
                    mulhilo32(a, b),
                    ((p >> 32) as u32, p as u32),
                    "{a:#x} * {b:#x}"
                );
            }
        }
    }

    #[test]
    fn native_product_variant_is_bit_identical() {
        let mut c = [1u32, 2, 3, 4];
        for i in 0..20000u32 {
            let key = [i.wrapping_mul(PHILOX_W1), !i];
            assert_eq!(philox4x32_10_native(c, key), philox4x32_10(c, key));
            c = philox4x32_10(c, key);
        }
    }

    #[test]
    fn unit_open_stays_strictly_inside() {
        assert!(unit_open(0) > 0.0 && unit_open(u32::MAX) < 1.0);
        assert!((unit_open(1 << 31) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn uniform_words_have_the_uniform_moments() {
        // Mean of U(0,1) is 1/2 and its variance 1/12: with n = 4 * 65536 words the standard
        // error of the mean is sqrt(1/12/n) ~ 5.6e-4; 6 sigma bounds make a false failure
        // practically impossible while a broken round (e.g. lost carries) fails by far.
        let key = seed_key(0x0123_4567_89ab_cdef);
        let (mut s, mut s2, mut n) = (0.0, 0.0, 0.0);
        for i in 0..65536u64 {
            for w in sample_words(key, i, 0, 0) {
                let u = unit_open(w);
                s += u;
                s2 += u * u;
                n += 1.0;
            }
        }
        let mean = s / n;
        let var = s2 / n - mean * mean;
        let se = (1.0f64 / 12.0 / n).sqrt();
        assert!((mean - 0.5).abs() < 6.0 * se, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 1e-3, "var {var}");
    }
}

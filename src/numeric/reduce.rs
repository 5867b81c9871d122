//! Mergeable statistics for Monte Carlo runs: exact sums, a fixed-bin histogram and a
//! log-linear quantile sketch. Every merge here is exact (integer counts, exactly-rounded
//! sums), so a result does not depend on how the samples were split between threads, chunks,
//! devices or machines.

use serde::{Deserialize, Serialize};

/// An exact floating-point sum (Shewchuk's non-overlapping partials, as in Python's
/// `math.fsum`): `value()` is the correctly rounded sum of everything added, in any order.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExactSum {
    partials: Vec<f64>,
}

impl ExactSum {
    pub fn new() -> Self {
        ExactSum::default()
    }

    /// Adds a finite `x` (two-sum into each partial, keeping the non-zero remainders).
    pub fn add(&mut self, mut x: f64) {
        let mut i = 0;
        for j in 0..self.partials.len() {
            let mut y = self.partials[j];
            if x.abs() < y.abs() {
                std::mem::swap(&mut x, &mut y);
            }
            let hi = x + y;
            let lo = y - (hi - x);
            if lo != 0.0 {
                self.partials[i] = lo;
                i += 1;
            }
            x = hi;
        }
        self.partials.truncate(i);
        self.partials.push(x);
    }

    pub fn merge(&mut self, other: &ExactSum) {
        for &p in &other.partials {
            self.add(p);
        }
    }

    /// The correctly rounded (half-even) sum.
    pub fn value(&self) -> f64 {
        let p = &self.partials;
        let mut n = p.len();
        if n == 0 {
            return 0.0;
        }
        n -= 1;
        let mut hi = p[n];
        let mut lo = 0.0;
        while n > 0 {
            let x = hi;
            let y = p[n - 1];
            n -= 1;
            hi = x + y;
            lo = y - (hi - x);
            if lo != 0.0 {
                break;
            }
        }
        // Round half to even across the remaining partials' sign.
        if n > 0 && ((lo < 0.0 && p[n - 1] < 0.0) || (lo > 0.0 && p[n - 1] > 0.0)) {
            let y = lo * 2.0;
            let x = hi + y;
            if y == x - hi {
                hi = x;
            }
        }
        hi
    }
}

/// Sub-buckets per octave of the sketch: 2^SKETCH_SUB_BITS.
pub const SKETCH_SUB_BITS: u32 = 8;
/// Octaves covered: [2^SKETCH_MIN_EXP, 2^SKETCH_MAX_EXP); below and above go to the end buckets.
pub const SKETCH_MIN_EXP: i32 = -48;
pub const SKETCH_MAX_EXP: i32 = 48;
/// Buckets: underflow (<= 2^MIN_EXP, zero and negatives included), the log-linear ones, overflow.
pub const SKETCH_BUCKETS: usize =
    ((SKETCH_MAX_EXP - SKETCH_MIN_EXP) as usize) << SKETCH_SUB_BITS | 2;

/// The bucket of `x`: for positive doubles the bit pattern is monotone in the value, and its
/// top `11 + SUB_BITS` bits (exponent and leading mantissa bits) index buckets of relative
/// width at most 2^-SUB_BITS (HDR-histogram style, no logarithm needed). Branch-free (a clamp
/// and a select), so a column of values vectorises: below 2^MIN_EXP, zero, negatives and NaN
/// go to bucket 0, 2^MAX_EXP and above (infinity included) to the last.
#[inline(always)]
pub fn sketch_bucket(x: f64) -> usize {
    const LO: u64 = ((1023 + SKETCH_MIN_EXP) as u64) << SKETCH_SUB_BITS;
    const HI: u64 = ((1023 + SKETCH_MAX_EXP) as u64) << SKETCH_SUB_BITS;
    // top in [LO, HI) -> top - LO + 1; below -> 0; at or above HI -> HI - LO + 1, the last.
    let top = x.to_bits() >> (52 - SKETCH_SUB_BITS);
    let b = top.clamp(LO - 1, HI) - (LO - 1);
    if x > 0.0 {
        b as usize
    } else {
        0
    }
}

/// The lower edge of log-linear bucket `b` (1 <= b < SKETCH_BUCKETS - 1).
pub fn sketch_lower_edge(b: usize) -> f64 {
    let lo = ((1023 + SKETCH_MIN_EXP) as u64) << SKETCH_SUB_BITS;
    f64::from_bits((lo + (b as u64 - 1)) << (52 - SKETCH_SUB_BITS))
}

/// The value reported for bucket `b`: the midpoint of its edges, within 2^-(SUB_BITS+1)
/// (relative) of every value in it; 0 for the underflow bucket, 2^MAX_EXP for overflow.
pub fn sketch_value(b: usize) -> f64 {
    if b == 0 {
        0.0
    } else if b >= SKETCH_BUCKETS - 1 {
        2f64.powi(SKETCH_MAX_EXP)
    } else {
        0.5 * (sketch_lower_edge(b) + sketch_lower_edge(b + 1))
    }
}

/// Counts per bucket (dense while accumulating).
#[derive(Debug, Clone, PartialEq)]
pub struct Sketch {
    pub counts: Vec<u64>,
}

impl Default for Sketch {
    fn default() -> Self {
        Sketch {
            counts: vec![0; SKETCH_BUCKETS],
        }
    }
}

impl Sketch {
    pub fn merge(&mut self, other: &Sketch) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The p-quantile (0 <= p <= 1): the bucket holding the sample of rank `ceil(p n)` (1-based,
    /// at least 1), reported as its midpoint; with `lo`/`hi` the exact extremes for p = 0, 1.
    pub fn quantile(&self, p: f64, lo: f64, hi: f64) -> f64 {
        let n = self.total();
        if n == 0 {
            return f64::NAN;
        }
        let rank = ((p * n as f64).ceil() as u64).clamp(1, n);
        if rank == 1 && p == 0.0 {
            return lo;
        }
        if rank == n && p == 1.0 {
            return hi;
        }
        let mut seen = 0;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                // Never outside the observed range.
                return sketch_value(b).clamp(lo, hi);
            }
        }
        hi
    }

    /// Non-empty buckets as `[bucket, count]` (for JSON).
    pub fn sparse(&self) -> Vec<[u64; 2]> {
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(|(b, &c)| [b as u64, c])
            .collect()
    }

    pub fn from_sparse(pairs: &[[u64; 2]]) -> Option<Sketch> {
        let mut s = Sketch::default();
        for &[b, c] in pairs {
            *s.counts.get_mut(b as usize)? += c;
        }
        Some(s)
    }
}

/// A histogram with fixed bins over [lo, hi]; values outside go to the end bins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<u64>,
}

impl Histogram {
    pub fn new(lo: f64, hi: f64, bins: usize) -> Self {
        Histogram {
            lo,
            hi,
            counts: vec![0; bins],
        }
    }

    #[inline(always)]
    pub fn bin(&self, x: f64) -> usize {
        let n = self.counts.len();
        let t = (x - self.lo) / (self.hi - self.lo) * n as f64;
        // NaN and negatives go to bin 0 through the saturating cast.
        (t as usize).min(n - 1)
    }

    pub fn merge(&mut self, other: &Histogram) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
    }

    pub fn edges(&self) -> Vec<f64> {
        let n = self.counts.len();
        (0..=n)
            .map(|i| self.lo + (self.hi - self.lo) * i as f64 / n as f64)
            .collect()
    }
}

/// The p-quantile of sorted values, linear between order statistics (Hyndman & Fan type 7).
pub fn quantile_sorted(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = (v.len() - 1) as f64 * p;
    let i = h.floor() as usize;
    let j = (i + 1).min(v.len() - 1);
    v[i] + (h - i as f64) * (v[j] - v[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_sum_is_exact_and_order_free() {
        // Integers times powers of two spanning 2^-40 .. 2^40 are exact in i128 units of 2^-40;
        // the exact sum, rounded once, must equal the i128 total converted once.
        let mut vals = Vec::new();
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for k in 0..3000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m = (x >> 44) as i64 - (1 << 19); // 20-bit signed mantissa
            let e = (k % 81) - 40;
            vals.push(m as f64 * 2f64.powi(e));
        }
        let units: i128 = vals.iter().map(|v| (v * 2f64.powi(40)) as i128).sum();
        let want = units as f64 * 2f64.powi(-40);
        let mut a = ExactSum::new();
        vals.iter().for_each(|&v| a.add(v));
        assert_eq!(a.value(), want);
        let mut b = ExactSum::new();
        vals.iter().rev().for_each(|&v| b.add(v));
        assert_eq!(b.value(), want);
        // Split anywhere and merged.
        let (mut c, mut d) = (ExactSum::new(), ExactSum::new());
        vals[..1234].iter().for_each(|&v| c.add(v));
        vals[1234..].iter().for_each(|&v| d.add(v));
        d.merge(&c);
        assert_eq!(d.value(), want);
        let mut e = ExactSum::new();
        for v in [1e100, 1.0, -1e100] {
            e.add(v);
        }
        assert_eq!(e.value(), 1.0);
    }

    #[test]
    fn sketch_buckets_are_monotone_and_narrow() {
        let mut last = 0;
        let mut x = 1e-12;
        while x < 1e12 {
            let b = sketch_bucket(x);
            assert!(b >= last);
            let (lo, hi) = (sketch_lower_edge(b), sketch_lower_edge(b + 1));
            assert!(lo <= x && x < hi, "{x} not in [{lo}, {hi})");
            assert!(
                (sketch_value(b) - x).abs()
                    <= x * 2f64.powi(-(SKETCH_SUB_BITS as i32 + 1)) * 1.0001
            );
            last = b;
            x *= 1.0137;
        }
        assert_eq!(sketch_bucket(0.0), 0);
        assert_eq!(sketch_bucket(-1.0), 0);
        assert_eq!(sketch_bucket(f64::NAN), 0);
        assert_eq!(sketch_bucket(1e300), SKETCH_BUCKETS - 1);
    }

    #[test]
    fn branch_free_bucket_is_the_bucket_of_its_definition() {
        // The definition with branches (bucket 0 for NaN, zero, negatives and values below
        // 2^MIN_EXP; the last for 2^MAX_EXP and above; else the top bits less the offset).
        let reference = |x: f64| -> usize {
            let lo = ((1023 + SKETCH_MIN_EXP) as u64) << SKETCH_SUB_BITS;
            let hi = ((1023 + SKETCH_MAX_EXP) as u64) << SKETCH_SUB_BITS;
            if x.is_nan() || x <= 0.0 {
                return 0;
            }
            let top = x.to_bits() >> (52 - SKETCH_SUB_BITS);
            if top < lo {
                0
            } else if top >= hi {
                SKETCH_BUCKETS - 1
            } else {
                (top - lo) as usize + 1
            }
        };
        let edge = |e: i32| 2f64.powi(e);
        let mut xs = vec![
            0.0,
            -0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
        ];
        for e in [SKETCH_MIN_EXP, SKETCH_MAX_EXP] {
            let v = edge(e);
            xs.extend([v, v.next_up(), v.next_down()]);
        }
        let mut x = 1e-20;
        while x < 1e20 {
            xs.extend([x, -x]);
            x *= 1.001;
        }
        for x in xs {
            assert_eq!(sketch_bucket(x), reference(x), "x = {x:e}");
        }
    }

    #[test]
    fn sketch_quantiles_of_a_uniform_grid() {
        // Values k/1000, k = 1..1000: the p-quantile of rank ceil(1000 p) is ceil(1000 p)/1000.
        let mut s = Sketch::default();
        for k in 1..=1000 {
            s.counts[sketch_bucket(k as f64 / 1000.0)] += 1;
        }
        for p in [0.05f64, 0.1, 0.5, 0.9, 0.95] {
            let want = (1000.0 * p).ceil() / 1000.0;
            let got = s.quantile(p, 0.001, 1.0);
            assert!(
                (got / want - 1.0).abs() <= 2f64.powi(-9) * 1.0001,
                "p={p} {got} vs {want}"
            );
        }
        let back = Sketch::from_sparse(&s.sparse()).unwrap();
        assert_eq!(back, s);
    }
}

//! Extremes of a grid of values in passes the compiler vectorises: sixteen running
//! accumulators per chunk (a select per value, no branch), chunks in parallel. The map's
//! statistics, colour scale and maximum marker all come from here.

use rayon::prelude::*;

const CHUNK: usize = 1 << 16;
const LANES: usize = 16;

/// Smallest and largest of the values that `keep` accepts (`(inf, -inf)` when none).
fn range_where(values: &[f32], keep: impl Fn(f32) -> bool + Sync) -> (f32, f32) {
    values
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut lo = [f32::INFINITY; LANES];
            let mut hi = [f32::NEG_INFINITY; LANES];
            let mut it = chunk.chunks_exact(LANES);
            for block in &mut it {
                for j in 0..LANES {
                    let v = block[j];
                    // Non-short-circuit tests, so that these stay selects (no branch).
                    let k = keep(v);
                    lo[j] = if k & (v < lo[j]) { v } else { lo[j] };
                    hi[j] = if k & (v > hi[j]) { v } else { hi[j] };
                }
            }
            for &v in it.remainder() {
                if keep(v) {
                    lo[0] = lo[0].min(v);
                    hi[0] = hi[0].max(v);
                }
            }
            let lo = lo.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = hi.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            (lo, hi)
        })
        .reduce(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        )
}

/// Smallest and largest value, NaNs ignored (infinities count).
pub fn range(values: &[f32]) -> (f32, f32) {
    range_where(values, |v| !v.is_nan())
}

/// Smallest and largest finite value (and, with `positive`, only those above 0).
pub fn finite_range(values: &[f32], positive: bool) -> (f32, f32) {
    range_where(values, |v| {
        (v.abs() < f32::INFINITY) & (!positive | (v > 0.0))
    })
}

/// The first index holding `target` (an extreme just found), if any.
pub fn first_index_of(values: &[f32], target: f32) -> Option<usize> {
    // The first chunk that holds it (chunks in parallel), then its place in that chunk.
    let holds = |c: &[f32]| {
        // Sixteen at a time without a branch inside (vectorises), then the tail.
        let mut it = c.chunks_exact(LANES);
        it.any(|b| b.iter().fold(false, |a, &v| a | (v == target)))
            || it.remainder().contains(&target)
    };
    let c = values.par_chunks(CHUNK).position_first(holds)?;
    let at = values[c * CHUNK..].iter().position(|&v| v == target)?;
    Some(c * CHUNK + at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extremes_agree_with_plain_scans() {
        // Lengths around the chunk and lane sizes, NaNs and infinities sprinkled in.
        for n in [0usize, 1, 15, 17, CHUNK - 1, CHUNK + 33, 3 * CHUNK + 5] {
            let mut v: Vec<f32> = (0..n)
                .map(|i| ((i as f32) * 0.618_034).sin() * (1.0 + (i % 7) as f32))
                .collect();
            for i in (0..n).step_by(97) {
                v[i] = f32::NAN;
            }
            if n > 40 {
                v[40] = f32::INFINITY;
                v[n - 1] = f32::NEG_INFINITY;
            }
            let plain = |keep: &dyn Fn(f32) -> bool| {
                v.iter()
                    .copied()
                    .filter(|&x| keep(x))
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), x| {
                        (a.min(x), b.max(x))
                    })
            };
            assert_eq!(range(&v), plain(&|x| !x.is_nan()), "n = {n}");
            assert_eq!(
                finite_range(&v, false),
                plain(&|x| x.is_finite()),
                "n = {n}"
            );
            assert_eq!(
                finite_range(&v, true),
                plain(&|x| x.is_finite() && x > 0.0),
                "n = {n}"
            );
            let (_, hi) = finite_range(&v, false);
            let first = v.iter().position(|&x| x == hi);
            assert_eq!(first_index_of(&v, hi), first, "n = {n}");
        }
    }
}

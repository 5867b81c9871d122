//! A noisy wave as straight pieces (docs/model.md §12): the least-squares fit of a
//! piecewise-linear function, free to jump between pieces, with a penalty per piece,
//!
//! `min over partitions  sum over pieces (SSR of the piece's straight line) + penalty * pieces`,
//!
//! solved exactly by dynamic programming over the last piece's start (optimal partitioning),
//! with the pruning of Killick, Fearnhead & Eckley (2012): a start that cannot begin the last
//! piece of an optimal partition now cannot later either, because a piece's SSR never falls
//! when samples are added to it. Fronts stay sharp (a piece ends where the wave jumps) and a
//! flat or straight stretch is the mean or line of its samples, with no shrinkage.
//!
//! A piece holds at most [`MAX_PIECE`] samples, which bounds the work by `MAX_PIECE n` (inside
//! a long straight stretch no start is ever pruned); a longer stretch is cut into lines that
//! agree to the noise, at one penalty each.

/// Most samples in one piece.
pub const MAX_PIECE: usize = 2048;

/// Penalty per piece for white noise of standard deviation `sigma` over `n` samples: the
/// Schwarz (BIC) criterion, `sigma^2 ln n` per parameter, three per piece (its line's two
/// coefficients and where it starts).
pub fn piece_penalty(sigma: f64, n: usize) -> f64 {
    3.0 * sigma * sigma * (n.max(2) as f64).ln()
}

/// Running sums of `1, k, k^2, y, k y, y^2` over the samples `0..k`.
struct Sums(Vec<[f64; 6]>);

impl Sums {
    fn new(y: &[f64]) -> Sums {
        let mut s = vec![[0.0; 6]; y.len() + 1];
        for (k, &v) in y.iter().enumerate() {
            let t = k as f64;
            let q = s[k];
            s[k + 1] = [
                q[0] + 1.0,
                q[1] + t,
                q[2] + t * t,
                q[3] + v,
                q[4] + t * v,
                q[5] + v * v,
            ];
        }
        Sums(s)
    }

    /// The straight line fitted to samples `a..b` as (mean time, mean value, slope), and its
    /// sum of squared residuals.
    fn line(&self, a: usize, b: usize) -> ((f64, f64, f64), f64) {
        let (p, q) = (&self.0[a], &self.0[b]);
        let d: [f64; 6] = std::array::from_fn(|i| q[i] - p[i]);
        let m = d[0];
        let (tbar, ybar) = (d[1] / m, d[3] / m);
        let syy = d[5] - d[3] * ybar;
        let stt = d[2] - d[1] * tbar;
        if stt <= 0.0 {
            return ((tbar, ybar, 0.0), syy.max(0.0));
        }
        let sty = d[4] - d[1] * ybar;
        let slope = sty / stt;
        ((tbar, ybar, slope), (syy - sty * slope).max(0.0))
    }
}

/// The penalised piecewise-linear least-squares fit of `y` (module doc), at every sample.
pub fn segmented_linear(y: &[f64], penalty: f64) -> Vec<f64> {
    let sums = Sums::new(y);
    let (starts, _) = partition(&sums, y.len(), penalty, true);
    let mut x = vec![0.0; y.len()];
    for (i, &s) in starts.iter().enumerate() {
        let e = starts.get(i + 1).copied().unwrap_or(y.len());
        let ((tbar, ybar, slope), _) = sums.line(s, e);
        for (k, v) in x.iter_mut().enumerate().take(e).skip(s) {
            *v = ybar + slope * (k as f64 - tbar);
        }
    }
    x
}

/// The optimal partition of `n` samples: the pieces' starts in order, and its cost. With
/// `prune`, starts that can no longer begin an optimal last piece are dropped (module doc).
fn partition(sums: &Sums, n: usize, penalty: f64, prune: bool) -> (Vec<usize>, f64) {
    // best[e]: the least cost of samples 0..e (the SSR plus the penalty per change of
    // piece); from[e]: where its last piece starts.
    let mut best = vec![0.0; n + 1];
    let mut from = vec![0; n + 1];
    best[0] = -penalty;
    let mut candidates = vec![0usize];
    for e in 1..=n {
        let (mut cost, mut start) = (f64::INFINITY, 0);
        for &s in &candidates {
            let c = best[s] + sums.line(s, e).1 + penalty;
            if c < cost {
                (cost, start) = (c, s);
            }
        }
        (best[e], from[e]) = (cost, start);
        // A start more than MAX_PIECE samples back can begin no later piece.
        candidates
            .retain(|&s| e + 1 - s <= MAX_PIECE && (!prune || best[s] + sums.line(s, e).1 <= cost));
        candidates.push(e);
    }
    let mut starts = Vec::new();
    let mut e = n;
    while e > 0 {
        e = from[e];
        starts.push(e);
    }
    starts.reverse();
    (starts, best[n])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::synth::SplitMix64;

    #[test]
    fn a_noise_free_broken_line_is_recovered_exactly() {
        // A pre-trigger at zero, a front, a falling straight stretch, a plateau, a drop.
        let y: Vec<f64> = (0..300)
            .map(|k| match k {
                0..=49 => 0.0,
                50..=149 => -1.0 + 0.004 * (k - 50) as f64,
                150..=249 => -0.3,
                _ => 0.0,
            })
            .collect();
        let x = segmented_linear(&y, 1e-6);
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn the_pruned_search_finds_the_exhaustive_minimum() {
        let mut rng = SplitMix64(7);
        for trial in 0..40 {
            let n = 5 + 3 * trial;
            let y: Vec<f64> = (0..n)
                .map(|k| {
                    let (a, _) = rng.normal_pair();
                    (if k > n / 3 { -1.0 } else { 0.0 }) + 0.05 * a
                })
                .collect();
            let penalty = piece_penalty(0.05, n);
            let sums = Sums::new(&y);
            let (_, got) = partition(&sums, n, penalty, true);
            let (_, want) = partition(&sums, n, penalty, false);
            assert!(
                (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                "n {n}: pruned {got}, exhaustive {want}"
            );
            // And that minimum is below the cost of one piece (its SSR) and of a piece per
            // sample (no residual, n - 1 changes).
            let one = sums.line(0, n).1;
            assert!(want <= one + 1e-15 && want <= penalty * (n - 1) as f64 + 1e-15);
        }
    }

    #[test]
    fn pieces_are_at_most_max_piece_long() {
        let y: Vec<f64> = (0..3 * MAX_PIECE).map(|k| 0.5 * k as f64).collect();
        let (starts, cost) = partition(&Sums::new(&y), y.len(), 1.0, true);
        // Three pieces of MAX_PIECE samples, each on the line: two changes, no residual.
        assert_eq!(starts, vec![0, MAX_PIECE, 2 * MAX_PIECE]);
        assert!((cost - 2.0).abs() < 1e-6, "{cost}");
    }

    #[test]
    fn an_infinite_penalty_gives_the_least_squares_line() {
        let y = [1.0, 3.0, 2.0, 5.0, 4.0];
        // The least-squares line through (k, y_k): slope 0.8, value 3 at k = 2.
        let x = segmented_linear(&y, 1e30);
        for (k, v) in x.iter().enumerate() {
            assert!((v - (3.0 + 0.8 * (k as f64 - 2.0))).abs() < 1e-12);
        }
    }

    #[test]
    fn noise_on_a_step_is_averaged_away_on_each_side() {
        // A unit step with white noise 0.02: each side is its samples' mean, within a few
        // standard errors 0.02/sqrt(n_side) of the truth, and the front stays at its sample.
        let mut rng = SplitMix64(11);
        let (n, sigma) = (2000, 0.02);
        let y: Vec<f64> = (0..n)
            .map(|k| (if k >= 500 { -1.0 } else { 0.0 }) + sigma * rng.normal_pair().0)
            .collect();
        let x = segmented_linear(&y, piece_penalty(sigma, n));
        assert!(x[499] > -0.5 && x[500] < -0.5, "front moved");
        let se = sigma / 500f64.sqrt();
        for k in [0, 250, 499] {
            assert!(x[k].abs() < 5.0 * se, "pre-trigger {k}: {}", x[k]);
        }
        let se = sigma / 1500f64.sqrt();
        for k in [500, 1200, 1999] {
            // A straight piece: its slope costs at most the end samples' share of the noise.
            assert!((x[k] + 1.0).abs() < 10.0 * se, "plateau {k}: {}", x[k]);
        }
    }
}

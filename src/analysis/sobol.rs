//! Variance-based sensitivity: first-order and total Sobol indices from Saltelli's sampling
//! scheme with Jansen's estimators (Saltelli et al. 2010, "Variance based sensitivity analysis
//! of model output", Comput. Phys. Commun. 181, Table 2, estimators (f) and (b)):
//!
//! with independent sample matrices A and B (n rows) and AB_j = A with column j taken from B,
//! - `V_j  = V - 1/(2n) sum_i (f(B)_i - f(AB_j)_i)^2`, `S_j = V_j/V` (first order),
//! - `VT_j = 1/(2n) sum_i (f(A)_i - f(AB_j)_i)^2`, `ST_j = VT_j/V` (total),
//!
//! where V is the variance of f over A and B together. Confidence intervals: the 2.5 and 97.5
//! percentiles of the indices over bootstrap resamples of the rows.

use serde::Serialize;

use crate::analysis::stats::quantile_sorted;
use crate::sample::rng::{philox4x32_10, seed_key};

/// The indices of one input with their 95% bootstrap intervals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SobolIndex {
    pub first: f64,
    pub first_ci: [f64; 2],
    pub total: f64,
    pub total_ci: [f64; 2],
    /// The first-order index above the total one beyond both intervals (S_j <= ST_j holds
    /// for the true indices, so this says the sample is too small or the output too noisy).
    pub first_above_total: bool,
}

/// Why indices are undefined for outputs of this mean and variance, if they are: a variance
/// within rounding of the mean (spread below 1e-12 of it, or zero) leaves V_j/V as noise
/// over noise.
pub fn undefined_reason(mean: f64, variance: f64) -> Option<String> {
    undefined_below(mean, variance, 1e-12)
}

/// The CPU maximiser's resolution of the sweet-spot WOB (engine::maximise::SPOT_RESOLUTION).
pub const SWEET_SPOT_RESOLUTION: f64 = crate::engine::maximise::SPOT_RESOLUTION;

/// As `undefined_reason`, with spreads below `rel` times the mean counted as none.
pub fn undefined_below(mean: f64, variance: f64, rel: f64) -> Option<String> {
    let spread = variance.max(0.0).sqrt();
    if !variance.is_finite() {
        return Some(format!("the output's variance is not finite ({variance})"));
    }
    if spread <= rel * mean.abs() || variance == 0.0 {
        return Some(format!(
            "the output does not vary over the inputs (standard deviation {:e}, mean {:e})",
            spread, mean
        ));
    }
    None
}

/// Mean and variance (n - 1) of the outputs over A and B together.
fn mean_var(fa: &[f64], fb: &[f64], rows: &[usize]) -> (f64, f64) {
    let m = 2.0 * rows.len() as f64;
    let mean = rows.iter().map(|&i| fa[i] + fb[i]).sum::<f64>() / m;
    let ss = rows
        .iter()
        .map(|&i| (fa[i] - mean).powi(2) + (fb[i] - mean).powi(2))
        .sum::<f64>();
    (mean, ss / (m - 1.0))
}

/// (S_j, ST_j) over the given rows.
fn indices(fa: &[f64], fb: &[f64], fab: &[f64], rows: &[usize], v: f64) -> (f64, f64) {
    let n2 = 2.0 * rows.len() as f64;
    let (mut first, mut total) = (0.0, 0.0);
    for &i in rows {
        first += (fb[i] - fab[i]).powi(2);
        total += (fa[i] - fab[i]).powi(2);
    }
    ((v - first / n2) / v, total / n2 / v)
}

/// Jansen's estimators for each input j (`fab[j]` = f over AB_j), with `bootstrap` resamples
/// drawn from the counter-based generator keyed by `seed` (stream 2).
pub fn sobol_indices(
    fa: &[f64],
    fb: &[f64],
    fab: &[Vec<f64>],
    bootstrap: u32,
    seed: u64,
) -> (f64, f64, Vec<SobolIndex>) {
    let n = fa.len();
    let all: Vec<usize> = (0..n).collect();
    let (mean, v) = mean_var(fa, fb, &all);
    let key = seed_key(seed);
    // Resample r: row k is index philox([k_lo, k_hi, r, 2], seed)[0] mod n (bias below n/2^32).
    let resamples: Vec<Vec<usize>> = (0..bootstrap)
        .map(|r| {
            (0..n as u64)
                .map(|k| {
                    (philox4x32_10([k as u32, (k >> 32) as u32, r, 2], key)[0] as u64 % n as u64)
                        as usize
                })
                .collect()
        })
        .collect();
    let boot_v: Vec<f64> = resamples
        .iter()
        .map(|rows| mean_var(fa, fb, rows).1)
        .collect();
    let out = fab
        .iter()
        .map(|f| {
            let (first, total) = indices(fa, fb, f, &all, v);
            let (mut bs, mut bt): (Vec<f64>, Vec<f64>) = resamples
                .iter()
                .zip(&boot_v)
                .map(|(rows, &bv)| indices(fa, fb, f, rows, bv))
                .unzip();
            bs.sort_by(f64::total_cmp);
            bt.sort_by(f64::total_cmp);
            let first_ci = [quantile_sorted(&bs, 0.025), quantile_sorted(&bs, 0.975)];
            let total_ci = [quantile_sorted(&bt, 0.025), quantile_sorted(&bt, 0.975)];
            SobolIndex {
                first,
                first_ci,
                total,
                total_ci,
                first_above_total: first_ci[0] > total_ci[1],
            }
        })
        .collect();
    (mean, v, out)
}

/// One row of a Saltelli design with several outputs: `a[k]` = output k at A_i, `b[k]` at
/// B_i, `ab[j][k]` at AB_j,i.
#[derive(Debug, Clone, PartialEq)]
pub struct SaltelliRow {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub ab: Vec<Vec<f64>>,
}

/// `sobol_indices` of each of `outputs` outputs over one design (the same rows and bootstrap
/// resamples for all): (mean, variance, indices per input) per output.
pub fn sobol_outputs(
    rows: &[SaltelliRow],
    outputs: usize,
    bootstrap: u32,
    seed: u64,
) -> Vec<(f64, f64, Vec<SobolIndex>)> {
    let d = rows.first().map_or(0, |r| r.ab.len());
    (0..outputs)
        .map(|k| {
            let fa: Vec<f64> = rows.iter().map(|r| r.a[k]).collect();
            let fb: Vec<f64> = rows.iter().map(|r| r.b[k]).collect();
            let fab: Vec<Vec<f64>> = (0..d)
                .map(|j| rows.iter().map(|r| r.ab[j][k]).collect())
                .collect();
            sobol_indices(&fa, &fb, &fab, bootstrap, seed)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::rng::{sample_words, unit_open};
    use std::f64::consts::PI;

    /// Saltelli matrices of `d` inputs uniform on (-pi, pi), and f over A, B and each AB_j.
    fn saltelli(
        n: usize,
        d: usize,
        f: impl Fn(&[f64]) -> f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        let key = seed_key(7);
        let row = |i: usize, s: u32| -> Vec<f64> {
            let w = sample_words(key, i as u64, 0, s);
            (0..d).map(|j| -PI + 2.0 * PI * unit_open(w[j])).collect()
        };
        let (mut fa, mut fb) = (Vec::new(), Vec::new());
        let mut fab = vec![Vec::new(); d];
        for i in 0..n {
            let (a, b) = (row(i, 0), row(i, 1));
            fa.push(f(&a));
            fb.push(f(&b));
            for (j, out) in fab.iter_mut().enumerate() {
                let mut x = a.clone();
                x[j] = b[j];
                out.push(f(&x));
            }
        }
        (fa, fb, fab)
    }

    /// Within 4 bootstrap standard errors (the 95% interval spans about 2 x 1.96 of them).
    fn close(est: f64, ci: [f64; 2], exact: f64) {
        let se = (ci[1] - ci[0]) / (2.0 * 1.96);
        assert!(
            (est - exact).abs() < 4.0 * se + 1e-12,
            "{est} vs {exact} (se {se})"
        );
    }

    #[test]
    fn ishigami_indices_match_the_analytic_values() {
        // f = sin x1 + a sin^2 x2 + b x3^4 sin x1, x ~ U(-pi, pi)^3 (Ishigami & Homma 1990).
        // Variances by direct integration of the Sobol-Hoeffding terms:
        // V1 = b pi^4/5 + b^2 pi^8/50 + 1/2, V2 = a^2/8, V3 = 0, V13 = 8 b^2 pi^8/225,
        // V = V1 + V2 + V13; ST1 = (V1 + V13)/V, ST2 = V2/V, ST3 = V13/V.
        let (a, b) = (7.0, 0.1);
        let f = |x: &[f64]| x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin();
        let v1 = b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 50.0 + 0.5;
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        let v = v1 + v2 + v13;
        let (fa, fb, fab) = saltelli(1 << 14, 3, f);
        let (_, var, idx) = sobol_indices(&fa, &fb, &fab, 100, 3);
        assert!((var / v - 1.0).abs() < 0.05, "{var} vs {v}");
        let first = [v1 / v, v2 / v, 0.0];
        let total = [(v1 + v13) / v, v2 / v, v13 / v];
        for j in 0..3 {
            close(idx[j].first, idx[j].first_ci, first[j]);
            close(idx[j].total, idx[j].total_ci, total[j]);
        }
    }

    #[test]
    fn first_order_indices_never_exceed_total_ones_beyond_their_intervals() {
        // S_j <= ST_j for the true indices (V_j is part of the variance that x_j's total
        // effect holds): on Ishigami's function (x3 with S_3 = 0 < ST_3) and an additive one
        // (S_j = ST_j, x3 exactly 0) no first-order interval lies above the total one.
        let (a, b) = (7.0, 0.1);
        let ishigami =
            |x: &[f64]| x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin();
        for (n, f) in [
            (1 << 12, &ishigami as &dyn Fn(&[f64]) -> f64),
            (1 << 12, &|x: &[f64]| x[0] + 2.0 * x[1]),
        ] {
            let (fa, fb, fab) = saltelli(n, 3, f);
            let (_, _, idx) = sobol_indices(&fa, &fb, &fab, 100, 3);
            for (j, i) in idx.iter().enumerate() {
                assert!(i.first_ci[0] <= i.total_ci[1], "{j}: {i:?}");
                assert!(!i.first_above_total, "{j}: {i:?}");
            }
        }
    }

    #[test]
    fn additive_function_has_equal_first_and_total_indices() {
        // f = x1 + 2 x2 (+ 0 x3): S_j = ST_j = c_j^2/(sum c^2) = 1/5, 4/5, 0; exact for x3
        // (f(AB_3) = f(A) row by row, so both sums of squares vanish).
        let (fa, fb, fab) = saltelli(1 << 13, 3, |x| x[0] + 2.0 * x[1]);
        let (_, _, idx) = sobol_indices(&fa, &fb, &fab, 100, 3);
        for (j, want) in [0.2, 0.8, 0.0].into_iter().enumerate() {
            close(idx[j].first, idx[j].first_ci, want);
            close(idx[j].total, idx[j].total_ci, want);
        }
        assert_eq!(idx[2].total, 0.0);
    }

    #[test]
    fn a_constant_output_has_undefined_indices() {
        // f does not depend on its inputs: V = 0, and rounding-level spreads are no better.
        let (fa, fb, fab) = saltelli(200, 2, |_| 0.7);
        let (mean, v, _) = sobol_indices(&fa, &fb, &fab, 10, 1);
        assert!(undefined_reason(mean, v).is_some());
        let (fa, fb, fab) = saltelli(200, 2, |x| 0.7 + 1e-15 * x[0]);
        let (mean, v, _) = sobol_indices(&fa, &fb, &fab, 10, 1);
        assert!(undefined_reason(mean, v).is_some(), "{v}");
        // A real spread is defined.
        let (fa, fb, fab) = saltelli(200, 2, |x| 0.7 + 1e-3 * x[0]);
        let (mean, v, idx) = sobol_indices(&fa, &fb, &fab, 10, 1);
        assert!(undefined_reason(mean, v).is_none());
        // f = x0 only: S_0 = ST_0 = 1 exactly in the estimator's limit; not flagged.
        assert!(!idx[0].first_above_total);
    }

    #[test]
    fn every_output_gets_its_own_indices() {
        // Two additive outputs of x ~ U(-pi, pi)^3 (equal variances): f1 = x1 + 2 x2 has
        // S = ST = (1/5, 4/5, 0), f2 = 3 x3 - x1 has S = ST = (1/10, 0, 9/10).
        let n = 1 << 13;
        let (f1a, f1b, f1ab) = saltelli(n, 3, |x| x[0] + 2.0 * x[1]);
        let (f2a, f2b, f2ab) = saltelli(n, 3, |x| 3.0 * x[2] - x[0]);
        let rows: Vec<SaltelliRow> = (0..n)
            .map(|i| SaltelliRow {
                a: vec![f1a[i], f2a[i]],
                b: vec![f1b[i], f2b[i]],
                ab: (0..3).map(|j| vec![f1ab[j][i], f2ab[j][i]]).collect(),
            })
            .collect();
        let out = sobol_outputs(&rows, 2, 100, 3);
        assert_eq!(out.len(), 2);
        for (k, want) in [[0.2, 0.8, 0.0], [0.1, 0.0, 0.9]].iter().enumerate() {
            let idx = &out[k].2;
            for j in 0..3 {
                close(idx[j].first, idx[j].first_ci, want[j]);
                close(idx[j].total, idx[j].total_ci, want[j]);
            }
        }
        // An input an output does not use has a total index of exactly 0.
        assert_eq!(out[0].2[2].total, 0.0);
        assert_eq!(out[1].2[1].total, 0.0);
        // The same as each output alone.
        assert_eq!(out[1], sobol_indices(&f2a, &f2b, &f2ab, 100, 3));
    }
}

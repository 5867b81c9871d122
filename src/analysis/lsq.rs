//! Nonlinear least squares for the fits of docs/model.md §10.1 (calibration from ROP logs):
//! Levenberg-Marquardt on a residual function with a finite-difference Jacobian, within
//! bounds, and what the uncertainty needs at the optimum: the normal matrix, its inverse, the
//! eigenvalues of its correlation form (the condition number) and Student's t quantile.
//!
//! The residual function returns `None` where the model cannot be evaluated (a trial point the
//! configuration refuses): such a trial step is rejected, and a finite difference falls back
//! to the one-sided difference on the side that can be evaluated.

// Small dense matrices indexed as the formulas write them.
#![allow(clippy::needless_range_loop)]

/// Levenberg-Marquardt limits.
const MAX_ITERATIONS: usize = 200;
/// Stop when a step gains less than this fraction of the sum of squares.
const SSR_RTOL: f64 = 1e-14;

/// A least-squares problem: residuals `r(p)` (already weighted: `sqrt(w_i) (y_i - m_i(p))`).
pub trait Residuals {
    fn residuals(&mut self, p: &[f64]) -> Option<Vec<f64>>;
}

impl<F: FnMut(&[f64]) -> Option<Vec<f64>>> Residuals for F {
    fn residuals(&mut self, p: &[f64]) -> Option<Vec<f64>> {
        self(p)
    }
}

/// The optimum and what the covariance needs.
#[derive(Debug, Clone)]
pub struct Optimum {
    pub p: Vec<f64>,
    /// Residuals at `p` and their sum of squares.
    pub r: Vec<f64>,
    pub ssr: f64,
    /// Jacobian of the residuals at `p`, one column per parameter.
    pub jacobian: Vec<Vec<f64>>,
    /// Parameters held on a bound at the end (their descent points outward).
    pub on_bound: Vec<bool>,
    pub iterations: usize,
    pub evaluations: usize,
}

pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `J^T J` from the columns of `J`.
pub fn normal_matrix(cols: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = cols.len();
    let mut a = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            a[i][j] = dot(&cols[i], &cols[j]);
        }
    }
    a
}

/// Solves `a x = b` (small) by Gaussian elimination with partial pivoting; None when a pivot
/// falls below 1e-14 of the largest diagonal entry (singular in practice).
pub fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = (0..n).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-14 * scale || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in 0..n {
            if r != c {
                let f = a[r][c] / a[c][c];
                for k in c..n {
                    a[r][k] -= f * a[c][k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    Some((0..n).map(|i| b[i] / a[i][i]).collect())
}

/// The inverse of a small matrix, column by column; None when singular.
pub fn inverse(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut inv = vec![vec![0.0; n]; n];
    for c in 0..n {
        let mut e = vec![0.0; n];
        e[c] = 1.0;
        let x = solve(a.to_vec(), e)?;
        for r in 0..n {
            inv[r][c] = x[r];
        }
    }
    Some(inv)
}

/// Eigenvalues (ascending) and eigenvectors (columns, `v[k][j]` is component k of vector j)
/// of a small symmetric matrix, by cyclic Jacobi rotations.
pub fn symmetric_eigen(a: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut a = a.to_vec();
    let mut v = vec![vec![0.0; n]; n];
    for i in 0..n {
        v[i][i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q]: tan(2 theta) = 2 a_pq/(a_qq - a_pp).
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k][p], v[k][q]);
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let values = order.iter().map(|&i| a[i][i]).collect();
    let vectors = (0..n)
        .map(|k| order.iter().map(|&j| v[k][j]).collect())
        .collect();
    (values, vectors)
}

/// Central differences of the residuals in each parameter (step `steps[i]`), one-sided where
/// a bound or a point the model refuses is in the way; a parameter that can be moved neither
/// way gets a zero column. Counts its evaluations into `evaluations`.
pub fn jacobian(
    f: &mut dyn Residuals,
    p: &[f64],
    r0: &[f64],
    bounds: &[(f64, f64)],
    steps: &[f64],
    evaluations: &mut usize,
) -> Vec<Vec<f64>> {
    let mut cols = Vec::with_capacity(p.len());
    for i in 0..p.len() {
        let d = steps[i];
        let mut at = |x: f64| -> Option<Vec<f64>> {
            if x < bounds[i].0 || x > bounds[i].1 {
                return None;
            }
            let mut q = p.to_vec();
            q[i] = x;
            *evaluations += 1;
            f.residuals(&q)
        };
        let (lo, hi) = (at(p[i] - d), at(p[i] + d));
        let col = match (lo, hi) {
            (Some(a), Some(b)) => b.iter().zip(&a).map(|(x, y)| (x - y) / (2.0 * d)).collect(),
            (None, Some(b)) => b.iter().zip(r0).map(|(x, y)| (x - y) / d).collect(),
            (Some(a), None) => r0.iter().zip(&a).map(|(x, y)| (x - y) / d).collect(),
            (None, None) => vec![0.0; r0.len()],
        };
        cols.push(col);
    }
    cols
}

/// Levenberg-Marquardt from `p0` within `bounds` (finite-difference steps `steps`). None when
/// the model cannot be evaluated at `p0`.
pub fn levenberg_marquardt(
    f: &mut dyn Residuals,
    p0: &[f64],
    bounds: &[(f64, f64)],
    steps: &[f64],
) -> Option<Optimum> {
    let len = p0.len();
    let mut evaluations = 1;
    let mut p = p0.to_vec();
    let mut r = f.residuals(&p)?;
    let mut ssr = dot(&r, &r);
    let mut mu = 1e-3;
    let mut iterations = 0;
    let mut on_bound = vec![false; len];
    let mut cols = jacobian(f, &p, &r, bounds, steps, &mut evaluations);
    while iterations < MAX_ITERATIONS && ssr > 0.0 {
        iterations += 1;
        let mut a = normal_matrix(&cols);
        // Gradient of S/2 is J^T r; the Gauss-Newton step solves (J^T J) d = -J^T r.
        let mut g: Vec<f64> = cols.iter().map(|c| -dot(c, &r)).collect();
        // A parameter on its bound whose descent points outward is held there (row and column
        // decoupled), so that the others can still move.
        for i in 0..len {
            on_bound[i] =
                (p[i] <= bounds[i].0 && g[i] < 0.0) || (p[i] >= bounds[i].1 && g[i] > 0.0);
            if on_bound[i] {
                for j in 0..len {
                    a[i][j] = 0.0;
                    a[j][i] = 0.0;
                }
                a[i][i] = 1.0;
                g[i] = 0.0;
            }
        }
        let dmax = (0..len).map(|i| a[i][i]).fold(0.0, f64::max);
        let mut improved = None;
        while mu < 1e14 {
            let mut damped = a.clone();
            for (i, row) in damped.iter_mut().enumerate() {
                row[i] += mu * (a[i][i] + 1e-12 * dmax);
            }
            let Some(step) = solve(damped, g.clone()) else {
                mu *= 10.0;
                continue;
            };
            let q: Vec<f64> = p
                .iter()
                .zip(&step)
                .zip(bounds)
                .map(|((x, d), b)| (x + d).clamp(b.0, b.1))
                .collect();
            evaluations += 1;
            if let Some(rq) = f.residuals(&q) {
                let sq = dot(&rq, &rq);
                if sq < ssr {
                    improved = Some((q, rq, sq));
                    mu = (mu * 0.3).max(1e-15);
                    break;
                }
            }
            mu *= 10.0;
        }
        let Some((q, rq, sq)) = improved else {
            break;
        };
        let gain = ssr - sq;
        let moved = q.iter().zip(&p).any(|(a, b)| (a - b).abs() > 1e-13);
        (p, r, ssr) = (q, rq, sq);
        cols = jacobian(f, &p, &r, bounds, steps, &mut evaluations);
        if gain <= SSR_RTOL * ssr || !moved {
            break;
        }
    }
    Some(Optimum {
        p,
        r,
        ssr,
        jacobian: cols,
        on_bound,
        iterations,
        evaluations,
    })
}

/// The regularised incomplete beta function `I_x(a, b)` by its continued fraction (modified
/// Lentz), used on the side where it converges fast.
fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let cf = |a: f64, b: f64, x: f64| {
        let tiny = 1e-300;
        let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
        d = 1.0 / if d.abs() < tiny { tiny } else { d };
        let mut h = d;
        for m in 1..300 {
            let m = m as f64;
            for num in [
                m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
                -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
            ] {
                d = 1.0 + num * d;
                d = 1.0 / if d.abs() < tiny { tiny } else { d };
                c = 1.0 + num / c;
                c = if c.abs() < tiny { tiny } else { c };
                h *= d * c;
            }
            if (d * c - 1.0).abs() < 1e-15 {
                break;
            }
        }
        h
    };
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * cf(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * cf(b, a, 1.0 - x) / b
    }
}

/// ln Gamma(x), x > 0 (Lanczos, g = 7, nine terms: about 1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi/sin(pi x).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut s = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// P(T <= t) for Student's t with `nu` degrees of freedom:
/// `1 - I_{nu/(nu+t^2)}(nu/2, 1/2)/2` for t >= 0, by symmetry below.
pub fn student_t_cdf(t: f64, nu: f64) -> f64 {
    let tail = 0.5 * incomplete_beta(0.5 * nu, 0.5, nu / (nu + t * t));
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The `p` quantile of Student's t with `nu` degrees of freedom (p in (0.5, 1)), by bisection
/// on the distribution function.
pub fn student_t_quantile(p: f64, nu: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while student_t_cdf(hi, nu) < p {
        hi *= 2.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms of t's quantile: nu = 1 is Cauchy, `t = tan(pi (p - 1/2))`; nu = 2 has
    /// `t = (2p - 1)/sqrt(2 p (1 - p))`; nu -> inf is the normal, 1.959964 at 0.975.
    #[test]
    fn t_quantile_matches_its_closed_forms() {
        for p in [0.6, 0.9, 0.975, 0.995] {
            let cauchy = (std::f64::consts::PI * (p - 0.5)).tan();
            assert!((student_t_quantile(p, 1.0) / cauchy - 1.0).abs() < 1e-9);
            let two = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            assert!((student_t_quantile(p, 2.0) / two - 1.0).abs() < 1e-9);
        }
        assert!((student_t_quantile(0.975, 1e7) - 1.959_963_984_540_054).abs() < 1e-5);
        // Symmetry of the distribution function.
        for t in [0.3, 1.7, 4.0] {
            assert!((student_t_cdf(t, 5.0) + student_t_cdf(-t, 5.0) - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn ln_gamma_hits_factorials() {
        let mut f: f64 = 1.0;
        for n in 1..20 {
            f *= n as f64;
            assert!((ln_gamma(n as f64 + 1.0) - f.ln()).abs() < 1e-12 * f.ln().max(1.0));
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
    }

    #[test]
    fn jacobi_eigen_of_a_known_matrix() {
        // [[2, 1], [1, 2]] has eigenvalues 1 and 3 with vectors (1, -1) and (1, 1)/sqrt 2.
        let (l, v) = symmetric_eigen(&[vec![2.0, 1.0], vec![1.0, 2.0]]);
        assert!((l[0] - 1.0).abs() < 1e-14 && (l[1] - 3.0).abs() < 1e-14);
        assert!((v[0][0].abs() - 0.5f64.sqrt()).abs() < 1e-14);
        assert!((v[0][0] + v[1][0]).abs() < 1e-14);
    }

    /// An exponential decay y = A exp(-k x) sampled without noise: LM finds A and k exactly
    /// from a start a factor 3 off, and a point outside the domain (k < 0 refused) is stepped
    /// around.
    #[test]
    fn lm_recovers_an_exponential_decay() {
        let xs: Vec<f64> = (0..20).map(|i| i as f64 * 0.25).collect();
        let (a, k) = (2.5, 0.8);
        let ys: Vec<f64> = xs.iter().map(|x| a * (-k * x).exp()).collect();
        let mut f = |p: &[f64]| -> Option<Vec<f64>> {
            (p[1] >= 0.0).then(|| {
                xs.iter()
                    .zip(&ys)
                    .map(|(x, y)| y - p[0] * (-p[1] * x).exp())
                    .collect()
            })
        };
        let inf = f64::INFINITY;
        let o = levenberg_marquardt(&mut f, &[7.0, 0.3], &[(-inf, inf); 2], &[1e-7, 1e-7]).unwrap();
        assert!((o.p[0] / a - 1.0).abs() < 1e-9, "{:?}", o.p);
        assert!((o.p[1] / k - 1.0).abs() < 1e-9, "{:?}", o.p);
    }
}

//! Noise on the incident wave (docs/model.md §12, "Noise on both waves"): the model is driven by
//! the measured incident wave, so its noise passes through the model into the residual. The
//! fit treats the true incident wave `x` as unknown, next to the interface's parameters, and
//! minimises
//!
//! `S(theta, x) = sum_C (f_r,model(x; theta) - y_r)^2 + sum_k (x_k - y_i,k)^2 / rho^2`
//!
//! with `rho = sigma_i/sigma_r` the ratio of the two channels' noise levels (estimated from
//! the record by [`noise_sd`]). For a given `theta` the inner minimum over `x` is found here
//! by Gauss-Newton on the model linearised in `x` ([`Linear`]), each step solved by
//! conjugate gradients.

// Index loops over nodes, as the solver steps through them.
#![allow(clippy::needless_range_loop)]

use crate::engine::misfit::Stepper;
use crate::model::Law;

/// Standard normal quantile of 3/4: the median of |N(0, 1)|.
const MAD_Q: f64 = 0.674_489_750_196_081_7;

/// The noise level of a sampled wave from its second differences: for white noise of
/// standard deviation `s` the second difference `y_(k+1) - 2 y_k + y_(k-1)` has standard
/// deviation `s sqrt(6)`, while a wave that is smooth on the sampling step contributes
/// `h^2 f''`, which is small. The median of their absolute values (over `0.6745`, the
/// median of `|N(0,1)|`) ignores the few that straddle a jump or a kink of the wave.
pub fn noise_sd(f: &[f64]) -> f64 {
    if f.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = f
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    let m = d.len() / 2;
    let (_, med, _) = d.select_nth_unstable_by(m, f64::total_cmp);
    *med / MAD_Q / 6f64.sqrt()
}

/// The model's reflected wave linearised in the incident wave: the tangent of the solver's
/// step. The solver carries the state `s = (f_t, p, p_max)` from node to node; one step is
/// `s_k = F(s_(k-1), x_(k-1), x_k)` and `f_r,k = f_t,k - x_k`. Its derivative is
/// `ds_k = A_k ds_(k-1) + B_k (dx_(k-1), dx_k)`, a 3 x 3 and a 3 x 2 matrix per step, taken
/// by forward differences of the solver's own step (exact for the switch-free steps, where
/// the step is linear; one-sided where a switch lies inside the step). The memory `p_max`
/// is part of the state, so a change of the peak reaches the later reloading.
pub struct Linear {
    /// Per step: `A` row-major (9), then `B` row-major (6).
    m: Vec<[f64; 15]>,
}

/// Relative size of the forward-difference steps.
const FD_REL: f64 = 1e-7;

impl Linear {
    /// The model's reflected wave for the incident `x` into `out`, and its linearisation.
    pub fn run(law: Law, h: f64, x: &[f64], out: &mut [f64]) -> Linear {
        let n = x.len();
        let scale = x.iter().fold(0.0, |a: f64, v| a.max(v.abs())).max(1e-300);
        let (ef, ep) = (FD_REL * scale, FD_REL * scale / law.kappa);
        let mut lin = Linear {
            m: vec![[0.0; 15]; n],
        };
        let mut sv = Stepper::new(law, h);
        if let Some(o) = out.first_mut() {
            *o = -x[0];
        }
        let state = |s: &Stepper| {
            let c = &s.solver.contact;
            [c.f, c.p, c.p_max]
        };
        for k in 1..n {
            let tau0 = (k - 1) as f64 * h;
            let base = sv;
            sv.step(tau0, x[k - 1], x[k]);
            let s1 = state(&sv);
            out[k] = s1[0] - x[k];
            let m = &mut lin.m[k];
            // Columns: f, p, p_max of the state, then x_(k-1), x_k.
            for j in 0..5 {
                let mut t = base;
                let (mut i0, mut i1) = (x[k - 1], x[k]);
                let e = match j {
                    0 => {
                        t.solver.contact.f += ef;
                        ef
                    }
                    1 => {
                        t.solver.contact.p += ep;
                        ep
                    }
                    2 => {
                        t.solver.contact.p_max += ep;
                        ep
                    }
                    3 => {
                        i0 += ef;
                        ef
                    }
                    _ => {
                        i1 += ef;
                        ef
                    }
                };
                t.step(tau0, i0, i1);
                let st = state(&t);
                for r in 0..3 {
                    let d = (st[r] - s1[r]) / e;
                    if j < 3 {
                        m[3 * r + j] = d;
                    } else {
                        m[9 + 2 * r + (j - 3)] = d;
                    }
                }
            }
        }
        lin
    }

    /// `J v`: the change of the reflected wave for a change `v` of the incident one.
    fn apply(&self, v: &[f64], out: &mut [f64]) {
        let n = v.len();
        let mut s = [0.0; 3];
        out[0] = -v[0];
        for k in 1..n {
            let m = &self.m[k];
            let mut t = [0.0; 3];
            for r in 0..3 {
                t[r] = m[3 * r] * s[0]
                    + m[3 * r + 1] * s[1]
                    + m[3 * r + 2] * s[2]
                    + m[9 + 2 * r] * v[k - 1]
                    + m[9 + 2 * r + 1] * v[k];
            }
            s = t;
            out[k] = s[0] - v[k];
        }
    }

    /// `J^T w`, by the recursion run backwards.
    fn adjoint(&self, w: &[f64], out: &mut [f64]) {
        let n = w.len();
        // mu_k = dS/ds_k for S = w . (f_t - v): mu_k = w_k e_f + A_(k+1)^T mu_(k+1).
        out.iter_mut().zip(w).for_each(|(o, w)| *o = -w);
        let mut mu = [0.0; 3];
        for k in (1..n).rev() {
            mu[0] += w[k];
            let m = &self.m[k];
            for r in 0..3 {
                out[k - 1] += m[9 + 2 * r] * mu[r];
                out[k] += m[9 + 2 * r + 1] * mu[r];
            }
            let mut prev = [0.0; 3];
            for c in 0..3 {
                prev[c] = (0..3).map(|r| m[3 * r + c] * mu[r]).sum();
            }
            mu = prev;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Relative residual at which the conjugate gradients stop.
const CG_RTOL: f64 = 1e-12;
const CG_MAX: usize = 200;
const GN_MAX: usize = 12;

/// The inner problem: the incident wave `x` that minimises [`S`](self) for fixed `theta`.
pub struct Inner<'a> {
    /// Measured incident wave.
    pub yi: &'a [f64],
    /// Measured reflected wave at the nodes (already shifted).
    pub yr: &'a [f64],
    /// Nodes that enter the misfit.
    pub compare: (usize, usize),
    /// `1/rho^2`: the weight of the incident wave's misfit.
    pub w: f64,
}

impl Inner<'_> {
    /// Residuals of the reflected wave on the compared nodes (zero elsewhere).
    fn masked(&self, model: &[f64], r: &mut [f64]) {
        let (lo, hi) = self.compare;
        for k in 0..r.len() {
            r[k] = if k >= lo && k < hi {
                model[k] - self.yr[k]
            } else {
                0.0
            };
        }
    }

    fn objective(&self, x: &[f64], r: &[f64]) -> f64 {
        let dx: f64 = x.iter().zip(self.yi).map(|(a, b)| (a - b) * (a - b)).sum();
        dot(r, r) + self.w * dx
    }

    /// Solves the inner problem for `law`; returns `x` and the model's reflected wave for
    /// it.
    pub fn solve(&self, law: Law, h: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.yi.len();
        let (lo, hi) = self.compare;
        let mask = |v: &mut [f64]| {
            for k in 0..v.len() {
                if k < lo || k >= hi {
                    v[k] = 0.0;
                }
            }
        };
        let mut x = self.yi.to_vec();
        let mut model = vec![0.0; n];
        let mut lin = Linear::run(law, h, &x, &mut model);
        let mut r = vec![0.0; n];
        self.masked(&model, &mut r);
        let mut phi = self.objective(&x, &r);
        let (mut jv, mut tmp) = (vec![0.0; n], vec![0.0; n]);
        for _ in 0..GN_MAX {
            // (J^T J + w I) d = -(J^T r + w (x - y_i)), J masked to the compared nodes.
            let mut b = vec![0.0; n];
            lin.adjoint(&r, &mut b);
            for k in 0..n {
                b[k] = -(b[k] + self.w * (x[k] - self.yi[k]));
            }
            let normal = |v: &[f64], out: &mut [f64], jv: &mut Vec<f64>| {
                lin.apply(v, jv);
                mask(jv);
                lin.adjoint(jv, out);
                for k in 0..n {
                    out[k] += self.w * v[k];
                }
            };
            let d = cg(&b, |v, out| normal(v, out, &mut jv), &mut tmp);
            // Accept the step if it lowers S, else halve it (a regime change on the way).
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..20 {
                let xt: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                let mut mt = vec![0.0; n];
                let lt = Linear::run(law, h, &xt, &mut mt);
                let mut rt = vec![0.0; n];
                self.masked(&mt, &mut rt);
                let pt = self.objective(&xt, &rt);
                if pt < phi {
                    let gain = phi - pt;
                    (x, model, lin, r, phi) = (xt, mt, lt, rt, pt);
                    accepted = gain > 1e-14 * phi;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        (x, model)
    }
}

/// Conjugate gradients for `A d = b` (`A` symmetric positive definite, given by `apply`),
/// from `d = 0`.
fn cg(b: &[f64], mut apply: impl FnMut(&[f64], &mut [f64]), ap: &mut [f64]) -> Vec<f64> {
    let n = b.len();
    let mut d = vec![0.0; n];
    let mut r = b.to_vec();
    let mut p = r.clone();
    let mut rr = dot(&r, &r);
    let stop = CG_RTOL * CG_RTOL * rr;
    for _ in 0..CG_MAX {
        if rr <= stop || rr == 0.0 {
            break;
        }
        apply(&p, ap);
        let pap = dot(&p, ap);
        if pap <= 0.0 || !pap.is_finite() {
            break;
        }
        let al = rr / pap;
        for k in 0..n {
            d[k] += al * p[k];
            r[k] -= al * ap[k];
        }
        let rr_new = dot(&r, &r);
        let be = rr_new / rr;
        rr = rr_new;
        for k in 0..n {
            p[k] = r[k] + be * p[k];
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(n: usize, h: f64) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let t = k as f64 * h;
                -(t * (-t).exp()) - 0.3 * (-(t - 3.0).powi(2)).exp()
            })
            .collect()
    }

    #[test]
    fn the_linearisation_is_the_model_and_its_adjoint_is_its_transpose() {
        let (n, h) = (400, 0.02);
        let x = wave(n, h);
        for law in [
            Law {
                kappa: 2.0,
                lambda: 0.3,
                gamma: f64::INFINITY,
            },
            Law {
                kappa: 0.5,
                lambda: 0.1,
                gamma: 4.0,
            },
        ] {
            let mut m = vec![0.0; n];
            let lin = Linear::run(law, h, &x, &mut m);
            // The model is positively homogeneous (docs/model.md §1) and linear within fixed
            // regimes: J x reproduces the wave wherever the steps switch no regime.
            let mut jx = vec![0.0; n];
            lin.apply(&x, &mut jx);
            // The model is positively homogeneous in the incident wave (docs/model.md §1), so
            // J x = f_r (Euler), wherever the model is differentiable at x.
            let peak = m.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
            let off = (0..n)
                .filter(|&k| (jx[k] - m[k]).abs() > 1e-5 * peak)
                .count();
            assert!(off <= n / 50, "{law:?}: {off} nodes off");
            // <J v, w> = <v, J^T w> for arbitrary v, w.
            let v: Vec<f64> = (0..n)
                .map(|k| ((k * 7919) % 101) as f64 / 50.0 - 1.0)
                .collect();
            let w: Vec<f64> = (0..n)
                .map(|k| ((k * 104729) % 97) as f64 / 48.0 - 1.0)
                .collect();
            let (mut jv, mut jtw) = (vec![0.0; n], vec![0.0; n]);
            lin.apply(&v, &mut jv);
            lin.adjoint(&w, &mut jtw);
            let (a, b) = (dot(&jv, &w), dot(&v, &jtw));
            assert!((a - b).abs() < 1e-10 * a.abs().max(1.0), "{a} {b}");
        }
    }

    #[test]
    fn noise_level_from_second_differences() {
        use crate::analysis::synth::SplitMix64;
        let (n, h) = (20000, 0.01);
        let mut g = SplitMix64(11);
        let mut x = wave(n, h);
        // A jump does not count.
        x[5000..].iter_mut().for_each(|v| *v += 1.0);
        let clean = noise_sd(&x);
        assert!(clean < 1e-4, "{clean}");
        x.iter_mut().for_each(|v| *v += 0.01 * g.normal_pair().0);
        let s = noise_sd(&x);
        // The median of 2e4 correlated values: a few per cent.
        assert!((s / 0.01 - 1.0).abs() < 0.05, "{s}");
    }

    #[test]
    fn the_inner_problem_is_least_squares_in_the_incident_wave() {
        // The reflected wave of the true incident one against a distorted incident wave: the
        // minimum over x lies below the value at either, with zero gradient; with a large
        // weight on the incident misfit x stays the measured wave.
        let (n, h) = (300, 0.02);
        let law = Law {
            kappa: 3.0,
            lambda: 0.2,
            gamma: f64::INFINITY,
        };
        let truth: Vec<f64> = (0..n)
            .map(|k| -(k as f64 * h) * (-(k as f64) * h).exp())
            .collect();
        let mut yr = vec![0.0; n];
        Linear::run(law, h, &truth, &mut yr);
        let yi: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(k, v)| v * (1.0 + 0.05 * ((k % 7) as f64 - 3.0) / 3.0))
            .collect();
        let inner = Inner {
            yi: &yi,
            yr: &yr,
            compare: (0, n),
            w: 1.0,
        };
        let s_of = |x: &[f64]| {
            let mut m = vec![0.0; n];
            Linear::run(law, h, x, &mut m);
            let mut r = vec![0.0; n];
            inner.masked(&m, &mut r);
            inner.objective(x, &r)
        };
        let (x, _) = inner.solve(law, h);
        // The minimum lies below both the measured and the true incident wave's value, and
        // the gradient vanishes there.
        let (sx, st, sy) = (s_of(&x), s_of(&truth), s_of(&yi));
        assert!(sx < 0.99 * st && sx < 0.99 * sy, "{sx} {st} {sy}");
        let mut m = vec![0.0; n];
        let lin = Linear::run(law, h, &x, &mut m);
        let mut r = vec![0.0; n];
        inner.masked(&m, &mut r);
        let mut g = vec![0.0; n];
        lin.adjoint(&r, &mut g);
        let gn = (0..n)
            .map(|k| (g[k] + x[k] - yi[k]).abs())
            .fold(0.0, f64::max);
        assert!(gn < 1e-6, "{gn}");
        let stiff = Inner { w: 1e8, ..inner };
        // (The weight is the only change.)
        let (x, _) = stiff.solve(law, h);
        let dx = (0..n).map(|k| (x[k] - yi[k]).abs()).fold(0.0, f64::max);
        assert!(dx < 1e-6, "{dx}");
    }
}

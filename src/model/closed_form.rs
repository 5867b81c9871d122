//! Rigid hammer (`f_i = -exp(-tau)`), gamma = inf: the closed form of docs/model.md §4-5.
//!
//! The textbook loading-phase integral `I1 = C^2 [..]` with `C = 2 kappa/(a-1)` cancels to
//! O((a-1)^2) inside its bracket. Using `exp(-a tau_p) = exp(-tau_p)/a` (from
//! `tau_p = ln(a)/(a-1)`) the bracket factors exactly as `(a-1)^2 [..]`, leaving
//!
//! `I1 = 2 kappa^2/(a (a+1)) * (1 - x^2 (a^2 + 3a + 1)/a^2)`, `x = exp(-tau_p)`,
//!
//! which has no 1/(a-1) left anywhere: one ln and one exp per case, sound at a = 1.

/// Every output of the closed form for one case (dimensionless, docs/model.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedForm {
    /// Peak time `tau_p = ln(a)/(a-1)` (P 12).
    pub tau_p: f64,
    /// Magnitude of the peak transmitted force, `|f_tmax| = 2 exp(-tau_p)/(1+lambda)` (P 12).
    pub ft_max: f64,
    /// Fraction of the incident energy dissipated in the interface, `f_tmax^2/kappa`.
    pub eta_frag: f64,
    /// Fraction radiated into the rock, `2 lambda (I1 + I2)`.
    pub eta_rad: f64,
    /// Transmission efficiency `eta_frag + eta_rad` (P 14-15).
    pub eta: f64,
    /// Fraction that leaves as the reflected wave, `1 - eta`.
    pub eta_refl: f64,
}

/// `ln(a)/(a-1)`, continuous through a = 1 where it equals 1.
///
/// For |a-1| < 1e-4 the series `1 - d/2 + d^2/3 - d^3/4` (d = a-1) is exact to f64 rounding
/// (the first omitted term is below 1e-16 relative); elsewhere `ln(a)/(a-1)` is well conditioned.
pub fn peak_time(a: f64) -> f64 {
    let d = a - 1.0;
    if d.abs() < 1e-4 {
        1.0 - d * (0.5 - d * (1.0 / 3.0 - d * 0.25))
    } else {
        a.ln() / d
    }
}

/// Loading-phase force `f_t(tau)` for `tau <= tau_p` (P 10), in the form
/// `-2 kappa tau exp(-tau) phi((a-1) tau)` with `phi(z) = (1 - exp(-z))/z`, continuous at a = 1.
pub fn loading_force(kappa: f64, lambda: f64, tau: f64) -> f64 {
    let z = (kappa * (1.0 + lambda) - 1.0) * tau;
    let phi = if z.abs() < 1e-8 {
        1.0 - z / 2.0
    } else {
        -(-z).exp_m1() / z
    };
    -2.0 * kappa * tau * (-tau).exp() * phi
}

/// Transmitted force `f_t(tau)` over the whole first pass: loading up to `tau_p`, then the
/// locked interface `f_t = 2 f_i/(1+lambda)` (gamma = inf).
pub fn transmitted_force(kappa: f64, lambda: f64, tau: f64) -> f64 {
    let tau_p = peak_time(kappa * (1.0 + lambda));
    if tau <= tau_p {
        loading_force(kappa, lambda, tau)
    } else {
        -2.0 * (-tau).exp() / (1.0 + lambda)
    }
}

/// Where the direct formula below is used: `a = kappa (1+lambda)` and `1+lambda` within
/// 1e-100..1e100, so that no product in it leaves the f64 range. Outside, the same closed
/// form in the scaled variables of [`closed_form_extreme`].
const DIRECT_RANGE: (f64, f64) = (1e-100, 1e100);

/// The closed form for one case (docs/model.md §4-5), for every finite `kappa > 0` and
/// `lambda >= 0` (docs/model.md §4: the kappa -> 0 and kappa -> inf forms).
pub fn closed_form(kappa: f64, lambda: f64) -> ClosedForm {
    let a = kappa * (1.0 + lambda);
    let inside = |v: f64| (DIRECT_RANGE.0..=DIRECT_RANGE.1).contains(&v);
    if inside(a) && inside(1.0 + lambda) {
        closed_form_direct(kappa, lambda)
    } else {
        closed_form_extreme(kappa, lambda)
    }
}

/// The closed form as written in the module's doc (a within [`DIRECT_RANGE`]).
fn closed_form_direct(kappa: f64, lambda: f64) -> ClosedForm {
    let a = kappa * (1.0 + lambda);
    let tau_p = peak_time(a);
    let x = (-tau_p).exp();
    let one_l = 1.0 + lambda;
    let ft_max = 2.0 * x / one_l;
    // Fragmentation: f_tmax^2/(2 kappa) over the incident energy 1/2.
    let eta_frag = ft_max * ft_max / kappa;
    // I1 (loading phase, factored form above); 2 kappa^2/(a(a+1)) = 2 kappa/((1+lambda)(a+1)).
    let x2 = x * x;
    let i1 = 2.0 * kappa / (one_l * (a + 1.0)) * (1.0 - x2 * (1.0 + (3.0 + 1.0 / a) / a));
    // I2 = 2 exp(-2 tau_p)/(1+lambda)^2 (after the peak).
    let i2 = 2.0 * x2 / (one_l * one_l);
    let eta_rad = 2.0 * lambda * (i1 + i2);
    let eta = eta_frag + eta_rad;
    ClosedForm {
        tau_p,
        ft_max,
        eta_frag,
        eta_rad,
        eta,
        eta_refl: 1.0 - eta,
    }
}

/// The closed form in variables that stay inside the f64 range for any finite kappa > 0 and
/// lambda >= 0 (very small or very large `a = kappa (1+lambda)`, or huge lambda), with
/// `ln a = ln kappa + ln(1+lambda)` so that `a` itself may overflow or underflow.
///
/// Small a (a <= 1): with `r = x/a`, `ln r = -a tau_p`, so `f_tmax = 2 kappa r`,
/// `eta_frag = 4 kappa r^2`, `I2 = 2 kappa^2 r^2` and the bracket of I1 is
/// `1 - r^2 (1 + 3a + a^2) = -(expm1(-2 a tau_p) + (3a + a^2) r^2)`. As a -> 0, r -> 1:
/// `eta -> 4 kappa` (all of it dissipated in the interface), `tau_p -> -ln a`.
///
/// Large a (a > 1): with `b = 1/a = exp(-ln a)`, `tau_p = ln(a) b/(1-b)`,
/// `I1 = 2/((1+lambda)^2 (1+b)) (-(expm1(-2 tau_p) + (3b + b^2) x^2))`. As a -> inf,
/// tau_p -> 0, x -> 1: `f_tmax -> 2/(1+lambda)`, `eta_frag -> 4/(kappa (1+lambda)^2) -> 0`
/// and `eta -> 4 lambda/(1+lambda)^2` ([`eta_stiff_limit`]). Products with lambda are
/// ordered `lambda/(1+lambda)` first so that huge lambda does not overflow.
pub fn closed_form_extreme(kappa: f64, lambda: f64) -> ClosedForm {
    let one_l = 1.0 + lambda;
    let inv_l = 1.0 / one_l;
    let l_frac = lambda * inv_l; // lambda/(1+lambda), in [0, 1)
    let ln_a = kappa.ln() + lambda.ln_1p();
    // tau_p = ln(a)/(a-1) = ln(a)/expm1(ln a), whose limit at a = 1 is 1 (there a is near 1
    // with 1+lambda huge and kappa tiny); the series 1 - ln(a)/2 + ln(a)^2/12 for |ln a| < 1e-5.
    let peak = |l: f64| {
        if l.abs() < 1e-5 {
            1.0 - l * (0.5 - l / 12.0)
        } else {
            l / l.exp_m1()
        }
    };
    if ln_a <= 0.0 {
        let a = ln_a.exp();
        let tau_p = peak(ln_a);
        let w = -2.0 * a * tau_p; // ln r^2
        let r2 = w.exp();
        let ft_max = 2.0 * kappa * (0.5 * w).exp();
        let eta_frag = 4.0 * kappa * r2;
        let bracket = -(w.exp_m1() + (3.0 + a) * a * r2);
        // 2 lambda I1 = 4 (lambda/(1+lambda)) kappa/(a+1) B; 2 lambda I2 = 4 (lambda kappa) kappa r^2.
        let eta_rad =
            4.0 * l_frac * kappa / (a + 1.0) * bracket + 4.0 * (lambda * kappa) * kappa * r2;
        let eta = eta_frag + eta_rad;
        ClosedForm {
            tau_p,
            ft_max,
            eta_frag,
            eta_rad,
            eta,
            eta_refl: 1.0 - eta,
        }
    } else {
        let b = (-ln_a).exp();
        // ln(a) b/(1-b) = ln(a)/(a-1), without forming a.
        let tau_p = if ln_a < 1e-5 {
            peak(ln_a)
        } else {
            ln_a * b / -(-ln_a).exp_m1()
        };
        let x = (-tau_p).exp();
        let e = (-2.0 * tau_p).exp_m1();
        let x2 = 1.0 + e;
        let ft_max = 2.0 * x * inv_l;
        // f_tmax^2/kappa = 4 x^2/(kappa (1+lambda)^2) = 4 x^2 b/(1+lambda).
        let eta_frag = 4.0 * x2 * b * inv_l;
        let bracket = -(e + (3.0 + b) * b * x2);
        // 2 lambda (I1 + I2) = 4 (lambda/(1+lambda)) (1/(1+lambda)) (B/(1+b) + x^2).
        let eta_rad = 4.0 * l_frac * inv_l * (bracket / (1.0 + b) + x2);
        let eta = eta_frag + eta_rad;
        ClosedForm {
            tau_p,
            ft_max,
            eta_frag,
            eta_rad,
            eta,
            eta_refl: 1.0 - eta,
        }
    }
}

/// The limit of eta as kappa -> inf: all energy radiated through a locked interface,
/// `4 lambda/(1+lambda)^2`.
pub fn eta_stiff_limit(lambda: f64) -> f64 {
    4.0 * lambda / ((1.0 + lambda) * (1.0 + lambda))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_time_series_meets_log_form() {
        for d in [-1.01e-4, -0.99e-4, 0.99e-4, 1.01e-4] {
            let a: f64 = 1.0 + d;
            let exact = a.ln() / (a - 1.0);
            assert!((peak_time(a) - exact).abs() < 1e-12, "d={d}");
        }
        assert_eq!(peak_time(1.0), 1.0);
    }

    fn close(x: f64, y: f64, rel: f64) -> bool {
        (x - y).abs() <= rel * y.abs().max(1e-300)
    }

    #[test]
    fn the_extreme_form_is_the_direct_form_where_both_hold() {
        // The same closed form in other variables: equal to rounding over the middle range.
        for k in [
            1e-90, 1e-30, 1e-6, 0.01, 0.3, 0.99, 1.7, 10.0, 1e4, 1e30, 1e90,
        ] {
            for l in [0.0, 1e-3, 0.4, 1.0, 30.0, 1e6] {
                let (d, x) = (closed_form_direct(k, l), closed_form_extreme(k, l));
                for (p, q) in [
                    (d.tau_p, x.tau_p),
                    (d.ft_max, x.ft_max),
                    (d.eta_frag, x.eta_frag),
                    (d.eta, x.eta),
                ] {
                    assert!(close(q, p, 1e-9), "kappa {k} lambda {l}: {q} vs {p}");
                }
                assert!((d.eta_rad - x.eta_rad).abs() <= 1e-9 * d.eta.max(1e-300));
            }
        }
    }

    #[test]
    fn extreme_inputs_follow_the_limits_and_stay_finite() {
        // kappa -> 0: eta -> 4 kappa (eta_frag), tau_p -> -ln(kappa (1+lambda)),
        // f_tmax -> 2 kappa.
        for k in [1e-320, 1e-300, 1e-200, 1e-120] {
            for l in [0.0, 1.0, 100.0] {
                let c = closed_form(k, l);
                assert!(close(c.eta, 4.0 * k, 1e-9), "kappa {k}: eta {}", c.eta);
                assert!(close(c.eta_frag, 4.0 * k, 1e-9));
                assert!(close(c.ft_max, 2.0 * k, 1e-9));
                let a_ln = k.ln() + f64::ln_1p(l);
                assert!(close(c.tau_p, -a_ln, 1e-9));
                assert!(c.eta_refl == 1.0);
            }
        }
        // kappa -> inf: eta -> 4 lambda/(1+lambda)^2 plus the leading eta_frag
        // 4/(kappa (1+lambda)^2), f_tmax -> 2/(1+lambda), tau_p -> 0.
        for k in [1e120, 1e200, 1e300, 1.7e308, f64::MAX] {
            for l in [0.0, 0.2, 1.0, 100.0, 1e300] {
                let c = closed_form(k, l);
                let lim = 4.0 * (l / (1.0 + l)) / (1.0 + l) + 4.0 / (k * (1.0 + l)) / (1.0 + l);
                assert!(
                    close(c.eta, lim, 1e-9),
                    "kappa {k} lambda {l}: {} vs {lim}",
                    c.eta
                );
                assert!(close(c.ft_max, 2.0 / (1.0 + l), 1e-9));
                assert!(c.tau_p >= 0.0 && c.tau_p < 1e-100);
            }
        }
        // Every output finite and eta within [0, 1] (no more energy than the blow's), over
        // the whole f64 range of both inputs.
        let ks = [
            f64::MIN_POSITIVE * 1e-10,
            1e-200,
            1e-6,
            1.0,
            1e6,
            1e200,
            f64::MAX,
        ];
        let ls = [0.0, 1e-300, 1.0, 1e100, 1e200, f64::MAX];
        for &k in &ks {
            for &l in &ls {
                let c = closed_form(k, l);
                for v in [c.tau_p, c.ft_max, c.eta_frag, c.eta_rad, c.eta, c.eta_refl] {
                    assert!(v.is_finite(), "kappa {k} lambda {l}: {c:?}");
                }
                assert!((0.0..=1.0).contains(&c.eta), "kappa {k} lambda {l}: {c:?}");
                assert!(
                    c.eta_frag >= 0.0 && c.eta_rad >= 0.0,
                    "kappa {k} lambda {l}: {c:?}"
                );
            }
        }
        // Huge lambda at kappa = 1: eta ~ 4/lambda (the locked interface's transmission).
        let c = closed_form(1.0, 1e200);
        assert!(close(c.eta, 4e-200, 1e-6), "{}", c.eta);
    }

    #[test]
    fn loading_force_peaks_at_tau_p() {
        for (k, l) in [(0.3, 0.2), (1.0, 0.0), (7.0, 0.4)] {
            let tp = peak_time(k * (1.0 + l));
            let h = 1e-4;
            let f0 = loading_force(k, l, tp);
            assert!(loading_force(k, l, tp - h) > f0 && loading_force(k, l, tp + h) > f0);
        }
    }
}

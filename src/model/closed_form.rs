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

/// The closed form for one case (docs/model.md §4-5). `kappa > 0`, `lambda >= 0`.
pub fn closed_form(kappa: f64, lambda: f64) -> ClosedForm {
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

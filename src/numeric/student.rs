//! The Student t distribution's two-sided 95% quantile, for intervals whose standard deviation
//! is itself estimated from `dof + 1` draws.

/// The standard normal's 0.975 quantile.
pub const Z975: f64 = 1.959_963_984_540_054;

/// `t_(0.975, dof)` by the Cornish-Fisher expansion in `1/dof` about the normal quantile
/// (Abramowitz & Stegun 26.7.5), four terms: within 3e-5 of the exact value for `dof >= 10`
/// (the test), the normal quantile as `dof -> inf`.
pub fn t975(dof: f64) -> f64 {
    let z = Z975;
    let (z3, z5, z7, z9) = (z.powi(3), z.powi(5), z.powi(7), z.powi(9));
    let g1 = (z3 + z) / 4.0;
    let g2 = (5.0 * z5 + 16.0 * z3 + 3.0 * z) / 96.0;
    let g3 = (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / 384.0;
    let g4 = (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / 92160.0;
    let u = 1.0 / dof;
    z + u * (g1 + u * (g2 + u * (g3 + u * g4)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `P(0 < T < t)` for Student's t with `dof` degrees of freedom: the density
    /// `c (1 + x^2/dof)^(-(dof+1)/2)`, `c = Gamma((dof+1)/2)/(sqrt(dof pi) Gamma(dof/2))`
    /// (the Gamma ratio by its recursion from Gamma(1/2) = sqrt(pi), Gamma(1) = 1, for whole
    /// `dof`), integrated by Simpson's rule.
    fn half_cdf(t: f64, dof: u32) -> f64 {
        // Gamma((d+1)/2)/Gamma(d/2): r(1) = 1/sqrt(pi), r(2) = sqrt(pi)/2, r(d+2) = r(d) (d+1)/d.
        let pi = std::f64::consts::PI;
        let mut r = if dof % 2 == 1 {
            1.0 / pi.sqrt()
        } else {
            pi.sqrt() / 2.0
        };
        let mut d = 2 - dof % 2;
        while d < dof {
            r *= (d + 1) as f64 / d as f64;
            d += 2;
        }
        let nu = dof as f64;
        let c = r / (nu * pi).sqrt();
        let f = |x: f64| c * (1.0 + x * x / nu).powf(-(nu + 1.0) / 2.0);
        let n = 20_000;
        let h = t / n as f64;
        let mut s = f(0.0) + f(t);
        for k in 1..n {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
        }
        s * h / 3.0
    }

    #[test]
    fn the_quantile_leaves_two_and_a_half_percent_in_each_tail() {
        for dof in [10, 19, 39, 99, 1000] {
            let t = t975(dof as f64);
            let p = half_cdf(t, dof);
            // dP/dt is the density at t (about 0.06): 2e-5 in t is about 1.2e-6 in P.
            assert!((p - 0.475).abs() < 1.5e-6, "dof {dof}: t {t}, P {p}");
        }
        assert!((t975(1e12) - Z975).abs() < 1e-11);
    }
}

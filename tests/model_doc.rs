//! Statements of docs/model.md that are derived there by hand, checked against the code:
//! the kappa -> 1/kappa symmetry of eta at lambda = 0 (§5), the large-stiffness expansion that
//! puts the critical ratio at 1/2 (§5), the bias of Eq. 16 on the loading phase (§12) and the
//! rock mappings of Table 1 (§9.2). Every expected value is a formula, not a printed number.

use sweetspot::model::closed_form::{closed_form, eta_stiff_limit, loading_force, peak_time};
use sweetspot::model::RockContact;

#[test]
fn eta_at_lambda_zero_is_symmetric_under_kappa_to_one_over_kappa() {
    // eta = 4 kappa^(-(kappa+1)/(kappa-1)) and (kappa+1) ln(kappa)/(kappa-1) is even in
    // ln(kappa); tau_p(1/kappa) = kappa tau_p(kappa) (docs/model.md §5).
    for kappa in [1e-3, 0.05, 0.25, 0.7, 0.999, 1.3, 4.0, 37.0, 1e4] {
        let (a, b) = (closed_form(kappa, 0.0), closed_form(1.0 / kappa, 0.0));
        assert!(
            (a.eta - b.eta).abs() <= 1e-13,
            "kappa {kappa}: {} {}",
            a.eta,
            b.eta
        );
        assert!(
            (b.tau_p - kappa * a.tau_p).abs() <= 1e-12 * b.tau_p,
            "kappa {kappa}"
        );
        let direct = 4.0 * kappa.powf(-(kappa + 1.0) / (kappa - 1.0));
        assert!((a.eta - direct).abs() <= 1e-12, "kappa {kappa}");
    }
}

#[test]
fn stiff_interface_expansion_has_the_derived_first_order_term() {
    // a (eta - 4 lambda/(1+lambda)^2) -> 4 (1 - 2 lambda)/(1+lambda)^2, with a remainder
    // O(ln(a)^2/a) (docs/model.md §5).
    for lambda in [0.0, 0.1, 0.3, 0.45, 0.5, 0.55, 0.8, 1.0, 2.0] {
        let c1 = 4.0 * (1.0 - 2.0 * lambda) / ((1.0 + lambda) * (1.0 + lambda));
        let gap = |a: f64| {
            let e = closed_form(a / (1.0 + lambda), lambda).eta;
            (a * (e - eta_stiff_limit(lambda)) - c1).abs()
        };
        for a in [1e3f64, 1e5] {
            let bound = 8.0 * a.ln().powi(2) / a;
            assert!(
                gap(a) <= bound,
                "lambda {lambda} a {a}: {} > {bound}",
                gap(a)
            );
        }
        // The sign that decides the optimum: above the limit for lambda < 1/2, below above it.
        let e = closed_form(1e5, lambda).eta - eta_stiff_limit(lambda);
        if lambda < 0.5 {
            assert!(e > 0.0, "lambda {lambda}");
        } else if lambda > 0.5 {
            assert!(e < 0.0, "lambda {lambda}");
        }
    }
}

#[test]
fn eq16_overestimates_lambda_on_the_loading_phase() {
    // 2 f_i/f_t - 1 = lambda + (a e^{-(a-1) tau} - 1)/(kappa (1 - e^{-(a-1) tau})) >= lambda,
    // equal at tau_p (docs/model.md §12).
    for (kappa, lambda) in [(0.3, 0.1), (0.5, 0.2), (2.0, 0.13), (50.0, 0.4)] {
        let a: f64 = kappa * (1.0 + lambda);
        let tp = peak_time(a);
        for j in 1..=20 {
            let tau = tp * j as f64 / 20.0;
            let (fi, ft) = (-(-tau).exp(), loading_force(kappa, lambda, tau));
            let est = 2.0 * fi / ft - 1.0;
            let e = (-(a - 1.0) * tau).exp();
            let bias = (a * e - 1.0) / (kappa * (1.0 - e));
            assert!(
                (est - (lambda + bias)).abs() <= 1e-9 * (1.0 + est.abs()),
                "{kappa} {tau}"
            );
            if j < 20 {
                assert!(est > lambda, "kappa {kappa} tau {tau}: {est} <= {lambda}");
            } else {
                assert!(
                    (est - lambda).abs() <= 1e-9,
                    "at the peak: {est} vs {lambda}"
                );
            }
        }
    }
}

#[test]
fn table_one_lambdas_under_the_column_and_the_half_space() {
    // docs/model.md §9.2: bit E 200 GPa, rho 7800, radius 2 cm; button radius 0.6 cm; third
    // body radius 3 cm; rock E 60 GPa, nu 0.2, rho 2707. lambda = Z/Z_r, Z = A sqrt(E rho).
    let (e, rho) = (200e9f64, 7800.0f64);
    let (er, nu, rr) = (60e9f64, 0.2f64, 2707.0f64);
    let pi = std::f64::consts::PI;
    let area = |r: f64| pi * r * r;
    let z_bit = area(0.02) * (e * rho).sqrt();
    let column = |r: f64| z_bit / RockContact::Column { area: area(r) }.impedance(er, rr);
    let half_space = |a: f64| {
        let contact = RockContact::HalfSpace {
            buttons: 1.0,
            button_radius: a,
            poisson: nu,
        };
        z_bit / contact.impedance(er, rr)
    };
    // Column: lambda = (A/A_r) sqrt(E rho/(E_r rho_r)).
    let per_area = (e * rho / (er * rr)).sqrt();
    for r in [0.02, 0.006, 0.03] {
        let expected = (0.02 / r) * (0.02 / r) * per_area;
        assert!(
            (column(r) - expected).abs() <= 1e-12 * expected,
            "column r {r}"
        );
    }
    // Half-space: Z_r = C = 3.4 a^2 sqrt(G rho_r)/(1 - nu), G = E_r/(2 (1 + nu)).
    let g = er / (2.0 * (1.0 + nu));
    for a in [0.006, 0.03, 0.02] {
        let c = 3.4 * a * a * (g * rr).sqrt() / (1.0 - nu);
        let expected = z_bit / c;
        assert!(
            (half_space(a) - expected).abs() <= 1e-12 * expected,
            "half-space a {a}"
        );
    }
    // Reading W as a diameter instead of a radius halves every length: lambda unchanged.
    let halved = {
        let z = area(0.01) * (e * rho).sqrt();
        let contact = RockContact::HalfSpace {
            buttons: 1.0,
            button_radius: 0.003,
            poisson: nu,
        };
        z / contact.impedance(er, rr)
    };
    assert!((halved - half_space(0.006)).abs() <= 1e-12 * halved);
    // The section's conclusion: no mapping comes near the paper's lambda < 0.1.
    let smallest = [column(0.02), column(0.006), column(0.03)]
        .into_iter()
        .chain([half_space(0.006), half_space(0.03), half_space(0.02)])
        .fold(f64::INFINITY, f64::min);
    assert!(smallest > 1.0, "smallest lambda {smallest}");
}

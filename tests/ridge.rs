//! The optimum ridge and the critical impedance ratio against derived results.

use sweetspot::analysis::{lambda_critical, ridge};
use sweetspot::engine::CpuEngine;
use sweetspot::model::closed_form;
use sweetspot::sample::Axis;

#[test]
fn lambda_zero_optimum_is_kappa_one() {
    // lambda = 0: eta = 4 exp(-2 ln(k)/(k-1))/k; d ln(eta)/d ln(k) = 0 at k = 1 (docs/model.md §5).
    let rows = ridge(&CpuEngine, Axis::new(0.0, 0.0, 1, false), 1e-6, 1e6).unwrap();
    assert!(rows[0].interior);
    assert!(
        (rows[0].kappa_opt - 1.0).abs() < 1e-6,
        "{}",
        rows[0].kappa_opt
    );
    assert!((rows[0].eta_max - 4.0 * (-2.0f64).exp()).abs() < 1e-12);
}

#[test]
fn ridge_rows_are_local_maxima() {
    let rows = ridge(&CpuEngine, Axis::new(0.0, 0.45, 10, false), 1e-6, 1e6).unwrap();
    for r in rows {
        assert!(r.interior, "lambda {}", r.lambda);
        for s in [1.0 - 1e-3, 1.0 + 1e-3] {
            assert!(
                closed_form(r.kappa_opt * s, r.lambda).eta < r.eta_max,
                "lambda {}",
                r.lambda
            );
        }
        assert!(r.eta_max > closed_form(1e6, r.lambda).eta);
    }
}

#[test]
fn above_critical_the_optimum_runs_to_the_limit() {
    // lambda >= 1/2: eta approaches 4 lambda/(1+lambda)^2 from below and rises monotonically.
    let rows = ridge(&CpuEngine, Axis::new(0.55, 2.0, 5, false), 1e-6, 1e6).unwrap();
    for r in rows {
        assert!(!r.interior, "lambda {}", r.lambda);
        assert_eq!(r.kappa_opt, 1e6);
    }
}

#[test]
fn critical_impedance_ratio_is_one_half() {
    // From the large-a expansion eta - 4l/(1+l)^2 = 4(1-2l)/((1+l)^2 a) + O(ln^2 a/a^2):
    // an interior optimum exists iff lambda < 1/2. With a finite kappa_max the computed value
    // sits just below 1/2 and approaches it as kappa_max grows.
    let l6 = lambda_critical(1e6, 1e-7);
    let l8 = lambda_critical(1e8, 1e-7);
    assert!((l6 - 0.5).abs() < 1e-4, "{l6}");
    assert!(l6 < 0.5 && l8 < 0.5 && l8 > l6, "{l6} {l8}");
    assert!((l8 - 0.5).abs() < 1e-5, "{l8}");
}

#[test]
fn eta_frag_ridge_is_one_over_one_plus_lambda_with_no_critical_ratio() {
    // docs/model.md §6: eta_frag = g(a)/(1+lambda), a = kappa (1+lambda), g peaks at a = 1, so
    // kappa* = 1/(1+lambda) and the maximum 4/(e^2 (1+lambda)), interior for every lambda.
    use sweetspot::analysis::ridge::{ridge_of, KAPPA_RTOL};
    use sweetspot::engine::Model;
    use sweetspot::model::objective::eta_frag_optimum;
    use sweetspot::model::Objective;
    let rows = ridge_of(
        &CpuEngine,
        Axis::new(0.0, 2.0, 41, false),
        1e-6,
        1e6,
        &Model::default(),
        Objective::EtaFrag,
    )
    .unwrap();
    for r in rows {
        let (k, m) = eta_frag_optimum(r.lambda);
        assert!((k - 1.0 / (1.0 + r.lambda)).abs() < 1e-15);
        assert!(r.interior, "lambda {}", r.lambda);
        assert!(
            (r.kappa_opt / k - 1.0).abs() < KAPPA_RTOL,
            "lambda {}: {} vs {k}",
            r.lambda,
            r.kappa_opt
        );
        // At a maximum the value is second order in the position's error.
        assert!(
            (r.eta_max / m - 1.0).abs() < 1e-12,
            "lambda {}: {} vs {m}",
            r.lambda,
            r.eta_max
        );
        assert!(r.eta_max > closed_form(1e6, r.lambda).eta_frag);
    }
}

//! The closed form against results derived by hand and an independent quadrature of its
//! waveforms (docs/model.md §4-5). No number here was copied from the program's output.

use sweetspot::model::closed_form::{
    closed_form, eta_stiff_limit, loading_force, peak_time, transmitted_force,
};

/// Composite Gauss-Legendre (5 points) of `f` on [a, b] with `n` panels.
fn gauss(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    const X: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683,
        0.538_469_310_105_683,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    let h = (b - a) / n as f64;
    let mut s = 0.0;
    for i in 0..n {
        let m = a + (i as f64 + 0.5) * h;
        for k in 0..5 {
            s += W[k] * f(m + 0.5 * h * X[k]);
        }
    }
    s * 0.5 * h
}

/// Integral over [0, inf) of a first-pass integrand of the waveforms: Gauss on [0, tau_p]
/// and on [tau_p, tau_p + 40] (after the peak every integrand decays as exp(-2 tau), so
/// the rest is below e^-80).
fn first_pass(kappa: f64, lambda: f64, f: &dyn Fn(f64) -> f64) -> f64 {
    let tp = peak_time(kappa * (1.0 + lambda));
    // Resolve the fast loading transient exp(-a tau) on [0, tau_p]: panels of width << 1/a.
    let a = kappa * (1.0 + lambda);
    let n_load = ((tp * a.max(1.0)) * 40.0).clamp(200.0, 200_000.0) as usize;
    gauss(f, 0.0, tp, n_load) + gauss(f, tp, tp + 40.0, 4000)
}

/// Energies of the first pass from the waveforms alone:
/// (int f_i^2, int f_r^2, W = int -f_t v_1, int f_t^2), with f_i = -exp(-tau),
/// f_r = f_t - f_i and v_1 = f_t - 2 f_i (d'Alembert, docs/model.md §3).
fn energies(kappa: f64, lambda: f64) -> (f64, f64, f64, f64) {
    let fi = |t: f64| -(-t).exp();
    let ft = |t: f64| transmitted_force(kappa, lambda, t);
    let e_i = first_pass(kappa, lambda, &|t| fi(t) * fi(t));
    let e_r = first_pass(kappa, lambda, &|t| (ft(t) - fi(t)).powi(2));
    let w = first_pass(kappa, lambda, &|t| -ft(t) * (ft(t) - 2.0 * fi(t)));
    let e_t = first_pass(kappa, lambda, &|t| ft(t) * ft(t));
    (e_i, e_r, w, e_t)
}

const CASES: [(f64, f64); 9] = [
    (1.0, 0.0),
    (0.3, 0.2),
    (5.0, 0.7),
    (1e-3, 2.0),
    (100.0, 0.1),
    (0.5, 1.0),
    (2.0, 0.0),
    (0.05, 10.0),
    (30.0, 3.0),
];

#[test]
fn eta_at_kappa_one_lambda_zero_is_four_over_e_squared() {
    // lambda = 0, kappa = 1: a = 1, tau_p = 1, f_tmax = 2/e, eta = f_tmax^2/kappa = 4 e^-2.
    let c = closed_form(1.0, 0.0);
    assert!((c.eta - 4.0 * (-2.0f64).exp()).abs() < 1e-12, "{}", c.eta);
    assert!((c.tau_p - 1.0).abs() < 1e-15);
    assert!((c.ft_max - 2.0 / std::f64::consts::E).abs() < 1e-15);
}

#[test]
fn waveform_solves_the_interface_ode() {
    // df_t/dtau = kappa (2 f_i - (1+lambda) f_t) on loading (P 9), f_t(0) = 0.
    for (k, l) in CASES {
        assert_eq!(loading_force(k, l, 0.0), 0.0);
        let tp = peak_time(k * (1.0 + l));
        for s in [0.1, 0.4, 0.7, 0.95] {
            let t = s * tp;
            let h = 1e-6 * tp;
            let d = (loading_force(k, l, t + h) - loading_force(k, l, t - h)) / (2.0 * h);
            let rhs = k * (-2.0 * (-t).exp() - (1.0 + l) * loading_force(k, l, t));
            assert!(
                (d - rhs).abs() < 1e-6 * (1.0 + rhs.abs() + k),
                "k={k} l={l} t={t}"
            );
        }
        // After the peak the interface is locked: v_1 = v_2, so f_t = 2 f_i/(1+lambda).
        let t = tp + 0.5;
        let locked = -2.0 * (-t).exp() / (1.0 + l);
        assert!((transmitted_force(k, l, t) - locked).abs() < 1e-15);
    }
}

#[test]
fn energy_balance_from_quadrature() {
    for (k, l) in CASES {
        let c = closed_form(k, l);
        let (e_i, e_r, w, e_t) = energies(k, l);
        // The incident wave carries the hammer's energy 1/2 (docs/model.md §2).
        assert!((e_i - 0.5).abs() < 1e-11, "e_i = {e_i}");
        // int f_i^2 = int f_r^2 + W (docs/model.md §5).
        assert!(
            (e_i - e_r - w).abs() < 1e-10,
            "k={k} l={l}: {e_i} vs {e_r} + {w}"
        );
        // eta = W/(1/2), eta_rad = 2 lambda int f_t^2, and eta + eta_refl = 1.
        assert!(
            (c.eta - 2.0 * w).abs() < 1e-9,
            "k={k} l={l}: {} vs {}",
            c.eta,
            2.0 * w
        );
        assert!((c.eta_rad - 2.0 * l * e_t).abs() < 1e-9, "k={k} l={l}");
        assert!((c.eta_refl - 2.0 * e_r).abs() < 1e-9, "k={k} l={l}");
        assert!((c.eta + c.eta_refl - 1.0).abs() < 1e-15);
        assert!((c.eta_frag + c.eta_rad - c.eta).abs() < 1e-15);
    }
}

#[test]
fn fixed_end_limit_doubles_the_force() {
    // lambda -> 0, kappa -> inf: tau_p = ln(kappa)/(kappa-1) -> 0, f_tmax = 2 exp(-tau_p) -> 2.
    let mut last = 0.0;
    for k in [10.0, 1e2, 1e3, 1e4, 1e5, 1e6] {
        let f = closed_form(k, 0.0).ft_max;
        assert!(f > last && f < 2.0);
        let tp = k.ln() / (k - 1.0);
        assert!((2.0 - f - 2.0 * (1.0 - (-tp).exp())).abs() < 1e-12);
        last = f;
    }
    assert!(2.0 - last < 3e-5);
    // lambda small: f_tmax -> 2/(1+lambda).
    let f = closed_form(1e6, 1e-6).ft_max;
    assert!((2.0 - f).abs() < 3e-5);
}

#[test]
fn matched_impedance_rises_monotonically_to_one() {
    // lambda = 1: 1 - eta = 1/a + O(ln(a)^2/a^2) with a = 2 kappa (expansion in ridge.rs).
    let mut last = 0.0;
    for i in 0..=1200 {
        let k = 10f64.powf(-6.0 + 12.0 * i as f64 / 1200.0);
        let e = closed_form(k, 1.0).eta;
        assert!(e > last, "not rising at kappa = {k}");
        assert!(e < 1.0);
        last = e;
    }
    let k = 1e6;
    let deficit = 1.0 - closed_form(k, 1.0).eta;
    assert!((deficit * 2.0 * k - 1.0).abs() < 1e-3, "deficit {deficit}");
}

#[test]
fn soft_interface_transmits_nothing() {
    // kappa -> 0: x = exp(-tau_p) ~ a, so eta = 4 x^2/((1+lambda)^2 kappa) + O(kappa^2 ln kappa)
    // -> 4 kappa, whatever lambda.
    for l in [0.0, 0.5, 10.0] {
        for k in [1e-6, 1e-5] {
            let e = closed_form(k, l).eta;
            assert!((e / (4.0 * k) - 1.0).abs() < 1e-3, "k={k} l={l} eta={e}");
        }
    }
}

#[test]
fn stiff_interface_approaches_radiation_limit() {
    // eta -> 4 lambda/(1+lambda)^2, with eta - that = 4 (1 - 2 lambda)/((1+lambda)^2 a) + ...
    for l in [0.1, 0.3, 0.5, 2.0, 20.0] {
        let k = 1e5;
        let a = k * (1.0 + l);
        let lead = 4.0 * (1.0 - 2.0 * l) / ((1.0 + l) * (1.0 + l) * a);
        let d = closed_form(k, l).eta - eta_stiff_limit(l);
        let next = 20.0 * a.ln().powi(2) / (a * a);
        assert!((d - lead).abs() < next, "l={l}: {d} vs {lead}");
    }
}

#[test]
fn continuous_through_a_equals_one() {
    // The closed form is analytic in a; near a = 1 its derivative is O(1), so the values at
    // a = 1 + d differ from a = 1 by O(d) with no jump, and they match the quadrature.
    for l in [0.0, 0.25, 3.0] {
        let k1 = 1.0 / (1.0 + l);
        let c1 = closed_form(k1, l);
        for e in 1..=15 {
            for s in [-1.0, 1.0] {
                let d = s * 10f64.powi(-e);
                let c = closed_form(k1 * (1.0 + d), l);
                for (x, y) in [(c.eta, c1.eta), (c.ft_max, c1.ft_max), (c.tau_p, c1.tau_p)] {
                    assert!(
                        (x - y).abs() <= 2.0 * d.abs() + 1e-15,
                        "l={l} d={d}: {x} vs {y}"
                    );
                }
            }
        }
        for d in [0.0, 1e-9, -1e-5, 3e-3] {
            let k = k1 * (1.0 + d);
            let (_, _, w, _) = energies(k, l);
            assert!(
                (closed_form(k, l).eta - 2.0 * w).abs() < 1e-9,
                "l={l} d={d}"
            );
        }
    }
}

#[test]
fn bounded_and_finite_over_the_whole_range() {
    for i in 0..=240 {
        let k = 10f64.powf(-6.0 + 12.0 * i as f64 / 240.0);
        for j in 0..=100 {
            let l = j as f64;
            let c = closed_form(k, l);
            for v in [c.eta, c.eta_frag, c.eta_rad, c.ft_max, c.tau_p] {
                assert!(v.is_finite() && v >= 0.0, "k={k} l={l}");
            }
            assert!(c.eta <= 1.0 + 1e-15, "k={k} l={l}");
            // The force never exceeds the fixed-end value 2 f_i(0)/(1+lambda) = 2/(1+lambda).
            assert!(c.ft_max <= 2.0 / (1.0 + l));
        }
    }
}

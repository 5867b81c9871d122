//! The vector-lane closed form (the CPU engine's kernel) against the f64 model, which is
//! itself checked against derived results in tests/closed_form.rs.

use sweetspot::engine::lanes::{
    closed_form_eta_f64, closed_form_eta_f64_on, closed_form_lanes_f64,
    closed_form_lanes_folded_f64, closed_form_row_on, DetectedIsa, Lambdas,
};
use sweetspot::engine::{Batch, CasePoint, CpuEngine, Engine, Quantity};
use sweetspot::model::closed_form;
use sweetspot::sample::Axis;

fn check(k: f64, l: f64) {
    let m = closed_form(k, l);
    let want = [m.eta, m.eta_frag, m.eta_rad, m.eta_refl, m.ft_max, m.tau_p];
    for (form, v) in [
        ("row", closed_form_lanes_f64(k, l)),
        ("folded", closed_form_lanes_folded_f64(k, l)),
    ] {
        for (q, (x, y)) in Quantity::ALL.iter().zip(v.iter().zip(want)) {
            // A few ulps relative, or absolute 1e-14 for values that are sums near zero.
            assert!(
                (x - y).abs() <= 1e-13 * y.abs() + 1e-14,
                "{} ({form}) at k={k} l={l}: {x} vs {y}",
                q.name()
            );
        }
    }
}

#[test]
fn lanes_match_the_model_over_the_range() {
    for i in 0..=600 {
        let k = 10f64.powf(-6.0 + 12.0 * i as f64 / 600.0);
        for l in [0.0, 1e-3, 0.1, 0.5, 1.0, 3.0, 10.0, 100.0] {
            check(k, l);
        }
    }
}

#[test]
fn lanes_match_the_model_around_a_equals_one() {
    for l in [0.0, 0.3, 5.0] {
        for e in 1..=16 {
            for s in [-1.0, 1.0] {
                let a = 1.0 + s * 10f64.powi(-e);
                check(a / (1.0 + l), l);
            }
        }
        check(1.0 / (1.0 + l), l);
    }
}

#[test]
fn engine_grid_and_list_agree_with_the_model() {
    let kappa = Axis::new(1e-6, 1e6, 97, true);
    let lambda = Axis::new(0.0, 100.0, 13, false);
    for q in Quantity::ALL {
        let grid = CpuEngine.evaluate(&Batch::grid(kappa, lambda, q)).unwrap();
        let cases: Vec<CasePoint> = (0..grid.len())
            .map(|i| CasePoint {
                kappa: kappa.value(i % 97),
                lambda: lambda.value(i / 97),
            })
            .collect();
        let list = CpuEngine.evaluate(&Batch::list(cases.clone(), q)).unwrap();
        for (i, c) in cases.iter().enumerate() {
            let want = q.of(&closed_form(c.kappa, c.lambda));
            assert!(
                (grid[i] as f64 - want).abs() <= 1e-7 * want.abs() + 1e-12,
                "{}",
                q.name()
            );
            assert_eq!(grid[i], list[i]);
        }
    }
}

#[test]
fn every_instruction_set_gives_the_model_values() {
    let kappas: Vec<f64> = (0..1001)
        .map(|i| 10f64.powf(-6.0 + 12.0 * i as f64 / 1000.0))
        .collect();
    for isa in DetectedIsa::available() {
        for l in [0.0, 0.5, 7.0] {
            for q in Quantity::ALL {
                let mut out = vec![0f32; kappas.len()];
                closed_form_row_on(isa, q, &kappas, Lambdas::Row(l), &mut out);
                for (&k, &v) in kappas.iter().zip(&out) {
                    let want = q.of(&closed_form(k, l));
                    assert!(
                        (v as f64 - want).abs() <= 1e-7 * want.abs() + 1e-12,
                        "{isa:?} {} k={k}",
                        q.name()
                    );
                }
            }
        }
    }
}

#[test]
fn eta_f64_entry_point_matches_the_model_on_every_instruction_set() {
    // Per-case lambda (the Monte Carlo layout): kappa over 1e-6..1e6 and lambda over 0..100,
    // interleaved so that neighbouring lanes differ, plus cases within 1e-9..1e-2 of a = 1.
    let mut kappas = Vec::new();
    let mut lambdas = Vec::new();
    for i in 0..2003 {
        let l = [0.0, 1e-3, 0.4, 2.0, 30.0, 100.0][i % 6];
        kappas.push(10f64.powf(-6.0 + 12.0 * i as f64 / 2002.0));
        lambdas.push(l);
    }
    for e in 2..=9 {
        for s in [-1.0, 1.0] {
            let l = 0.25 * e as f64;
            kappas.push((1.0 + s * 10f64.powi(-e)) / (1.0 + l));
            lambdas.push(l);
        }
    }
    for isa in DetectedIsa::available() {
        let mut out = vec![f64::NAN; kappas.len()];
        closed_form_eta_f64_on(isa, &kappas, &lambdas, &mut out);
        for ((&k, &l), &v) in kappas.iter().zip(&lambdas).zip(&out) {
            let want = closed_form(k, l).eta;
            assert!(
                (v - want).abs() <= 1e-13 * want.abs() + 1e-14,
                "{isa:?} k={k} l={l}: {v} vs {want}"
            );
        }
    }
    // The default entry point picks one of them.
    let mut out = vec![f64::NAN; kappas.len()];
    closed_form_eta_f64(&kappas, &lambdas, &mut out);
    for ((&k, &l), &v) in kappas.iter().zip(&lambdas).zip(&out) {
        let want = closed_form(k, l).eta;
        assert!((v - want).abs() <= 1e-13 * want.abs() + 1e-14);
    }
}

#[test]
fn branch_free_ln_and_exp_match_the_library_to_a_few_ulps() {
    use sweetspot::engine::lanes::{exp_lane, ln_lane};
    // ln over 1e-300..1e300 and exp over the clamp range -700..700: relative error within 4 ulps (4.4e-16) of
    // the library's (itself within 1 ulp), absolute 1e-300 for ln near x = 1 where ln x -> 0
    // is compared relative to 1 ulp of x - 1.
    let mut x = 1e-300f64;
    while x < 1e300 {
        for y in [x, 1.0 + (x - 1.0) * 1e-12] {
            let (got, want) = (ln_lane(y), y.ln());
            assert!(
                (got - want).abs() <= 4.5e-16 * want.abs().max((y - 1.0).abs()),
                "ln {y}: {got} vs {want}"
            );
        }
        x *= 1.37;
    }
    for i in -6999..=6999 {
        let x = i as f64 * 0.1 + 0.013;
        let (got, want) = (exp_lane(x), x.exp());
        assert!(
            (got / want - 1.0).abs() <= 4.5e-16,
            "exp {x}: {got} vs {want}"
        );
    }
    assert_eq!(exp_lane(0.0), 1.0);
    assert_eq!(ln_lane(1.0), 0.0);
}

//! The default step choice (docs/model.md §7): eta and ft_max within the stated accuracy of a
//! converged reference, per case, over every profile, gamma in {1, 3, inf} and kappa 1e-2..1e3,
//! and densely over the stiff interfaces, where the peak's place inside its step matters.

use std::path::PathBuf;

use sweetspot::engine::transient_lanes::{transient_cases, transient_cases_to};
use sweetspot::model::pulse::{Pulse, Steps, DEFAULT_ACCURACY};
use sweetspot::model::transient::ACCURACY_FLOOR;
use sweetspot::model::{closed_form, transient, transient_to, Incident, Ladder, Law};

const INF: f64 = f64::INFINITY;

/// A measured-like record: compression, a tensile dip, compression again, zero at the end.
fn record() -> Pulse {
    Pulse::Sampled {
        source: PathBuf::from("record.csv"),
        t: vec![0.0, 0.2, 0.5, 0.9, 1.4, 1.8, 2.3, 2.6, 3.0],
        f: vec![0.0, -0.6, -1.0, -0.7, 0.2, 0.1, -0.5, -0.3, 0.0],
    }
}

/// `inc` with every step cut into `m` equal pieces (the same piecewise-linear wave).
fn refine(inc: &Incident, m: usize) -> Incident {
    let (mut t, mut f) = (vec![inc.t[0]], vec![inc.f[0]]);
    for k in 1..inc.t.len() {
        for j in 1..=m {
            let w = j as f64 / m as f64;
            t.push(inc.t[k - 1] + w * (inc.t[k] - inc.t[k - 1]));
            f.push(inc.f[k - 1] + w * (inc.f[k] - inc.f[k - 1]));
        }
    }
    Incident { t, f }
}

/// The converged reference of eta and ft_max: for a smooth profile the same solver on the
/// ladder's levels 8 and 9 (256 and 512 times the coarsest table's steps), Richardson-
/// extrapolated; for a piecewise-linear one the table with 16x the nodes (exact either way).
fn reference(law: &Law, pulse: &Pulse, ladder: &Ladder) -> (f64, f64) {
    if pulse.is_piecewise_linear() {
        let t = transient(law, &refine(ladder.level(0), 16), None);
        return (t.eta, t.ft_max);
    }
    let a = transient(law, ladder.level(8), None);
    let b = transient(law, ladder.level(9), None);
    let r = Ladder::extrapolate(&a, &b);
    (r.eta, r.ft_max)
}

fn within(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs().max(ACCURACY_FLOOR)
}

#[test]
fn default_steps_meet_the_stated_accuracy_for_every_profile() {
    let rel = DEFAULT_ACCURACY;
    assert_eq!(Steps::default(), Steps::Accuracy { rel });
    let pulses = [
        Pulse::Exp,
        Pulse::Rect { duration: 0.7 },
        Pulse::Texp,
        Pulse::HalfSine { duration: 2.0 },
        Pulse::HalfSine { duration: 0.5 },
        Pulse::Stepped { ratio: 3.0 },
        Pulse::Stepped { ratio: 0.5 },
        record(),
    ];
    let kappas = [1e-2, 0.1, 1.0, 10.0, 100.0, 1e3];
    let lambdas = [0.0, 0.4, 1.0];
    let mut worst = 0.0f64;
    for pulse in &pulses {
        let ladder = Ladder::new(pulse, rel);
        for gamma in [1.0, 3.0, INF] {
            for &kappa in &kappas {
                for &lambda in &lambdas {
                    let law = Law {
                        kappa,
                        lambda,
                        gamma,
                    };
                    let a = transient_to(&law, &ladder);
                    let (eta, ft) = reference(&law, pulse, &ladder);
                    let what = format!("{pulse:?} gamma {gamma} kappa {kappa} lambda {lambda}");
                    meets(&what, &a, (eta, ft), rel);
                    // The energy balance survives the extrapolation.
                    assert!(
                        (a.t.incident - a.t.eta - a.t.eta_refl).abs() < 1e-9,
                        "{what}"
                    );
                    let e = ((a.t.eta - eta).abs() / eta.abs().max(ACCURACY_FLOOR))
                        .max((a.t.ft_max - ft).abs() / ft.abs().max(ACCURACY_FLOOR));
                    worst = worst.max(e);
                    if gamma == INF && *pulse == Pulse::Exp {
                        // The closed form (docs/model.md §4).
                        let c = closed_form(kappa, lambda);
                        assert!(within(a.t.eta, c.eta, rel), "{what}: closed form eta");
                        assert!(within(a.t.ft_max, c.ft_max, rel), "{what}: closed form ft");
                    }
                }
            }
        }
    }
    // The test can fail: the accuracy is not met by a margin of 1e6 trivially.
    assert!(worst > 0.0 && worst <= rel, "worst {worst}");
}

#[test]
fn lock_step_cases_take_the_same_steps_as_single_cases() {
    for pulse in [
        Pulse::HalfSine { duration: 2.0 },
        Pulse::Texp,
        Pulse::Rect { duration: 1.0 },
    ] {
        let ladder = Ladder::new(&pulse, DEFAULT_ACCURACY);
        let laws: Vec<Law> = (0..37)
            .map(|j| Law {
                kappa: 1e-2 * 1e5f64.powf(j as f64 / 36.0),
                lambda: 0.05 * (j % 7) as f64,
                gamma: 3.0,
            })
            .collect();
        let mut got = vec![None; laws.len()];
        transient_cases_to(laws.len(), |j| laws[j], &ladder, |j, a| got[j] = Some(*a));
        for (j, l) in laws.iter().enumerate() {
            let want = transient_to(l, &ladder);
            assert_eq!(got[j], Some(want), "{pulse:?} case {j}");
        }
    }
}

#[test]
fn coarse_levels_alone_would_miss_the_accuracy() {
    // The estimate matters: the plain coarsest table is off by far more than 1e-6 for a
    // stiff interface on the half-sine, so accepting it blindly would fail the test above.
    let pulse = Pulse::HalfSine { duration: 2.0 };
    let ladder = Ladder::new(&pulse, DEFAULT_ACCURACY);
    let law = Law {
        kappa: 100.0,
        lambda: 0.0,
        gamma: 3.0,
    };
    let coarse = transient(&law, ladder.level(0), None);
    let (eta, ft) = reference(&law, &pulse, &ladder);
    assert!(!within(coarse.eta, eta, 1e-6) || !within(coarse.ft_max, ft, 1e-6));
    assert!(transient_to(&law, &ladder).level >= 2);
}

/// The 64 x 64 grid `kappa = 10^(-2 + 4 i/63)`, `lambda = j/63` (i, j < 64): the map's range.
fn grid_kappa(i: usize) -> f64 {
    10f64.powf(-2.0 + 4.0 * i as f64 / 63.0)
}

/// The default's answer `a` states an estimate within `rel`, and its eta and ft_max are within
/// `rel` of the reference `(eta, ft_max)`.
fn meets(what: &str, a: &sweetspot::model::transient::Accurate, (eta, ft): (f64, f64), rel: f64) {
    assert!(a.error <= rel, "{what}: estimate {}", a.error);
    assert!(
        within(a.t.eta, eta, rel),
        "{what}: eta {} vs {eta}",
        a.t.eta
    );
    assert!(
        within(a.t.ft_max, ft, rel),
        "{what}: ft {} vs {ft}",
        a.t.ft_max
    );
}

#[test]
fn stiff_cases_meet_the_stated_accuracy_wherever_the_peak_falls_in_its_step() {
    // A stiff interface tracks g = 2 f_i/(1 + lambda), so the chord's defect at the peak's
    // step, which depends on where the peak falls in it, enters ft_max (and eta through the
    // loop area) directly; two levels can agree while both are off by it. The exp pulse with
    // rigid unloading over the whole 64 x 64 grid against the closed form (docs/model.md §4),
    // lock-step as the map runs it.
    let rel = DEFAULT_ACCURACY;
    let ladder = Ladder::new(&Pulse::Exp, rel);
    let laws: Vec<Law> = (0..64 * 64)
        .map(|c| Law {
            kappa: grid_kappa(c / 64),
            lambda: (c % 64) as f64 / 63.0,
            gamma: INF,
        })
        .collect();
    let mut worst = 0.0f64;
    transient_cases_to(
        laws.len(),
        |c| laws[c],
        &ladder,
        |c, a| {
            let l = laws[c];
            let what = format!("exp kappa {} lambda {}", l.kappa, l.lambda);
            let cf = closed_form(l.kappa, l.lambda);
            meets(&what, a, (cf.eta, cf.ft_max), rel);
            worst = worst.max((a.t.ft_max - cf.ft_max).abs() / cf.ft_max.max(ACCURACY_FLOOR));
        },
    );
    assert!(worst > 0.0 && worst <= rel, "worst {worst}");

    // texp and halfsine:2 over stiff kappa (1..86) and lambda 0..0.95, gamma 3 and inf, with the
    // cases that the plain step-doubling estimate missed, against one table with its
    // interpolation defect at 1e-10 of the peak (steps 100x finer than the default's finest).
    let mut extra = vec![
        (Pulse::Texp, 30.0, 1.0, 3.0),
        (Pulse::HalfSine { duration: 2.0 }, 20.0, 0.016, 3.0),
        (Pulse::HalfSine { duration: 2.0 }, 20.0, 0.016, INF),
    ];
    for pulse in [Pulse::Texp, Pulse::HalfSine { duration: 2.0 }] {
        for gamma in [3.0, INF] {
            for i in (32..64).step_by(2) {
                for j in (0..64).step_by(4) {
                    extra.push((pulse.clone(), grid_kappa(i), j as f64 / 63.0, gamma));
                }
            }
        }
    }
    for pulse in [Pulse::Texp, Pulse::HalfSine { duration: 2.0 }] {
        let cases: Vec<Law> = extra
            .iter()
            .filter(|c| c.0 == pulse)
            .map(|c| Law {
                kappa: c.1,
                lambda: c.2,
                gamma: c.3,
            })
            .collect();
        let fine = pulse.incident(Steps::Auto { tol: 1e-10 });
        let mut refs = vec![None; cases.len()];
        transient_cases(cases.len(), |c| cases[c], &fine, |c, t| refs[c] = Some(*t));
        let ladder = Ladder::new(&pulse, rel);
        let mut worst = 0.0f64;
        transient_cases_to(
            cases.len(),
            |c| cases[c],
            &ladder,
            |c, a| {
                let l = cases[c];
                let r = refs[c].expect("every case has its reference");
                let what = format!(
                    "{pulse:?} kappa {} lambda {} gamma {}",
                    l.kappa, l.lambda, l.gamma
                );
                meets(&what, a, (r.eta, r.ft_max), rel);
                worst = worst.max(Ladder::difference(&a.t, &r));
            },
        );
        assert!(worst > 0.0 && worst <= rel, "{pulse:?}: worst {worst}");
    }
}

#[test]
fn the_peak_phase_bound_is_the_chord_defect_for_a_stiff_interface() {
    // On a stiff interface (a h >> 1) the bound is (4 + 4)/3 h^2 |g''|/12 = (2/9) h^2 |g''|
    // with h the peak's step and g'' = 2 f_i''/(1 + lambda); for the exp pulse f_i'' = f_i
    // (times the table's scale, 1 to 1e-12), so it is (4/9) h^2 e^(-tau)/(1 + lambda). On a
    // soft one it is third order: a h^3 |g''|/62 per level.
    let ladder = Ladder::new(&Pulse::Exp, DEFAULT_ACCURACY);
    let inc = ladder.level(3);
    let tau_p = 0.5 * (inc.t[5] + inc.t[6]);
    let h = inc.t[6] - inc.t[5];
    let t = |ft_max: f64| sweetspot::model::Transient {
        eta: 0.5,
        eta_frag: 0.1,
        eta_rad: 0.4,
        eta_refl: 0.5,
        incident: 1.0,
        interface_work: 0.1,
        ft_max,
        tau_p,
        steps: inc.steps(),
    };
    let lambda = 0.5;
    let stiff = Law {
        kappa: 1e9,
        lambda,
        gamma: INF,
    };
    let [b_eta, b_ft] = ladder.peak_phase_bound(&stiff, &t(1.0), 3);
    let want = 4.0 / 9.0 * h * h * (-tau_p).exp() / (1.0 + lambda);
    assert!((b_ft / want - 1.0).abs() < 0.05, "{b_ft} vs {want}");
    // eta through the loop area ft^2/kappa: 2 ft b_ft/kappa.
    assert!((b_eta - 2.0 * b_ft / 1e9).abs() <= 1e-12 * b_eta);
    let soft = Law {
        kappa: 1e-3,
        lambda,
        gamma: 1.0,
    };
    let [b_eta, b_ft] = ladder.peak_phase_bound(&soft, &t(1.0), 3);
    let a = 1e-3 * (1.0 + lambda);
    let want = (4.0 + 8.0) / 3.0 * a * h.powi(3) / 62.0 * 2.0 * (-tau_p).exp() / (1.0 + lambda);
    assert!((b_ft / want - 1.0).abs() < 0.05, "{b_ft} vs {want}");
    assert_eq!(b_eta, 0.0, "a linear law dissipates nothing");
}

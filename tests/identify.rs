//! Identification recovers the interface from synthetic measured waves (docs/model.md §12).

use sweetspot::analysis::identify::{fit, FitOptions, IncidentModel, TRIM_LEVEL};
use sweetspot::analysis::synth::{synth, SynthSpec};
use sweetspot::engine::CpuEngine;
use sweetspot::model::{Law, Pulse};
use sweetspot::sample::Axis;

/// The experiment: a rectangular incident pulse of 15 T* in a record of 20 T*, 2000 samples
/// (step 0.01 T*), 2% noise (relative to the incident peak) on both waves.
///
/// Why this pulse: while loading, f_t = -(2A/(1+lambda)) (1 - e^(-a tau)) with
/// a = kappa (1+lambda) (docs/model.md §3 with f_i = -A constant), so the reflected wave shows both
/// the rate a and the limit 2A/(1+lambda), and kappa and lambda separate. The sharp front
/// resolves the rise time 1/a >= 1/15 T* with at least 6 samples at kappa = 10; the plateau
/// lasts a D >= 1.5 rise times at kappa = 0.1, so the limit is approached there too. (With
/// the exponential pulse of the rigid hammer the wave carrying lambda at small kappa decays
/// into the noise, and the noise on the incident wave that drives the model biases lambda up:
/// an errors-in-variables effect of order sigma^2 N/sum f_i^2.)
fn record(kappa: f64, lambda: f64, seed: u64) -> sweetspot::analysis::record::Record {
    let (_, noisy) = synth(&SynthSpec {
        law: Law {
            kappa,
            lambda,
            gamma: f64::INFINITY,
        },
        pulse: Pulse::Rect { duration: 15.0 },
        samples: 2000,
        duration: 20.0,
        pre: 1.0,
        noise: 0.02,
        seed,
    });
    let (mut u, _, _) = noisy.uniform();
    let t0 = u.t[0];
    u.t.iter_mut().for_each(|t| *t -= t0);
    u
}

fn options() -> FitOptions {
    FitOptions {
        // A 512 x 512 brute force (the CLI's default is 1024 x 1024): the basin is the same.
        kappa: Axis::new(1e-2, 1e2, 512, true),
        lambda: Axis::new(0.0, 1.5, 512, false),
        gamma: f64::INFINITY,
        fit_gamma: false,
        align: 0.0,
        align_steps: 17,
        coarse: 96,
        trim: TRIM_LEVEL,
        incident: IncidentModel::Measured,
    }
}

#[test]
fn recovers_kappa_and_lambda_within_3_percent_under_2_percent_noise() {
    // Tolerances: kappa within 3%; lambda within 3% where lambda > 0. At lambda = 0 a relative
    // error means nothing; the model depends on lambda only through 1 + lambda (a = kappa
    // (1+lambda), g = 2 f_i/(1+lambda), docs/model.md §3), so an error d lambda disturbs the waves
    // as much at lambda = 0 as at lambda = 0.5, and the absolute demand made at the top of the
    // tested range, 3% of 0.5 = 0.015, is the consistent one there.
    let h = 20.0 / 1999.0;
    for (i, &kappa) in [0.1, 0.5, 2.0, 10.0].iter().enumerate() {
        for (j, &lambda) in [0.0, 0.2, 0.5].iter().enumerate() {
            let rec = record(kappa, lambda, 100 + (3 * i + j) as u64);
            let f = fit(&CpuEngine, &rec, h, &options()).unwrap();
            let what = format!(
                "kappa {kappa} lambda {lambda}: {:?} {:?}",
                f.kappa, f.lambda
            );
            assert!((f.kappa.value / kappa - 1.0).abs() < 0.03, "{what}");
            let tol = if lambda > 0.0 { 0.03 * lambda } else { 0.015 };
            assert!((f.lambda.value - lambda).abs() < tol, "{what}");
            // The residual is the noise: model driven by the noisy incident against the noisy
            // reflected wave, so between sigma and sigma sqrt(1 + 1) (peak = sqrt(0.5/15)).
            let sigma = 0.02 * (0.5f64 / 15.0).sqrt();
            assert!(
                f.residual > 0.95 * sigma && f.residual < 1.5 * sigma,
                "{what}: {} (sigma {sigma})",
                f.residual
            );
        }
    }
}

#[test]
fn noise_free_waves_give_the_interface_to_high_accuracy() {
    // No noise: the model is exact for the piecewise-linear incident wave of the samples
    // (analysis::synth), so the least-squares optimum is the truth itself.
    let h = 20.0 / 1999.0;
    for (kappa, lambda, gamma) in [
        (0.3, 0.4, f64::INFINITY),
        (4.0, 0.1, f64::INFINITY),
        (1.5, 0.25, 3.0),
    ] {
        let (_, rec) = synth(&SynthSpec {
            law: Law {
                kappa,
                lambda,
                gamma,
            },
            pulse: Pulse::HalfSine { duration: 6.0 },
            samples: 2000,
            duration: 20.0,
            pre: 1.0,
            noise: 0.0,
            seed: 0,
        });
        let (mut u, _, _) = rec.uniform();
        let t0 = u.t[0];
        u.t.iter_mut().for_each(|t| *t -= t0);
        let mut o = options();
        o.fit_gamma = gamma.is_finite();
        let f = fit(&CpuEngine, &u, h, &o).unwrap();
        assert!(
            (f.kappa.value / kappa - 1.0).abs() < 1e-4,
            "{kappa} {lambda}: {:?}",
            f.kappa
        );
        assert!(
            (f.lambda.value - lambda).abs() < 1e-4,
            "{kappa} {lambda}: {:?}",
            f.lambda
        );
        if gamma.is_finite() {
            assert!((f.gamma.value / gamma - 1.0).abs() < 1e-3, "{:?}", f.gamma);
        }
        assert!(f.residual < 1e-6);
    }
}

#[test]
fn intervals_are_calibrated_when_only_the_reflected_wave_is_noisy() {
    // With noise on the reflected wave alone (the output-error model the Gauss-Newton
    // covariance assumes: white residuals of variance s^2) the 95% intervals must cover the
    // truth at 4 standard deviations; a wrong curvature or residual variance fails this.
    // (Noise on the incident wave also drives the model; the intervals do not account for it
    // and come out narrower than the scatter.)
    use sweetspot::analysis::synth::SplitMix64;
    let h = 20.0 / 1999.0;
    for (seed, &(kappa, lambda)) in [(0.2, 0.3), (1.0, 0.1), (5.0, 0.4)].iter().enumerate() {
        let (mut rec, _) = synth(&SynthSpec {
            law: Law {
                kappa,
                lambda,
                gamma: f64::INFINITY,
            },
            pulse: Pulse::Rect { duration: 15.0 },
            samples: 2000,
            duration: 20.0,
            pre: 1.0,
            noise: 0.0,
            seed: 0,
        });
        let sigma = 0.02 * rec.incident_peak();
        let mut g = SplitMix64(500 + seed as u64);
        for v in &mut rec.fr {
            *v += sigma * g.normal_pair().0;
        }
        let t0 = rec.t[0];
        rec.t.iter_mut().for_each(|t| *t -= t0);
        let f = fit(&CpuEngine, &rec, h, &options()).unwrap();
        let sd_k = (f.kappa.ci[1] / f.kappa.value).ln() / 1.96;
        let sd_l = (f.lambda.ci[1] - f.lambda.value) / 1.96;
        let what = format!(
            "kappa {kappa} lambda {lambda}: {:?} {:?}",
            f.kappa, f.lambda
        );
        assert!((f.kappa.value / kappa).ln().abs() < 4.0 * sd_k, "{what}");
        assert!((f.lambda.value - lambda).abs() < 4.0 * sd_l, "{what}");
        // The residual estimates sigma (N ~ 1700: within 10%).
        assert!(
            (f.residual / sigma - 1.0).abs() < 0.1,
            "{what}: {}",
            f.residual
        );
    }
}

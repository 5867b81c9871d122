//! Identification with noise on both waves (docs/model.md §12): over 30 noise seeds at 2%
//! noise on the incident and on the reflected wave, across kappa 0.3..10 and lambda
//! 0.02..0.5, the fit's mean error is under 2% and its 95% intervals hold the truth in at
//! least 90% of the seeds, with the parametric bootstrap of the fit (`--incident bootstrap`,
//! the default). For the rigid hammer's wave (a front, then a decay that straight pieces only
//! approximate) the intervals hold the truth as often, and the mean error is under 2% where the
//! seeds can resolve that (its short decay says little of a small lambda).
//! Tables: `-- --nocapture`.

use rayon::prelude::*;
use sweetspot::analysis::identify::{fit, FitOptions, IncidentModel, TRIM_LEVEL};
use sweetspot::analysis::synth::{synth, SynthSpec};
use sweetspot::engine::CpuEngine;
use sweetspot::model::{Law, Pulse};
use sweetspot::sample::Axis;

const SEEDS: u64 = 30;
const SAMPLES: usize = 2000;
const DURATION: f64 = 20.0;

/// A rectangular pulse of 15 T* in a record of 20 T* (step 0.01 T*), 2% noise on both waves
/// (the experiment of tests/identify.rs: the front resolves the loading rate, the plateau
/// shows the locked limit 2/(1+lambda)).
fn record(
    pulse: &Pulse,
    kappa: f64,
    lambda: f64,
    seed: u64,
) -> sweetspot::analysis::record::Record {
    let (_, noisy) = synth(&SynthSpec {
        law: Law {
            kappa,
            lambda,
            gamma: f64::INFINITY,
        },
        pulse: pulse.clone(),
        samples: SAMPLES,
        duration: DURATION,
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
        // A coarse brute force: it only has to find the basin.
        kappa: Axis::new(1e-2, 1e2, 128, true),
        lambda: Axis::new(0.0, 1.5, 128, false),
        gamma: f64::INFINITY,
        fit_gamma: false,
        align: 0.0,
        align_steps: 17,
        coarse: 96,
        trim: TRIM_LEVEL,
        incident: IncidentModel::Bootstrap,
    }
}

/// One row of the table: mean and RMS relative errors, coverage counts.
#[derive(Debug)]
struct Row {
    kappa: f64,
    lambda: f64,
    mean_k: f64,
    mean_l: f64,
    rms_k: f64,
    rms_l: f64,
    cover_k: usize,
    cover_l: usize,
}

fn row(pulse: &Pulse, kappa: f64, lambda: f64, first_seed: u64) -> Row {
    let h = DURATION / (SAMPLES - 1) as f64;
    let fits: Vec<_> = (0..SEEDS)
        .into_par_iter()
        .map(|s| {
            let rec = record(pulse, kappa, lambda, first_seed + s);
            fit(&CpuEngine, &rec, h, &options()).unwrap()
        })
        .collect();
    let n = fits.len() as f64;
    let ek: Vec<f64> = fits.iter().map(|f| f.kappa.value / kappa - 1.0).collect();
    let el: Vec<f64> = fits.iter().map(|f| f.lambda.value / lambda - 1.0).collect();
    let inside = |ci: [f64; 2], v: f64| ci[0] <= v && v <= ci[1];
    Row {
        kappa,
        lambda,
        mean_k: ek.iter().sum::<f64>() / n,
        mean_l: el.iter().sum::<f64>() / n,
        rms_k: (ek.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        rms_l: (el.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        cover_k: fits.iter().filter(|f| inside(f.kappa.ci, kappa)).count(),
        cover_l: fits.iter().filter(|f| inside(f.lambda.ci, lambda)).count(),
    }
}

/// How far the mean error may lie from zero: under a bound, or under the bound where the seeds
/// resolve it, i.e. below the larger of the bound and three standard errors of the mean over
/// the seeds, `3 rms/sqrt(30)`.
#[derive(Clone, Copy)]
enum Bias {
    Under(f64),
    UnderWhereResolved(f64),
}

/// The table over kappa and lambda for `pulse`, printed, and the requirement checked: the
/// mean errors within `bias`, the 95% intervals holding the truth in 90% of the seeds.
fn requirement(pulse: &Pulse, kappas: &[f64], lambdas: &[f64], bias: Bias) {
    let mut rows = Vec::new();
    for (i, &kappa) in kappas.iter().enumerate() {
        for (j, &lambda) in lambdas.iter().enumerate() {
            rows.push(row(pulse, kappa, lambda, 1000 * (3 * i + j + 1) as u64));
        }
    }
    println!("{}:", pulse.spec());
    println!("| kappa | lambda | mean error kappa | mean error lambda | RMS error kappa | RMS error lambda | kappa_ci holds | lambda_ci holds |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:+.2}% | {:+.2}% | {:.2}% | {:.2}% | {}/{SEEDS} | {}/{SEEDS} |",
            r.kappa,
            r.lambda,
            100.0 * r.mean_k,
            100.0 * r.mean_l,
            100.0 * r.rms_k,
            100.0 * r.rms_l,
            r.cover_k,
            r.cover_l
        );
    }
    for r in &rows {
        let bound = |rms: f64| match bias {
            Bias::Under(b) => b,
            Bias::UnderWhereResolved(b) => b.max(3.0 * rms / (SEEDS as f64).sqrt()),
        };
        assert!(
            r.mean_k.abs() < bound(r.rms_k) && r.mean_l.abs() < bound(r.rms_l),
            "{r:?}"
        );
        let need = (0.9 * SEEDS as f64).ceil() as usize;
        assert!(r.cover_k >= need && r.cover_l >= need, "{r:?}");
    }
}

#[test]
fn noise_on_both_waves_leaves_no_bias_and_intervals_cover_the_truth() {
    requirement(
        &Pulse::Rect { duration: 15.0 },
        &[0.3, 1.0, 3.0, 10.0],
        &[0.02, 0.1, 0.5],
        Bias::Under(0.02),
    );
}

#[test]
fn the_rigid_hammer_s_wave_shows_no_bias_and_its_intervals_cover_the_truth() {
    // Its short decay says less of lambda than a plateau does: at lambda = 0.02 a single fit
    // errs by 15-60% (RMS), so a mean over 30 seeds resolves a bias only to some 3-10%.
    requirement(
        &Pulse::Exp,
        &[0.3, 1.0, 3.0, 10.0],
        &[0.02, 0.1, 0.5],
        Bias::UnderWhereResolved(0.02),
    );
}

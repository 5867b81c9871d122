//! Identification benchmark (docs/model.md §12): one full fit (brute force over 1024 x 1024 candidates
//! on the CPU engine + refinement) from a 2000-sample synthetic record with 2% noise.
//! Run: cargo bench --bench identify. Prints the best of 3 after a warm-up, per record.

use std::time::Instant;

use sweetspot::analysis::identify::{
    fit, FitOptions, IncidentModel, ALIGN_STEPS, COARSE_SAMPLES, TRIM_LEVEL,
};
use sweetspot::analysis::synth::{synth, SynthSpec};
use sweetspot::engine::CpuEngine;
use sweetspot::model::{Law, Pulse};
use sweetspot::sample::Axis;

fn main() {
    let opts = FitOptions {
        kappa: Axis::new(1e-2, 1e2, 1024, true),
        lambda: Axis::new(0.0, 1.5, 1024, false),
        gamma: f64::INFINITY,
        fit_gamma: false,
        align: 0.0,
        align_steps: ALIGN_STEPS,
        coarse: COARSE_SAMPLES,
        trim: TRIM_LEVEL,
        incident: IncidentModel::Joint,
    };
    for (name, pulse, duration) in [
        ("exp, 10 T*", Pulse::Exp, 10.0),
        ("rect:15, 20 T*", Pulse::Rect { duration: 15.0 }, 20.0),
    ] {
        let (_, rec) = synth(&SynthSpec {
            law: Law {
                kappa: 2.0,
                lambda: 0.3,
                gamma: f64::INFINITY,
            },
            pulse,
            samples: 2000,
            duration,
            pre: 0.05 * duration,
            noise: 0.02,
            seed: 1,
        });
        let (mut u, h, _) = rec.uniform();
        let t0 = u.t[0];
        u.t.iter_mut().for_each(|t| *t -= t0);
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for rep in 0..4 {
            let t = Instant::now();
            let f = fit(&CpuEngine, &u, h, &opts).unwrap();
            let s = t.elapsed().as_secs_f64();
            if rep > 0 && s < best.0 {
                best = (s, f.brute.seconds, f.refine_seconds);
            }
        }
        println!(
            "identify {name}: 2000 samples, {} candidates: best {:.3} s (brute force {:.3} s, refinement {:.3} s), {} threads",
            opts.kappa.n * opts.lambda.n,
            best.0,
            best.1,
            best.2,
            rayon::current_num_threads()
        );
    }
}

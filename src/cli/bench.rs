//! `sweetspot bench`: each engine kernel on fixed sizes, after a warm-up.

use std::time::Instant;

use clap::Args;
use serde_json::json;

use crate::engine::{Batch, CpuEngine, Engine, Quantity};
use crate::sample::Axis;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Side of the square closed-form grid.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(16..=65536))]
    pub side: u32,
    /// Timed repetitions (the best is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
    /// Samples of the Monte Carlo row (closed form at one WOB, four uncertain inputs).
    #[arg(long, value_parser = super::args::count, default_value = "1e7")]
    pub mc_samples: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Best wall time of `repeat` runs of `f` after one warm-up run.
pub fn best_of(repeat: u32, mut f: impl FnMut() -> crate::Result<()>) -> crate::Result<f64> {
    f()?;
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

pub fn run(args: BenchArgs) -> crate::Result<()> {
    let n = args.side as usize;
    let batch = Batch::grid(
        Axis::new(1e-2, 1e2, n, true),
        Axis::new(0.0, 1.0, n, false),
        Quantity::Eta,
    );
    let engines: Vec<Box<dyn Engine>> = vec![Box::new(CpuEngine)];
    let mut results = Vec::new();
    for e in &engines {
        let s = best_of(args.repeat, || {
            std::hint::black_box(e.evaluate(&batch)?);
            Ok(())
        })?;
        results.push(json!({
            "kernel": "closed_form",
            "backend": e.backend(),
            "device": e.describe(),
            "n": batch.len(),
            "seconds": s,
            "cases_per_s": batch.len() as f64 / s,
        }));
    }
    // Monte Carlo: generation (Philox, inversion), closed form and reduction, all included.
    let job = mc_bench_job(args.mc_samples);
    for e in &engines {
        let s = best_of(args.repeat, || {
            std::hint::black_box(e.monte_carlo(&job, 0..job.blocks())?);
            Ok(())
        })?;
        results.push(json!({
            "kernel": "mc",
            "backend": e.backend(),
            "device": e.describe(),
            "n": job.n,
            "seconds": s,
            "samples_per_s": job.n as f64 / s,
        }));
    }
    if args.json {
        println!("{}", json!({ "results": results }));
    } else {
        for r in &results {
            println!(
                "{:<14} {:<5} n = {:>10}  {:>9.4} s  {:>8.1} M /s        ({})",
                r["kernel"].as_str().unwrap_or(""),
                r["backend"].as_str().unwrap_or(""),
                r["n"],
                r["seconds"].as_f64().unwrap_or(0.0),
                r["cases_per_s"]
                    .as_f64()
                    .or(r["samples_per_s"].as_f64())
                    .unwrap_or(0.0)
                    / 1e6,
                r["device"].as_str().unwrap_or("")
            );
        }
    }
    Ok(())
}

/// The benchmark's Monte Carlo: a DTH hammer in granite with four uncertain inputs (normal,
/// normal, triangular, lognormal), as in examples/dth_granite.toml.
pub fn mc_bench_job(n: u64) -> crate::engine::McJob {
    const CONFIG: &str = r#"
[hammer]
mass = 12.0
impact_velocity = { dist = "normal", mean = 9.0, std = 0.3 }
frequency = 25.0
[bit]
modulus = 210e9
density = 7850.0
area = 4.5e-3
[rock]
modulus = { dist = "normal", mean = 60e9, std = 6e9 }
density = { dist = "triangular", lo = 2600.0, mode = 2650.0, hi = 2700.0 }
area = 7.5e-2
specific_energy = { dist = "lognormal", median = 2.5e8, sigma = 0.25 }
hole_area = 1.04e-2
[interface]
law = "power"
stiffness_ref = 4e9
wob_ref = 8e3
exponent = 0.7
"#;
    let c =
        crate::config::Config::parse("bench", CONFIG).expect("the benchmark configuration parses");
    crate::engine::McJob::new(c.space(), 8e3, 1, n)
}

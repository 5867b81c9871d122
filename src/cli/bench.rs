//! `sweetspot bench`: each engine kernel on fixed sizes, after a warm-up.

use std::time::Instant;

use clap::Args;
use serde_json::json;

use crate::engine::{Batch, CpuEngine, Engine, Model, Quantity, SolverChoice};
use crate::model::{Pulse, Steps};
use crate::sample::Axis;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Side of the square closed-form grid.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(16..=65536))]
    pub side: u32,
    /// Side of the square grid of the time-stepped rows.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(2..=65536))]
    pub transient_side: u32,
    /// Steps per case of the time-stepped rows (uniform over the pulse).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub transient_steps: u32,
    /// Timed repetitions (the best is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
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
    // The time-stepped solver: the rigid hammer with gamma = inf (the row compared with
    // benches/python), then a finite gamma and a general pulse.
    let m = args.transient_side as usize;
    let steps = args.transient_steps as usize;
    let rows: [(&str, Pulse, f64); 3] = [
        ("transient", Pulse::Exp, f64::INFINITY),
        ("transient_gamma3", Pulse::Exp, 3.0),
        (
            "transient_halfsine",
            Pulse::HalfSine { duration: 2.0 },
            f64::INFINITY,
        ),
    ];
    for (name, pulse, gamma) in rows {
        let model = Model {
            pulse,
            gamma,
            solver: SolverChoice::Transient,
            steps: Steps::Fixed(steps),
            ..Model::default()
        };
        let batch = Batch::grid(
            Axis::new(1e-2, 1e2, m, true),
            Axis::new(0.0, 1.0, m, false),
            Quantity::Eta,
        )
        .with_model(model);
        let engine = CpuEngine;
        let s = best_of(args.repeat, || {
            std::hint::black_box(engine.evaluate(&batch)?);
            Ok(())
        })?;
        let case_steps = (batch.len() * steps) as f64;
        results.push(json!({
            "kernel": name,
            "backend": engine.backend(),
            "device": engine.describe(),
            "n": batch.len(),
            "steps": steps,
            "seconds": s,
            "cases_per_s": batch.len() as f64 / s,
            "case_steps_per_s": case_steps / s,
        }));
    }
    if args.json {
        println!("{}", json!({ "results": results }));
    } else {
        for r in &results {
            if let Some(cs) = r["case_steps_per_s"].as_f64() {
                println!(
                    "{:<18} {:<5} n = {:>10}  {:>9.4} s  {:>8.3e} case-steps/s   ({})",
                    r["kernel"].as_str().unwrap_or(""),
                    r["backend"].as_str().unwrap_or(""),
                    r["n"],
                    r["seconds"].as_f64().unwrap_or(0.0),
                    cs,
                    r["device"].as_str().unwrap_or("")
                );
                continue;
            }
            println!(
                "{:<14} {:<5} n = {:>10}  {:>9.4} s  {:>8.1} M cases/s   ({})",
                r["kernel"].as_str().unwrap_or(""),
                r["backend"].as_str().unwrap_or(""),
                r["n"],
                r["seconds"].as_f64().unwrap_or(0.0),
                r["cases_per_s"].as_f64().unwrap_or(0.0) / 1e6,
                r["device"].as_str().unwrap_or("")
            );
        }
    }
    Ok(())
}

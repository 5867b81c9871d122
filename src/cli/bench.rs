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
    if args.json {
        println!("{}", json!({ "results": results }));
    } else {
        for r in &results {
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

//! `sweetspot wob`: ROP against weight on bit for a drilling configuration, the sweet spot by
//! an optimiser, and (`--mc N`) P10/P50/P90 bands and the distribution of the sweet spot.

use std::path::PathBuf;

use clap::Args;

use super::args::count;
use crate::analysis::report;
use crate::analysis::sweetspot::{Bound, SPOT_PERCENTILES, WINDOWS};
use crate::config::Config;
use crate::engine::sobol::{SobolJob, Vectors};
use crate::engine::{self, Backend};
use crate::figures::wob::wob_scene;
use crate::model::{Objective, WobPoint};
use crate::render::{export, output};

#[derive(Debug, Args)]
pub struct WobArgs {
    /// Drilling configuration (TOML, docs/config.md) with a [wob] range.
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// Plot of ROP against WOB with the sweet spot marked (PNG or SVG).
    #[arg(short = 'o', long = "output", value_name = "FILE.png|FILE.svg")]
    pub output: Option<PathBuf>,
    /// Monte Carlo over the uncertain inputs: P10/P50/P90 bands and the sweet-spot distribution.
    #[arg(long, value_parser = count, value_name = "N")]
    pub mc: Option<u64>,
    /// Engine of --mc: auto takes a GPU when there is one, else the CPU (the closed form with
    /// a power law on the GPU; anything else on the CPU).
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Use the adapter whose name contains this (case-insensitive; see `sweetspot adapters`).
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// Seed of the counter-based generator (with --mc).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// What counts as useful energy (docs/model.md §6): eta (fragmentation + radiation, the
    /// paper's) or eta_frag (the interface's loop alone); the ROP and its sweet spot come from
    /// it. Default: the configuration's `objective`, else eta.
    #[arg(long, value_enum, value_name = "OBJECTIVE")]
    pub objective: Option<Objective>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: WobArgs) -> crate::Result<()> {
    let config = Config::load("--config", &args.config)?;
    report::wob_axis(&config)?;
    if let Some(o) = &args.output {
        output::check_output("--output", o, &export::FIGURE_EXTS)?;
    }
    let mut run = report::wob_nominal(&config, args.objective)?;
    run.seed = args.seed;
    if !run.interior {
        errln!(
            "warning: ROP is largest at the end of wob.range ({} N): no interior sweet spot in this range",
            run.spot.wob
        );
    }
    if let Some(n) = args.mc {
        if run.nothing_uncertain {
            errln!("warning: --mc: the configuration has no distributions; the bands are the nominal curve");
        }
        // Each sample's curve and sweet spot: the kernel mc_sobol (shaders/mc_sobol.wgsl, CPU
        // twin engine::cpu::mc_sobol) with the curve's WOBs.
        let probe = SobolJob {
            space: config.space(),
            wob: f64::NAN,
            at_spot: true,
            range: Some(run.axis),
            seed: args.seed,
            objective: run.objective,
            vectors: Vectors::A,
            curve: run.axis.values(),
        };
        let engine: Box<dyn engine::Engine> = match probe.gpu_unsupported() {
            Some(why) => {
                if args.backend == Backend::Gpu {
                    errln!("note: {why}: --mc runs on the CPU engine");
                }
                Box::new(engine::CpuEngine)
            }
            None => engine::select::select_for(
                args.backend,
                args.adapter.as_deref(),
                Some(n.saturating_mul(probe.evaluations_per_vector() + probe.curve.len() as u64)),
                !args.json,
            )?,
        };
        let t0 = std::time::Instant::now();
        report::wob_mc(&*engine, &config, &mut run, n, args.seed)?;
        if engine.backend() != Backend::Cpu {
            // The device it ran on (a CPU run says nothing, as before the GPU kernel).
            errln!(
                "wob --mc: {n} samples in {:.3} s on {}",
                t0.elapsed().as_secs_f64(),
                engine.describe()
            );
        }
        if let Some(spots) = run
            .mc
            .as_ref()
            .map(|m| &m.spots)
            .filter(|s| s.censored_low + s.censored_high > 0)
        {
            errln!(
                "warning: --mc: the sweet spot of {} of {n} samples lies at the low end of wob.range and of {} at the high end (their optimum is beyond the range: censored, counted apart; percentiles that use them are bounds)",
                spots.censored_low,
                spots.censored_high
            );
        }
    }
    let (rows, spot, objective) = (&run.rows, &run.spot, run.objective);
    let mc = run.mc.as_ref();
    if let Some(o) = &args.output {
        let scene = wob_scene(
            &config.file,
            &run.axis,
            rows,
            (spot, run.interior),
            &run.windows,
            mc.map(|m| (&m.bands, &m.spots)),
        );
        export::write_scene(o, &scene)?;
    }
    if args.json {
        outln!("{}", run.json());
        return Ok(());
    }
    let name = objective.name();
    if objective != Objective::Eta {
        outln!("objective: {name} (energy and ROP from it; docs/model.md §6)");
    }
    outln!(
        "{:>12}{:>14}{:>12}{:>10}{:>10}{:>12}{:>11}",
        "wob (N)",
        "K (N/m)",
        "kappa",
        "lambda",
        name,
        "energy (J)",
        "rop (m/h)"
    );
    let useful = |p: &WobPoint| objective.pick(p.eta, p.eta_frag);
    for p in rows {
        outln!(
            "{:>12.1}{:>14.4e}{:>12}{:>10}{:>10.5}{:>12}{:>11}",
            p.wob,
            p.stiffness,
            cell(p.kappa, 5),
            cell(p.lambda, 5),
            useful(p),
            cell(p.energy, 3),
            cell(p.rop, 4)
        );
    }
    let s = spot;
    outln!(
        "sweet spot: wob = {:.1} N, rop = {:.4} m/h, {name} = {:.6}, kappa = {:.6}{}",
        s.wob,
        s.rop,
        useful(s),
        s.kappa,
        if run.interior {
            ""
        } else {
            " (end of the range)"
        }
    );
    for ((frac, _), w) in WINDOWS.iter().zip(&run.windows) {
        let ends = match (w.at_low, w.at_high) {
            (false, false) => "",
            (true, false) => " (reaches the low end of wob.range: its edge is there or below)",
            (false, true) => " (reaches the high end of wob.range: its edge is there or above)",
            (true, true) => " (the whole of wob.range: its edges are beyond it)",
        };
        outln!(
            "rop within {}% of its maximum: wob {:.1} N to {:.1} N{ends}",
            frac * 100.0,
            w.lo,
            w.hi
        );
    }
    if let Some(m) = mc {
        let (n, spots) = (m.n, &m.spots);
        let q = SPOT_PERCENTILES.map(|(p, _)| spots.quantile(p));
        let says = |(v, b): (f64, Bound)| match b {
            Bound::Exact => format!("{v:.1} N"),
            Bound::Upper => format!("<= {v:.1} N"),
            Bound::Lower => format!(">= {v:.1} N"),
            Bound::None => format!("{v:.1} N (unbounded)"),
        };
        outln!(
            "sweet-spot wob over {n} samples: P10 {}, P50 {}, P90 {}",
            says(q[0]),
            says(q[1]),
            says(q[2])
        );
        if spots.censored_low + spots.censored_high > 0 {
            outln!(
                "censored: {} samples at the low end, {} at the high end of wob.range (optimum beyond the range); {} interior",
                spots.censored_low,
                spots.censored_high,
                spots.interior().len()
            );
        }
    }
    if let Some(o) = &args.output {
        outln!(
            "wrote {} (ROP against WOB, sweet spot marked{})",
            o.display(),
            if mc.is_some() {
                ", P10-P90 band and P50; below: the sweet-spot WOB histogram"
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// A table cell: `prec` decimals where that is short, else the exponent form.
fn cell(v: f64, prec: usize) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.prec$}")
    } else {
        format!("{v:.3e}")
    }
}

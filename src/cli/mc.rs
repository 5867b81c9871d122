//! `sweetspot mc`: Monte Carlo over the uncertain inputs of a configuration at one WOB or
//! (`--at sweet-spot`) at each sample's sweet spot, or (`--sobol`) the Sobol sensitivity
//! indices of every output.

use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value as Json};

use super::args::{count, positive, shard, Shard};
use crate::config::Config;
use crate::engine::mc::{mc_quantities, McJob, McShard, McSummary};
use crate::engine::sobol::{SobolJob, Vectors};
use crate::engine::{self, Backend};
use crate::figures::mc::histogram_scene;
use crate::model::Objective;
use crate::render::{export, output};
use crate::InputError;

#[derive(Debug, Args)]
pub struct McArgs {
    /// Drilling configuration (TOML, docs/config.md); numeric inputs may be distributions.
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// Number of samples (`1e9` accepted); with --sobol, the base sample count.
    #[arg(short = 'n', long = "samples", value_parser = count, default_value = "1000000")]
    pub n: u64,
    /// Seed of the counter-based generator: sample i depends only on (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Weight on bit, N (default: interface.wob_ref).
    #[arg(long, value_parser = positive)]
    pub wob: Option<f64>,
    /// Engine: auto takes a GPU when there is one, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Use the adapter whose name contains this (case-insensitive; see `sweetspot adapters`).
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// FILE.png or FILE.svg: histograms of eta and ROP (with --sobol: the indices as bars, one
    /// chart per output);
    /// FILE.json: the mergeable summary (for `sweetspot merge`).
    #[arg(
        short = 'o',
        long = "output",
        value_name = "FILE.png|FILE.svg|FILE.json"
    )]
    pub output: Option<PathBuf>,
    /// Run only shard I of N (1-based) of the samples; -o FILE.json keeps its summary.
    #[arg(long, value_parser = shard, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// First-order and total Sobol indices (Saltelli sampling, Jansen estimators) of eta, the
    /// energy per blow, the ROP and, with a [wob] range, the sweet-spot WOB.
    #[arg(long, conflicts_with = "shard")]
    pub sobol: bool,
    /// What counts as useful energy (docs/model.md §6): eta (fragmentation + radiation, the
    /// paper's) or eta_frag (the interface's loop alone); the statistics, energy and ROP are of
    /// it. Default: the configuration's `objective`, else eta.
    #[arg(long, value_enum, value_name = "OBJECTIVE")]
    pub objective: Option<Objective>,
    /// Bootstrap resamples for the Sobol confidence intervals (95%).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(10..=10000))]
    pub bootstrap: u32,
    /// Where each sample is evaluated: at one WOB (--wob, default interface.wob_ref) or at
    /// its own sweet spot over the configuration's wob.range (docs/model.md §10, §11).
    #[arg(long, value_enum, default_value = "wob", value_name = "WHERE")]
    pub at: At,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Where `mc` evaluates each sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum At {
    /// At one fixed WOB.
    Wob,
    /// At the sample's own sweet spot (the WOB of its largest ROP) over wob.range.
    SweetSpot,
}

pub fn run(args: McArgs) -> crate::Result<()> {
    let config = Config::load("--config", &args.config)?;
    let at_spot = match args.at {
        At::Wob => None,
        At::SweetSpot => {
            if let Some(w) = args.wob {
                return Err(InputError::new(
                    "--wob",
                    w,
                    "excludes --at sweet-spot (each sample runs at its own sweet spot)",
                )
                .into());
            }
            if let Some(s) = &args.shard {
                return Err(InputError::new(
                    "--shard",
                    format!("{}/{}", s.index, s.count),
                    "--at sweet-spot runs whole (its sweet-spot percentiles are exact, not mergeable)",
                )
                .into());
            }
            Some(crate::analysis::report::sweet_range(&config, "--at")?)
        }
    };
    let wob = match at_spot {
        Some(_) => f64::NAN,
        None => crate::analysis::report::mc_wob(&config, args.wob)?,
    };
    if let Some(o) = &args.output {
        let exts: &[&str] = if args.sobol {
            &["png", "svg"]
        } else {
            &["png", "svg", "json"]
        };
        output::check_output("--output", o, exts)?;
        if at_spot.is_some()
            && !args.sobol
            && o.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            return Err(InputError::new(
                "--output",
                o.display(),
                "--at sweet-spot writes figures only (FILE.png or FILE.svg); its JSON is --json",
            )
            .into());
        }
        if args.shard.is_some()
            && !o
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            return Err(InputError::new(
                "--output",
                o.display(),
                "a shard writes its mergeable summary: give FILE.json",
            )
            .into());
        }
    }
    let space = config.space();
    let objective = config.objective_or(args.objective);
    let range = config.wob_range.as_ref().map(|r| r.value);
    if args.sobol && space.uncertain.is_empty() {
        // Refused before an engine is opened (report::sobol says the same).
        return Err(InputError::new(
            "--sobol",
            &config.file,
            "the configuration has no distributions: nothing is uncertain",
        )
        .into());
    }
    if args.sobol || at_spot.is_some() {
        // The Saltelli design and the per-sample sweet-spot search: the kernel mc_sobol
        // (shaders/mc_sobol.wgsl, CPU twin engine::cpu::mc_sobol).
        let job = SobolJob {
            space: space.clone(),
            wob,
            at_spot: at_spot.is_some(),
            range: if args.sobol { range } else { at_spot },
            seed: args.seed,
            objective,
            vectors: if args.sobol {
                Vectors::Saltelli
            } else {
                Vectors::A
            },
            curve: Vec::new(),
        };
        let what = if args.sobol {
            "--sobol"
        } else {
            "--at sweet-spot"
        };
        let engine: Box<dyn engine::Engine> = match job.gpu_unsupported() {
            Some(why) => {
                if args.backend != Backend::Cpu {
                    errln!("note: {why}: {what} runs on the CPU engine");
                }
                Box::new(engine::CpuEngine)
            }
            None => {
                let vectors = args.n.saturating_mul(job.per_sample() as u64);
                engine::select::select_for(
                    args.backend,
                    args.adapter.as_deref(),
                    Some(vectors.saturating_mul(job.evaluations_per_vector())),
                    !args.json,
                )?
            }
        };
        if !args.sobol {
            if let Some(axis) = at_spot {
                return run_at_sweet_spot(&args, &config, space, axis, objective, &*engine);
            }
        }
        let sobol = super::sobol::SobolArgs {
            n: args.n,
            seed: args.seed,
            bootstrap: args.bootstrap,
            output: &args.output,
            json: args.json,
        };
        return super::sobol::run(
            &sobol,
            &config,
            space,
            wob,
            at_spot.is_some(),
            range,
            objective,
            &*engine,
        );
    }
    let job = McJob::with_objective(space, wob, args.seed, args.n, objective);
    let shard = args.shard.unwrap_or(Shard { index: 1, count: 1 });
    let blocks = job.shard_blocks(shard.index - 1, shard.count);
    // auto: a real GPU (shaders/monte_carlo.wgsl) unless the job is small enough for the CPU
    // to finish before a device opens, or there is none; gpu: any adapter, lavapipe included.
    let samples = (blocks.end - blocks.start) * engine::mc::MC_BLOCK;
    let engine: Box<dyn engine::Engine> = match &job.space.physics {
        // The GPU kernel (shaders/monte_carlo.wgsl) is the closed form: the solvers run here.
        Some(ph) => {
            if args.backend != Backend::Cpu {
                errln!(
                    "note: {} needs the time-stepped solver, which has no GPU Monte Carlo kernel: the samples run on the CPU engine",
                    ph.why_cpu()
                );
            }
            Box::new(engine::CpuEngine)
        }
        None => engine::select::select_for(
            args.backend,
            args.adapter.as_deref(),
            Some(samples),
            !args.json,
        )?,
    };
    let t0 = std::time::Instant::now();
    let summary = engine.monte_carlo(&job, blocks.clone())?;
    let secs = t0.elapsed().as_secs_f64();
    errln!(
        "mc: {} samples in {secs:.3} s ({:.1} M samples/s) on {}",
        summary.n + summary.nonfinite,
        (summary.n + summary.nonfinite) as f64 / secs / 1e6,
        engine.describe()
    );
    let meta = Meta {
        file: config.file.clone(),
        keys: job.space.uncertain_keys(),
        seed: args.seed,
        n: args.n,
        wob,
        objective,
        spots: None,
    };
    if let Some(o) = &args.output {
        if o.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            let part = McShard::new(
                &job,
                &config.file,
                &engine.describe(),
                [shard.index, shard.count],
                blocks,
                &summary,
            );
            output::write_json(o, &serde_json::to_value(&part).expect("plain data"))?;
        } else {
            write_histograms(o, &summary, &meta)?;
        }
    }
    if args.shard.is_some() && shard.count > 1 {
        // A part's statistics are not the run's: say so, and report the part.
        if args.json {
            outln!(
                "{}",
                json!({"shard": [shard.index, shard.count], "samples": summary.n + summary.nonfinite, "output": args.output})
            );
        } else {
            outln!(
                "shard {}/{}: {} samples; merge the parts with `sweetspot merge`",
                shard.index,
                shard.count,
                summary.n + summary.nonfinite
            );
        }
        return Ok(());
    }
    report(&meta, &summary, args.json, args.output.as_ref());
    Ok(())
}

pub use crate::analysis::report::McMeta as Meta;

/// `mc --at sweet-spot`: each sample at the WOB of its largest ROP over `axis` (the optimiser
/// of analysis::sweetspot), on `engine`; the statistics are those of a fixed-WOB run, and the
/// sweet-spot WOBs are kept whole for exact, censoring-aware percentiles.
fn run_at_sweet_spot(
    args: &McArgs,
    config: &Config,
    space: crate::sample::space::Space,
    axis: crate::sample::Axis,
    objective: Objective,
    engine: &dyn engine::Engine,
) -> crate::Result<()> {
    if space.uncertain.is_empty() {
        errln!("warning: --at sweet-spot: the configuration has no distributions; every sample is the nominal case");
    }
    let t0 = std::time::Instant::now();
    let (summary, spots) = crate::analysis::report::mc_at_sweet_spot(
        engine, &space, axis, args.n, args.seed, objective,
    )?;
    let (low, high) = (spots.censored_low, spots.censored_high);
    errln!(
        "mc: {} samples, each at its sweet spot, in {:.3} s on {}",
        args.n,
        t0.elapsed().as_secs_f64(),
        super::sobol::engine_words(engine)
    );
    if low + high > 0 {
        errln!(
            "warning: --at sweet-spot: the sweet spot of {low} of {} samples lies at the low end of wob.range and of {high} at the high end (censored: their outputs are at the range's end; percentiles of the sweet-spot WOB that use them are bounds)",
            args.n
        );
    }
    let meta = Meta {
        file: config.file.clone(),
        keys: space.uncertain_keys(),
        seed: args.seed,
        n: args.n,
        wob: f64::NAN,
        objective,
        spots: Some(spots),
    };
    if let Some(o) = &args.output {
        write_histograms(o, &summary, &meta)?;
    }
    report(&meta, &summary, args.json, args.output.as_ref());
    Ok(())
}

/// The run's JSON object (the same from `mc` and from `merge` of its shards).
pub fn result_json(meta: &Meta, s: &McSummary) -> Json {
    crate::analysis::report::mc_json(meta, s)
}

pub fn report(meta: &Meta, s: &McSummary, as_json: bool, written: Option<&PathBuf>) {
    if s.nonfinite > 0 {
        errln!(
            "warning: {} of {} samples gave a non-finite output and are left out of the statistics (JSON: nonfinite)",
            s.nonfinite,
            s.n + s.nonfinite
        );
    }
    if as_json {
        outln!("{}", result_json(meta, s));
        return;
    }
    let place = match &meta.spots {
        None => format!("WOB = {} N", meta.wob),
        Some(_) => "each sample's sweet spot".to_string(),
    };
    outln!(
        "{} samples at {place}, seed {} ({} uncertain: {})",
        meta.n,
        meta.seed,
        meta.keys.len(),
        meta.keys.join(", ")
    );
    if s.nonfinite > 0 {
        outln!(
            "{} samples gave non-finite outputs and are left out",
            s.nonfinite
        );
    }
    if meta.objective != Objective::Eta {
        outln!(
            "objective: {} (energy and ROP from it; docs/model.md §6)",
            meta.objective.name()
        );
    }
    outln!(
        "{:<8}{:>14}{:>14}{:>14}{:>14}{:>14}{:>14}{:>14}",
        "",
        "mean",
        "std",
        "p5",
        "p10",
        "p50",
        "p90",
        "p95"
    );
    let units = ["", "", "", " J", " m/h"];
    for (q, name) in mc_quantities(meta.objective).iter().enumerate() {
        let st = s.stats(q);
        outln!(
            "{:<8}{:>14.6e}{:>14.6e}{:>14.6e}{:>14.6e}{:>14.6e}{:>14.6e}{:>14.6e}{}",
            name,
            st.mean,
            st.std,
            st.p5,
            st.p10,
            st.p50,
            st.p90,
            st.p95,
            units[q]
        );
    }
    if let Some(spots) = &meta.spots {
        use crate::analysis::sweetspot::{Bound, SPOT_PERCENTILES};
        let says = |(v, b): (f64, Bound)| match b {
            Bound::Exact => format!("{v:.1} N"),
            Bound::Upper => format!("<= {v:.1} N"),
            Bound::Lower => format!(">= {v:.1} N"),
            Bound::None => format!("{v:.1} N (unbounded)"),
        };
        let q = SPOT_PERCENTILES.map(|(p, _)| says(spots.quantile(p)));
        outln!(
            "sweet-spot wob: P10 {}, P50 {}, P90 {}; censored: {} at the low end, {} at the high end of wob.range",
            q[0],
            q[1],
            q[2],
            spots.censored_low,
            spots.censored_high
        );
    }
    if let Some(p) = written {
        outln!("wrote {}", p.display());
    }
}

/// Writes `histogram_scene` as PNG or SVG.
pub fn write_histograms(
    path: &std::path::Path,
    s: &McSummary,
    meta: &Meta,
) -> Result<(), output::OutputError> {
    export::write_scene(path, &histogram_scene(s, meta))
}

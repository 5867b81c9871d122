//! `sweetspot mc`: Monte Carlo over the uncertain inputs of a configuration at one WOB or
//! (`--at sweet-spot`) at each sample's sweet spot, or (`--sobol`) the Sobol sensitivity
//! indices of every output.

use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value as Json};

use super::args::{count, positive, shard, Shard};
use crate::analysis::stats::{sketch_value, Histogram};
use crate::config::Config;
use crate::engine::mc::{mc_quantities, McJob, McShard, McSummary};
use crate::engine::{self, Backend};
use crate::model::Objective;
use crate::render::plot::{auto_range, line_plot_with, plot_left, Bars, Layers, LinePlot};
use crate::render::plot::{Mark, PlotAxis};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;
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
    /// its own sweet spot over the configuration's wob.range (docs/model.md §10, §11; CPU).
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

/// The configuration's WOB range, which `--at sweet-spot` needs.
fn sweet_range(config: &Config) -> Result<crate::sample::Axis, InputError> {
    config.wob_range.as_ref().map(|r| r.value).ok_or_else(|| {
        InputError::new(
            "--at",
            "sweet-spot",
            format!(
                "{}: needs a [wob] section with range = \"LO:HI:N\" to search each sample's sweet spot in",
                config.file
            ),
        )
    })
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
            Some(sweet_range(&config)?)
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
    if args.sobol {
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
        );
    }
    if let Some(axis) = at_spot {
        return run_at_sweet_spot(&args, &config, space, axis, objective);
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
/// of analysis::sweetspot), on the CPU; the statistics are those of a fixed-WOB run, and the
/// sweet-spot WOBs are kept whole for exact, censoring-aware percentiles.
fn run_at_sweet_spot(
    args: &McArgs,
    config: &Config,
    space: crate::sample::space::Space,
    axis: crate::sample::Axis,
    objective: Objective,
) -> crate::Result<()> {
    if space.uncertain.is_empty() {
        errln!("warning: --at sweet-spot: the configuration has no distributions; every sample is the nominal case");
    }
    let t0 = std::time::Instant::now();
    let (summary, spots) =
        crate::analysis::report::mc_at_sweet_spot(&space, axis, args.n, args.seed, objective)?;
    let (low, high) = (spots.censored_low, spots.censored_high);
    errln!(
        "mc: {} samples, each at its sweet spot, in {:.3} s on the CPU",
        args.n,
        t0.elapsed().as_secs_f64()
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

/// Linear bins over [lo, hi] filled from the sketch's buckets. Each bucket's count is spread
/// over the bins its value interval overlaps (uniform inside the bucket, the interval clipped
/// to the samples' [min, max], where all samples lie), with cumulative rounding so that every
/// count is kept; what lies outside [lo, hi] goes to the end bins. Putting a whole bucket in
/// the bin of its midpoint instead aliases: bins of unequal bucket counts, a comb-like histogram.
fn rebin(
    s: &crate::analysis::stats::Sketch,
    (min, max): (f64, f64),
    lo: f64,
    hi: f64,
    bins: usize,
) -> Histogram {
    use crate::analysis::stats::{sketch_lower_edge, SKETCH_BUCKETS};
    let mut h = Histogram::new(lo, if hi > lo { hi } else { lo + 1.0 }, bins);
    let (hlo, hhi) = (h.lo, h.hi);
    let width = (hhi - hlo) / bins as f64;
    for (b, &c) in s.counts.iter().enumerate() {
        if c == 0 {
            continue;
        }
        // The bucket's values, clipped to where the samples are.
        let (a, z) = if b == 0 || b >= SKETCH_BUCKETS - 1 {
            let v = sketch_value(b).max(min).min(max);
            (v, v)
        } else {
            (
                sketch_lower_edge(b).max(min).min(max),
                sketch_lower_edge(b + 1).max(min).min(max),
            )
        };
        // A point mass (or a degenerate histogram, or NaN edges): one bin.
        let spread = z > a && width > 0.0;
        if !spread {
            let i = h.bin(a.max(hlo).min(hhi));
            h.counts[i] += c;
            continue;
        }
        // Bins first..=last overlap [a, z] (clamped into the histogram: the ends take the rest).
        let (first, last) = (h.bin(a.max(hlo).min(hhi)), h.bin(z.max(hlo).min(hhi)));
        let mut given = 0u64;
        for i in first..=last {
            // The count up to the right edge of bin i: the share of [a, z] left of that edge
            // (the last bin takes the rest, so the count is kept exactly).
            let upto = if i == last {
                c
            } else {
                let edge = hlo + (i + 1) as f64 * width;
                let cum = ((edge.min(z) - a) / (z - a)).clamp(0.0, 1.0);
                ((c as f64 * cum).round() as u64).min(c)
            };
            if upto > given {
                h.counts[i] += upto - given;
                given = upto;
            }
        }
    }
    h
}

/// Mean, P10, P50 and P90 of a quantity as legend-named vertical lines (`unit` after the
/// numbers), the non-finite ones left out.
pub fn stat_marks(mean: f64, p: [f64; 3], unit: &str) -> Vec<Mark> {
    let grey = Rgba::rgb(110, 110, 110);
    [
        ("mean", mean, Rgba::rgb(214, 39, 40), false),
        ("P10", p[0], grey, true),
        ("P50", p[1], Rgba::BLACK, true),
        ("P90", p[2], grey, true),
    ]
    .into_iter()
    .filter(|m| m.1.is_finite())
    .map(|(name, v, color, dashed)| Mark {
        label: format!("{name} {}{unit}", format_number(v, 4)),
        value: v,
        color,
        dashed,
    })
    .collect()
}

/// A histogram as a plot: bars over the bins, the statistics marked.
pub fn histogram_plot(
    title: String,
    x_label: &str,
    h: &Histogram,
    color: Rgba,
    marks: Vec<Mark>,
) -> (LinePlot, Layers) {
    let (ylo, yhi) = auto_range(
        h.counts.iter().map(|&c| c as f64).chain([0.0]),
        false,
        Some(0.0),
    );
    let plot = LinePlot {
        title,
        x: PlotAxis {
            label: x_label.into(),
            lo: h.lo,
            hi: h.hi,
            log: false,
        },
        y: PlotAxis {
            label: "samples per bin".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: Vec::new(),
        refs: Vec::new(),
        marker_label: None,
        width: 720,
        height: 300,
    };
    let layers = Layers {
        bars: vec![Bars {
            label: None,
            edges: h.edges(),
            heights: h.counts.iter().map(|&c| c as f64).collect(),
            color,
        }],
        marks,
        ..Layers::default()
    };
    (plot, layers)
}

/// Plots one above the other with their plot areas' left edges aligned.
pub fn stacked(mut plots: Vec<(LinePlot, Layers)>) -> Scene {
    let left = plots
        .iter()
        .map(|(p, l)| plot_left(p, l))
        .fold(0.0, f32::max);
    for (_, l) in plots.iter_mut() {
        l.min_left = left;
    }
    let scenes: Vec<Scene> = plots.iter().map(|(p, l)| line_plot_with(p, l)).collect();
    Scene::stack(&scenes)
}

/// The figure of a run: above, eta over its fixed bins (trimmed to the occupied range);
/// below, ROP (m/h) over its central 99.8 % (values outside counted in the end bins); mean,
/// P10, P50 and P90 marked on each.
pub fn histogram_scene(s: &McSummary, meta: &Meta) -> Scene {
    let eta = &s.quantities[0];
    let mut h = s.eta_hist.clone();
    let (first, last) = (h.bin(eta.min), h.bin(eta.max));
    let e = h.edges();
    if s.n > 0 {
        h = Histogram {
            lo: e[first],
            hi: e[last + 1],
            counts: h.counts[first..=last].to_vec(),
        };
    }
    let rop = &s.quantities[4];
    // ROP from its sketch, over the central 99.8% (long tails would squeeze the bulk).
    let (lo, hi) = (
        rop.sketch.quantile(0.001, rop.min, rop.max),
        rop.sketch.quantile(0.999, rop.min, rop.max),
    );
    // Every sample alike (nothing uncertain): a range centred on the value.
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else if !lo.is_finite() {
        (0.0, 1.0)
    } else {
        let d = (lo.abs() * 0.01).max(1e-9);
        (lo - d, lo + d)
    };
    let hr = rebin(&rop.sketch, (rop.min, rop.max), lo, hi, 60);
    let marks = |q: usize, unit: &str| {
        let st = s.stats(q);
        stat_marks(st.mean, [st.p10, st.p50, st.p90], unit)
    };
    stacked(vec![
        histogram_plot(
            format!(
                "{} over {} samples at {}",
                super::mapfig::capitalise(objective_label(meta.objective)),
                s.n,
                match meta.spots {
                    None => format!("WOB = {} kN", format_number(meta.wob / 1e3, 4)),
                    Some(_) => "each sample's sweet spot".into(),
                }
            ),
            objective_label(meta.objective),
            &h,
            Rgba::rgb(174, 199, 232),
            marks(0, ""),
        ),
        histogram_plot(
            "Rate of penetration (central 99.8 %; the end bins hold the rest)".into(),
            "rate of penetration ROP (m/h)",
            &hr,
            Rgba::rgb(255, 187, 120),
            marks(4, " m/h"),
        ),
    ])
}

/// The axis label of an objective's efficiency.
pub fn objective_label(objective: Objective) -> &'static str {
    crate::render::figure::quantity_label(super::curve::objective_quantity(objective)).0
}

/// Writes `histogram_scene` as PNG or SVG.
pub fn write_histograms(
    path: &std::path::Path,
    s: &McSummary,
    meta: &Meta,
) -> Result<(), output::OutputError> {
    export::write_scene(path, &histogram_scene(s, meta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::{sketch_bucket, Sketch};

    #[test]
    fn rebinned_uniform_sample_is_flat_and_keeps_every_count() {
        // n values spread evenly over [5, 25]: every linear bin holds n/bins of them. The
        // sketch's buckets (0.4% wide, about 8 per bin here) straddle the bin edges; spread
        // in proportion they must give flat bins (the midpoint rule gave a comb of +-12%).
        let n = 1_000_000u64;
        let mut s = Sketch::default();
        for i in 0..n {
            let x = 5.0 + 20.0 * (i as f64 + 0.5) / n as f64;
            s.counts[sketch_bucket(x)] += 1;
        }
        let bins = 50;
        let h = rebin(&s, (5.0, 25.0), 5.0, 25.0, bins);
        assert_eq!(h.counts.iter().sum::<u64>(), n);
        let per = n as f64 / bins as f64;
        for (i, &c) in h.counts.iter().enumerate() {
            assert!(
                (c as f64 - per).abs() < 0.01 * per,
                "bin {i}: {c} against {per}"
            );
        }
    }
}

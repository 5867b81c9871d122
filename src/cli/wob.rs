//! `sweetspot wob`: ROP against weight on bit for a drilling configuration, the sweet spot by
//! an optimiser, and (`--mc N`) P10/P50/P90 bands and the distribution of the sweet spot.

use std::path::PathBuf;

use clap::Args;
use rayon::prelude::*;
use serde_json::json;

use super::args::count;
use crate::analysis::stats::{quantile_sorted, Histogram};
use crate::analysis::sweetspot::maximise;
use crate::config::Config;
use crate::engine::check_host_memory;
use crate::model::WobPoint;
use crate::render::{chart as plot, output};
use crate::sample::rng::seed_key;
use crate::InputError;

#[derive(Debug, Args)]
pub struct WobArgs {
    /// Drilling configuration (TOML, docs/config.md) with a [wob] range.
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// Plot of ROP against WOB with the sweet spot marked (PNG).
    #[arg(short = 'o', long = "output", value_name = "FILE.png")]
    pub output: Option<PathBuf>,
    /// Monte Carlo over the uncertain inputs: P10/P50/P90 bands and the sweet-spot distribution.
    #[arg(long, value_parser = count, value_name = "N")]
    pub mc: Option<u64>,
    /// Seed of the counter-based generator (with --mc).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn row(p: &WobPoint) -> serde_json::Value {
    json!({"wob": p.wob, "stiffness": p.stiffness, "kappa": p.kappa, "lambda": p.lambda, "eta": p.eta, "energy": p.energy, "rop": p.rop})
}

/// P10, P50, P90 of sorted values.
fn bands(v: &[f64]) -> [f64; 3] {
    [
        quantile_sorted(v, 0.1),
        quantile_sorted(v, 0.5),
        quantile_sorted(v, 0.9),
    ]
}

pub fn run(args: WobArgs) -> crate::Result<()> {
    let config = Config::load("--config", &args.config)?;
    config.closed_form_only()?;
    let axis = config.wob_range.as_ref().map(|r| r.value).ok_or_else(|| {
        InputError::new(
            format!("{}: wob.range", config.file),
            "(missing)",
            "the wob command needs a [wob] section with range = \"LO:HI:N\"",
        )
    })?;
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["png"])?;
    }
    let space = config.space();
    let wobs = axis.values();
    // The nominal case: every distribution at its mean.
    let rows: Vec<WobPoint> = wobs.iter().map(|&w| space.point(&space.base, w)).collect();
    let spot = maximise(|w| space.point(&space.base, w), axis.lo, axis.hi);
    if !spot.interior {
        eprintln!(
            "warning: ROP is largest at the end of wob.range ({} N): no interior sweet spot in this range",
            spot.point.wob
        );
    }
    // Monte Carlo: sample i of the inputs is the same rock at every WOB (common numbers).
    let mc = match args.mc {
        None => None,
        Some(n) => {
            if space.uncertain.is_empty() {
                eprintln!("warning: --mc: the configuration has no distributions; the bands are the nominal curve");
            }
            check_host_memory(
                &format!("--mc {n} over {} WOB points", wobs.len()),
                n.saturating_mul(8 * (wobs.len() as u64 + 1)),
            )?;
            let key = seed_key(args.seed);
            let per: Vec<(Vec<f64>, f64)> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let mut v = space.base.clone();
                    space.draw(key, i, 0, &mut v);
                    let rops = wobs.iter().map(|&w| space.point(&v, w).rop).collect();
                    (
                        rops,
                        maximise(|w| space.point(&v, w), axis.lo, axis.hi).point.wob,
                    )
                })
                .collect();
            let mut b = Vec::with_capacity(wobs.len());
            let mut col = vec![0.0; per.len()];
            for j in 0..wobs.len() {
                for (c, p) in col.iter_mut().zip(&per) {
                    *c = p.0[j];
                }
                col.sort_by(f64::total_cmp);
                b.push(bands(&col));
            }
            let mut spots: Vec<f64> = per.iter().map(|p| p.1).collect();
            spots.sort_by(f64::total_cmp);
            Some((n, b, spots))
        }
    };

    if let Some(o) = &args.output {
        plot_wob(
            o,
            &axis,
            &rows,
            &spot.point,
            mc.as_ref().map(|m| (&m.1, &m.2)),
        )?;
    }
    let sweet = json!({"wob": spot.point.wob, "rop": spot.point.rop, "eta": spot.point.eta, "kappa": spot.point.kappa});
    if args.json {
        let mut out =
            json!({"rows": rows.iter().map(row).collect::<Vec<_>>(), "sweet_spot": sweet});
        if let Some((n, b, spots)) = &mc {
            let mean = spots.iter().sum::<f64>() / spots.len() as f64;
            let s = bands(spots);
            out["mc"] = json!({
                "n": n, "seed": args.seed,
                "bands": wobs.iter().zip(b).map(|(w, q)| json!({"wob": w, "p10": q[0], "p50": q[1], "p90": q[2]})).collect::<Vec<_>>(),
                "sweet_spot_wob": {"mean": mean, "p10": s[0], "p50": s[1], "p90": s[2]},
            });
        }
        println!("{out}");
        return Ok(());
    }
    println!(
        "{:>12}{:>14}{:>12}{:>10}{:>10}{:>12}{:>11}",
        "wob (N)", "K (N/m)", "kappa", "lambda", "eta", "energy (J)", "rop (m/h)"
    );
    for p in &rows {
        println!(
            "{:>12.1}{:>14.4e}{:>12.5}{:>10.5}{:>10.5}{:>12.3}{:>11.4}",
            p.wob, p.stiffness, p.kappa, p.lambda, p.eta, p.energy, p.rop
        );
    }
    let s = &spot.point;
    println!(
        "sweet spot: wob = {:.1} N, rop = {:.4} m/h, eta = {:.6}, kappa = {:.6}{}",
        s.wob,
        s.rop,
        s.eta,
        s.kappa,
        if spot.interior {
            ""
        } else {
            " (end of the range)"
        }
    );
    if let Some((n, _, spots)) = &mc {
        let q = bands(spots);
        println!(
            "sweet-spot wob over {n} samples: P10 {:.1} N, P50 {:.1} N, P90 {:.1} N",
            q[0], q[1], q[2]
        );
    }
    if let Some(o) = &args.output {
        println!(
            "wrote {} (ROP against WOB{}; sweet spot in red)",
            o.display(),
            if mc.is_some() {
                ", P10-P90 band, P50 orange; below: sweet-spot WOB histogram"
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// The plot: ROP against WOB (log axis when the range is), the band, the sweet spot; with a
/// Monte Carlo, a second panel with the histogram of the sweet-spot WOB.
fn plot_wob(
    path: &std::path::Path,
    axis: &crate::sample::Axis,
    rows: &[WobPoint],
    spot: &WobPoint,
    mc: Option<(&Vec<[f64; 3]>, &Vec<f64>)>,
) -> Result<(), output::OutputError> {
    let xs: Vec<f64> = rows.iter().map(|r| r.wob).collect();
    let ys: Vec<f64> = rows.iter().map(|r| r.rop).collect();
    let mut top = ys.iter().cloned().fold(0.0, f64::max);
    if let Some((b, _)) = mc {
        top = b.iter().map(|q| q[2]).fold(top, f64::max);
    }
    let log = axis.log || axis.hi / axis.lo > 20.0;
    let mut p = plot::Panel::new((axis.lo, axis.hi), (0.0, top * 1.08), log);
    let mut panels = Vec::new();
    if let Some((b, spots)) = mc {
        p = p
            .with(plot::Item::Band {
                xs: xs.clone(),
                lo: b.iter().map(|q| q[0]).collect(),
                hi: b.iter().map(|q| q[2]).collect(),
                color: plot::LIGHT_BLUE,
            })
            .with(plot::Item::Line {
                xs: xs.clone(),
                ys: b.iter().map(|q| q[1]).collect(),
                color: plot::ORANGE,
                width: 2,
            });
        let mut h = Histogram::new(axis.lo, axis.hi, 40);
        for &s in spots {
            let i = h.bin(s);
            h.counts[i] += 1;
        }
        let e = h.edges();
        let hi = h.counts.iter().copied().max().unwrap_or(1).max(1) as f64;
        panels.push(
            plot::Panel::new((axis.lo, axis.hi), (0.0, hi * 1.05), false).with(plot::Item::Bars {
                left: e[..40].to_vec(),
                right: e[1..].to_vec(),
                height: h.counts.iter().map(|&c| c as f64).collect(),
                color: plot::GREY,
            }),
        );
    }
    p = p
        .with(plot::Item::Line {
            xs,
            ys,
            color: plot::BLUE,
            width: 3,
        })
        .with(plot::Item::VLine {
            x: spot.wob,
            color: plot::RED,
        })
        .with(plot::Item::Dot {
            x: spot.wob,
            y: spot.rop,
            color: plot::RED,
        });
    panels.insert(0, p);
    let h = 450 * panels.len() as u32;
    output::write_png(path, &plot::render(&panels, 900, h), 900, h)
}

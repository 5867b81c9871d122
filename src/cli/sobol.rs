//! `sweetspot mc --sobol`: Sobol indices of eta for each uncertain input (analysis::sobol).

use super::mc::McArgs;
use crate::analysis::report;
use crate::analysis::sobol::SobolIndex;
use crate::config::Config;
use crate::model::Objective;
use crate::render::bars::{bar_chart, BarChart, BarGroup};
use crate::render::export;
use crate::render::plot::{auto_range, PlotAxis};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;
use crate::sample::space::Space;

pub fn run(
    args: &McArgs,
    config: &Config,
    space: Space,
    wob: f64,
    objective: Objective,
) -> crate::Result<()> {
    let t0 = std::time::Instant::now();
    let run = report::sobol(
        &config.file,
        &space,
        wob,
        args.n,
        args.seed,
        args.bootstrap,
        objective,
    )?;
    let idx = &run.indices;
    let d = run.keys.len();
    errln!(
        "sobol: {} model evaluations in {:.3} s",
        run.evaluations,
        t0.elapsed().as_secs_f64()
    );
    let keys = &run.keys;
    let undefined = &run.undefined;
    if let Some(why) = undefined {
        errln!("warning: eta at WOB = {wob} N: {why}; the Sobol indices are undefined");
        if let Some(o) = &args.output {
            errln!(
                "warning: --output {}: not written (no indices to draw)",
                o.display()
            );
        }
    }
    for (k, i) in keys.iter().zip(idx) {
        if undefined.is_none() && i.first_above_total {
            errln!(
                "warning: {k}: the first-order index {:.4} exceeds the total {:.4} beyond both 95% intervals (raise -n)",
                i.first,
                i.total
            );
        }
    }
    if let (Some(o), None) = (&args.output, undefined) {
        export::write_scene(o, &sobol_scene(keys, idx, wob, args.n, args.bootstrap))?;
    }
    if args.json {
        outln!("{}", run.json());
    } else if let Some(why) = undefined {
        outln!("Sobol indices of eta at WOB = {wob} N: undefined ({why})");
    } else {
        outln!("Sobol indices of {} at WOB = {wob} N: n = {} (x {} evaluations), {} bootstrap resamples, 95% intervals", objective.name(), args.n, d + 2, args.bootstrap);
        outln!(
            "{:<4}{:<36}{:>10}{:>22}{:>10}{:>22}",
            "bar",
            "input",
            "first",
            "",
            "total",
            ""
        );
        for (j, (k, i)) in keys.iter().zip(idx).enumerate() {
            outln!(
                "{:<4}{:<36}{:>10.4}   [{:>8.4}, {:>8.4}]{:>10.4}   [{:>8.4}, {:>8.4}]",
                j + 1,
                k,
                i.first,
                i.first_ci[0],
                i.first_ci[1],
                i.total,
                i.total_ci[0],
                i.total_ci[1]
            );
        }
        if let Some(o) = &args.output {
            outln!(
                "wrote {} (bars: first order and total per input, 95% intervals as whiskers)",
                o.display()
            );
        }
    }
    Ok(())
}

/// The figure: first-order and total indices per input as bars, their bootstrap intervals as
/// whiskers, the inputs named under the axis.
pub fn sobol_scene(keys: &[String], idx: &[SobolIndex], wob: f64, n: u64, bootstrap: u32) -> Scene {
    let (lo, hi) = auto_range(
        idx.iter().flat_map(|i| {
            [i.first, i.total]
                .into_iter()
                .chain(i.first_ci)
                .chain(i.total_ci)
        }),
        false,
        Some(0.0),
    );
    bar_chart(&BarChart {
        title: format!(
            "Sobol indices of η at WOB = {} kN (n = {n}, {bootstrap} bootstrap resamples)",
            format_number(wob / 1e3, 4)
        ),
        x_label: "uncertain input".into(),
        categories: keys.to_vec(),
        groups: vec![
            BarGroup {
                label: "first order S_{i}".into(),
                values: idx.iter().map(|i| i.first).collect(),
                intervals: Some(idx.iter().map(|i| i.first_ci).collect()),
                color: Rgba::rgb(31, 119, 180),
            },
            BarGroup {
                label: "total S_{T,i}".into(),
                values: idx.iter().map(|i| i.total).collect(),
                intervals: Some(idx.iter().map(|i| i.total_ci).collect()),
                color: Rgba::rgb(255, 127, 14),
            },
        ],
        y: PlotAxis {
            label: "Sobol index of η".into(),
            lo,
            hi,
            log: false,
        },
        interval_label: Some("95 % bootstrap interval".into()),
        width: 160 * keys.len().clamp(3, 8) as u32,
        height: 360,
    })
}

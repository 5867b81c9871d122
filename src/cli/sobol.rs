//! `sweetspot mc --sobol`: Sobol indices of eta for each uncertain input (analysis::sobol).

use rayon::prelude::*;
use serde_json::json;

use crate::analysis::sobol::sobol_indices;
use crate::analysis::sobol::SobolIndex;
use crate::config::Config;
use crate::engine::check_host_memory;
use crate::model::Objective;
use crate::render::bars::{bar_chart, BarChart, BarGroup};
use crate::render::export;
use crate::render::plot::{auto_range, PlotAxis};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;
use crate::sample::rng::seed_key;
use crate::sample::space::Space;
use crate::InputError;

/// What `mc --sobol` takes of `mc`'s arguments.
pub struct SobolArgs<'a> {
    /// The base sample count.
    pub n: u64,
    pub seed: u64,
    /// Bootstrap resamples for the intervals.
    pub bootstrap: u32,
    pub output: &'a Option<std::path::PathBuf>,
    pub json: bool,
}

pub fn run(
    args: &SobolArgs,
    config: &Config,
    space: Space,
    wob: f64,
    objective: Objective,
) -> crate::Result<()> {
    let d = space.uncertain.len();
    if d == 0 {
        return Err(InputError::new(
            "--sobol",
            config.file.as_str(),
            "the configuration has no distributions: nothing is uncertain",
        )
        .into());
    }
    let n = args.n as usize;
    // f(A), f(B) and f(AB_j) for every row, plus the bootstrap's index vectors (all held
    // at once by analysis::sobol).
    let bytes = (args.n)
        .saturating_mul(8 * (d as u64 + 3))
        .saturating_add(args.n.saturating_mul(8 * u64::from(args.bootstrap)));
    check_host_memory(
        &format!(
            "--sobol with -n {}, {d} uncertain inputs and --bootstrap {}",
            args.n, args.bootstrap
        ),
        bytes,
    )?;
    let key = seed_key(args.seed);
    let t0 = std::time::Instant::now();
    // Row i: A from stream 0, B from stream 1 (sample/space.rs layout); eta at `wob`.
    let rows: Vec<(f64, f64, Vec<f64>)> = (0..n as u64)
        .into_par_iter()
        .map(|i| {
            let (mut a, mut b) = (space.base.clone(), space.base.clone());
            space.draw(key, i, 0, &mut a);
            space.draw(key, i, 1, &mut b);
            let eta = |v: &[f64]| {
                let p = space.point(v, wob, objective);
                objective.pick(p.eta, p.eta_frag)
            };
            let fab = space
                .uncertain
                .iter()
                .map(|u| {
                    let mut x = a.clone();
                    x[u.slot] = b[u.slot];
                    eta(&x)
                })
                .collect();
            (eta(&a), eta(&b), fab)
        })
        .collect();
    let fa: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let fb: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let fab: Vec<Vec<f64>> = (0..d)
        .map(|j| rows.iter().map(|r| r.2[j]).collect())
        .collect();
    drop(rows);
    let (mean, var, idx) = sobol_indices(&fa, &fb, &fab, args.bootstrap, args.seed);
    errln!(
        "sobol: {} model evaluations in {:.3} s",
        n * (d + 2),
        t0.elapsed().as_secs_f64()
    );
    let keys = space.uncertain_keys();
    // Indices of an output that does not vary are undefined: null with the reason, no bars.
    let undefined = crate::analysis::sobol::undefined_reason(mean, var);
    if let Some(why) = &undefined {
        errln!("warning: eta at WOB = {wob} N: {why}; the Sobol indices are undefined");
        if let Some(o) = &args.output {
            errln!(
                "warning: --output {}: not written (no indices to draw)",
                o.display()
            );
        }
    }
    for (k, i) in keys.iter().zip(&idx) {
        if undefined.is_none() && i.first_above_total {
            errln!(
                "warning: {k}: the first-order index {:.4} exceeds the total {:.4} beyond both 95% intervals (raise -n)",
                i.first,
                i.total
            );
        }
    }
    if let (Some(o), None) = (&args.output, &undefined) {
        export::write_scene(o, &sobol_scene(&keys, &idx, wob, args.n, args.bootstrap))?;
    }
    if args.json {
        let inputs: Vec<_> = keys
            .iter()
            .zip(&idx)
            .map(|(k, i)| match &undefined {
                Some(why) => json!({"key": k, "first": null, "first_ci": null, "total": null, "total_ci": null, "undefined": why}),
                None => json!({"key": k, "first": i.first, "first_ci": i.first_ci, "total": i.total, "total_ci": i.total_ci, "first_above_total": i.first_above_total}),
            })
            .collect();
        outln!(
            "{}",
            json!({"quantity": objective.name(), "n": args.n, "seed": args.seed, "wob": wob, "bootstrap": args.bootstrap, "mean": mean, "variance": var, "undefined": undefined, "inputs": inputs})
        );
    } else if let Some(why) = &undefined {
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
        for (j, (k, i)) in keys.iter().zip(&idx).enumerate() {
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

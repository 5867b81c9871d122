//! `sweetspot mc --sobol`: Sobol indices of every output (the efficiency, the energy per blow,
//! the ROP and the sweet-spot WOB) for each uncertain input (analysis::sobol).

use rayon::prelude::*;
use serde_json::json;

use super::mc::McArgs;
use crate::analysis::sobol::{
    sobol_outputs, undefined_below, undefined_reason, SaltelliRow, SobolIndex,
    SWEET_SPOT_RESOLUTION,
};
use crate::analysis::sweetspot::{maximise, RangeEnd};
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
use crate::sample::Axis;
use crate::InputError;

/// One output's indices, as reported.
struct Output {
    name: &'static str,
    mean: f64,
    variance: f64,
    undefined: Option<String>,
    idx: Vec<SobolIndex>,
}

#[allow(clippy::too_many_arguments)]
pub fn run(
    args: &McArgs,
    config: &Config,
    space: Space,
    wob: f64,
    at_spot: bool,
    range: Option<Axis>,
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
    // The outputs: the efficiency, the energy per blow and the ROP (at `wob`, or at each
    // sample's sweet spot), and with a [wob] range the sweet-spot WOB itself.
    let mut names = vec![objective.name(), "energy", "rop"];
    if range.is_some() {
        names.push("sweet_spot_wob");
    }
    let k = names.len() as u64;
    let n = args.n as usize;
    // f(A), f(B) and f(AB_j) of every output for every row, plus the bootstrap's index
    // vectors (all held at once by analysis::sobol).
    let bytes = (args.n)
        .saturating_mul(8 * k * (d as u64 + 3))
        .saturating_add(args.n.saturating_mul(8 * u64::from(args.bootstrap)));
    check_host_memory(
        &format!(
            "--sobol with -n {}, {d} uncertain inputs, {k} outputs and --bootstrap {}",
            args.n, args.bootstrap
        ),
        bytes,
    )?;
    let key = seed_key(args.seed);
    let t0 = std::time::Instant::now();
    // The outputs of one input vector, and where its sweet spot lies (None: inside).
    let eval = |v: &[f64]| -> (Vec<f64>, Option<RangeEnd>) {
        let f = |w: f64| space.point(v, w, objective);
        let spot = range.map(|r| maximise(f, r.lo, r.hi));
        let p = match (&spot, at_spot) {
            (Some(s), true) => s.point,
            _ => f(wob),
        };
        let mut out = vec![objective.pick(p.eta, p.eta_frag), p.energy, p.rop];
        let mut end = None;
        if let (Some(s), Some(r)) = (spot, range) {
            out.push(s.point.wob);
            end = s.end(r.lo, r.hi);
        }
        (out, end)
    };
    // Row i: A from stream 0, B from stream 1 (sample/space.rs layout).
    type Row = (SaltelliRow, [Option<RangeEnd>; 2]);
    let rows: Vec<Row> = (0..n as u64)
        .into_par_iter()
        .map(|i| {
            let (mut a, mut b) = (space.base.clone(), space.base.clone());
            space.draw(key, i, 0, &mut a);
            space.draw(key, i, 1, &mut b);
            let ab = space
                .uncertain
                .iter()
                .map(|u| {
                    let mut x = a.clone();
                    x[u.slot] = b[u.slot];
                    eval(&x).0
                })
                .collect();
            let ((fa, ea), (fb, eb)) = (eval(&a), eval(&b));
            (SaltelliRow { a: fa, b: fb, ab }, [ea, eb])
        })
        .collect();
    let count = |e: RangeEnd| {
        rows.iter()
            .flat_map(|r| r.1)
            .filter(|&x| x == Some(e))
            .count()
    };
    let censored = [count(RangeEnd::Low), count(RangeEnd::High)];
    let design: Vec<SaltelliRow> = rows.into_iter().map(|r| r.0).collect();
    let per = sobol_outputs(&design, names.len(), args.bootstrap, args.seed);
    drop(design);
    errln!(
        "sobol: {} model evaluations in {:.3} s",
        n * (d + 2),
        t0.elapsed().as_secs_f64()
    );
    let keys = space.uncertain_keys();
    let place = if at_spot {
        "each sample's sweet spot".to_string()
    } else {
        format!("WOB = {wob} N")
    };
    let fig_place = if at_spot {
        place.clone()
    } else {
        format!("WOB = {} kN", format_number(wob / 1e3, 4))
    };
    let outputs: Vec<Output> = names
        .iter()
        .zip(per)
        .map(|(&name, (mean, variance, idx))| Output {
            name,
            mean,
            variance,
            // Indices of an output that does not vary are undefined: null with the reason.
            undefined: if name == "sweet_spot_wob" {
                undefined_below(mean, variance, SWEET_SPOT_RESOLUTION)
            } else {
                undefined_reason(mean, variance)
            },
            idx,
        })
        .collect();
    for o in &outputs {
        if let Some(why) = &o.undefined {
            errln!(
                "warning: {} at {place}: {why}; its Sobol indices are undefined",
                o.name
            );
            continue;
        }
        for (key, i) in keys.iter().zip(&o.idx) {
            if i.first_above_total {
                errln!(
                    "warning: {}: {key}: the first-order index {:.4} exceeds the total {:.4} beyond both 95% intervals (raise -n)",
                    o.name,
                    i.first,
                    i.total
                );
            }
        }
    }
    if censored[0] + censored[1] > 0 {
        errln!(
            "warning: the sweet spot of {} of the {} A and B samples lies at the low end of wob.range and of {} at the high end (censored: the sweet-spot WOB's indices are of its value clipped to the range)",
            censored[0],
            2 * n,
            censored[1]
        );
    }
    let drawn: Vec<&Output> = outputs.iter().filter(|o| o.undefined.is_none()).collect();
    if let Some(o) = &args.output {
        if drawn.is_empty() {
            errln!(
                "warning: --output {}: not written (no indices to draw)",
                o.display()
            );
        } else {
            let scenes: Vec<Scene> = drawn
                .iter()
                .map(|out| {
                    sobol_scene(
                        &keys,
                        &out.idx,
                        quantity_label(out.name),
                        &fig_place,
                        args.n,
                        args.bootstrap,
                    )
                })
                .collect();
            export::write_scene(o, &Scene::stack(&scenes))?;
        }
    }
    let inputs_json = |o: &Output| -> Vec<serde_json::Value> {
        keys.iter()
            .zip(&o.idx)
            .map(|(k, i)| match &o.undefined {
                Some(why) => json!({"key": k, "first": null, "first_ci": null, "total": null, "total_ci": null, "undefined": why}),
                None => json!({"key": k, "first": i.first, "first_ci": i.first_ci, "total": i.total, "total_ci": i.total_ci, "first_above_total": i.first_above_total}),
            })
            .collect()
    };
    if args.json {
        let list: Vec<serde_json::Value> = outputs
            .iter()
            .map(|o| {
                let mut e = json!({"quantity": o.name, "mean": o.mean, "variance": o.variance, "undefined": o.undefined, "inputs": inputs_json(o)});
                if o.name == "sweet_spot_wob" {
                    e["censored_low"] = json!(censored[0]);
                    e["censored_high"] = json!(censored[1]);
                }
                e
            })
            .collect();
        // The first output's fields at the top level too (the efficiency), then all of them.
        let first = &outputs[0];
        let mut out = json!({"quantity": first.name, "n": args.n, "seed": args.seed, "wob": if at_spot { json!(null) } else { json!(wob) }, "bootstrap": args.bootstrap, "mean": first.mean, "variance": first.variance, "undefined": first.undefined, "inputs": inputs_json(first), "outputs": list});
        if at_spot {
            out["at"] = json!("sweet-spot");
        }
        outln!("{out}");
        return Ok(());
    }
    outln!(
        "Sobol indices at {place}: n = {} (x {} evaluations), {} bootstrap resamples, 95% intervals",
        args.n,
        d + 2,
        args.bootstrap
    );
    for o in &outputs {
        if let Some(why) = &o.undefined {
            outln!("{}: undefined ({why})", o.name);
            continue;
        }
        outln!(
            "{:<4}{:<36}{:>10}{:>22}{:>10}{:>22}",
            "bar",
            o.name,
            "first",
            "",
            "total",
            ""
        );
        for (j, (k, i)) in keys.iter().zip(&o.idx).enumerate() {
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
    }
    if censored[0] + censored[1] > 0 {
        outln!(
            "sweet_spot_wob: {} of the A and B samples censored at the low end of wob.range, {} at the high end",
            censored[0],
            censored[1]
        );
    }
    if let Some(o) = &args.output {
        if !drawn.is_empty() {
            outln!(
                "wrote {} (one chart per output: first order and total per input, 95% intervals as whiskers)",
                o.display()
            );
        }
    }
    Ok(())
}

/// How an output is named on a figure.
fn quantity_label(name: &str) -> &'static str {
    match name {
        "eta" => "η",
        "eta_frag" => "η_frag",
        "energy" => "energy per blow",
        "rop" => "ROP",
        _ => "sweet-spot WOB",
    }
}

/// The figure: first-order and total indices per input as bars, their bootstrap intervals as
/// whiskers, the inputs named under the axis.
pub fn sobol_scene(
    keys: &[String],
    idx: &[SobolIndex],
    quantity: &str,
    place: &str,
    n: u64,
    bootstrap: u32,
) -> Scene {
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
            "Sobol indices of {quantity} at {place} (n = {n}, {bootstrap} bootstrap resamples)"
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
            label: format!("Sobol index of {quantity}"),
            lo,
            hi,
            log: false,
        },
        interval_label: Some("95 % bootstrap interval".into()),
        width: 160 * keys.len().clamp(3, 8) as u32,
        height: 360,
    })
}

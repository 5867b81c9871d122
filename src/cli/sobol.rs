//! `sweetspot mc --sobol`: Sobol indices of eta for each uncertain input (analysis::sobol).

use rayon::prelude::*;
use serde_json::json;

use super::mc::McArgs;
use crate::analysis::sobol::sobol_indices;
use crate::config::Config;
use crate::engine::check_host_memory;
use crate::render::{chart as plot, output};
use crate::sample::rng::seed_key;
use crate::sample::space::Space;
use crate::InputError;

pub fn run(args: &McArgs, config: &Config, space: Space, wob: f64) -> crate::Result<()> {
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
    // f(A), f(B) and f(AB_j) for every row, plus a bootstrap index vector.
    let bytes = (args.n).saturating_mul(8 * (d as u64 + 3));
    check_host_memory(
        &format!("--sobol with -n {} and {d} uncertain inputs", args.n),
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
            let eta = |v: &[f64]| space.point(v, wob).eta;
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
    eprintln!(
        "sobol: {} model evaluations in {:.3} s",
        n * (d + 2),
        t0.elapsed().as_secs_f64()
    );
    if var == 0.0 {
        eprintln!(
            "warning: eta does not vary over the inputs at this WOB; the indices are undefined"
        );
    }
    let keys = space.uncertain_keys();
    if let Some(o) = &args.output {
        let x: Vec<f64> = (1..=d).map(|j| j as f64).collect();
        let off = |s: f64| x.iter().map(|v| v + s).collect::<Vec<f64>>();
        let p = plot::Panel::new((0.4, d as f64 + 0.6), (0.0, 1.05), false)
            .with(plot::Item::Bars {
                left: off(-0.35),
                right: off(-0.02),
                height: idx.iter().map(|i| i.first).collect(),
                color: plot::BLUE,
            })
            .with(plot::Item::Bars {
                left: off(0.02),
                right: off(0.35),
                height: idx.iter().map(|i| i.total).collect(),
                color: plot::ORANGE,
            })
            .with(plot::Item::Whiskers {
                x: off(-0.185),
                lo: idx.iter().map(|i| i.first_ci[0]).collect(),
                hi: idx.iter().map(|i| i.first_ci[1]).collect(),
                color: plot::GREY,
            })
            .with(plot::Item::Whiskers {
                x: off(0.185),
                lo: idx.iter().map(|i| i.total_ci[0]).collect(),
                hi: idx.iter().map(|i| i.total_ci[1]).collect(),
                color: plot::GREY,
            });
        output::write_png(o, &plot::render(&[p], 900, 450), 900, 450)?;
    }
    if args.json {
        let inputs: Vec<_> = keys
            .iter()
            .zip(&idx)
            .map(|(k, i)| json!({"key": k, "first": i.first, "first_ci": i.first_ci, "total": i.total, "total_ci": i.total_ci}))
            .collect();
        println!(
            "{}",
            json!({"quantity": "eta", "n": args.n, "seed": args.seed, "wob": wob, "bootstrap": args.bootstrap, "mean": mean, "variance": var, "inputs": inputs})
        );
    } else {
        println!("Sobol indices of eta at WOB = {wob} N: n = {} (x {} evaluations), {} bootstrap resamples, 95% intervals", args.n, d + 2, args.bootstrap);
        println!(
            "{:<4}{:<36}{:>10}{:>22}{:>10}{:>22}",
            "bar", "input", "first", "", "total", ""
        );
        for (j, (k, i)) in keys.iter().zip(&idx).enumerate() {
            println!(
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
            println!(
                "wrote {} (bars: first order blue, total orange, in the order above)",
                o.display()
            );
        }
    }
    Ok(())
}

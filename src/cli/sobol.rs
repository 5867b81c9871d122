//! `sweetspot mc --sobol`: Sobol indices of every output (the efficiency, the energy per blow,
//! the ROP and the sweet-spot WOB) for each uncertain input (analysis::sobol).

use crate::analysis::report::{self, SobolOutput};
use crate::config::Config;
use crate::figures::sobol::{quantity_label, sobol_scene};
use crate::model::Objective;
use crate::render::export;
use crate::render::scene::Scene;
use crate::render::text::format_number;
use crate::sample::space::Space;
use crate::sample::Axis;

/// Where a design or sweet-spot run ran, for its line on stderr: "the CPU", or the GPU
/// engine and its device.
pub fn engine_words(engine: &dyn crate::engine::Engine) -> String {
    match engine.backend() {
        crate::engine::Backend::Cpu => "the CPU".into(),
        _ => engine.describe(),
    }
}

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

#[allow(clippy::too_many_arguments)]
pub fn run(
    args: &SobolArgs,
    config: &Config,
    space: Space,
    wob: f64,
    at_spot: bool,
    range: Option<Axis>,
    objective: Objective,
    engine: &dyn crate::engine::Engine,
) -> crate::Result<()> {
    let t0 = std::time::Instant::now();
    let run = report::sobol(
        engine,
        &config.file,
        &space,
        wob,
        at_spot,
        range,
        args.n,
        args.seed,
        args.bootstrap,
        objective,
    )?;
    let (outputs, censored, d, n) = (&run.outputs, run.censored, run.keys.len(), args.n);
    errln!(
        "sobol: {} model evaluations in {:.3} s on {}",
        run.evaluations,
        t0.elapsed().as_secs_f64(),
        engine_words(engine)
    );
    let keys = &run.keys;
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
    for o in outputs {
        if let Some(why) = &o.undefined {
            errln!(
                "warning: {} at {place}: {why}; its Sobol indices are undefined",
                o.name
            );
            continue;
        }
        for (key, i) in keys.iter().zip(&o.indices) {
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
    let drawn: Vec<&SobolOutput> = outputs.iter().filter(|o| o.undefined.is_none()).collect();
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
                        keys,
                        &out.indices,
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
    if args.json {
        outln!("{}", run.json());
        return Ok(());
    }
    outln!(
        "Sobol indices at {place}: n = {} (x {} evaluations), {} bootstrap resamples, 95% intervals",
        args.n,
        d + 2,
        args.bootstrap
    );
    for o in outputs {
        if let Some(why) = &o.undefined {
            outln!("{}: undefined ({why})", o.name);
            continue;
        }
        outln!(
            "{:<4}{:<36}{:>10}{:>23}{:>10}{:>23}",
            "#",
            o.name,
            "first",
            "",
            "total",
            ""
        );
        for (j, (k, i)) in keys.iter().zip(&o.indices).enumerate() {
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

//! `sweetspot ridge`: the optimum kappa of the objective for each lambda and the critical
//! impedance ratio (eta's; eta_frag has none, docs/model.md §6).

use clap::Args;

use super::args::{non_negative_axis, positive};
use super::model_args::ModelArgs;
use crate::analysis::report::{self, NO_CRITICAL_RATIO};
use crate::engine::{self, Backend};
use crate::model::Objective;
use crate::sample::Axis;

#[derive(Debug, Args)]
pub struct RidgeArgs {
    /// Lambda values LO:HI:N[:log].
    #[arg(long, allow_hyphen_values = true, value_parser = non_negative_axis, default_value = "0:1:21")]
    pub lambda: Axis,
    /// Upper end of the kappa search, between 10 and 1e8; an optimum that runs into it is not
    /// interior, and the critical ratio found approaches 1/2 as it grows (docs/model.md §5).
    #[arg(long, allow_hyphen_values = true, value_parser = positive, default_value = "1e6")]
    pub kappa_max: f64,
    /// Lower end of the kappa search, below --kappa-max / 10.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, default_value = "1e-6")]
    pub kappa_min: f64,
    /// Engine for the coarse scan: auto takes a discrete or integrated GPU when there is one,
    /// else the CPU; gpu takes any adapter, software ones included.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Use the adapter whose name contains this (case-insensitive; see `sweetspot adapters`).
    /// Overrides WGPU_ADAPTER_NAME.
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// The efficiency maximised (docs/model.md §6): eta (fragmentation + radiation, the
    /// paper's, with a critical impedance ratio) or eta_frag (the interface's loop alone, whose
    /// optimum is interior for every lambda: no critical ratio).
    #[arg(long, value_enum, default_value = "eta", value_name = "OBJECTIVE")]
    pub objective: Objective,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: RidgeArgs) -> crate::Result<()> {
    report::ridge_range(args.kappa_min, args.kappa_max)?;
    report::ridge_memory(args.lambda.n)?;
    let (model, _) = args.model.model(None, None)?;
    report::ridge_model(&model, &args.model.pulse)?;
    let backend = match engine::gpu::cpu_only_model(&model) {
        None => args.backend,
        Some(what) => engine::select::cpu_only_work(args.backend, what, true),
    };
    let engine = engine::select_with(backend, args.adapter.as_deref(), true)?;
    let run = report::ridge(
        engine.as_ref(),
        args.lambda,
        args.kappa_min,
        args.kappa_max,
        &model,
        args.objective,
    )?;
    let max_name = format!("{}_max", args.objective.name());
    if args.json {
        outln!("{}", run.json());
    } else {
        outln!(
            "{:>10} {:>16} {:>14}  interior",
            "lambda",
            "kappa_opt",
            max_name
        );
        for r in &run.rows {
            outln!(
                "{:>10.6} {:>16.9e} {:>14.10}  {}",
                r.lambda,
                r.kappa_opt,
                r.eta_max,
                if r.interior {
                    "yes"
                } else {
                    "no (runs to --kappa-max)"
                }
            );
        }
        match run.lambda_critical {
            None if args.objective == Objective::EtaFrag => {
                outln!("critical impedance ratio: {NO_CRITICAL_RATIO}")
            }
            Some(lc) => outln!(
                "critical impedance ratio (no interior optimum below kappa = {:e} above it): {lc:.6}",
                args.kappa_max
            ),
            None => outln!("model: {}", run.model),
        }
    }
    Ok(())
}

//! `sweetspot ridge`: the optimum kappa of the objective for each lambda and the critical
//! impedance ratio (eta's; eta_frag has none, docs/model.md §6).

use clap::Args;
use serde_json::json;

use super::args::{non_negative_axis, positive};
use super::model_args::ModelArgs;
use crate::analysis::lambda_critical;
use crate::analysis::ridge::ridge_of;
use crate::engine::{self, Backend};
use crate::model::Objective;
use crate::sample::Axis;
use crate::InputError;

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

/// What `ridge --objective eta_frag` reports in place of a critical ratio.
pub const NO_CRITICAL_RATIO: &str = "none: eta_frag has an interior maximum for every lambda (closed form: kappa = 1/(1+lambda), docs/model.md §6)";

/// Tolerance on the critical impedance ratio.
const LAMBDA_TOL: f64 = 1e-6;

pub fn run(args: RidgeArgs) -> crate::Result<()> {
    if !(10.0..=1e8).contains(&args.kappa_max) {
        return Err(
            InputError::new("--kappa-max", args.kappa_max, "must be between 10 and 1e8 (beyond 1e8 the slope of eta at kappa_max falls below f64 rounding)").into(),
        );
    }
    if args.kappa_min >= args.kappa_max / 10.0 {
        return Err(InputError::new(
            "--kappa-min",
            args.kappa_min,
            "must be below --kappa-max / 10",
        )
        .into());
    }
    // One row per lambda (the row and its evaluations): refuse what cannot fit first.
    crate::engine::check_host_memory(
        &format!("--lambda with {} rows", args.lambda.n),
        (args.lambda.n as u64).saturating_mul(256),
    )?;
    let (model, spec) = args.model.model(None, None)?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "--pulse",
            &args.model.pulse,
            "ridge runs over lambda: give one value of the pulse parameter",
        )
        .into());
    }
    let backend = match engine::gpu::cpu_only_model(&model) {
        None => args.backend,
        Some(what) => engine::select::cpu_only_work(args.backend, what, true),
    };
    let engine = engine::select_with(backend, args.adapter.as_deref(), true)?;
    let rows = ridge_of(
        engine.as_ref(),
        args.lambda,
        args.kappa_min,
        args.kappa_max,
        &model,
        args.objective,
    )?;
    // The critical ratio is computed from the closed form's slope at kappa_max; the
    // time-stepped solver's step error is larger than that slope there, so it is left out.
    let lc = (model.uses_closed_form() && args.objective == Objective::Eta)
        .then(|| lambda_critical(args.kappa_max, LAMBDA_TOL));
    let max_name = format!("{}_max", args.objective.name());
    if args.json {
        let out = match args.objective {
            Objective::Eta => {
                json!({ "rows": rows, "lambda_critical": lc, "kappa_max": args.kappa_max, "model": model.describe(), "gamma": super::args::gamma_json(model.gamma) })
            }
            // No lambda_critical key: there is no such ratio (not a value left uncomputed).
            Objective::EtaFrag => {
                let rows: Vec<_> = rows
                    .iter()
                    .map(|r| json!({"lambda": r.lambda, "kappa_opt": r.kappa_opt, "eta_frag_max": r.eta_max, "interior": r.interior}))
                    .collect();
                json!({ "objective": "eta_frag", "rows": rows, "critical_ratio": NO_CRITICAL_RATIO, "kappa_max": args.kappa_max, "model": model.describe(), "gamma": super::args::gamma_json(model.gamma) })
            }
        };
        outln!("{out}");
    } else {
        outln!(
            "{:>10} {:>16} {:>14}  interior",
            "lambda",
            "kappa_opt",
            max_name
        );
        for r in &rows {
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
        match lc {
            None if args.objective == Objective::EtaFrag => {
                outln!("critical impedance ratio: {NO_CRITICAL_RATIO}")
            }
            Some(lc) => outln!(
                "critical impedance ratio (no interior optimum below kappa = {:e} above it): {lc:.6}",
                args.kappa_max
            ),
            None => outln!("model: {}", model.describe()),
        }
    }
    Ok(())
}

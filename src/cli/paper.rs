//! `sweetspot paper`: parses the flags, prepares the output folder, runs the figures and the
//! report of figures::paper in one output group and prints the summary.

use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::progress::{allowed, Progress};
use crate::analysis::claims;
use crate::engine::{self, Backend};
use crate::figures::paper::{
    draw_figures, profiles, sort_claims, write_reports, Ctx, Report, FIGURES, TABLE_LAMBDAS,
};
use crate::render::{output, Colormap};
use crate::sample::Axis;
use crate::InputError;

#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Folder for the figures and the report (created if missing; its parent must exist).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Kappa points of each map (lambda gets half as many).
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(32..=4096))]
    pub resolution: u32,
    /// Colormap of the maps.
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    /// Engine: auto takes a GPU when there is one, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Largest stiffness of the ridge and critical-ratio searches, in [10, 1e8] (above 1e8 the
    /// slope test of lambda_c sinks into f64 rounding; docs/model.md §5).
    #[arg(long, default_value_t = 1e6, value_parser = kappa_max, value_name = "K")]
    pub kappa_max: f64,
    /// Print one JSON object on stdout (the claims and the files).
    #[arg(long)]
    pub json: bool,
}

fn kappa_max(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (10.0..=1e8).contains(&v) => Ok(v),
        Ok(_) => Err(format!("'{s}' is outside [10, 1e8]")),
        Err(_) => Err(format!("'{s}' is not a number")),
    }
}

/// The output folder: created when missing; an existing file or a missing parent is refused.
fn prepare_dir(dir: &Path) -> Result<(), crate::Error> {
    let bad = |reason: &str| InputError::new("--output", dir.display(), reason);
    if dir.exists() && !dir.is_dir() {
        return Err(bad("exists and is not a folder").into());
    }
    if !dir.exists() {
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(bad("its parent folder does not exist").into());
        }
        std::fs::create_dir(dir).map_err(|e| bad(&format!("cannot be created ({e})")))?;
    }
    output::check_output("--output", &dir.join("report.md"), &["md"])?;
    Ok(())
}

pub fn run(args: PaperArgs) -> crate::Result<()> {
    let created = !args.output.exists();
    prepare_dir(&args.output)?;
    // One group: the figures and the reports appear together, the report last
    // (render::output); a folder this run created is removed again on an error.
    let r = output::group(|| write_all(&args));
    if r.is_err() && created {
        let _ = std::fs::remove_dir(&args.output);
    }
    r
}

fn write_all(args: &PaperArgs) -> crate::Result<()> {
    let dir = args.output.as_path();
    let engine = engine::select(args.backend, true)?;
    let e = engine.as_ref();
    let nk = args.resolution as usize;
    let progress = Progress::new(Some(FIGURES.len() as u64 + 2), "paper", allowed(args.json));
    progress.message("ridge");
    let rows = crate::analysis::ridge(e, Axis::new(0.0, 1.0, 201, false), 1e-6, args.kappa_max)?;
    let marks = claims::ridge_marks(e, args.kappa_max)?;
    progress.inc();
    let ctx = Ctx {
        engine: e,
        dir,
        nk,
        nl: nk.div_ceil(2),
        colormap: args.colormap,
        kappa_max: args.kappa_max,
        rows,
        marks,
    };
    let (figs, mut rows) = draw_figures(&ctx, &|name| progress.message(name), &|| progress.inc())?;
    progress.message("report");
    rows.push((claims::fe_lambda(&claims::TABLE1), None));
    sort_claims(&mut rows);
    let checks = vec![claims::energy_balance(e)?];
    let table = claims::ridge_table(e, &TABLE_LAMBDAS, args.kappa_max)?;
    let report = Report {
        claims: &rows,
        checks: &checks,
        table: &table,
        marks: &ctx.marks,
        figs: &figs,
        engine: &engine.describe(),
    };
    write_reports(dir, &report)?;
    progress.inc();
    progress.finish();
    print_summary(args, &report);
    if !checks.iter().all(|c| c.holds) {
        errln!("paper: a self-check of the model failed (see the report)");
    }
    Ok(())
}

/// What the run prints on stdout: one JSON object with `--json`, else a line per claim and
/// self-check and the files written.
fn print_summary(args: &PaperArgs, r: &Report) {
    let dir = args.output.as_path();
    let checks_hold = r.checks.iter().all(|c| c.holds);
    if args.json {
        outln!(
            "{}",
            json!({
                "folder": dir,
                "claims": r.claims.iter().map(|(c, f)| json!({
                    "id": c.id,
                    "claim": c.claim,
                    "paper": c.paper,
                    "ours": c.ours,
                    "verdict": c.verdict,
                    "note": c.note,
                    "values": c.values.iter().map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
                    "figure": f,
                })).collect::<Vec<_>>(),
                "checks": r.checks,
                "checks_hold": checks_hold,
                "kappa_max": args.kappa_max,
                "lambda_critical": r.marks.lambda_c,
                "ridge_marks": r.marks,
                "figures": r.figs.iter().map(|f| f.0).collect::<Vec<_>>(),
                "reports": ["report.md", "report.html"],
                "profiles": profiles().iter().map(|p| p.name).collect::<Vec<_>>(),
                "engine": r.engine,
            })
        );
    } else {
        for (c, _) in r.claims {
            outln!("{:<18} {}: {}", c.verdict.label(), c.id, c.ours);
        }
        for c in r.checks {
            outln!(
                "{:<18} {}: {}",
                if c.holds {
                    "self-check ok"
                } else {
                    "SELF-CHECK FAILS"
                },
                c.id,
                c.computed
            );
        }
        outln!(
            "wrote {} figures, report.md and report.html to {}",
            r.figs.len(),
            dir.display()
        );
    }
}

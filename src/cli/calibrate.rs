//! `sweetspot calibrate`: a configuration's free keys fitted to a rig's ROP log
//! (docs/model.md §10.1), with 95% intervals, identifiability, the fitted configuration as
//! TOML and a figure of the data, the fitted curve, its band and the sweet spot's window.

use std::path::PathBuf;

use clap::Args;

use crate::analysis::calibrate::{
    calibrate, default_keys, short, Calibration, CalibrationInput, RopLog, RATIO_MAX,
};
use crate::config::Config;
use crate::model::Objective;
use crate::render::{export, output};
use crate::InputError;

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Drilling configuration (TOML, docs/config.md): the model and the starting values.
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// The ROP log: CSV with a header naming wob_n (N) and rop_m_per_h (m/h), and optionally
    /// weight (relative, 1/variance). Rows in any order; rows of equal WOB are averaged.
    #[arg(value_name = "LOG.csv")]
    pub log: PathBuf,
    /// The free keys, by their configuration path, comma separated: any numeric key, e.g.
    /// interface.stiffness_ref,interface.exponent,rock.specific_energy (the default for
    /// law = "power"). Positive keys are fitted in ln (docs/model.md §10.1).
    #[arg(long, value_delimiter = ',', value_name = "KEY,...")]
    pub fit: Vec<String>,
    /// The fitted configuration (TOML): the input's text with the fitted numbers. Written
    /// only when every free key is identifiable.
    #[arg(short = 'o', long = "output", value_name = "FITTED.toml")]
    pub output: Option<PathBuf>,
    /// Figure: the log, the fitted curve with its 95% band, the sweet spot and its 1%/5%
    /// windows (PNG or SVG).
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<PathBuf>,
    /// What counts as useful energy (docs/model.md §6). Default: the configuration's
    /// `objective`, else eta.
    #[arg(long, value_enum, value_name = "OBJECTIVE")]
    pub objective: Option<Objective>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: CalibrateArgs) -> crate::Result<()> {
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["toml"])?;
    }
    if let Some(o) = &args.plot {
        output::check_output("--plot", o, &export::FIGURE_EXTS)?;
    }
    let text = crate::inputs::read_to_string(&args.config).map_err(|e| {
        InputError::new(
            "--config",
            args.config.display(),
            format!("cannot be read ({e})"),
        )
    })?;
    let config = Config::parse(&args.config.display().to_string(), &text)?;
    let log_name = args.log.display().to_string();
    let log_text = crate::inputs::read_to_string(&args.log)
        .map_err(|e| InputError::new("LOG", &log_name, format!("cannot be read ({e})")))?;
    let log = RopLog::parse(&log_name, &log_text)?;
    let keys = if args.fit.is_empty() {
        default_keys(&config)?
    } else {
        args.fit.iter().map(|k| k.trim().to_string()).collect()
    };
    let cal = calibrate(&CalibrationInput {
        config: &config,
        text: &text,
        log: &log,
        log_name: &log_name,
        keys: &keys,
        objective: args.objective,
    })?;

    if !log.was_sorted {
        errln!("note: {log_name}: rows not in increasing WOB; sorted");
    }
    for (w, n) in log.averaged() {
        errln!(
            "note: {log_name}: {n} rows at wob_n = {} averaged (weighted mean; their scatter counts in the residual)",
            crate::error::num(w)
        );
    }
    for k in cal.keys.iter().filter(|k| k.was_distribution) {
        errln!(
            "note: {} is a distribution in {}: fitted as its mean, written as the fitted number",
            k.key,
            config.file
        );
    }
    let (first, last) = (log.points[0].wob, log.points[log.points.len() - 1].wob);
    if cal.spot.wob < first || cal.spot.wob > last {
        errln!(
            "warning: the fitted sweet spot ({} N) lies outside the logged WOBs ({}..{} N): it is an extrapolation of the model",
            short(cal.spot.wob),
            short(first),
            short(last)
        );
    }
    let write_toml = cal.identifiable();
    output::group(|| -> crate::Result<()> {
        if let Some(o) = &args.plot {
            export::write_scene(
                o,
                &crate::figures::calibrate::scene(&config.file, &log_name, &cal),
            )?;
        }
        if let (Some(o), true) = (&args.output, write_toml) {
            output::write_atomic(o, |w| {
                std::io::Write::write_all(w, cal.fitted_text.as_bytes())
            })?;
        }
        Ok(())
    })?;

    if args.json {
        outln!("{}", cal.json());
    } else {
        print_table(&config.file, &log_name, &cal);
        if let Some(o) = &args.plot {
            outln!("wrote {} (the log, the fitted curve, its 95% band, the sweet spot and its windows)", o.display());
        }
        if let (Some(o), true) = (&args.output, write_toml) {
            outln!(
                "wrote {} (the configuration with the fitted values)",
                o.display()
            );
        }
    }
    if !cal.identifiable() {
        for r in &cal.reasons {
            errln!("not identifiable: {r}");
        }
        let withheld = match &args.output {
            Some(o) => format!("; {} not written", o.display()),
            None => String::new(),
        };
        return Err(crate::Error::Unanswered(format!(
            "not identifiable from {log_name}: fix fewer keys (--fit) or log WOBs on both sides of the sweet spot{withheld}"
        )));
    }
    Ok(())
}

fn print_table(file: &str, log_name: &str, c: &Calibration) {
    let averaged = c.log.averaged().len();
    outln!(
        "{file} fitted to {log_name}: {} rows at {} WOBs{}, objective {}",
        c.log.rows,
        c.log.points.len(),
        if averaged > 0 {
            format!(" ({averaged} WOBs averaged)")
        } else {
            String::new()
        },
        c.objective.name()
    );
    let w = c.keys.iter().map(|k| k.key.len()).max().unwrap_or(3).max(3);
    outln!(
        "{:<w$}  {:>12}  {:>12}  {:>27}  {}",
        "key",
        "start",
        "fitted",
        "95% interval",
        "identifiable"
    );
    for k in &c.keys {
        let ci = k.ci.map_or("-".to_string(), |c| {
            format!("{} .. {}", short(c[0]), short(c[1]))
        });
        outln!(
            "{:<w$}  {:>12}  {:>12}  {:>27}  {}",
            k.key,
            short(k.start),
            short(k.value),
            ci,
            if k.identifiable { "yes" } else { "no" }
        );
    }
    outln!(
        "residual: s = {} m/h at unit weight, {} degrees of freedom (t = {}); condition number {} (identifiable: below 1e10 and intervals within a factor {RATIO_MAX})",
        short(c.s),
        c.dof,
        short(c.t95),
        short(c.condition)
    );
    let s = &c.spot;
    let kn = |v: f64| short(v / 1e3);
    outln!(
        "sweet spot: wob = {} kN{}{}, rop = {} m/h; ROP within 1% over {}..{} kN, within 5% over {}..{} kN",
        kn(s.wob),
        s.wob_ci
            .map_or(String::new(), |ci| format!(" (95% {}..{} kN)", kn(ci[0]), kn(ci[1]))),
        if s.interior { "" } else { " (end of the range)" },
        short(s.rop),
        kn(s.window_1pct[0]),
        kn(s.window_1pct[1]),
        kn(s.window_5pct[0]),
        kn(s.window_5pct[1])
    );
}

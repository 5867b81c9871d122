//! `sweetspot synth`: synthetic measured waves (t,f_i,f_r) for a known interface, with seeded
//! noise, for tests and demonstrations of `identify`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::args::{non_negative, positive};
use crate::analysis::synth::{synth, SynthSpec};
use crate::model::Law;
use crate::render::output;
use crate::sample::pulse_spec::{PulseSpec, TimeUnit};
use crate::InputError;

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Scaled interface stiffness kappa.
    #[arg(long, value_parser = positive)]
    pub kappa: f64,
    /// Bit/rock impedance ratio lambda.
    #[arg(long, value_parser = non_negative)]
    pub lambda: f64,
    /// Unloading slope ratio gamma (>= 1, or inf).
    #[arg(long, default_value = "inf")]
    pub gamma: String,
    /// Incident profile: exp, rect:D, texp, halfsine:D, stepped:R, csv:FILE (no sweep).
    #[arg(long, default_value = "exp")]
    pub pulse: String,
    /// Noise standard deviation on each wave, relative to the incident peak.
    #[arg(long, value_parser = non_negative, default_value_t = 0.0)]
    pub noise: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number of samples.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(16..=100_000_000))]
    pub samples: u32,
    /// Record length (T*).
    #[arg(long, value_parser = positive, default_value_t = 10.0)]
    pub duration: f64,
    /// Pre-trigger length before the pulse arrives (T*).
    #[arg(long, value_parser = non_negative, default_value_t = 0.5)]
    pub pre: f64,
    /// Output CSV (t,f_i,f_r in units of T* and F*).
    #[arg(short = 'o', long = "output", value_name = "FILE.csv")]
    pub output: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: SynthArgs) -> crate::Result<()> {
    output::check_output("--output", &args.output, &["csv"])?;
    let gamma = match args.gamma.trim() {
        "inf" | "infinity" => f64::INFINITY,
        s => match s.parse::<f64>() {
            Ok(v) if v >= 1.0 && v.is_finite() => v,
            _ => {
                return Err(
                    InputError::new("--gamma", &args.gamma, "must be a number >= 1 or inf").into(),
                )
            }
        },
    };
    let spec = PulseSpec::parse(&args.pulse, TimeUnit::TStar, None)?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "--pulse",
            &args.pulse,
            "synth takes one profile, not a sweep",
        )
        .into());
    }
    if args.pre >= args.duration {
        return Err(InputError::new(
            "--pre",
            args.pre,
            format!("must be below --duration {}", args.duration),
        )
        .into());
    }
    let s = SynthSpec {
        law: Law {
            kappa: args.kappa,
            lambda: args.lambda,
            gamma,
        },
        pulse: spec.pulse,
        samples: args.samples as usize,
        duration: args.duration,
        pre: args.pre,
        noise: args.noise,
        seed: args.seed,
    };
    let (clean, noisy) = synth(&s);
    output::write_atomic(&args.output, |w| {
        w.write_all(crate::analysis::synth::to_csv(&noisy).as_bytes())
    })?;
    let sigma = args.noise * clean.incident_peak();
    if args.json {
        outln!(
            "{}",
            json!({
                "output": args.output,
                "kappa": args.kappa,
                "lambda": args.lambda,
                "gamma": super::args::gamma_json(gamma),
                "pulse": s.pulse.spec(),
                "samples": s.samples,
                "step": s.duration / (s.samples - 1) as f64,
                "noise_sigma": sigma,
                "incident_peak": clean.incident_peak(),
                "seed": args.seed,
            })
        );
    } else {
        outln!(
            "wrote {} ({} samples, step {:.6} T*, noise sigma {:.3e} F*)",
            args.output.display(),
            s.samples,
            s.duration / (s.samples - 1) as f64,
            sigma
        );
    }
    Ok(())
}

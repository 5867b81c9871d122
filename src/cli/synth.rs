//! `sweetspot synth`: synthetic measured waves (t,f_i,f_r) for a known interface, with seeded
//! noise, for tests and demonstrations of `identify`.

use std::path::PathBuf;

use clap::Args;

use super::args::{non_negative, positive};
use crate::analysis::report;
use crate::analysis::synth::SynthSpec;
use crate::model::Law;
use crate::render::output;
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
    /// Number of samples, at least 16 (`2000` or `2e3`); the record must fit in the memory
    /// available (checked before anything is computed).
    #[arg(long, default_value = "2000", value_parser = super::args::count)]
    pub samples: u64,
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
    let gamma = super::model_args::gamma(&args.gamma)
        .map_err(|why| InputError::new("--gamma", &args.gamma, why))?;
    let pulse = report::synth_pulse(&args.pulse)?;
    let s = report::synthesise(SynthSpec {
        law: Law {
            kappa: args.kappa,
            lambda: args.lambda,
            gamma,
        },
        pulse,
        samples: args.samples as usize,
        duration: args.duration,
        pre: args.pre,
        noise: args.noise,
        seed: args.seed,
    })?;
    output::write_atomic(&args.output, |w| {
        crate::analysis::synth::write_csv(&s.noisy, w)
    })?;
    let sigma = args.noise * s.clean.incident_peak();
    if args.json {
        outln!("{}", s.json(Some(&args.output)));
    } else {
        outln!(
            "wrote {} ({} samples, step {:.6} T*, noise sigma {:.3e} F*)",
            args.output.display(),
            s.spec.samples,
            s.spec.duration / (s.spec.samples - 1) as f64,
            sigma
        );
    }
    Ok(())
}

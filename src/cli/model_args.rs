//! The model options shared by point, map and ridge: impact profile, interface law, solver,
//! steps and multiple reflections.

use clap::Args;

use crate::engine::{Bit, Model, SolverChoice};
use crate::model::pulse::{DEFAULT_ACCURACY, MAX_TOL};
use crate::model::{Steps, Stop};
use crate::sample::pulse_spec::{PulseSpec, TimeUnit};
use crate::InputError;

const HEADING: &str = "Model (impact profile, interface law, solver)";

#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Impact profile: exp (rigid hammer), rect:D, texp, halfsine:D, stepped:R (area ratio),
    /// csv:FILE (columns t,f); a parameter range such as rect:0.5:8:64 sweeps it (map: rows).
    #[arg(long, default_value = "exp", help_heading = HEADING)]
    pub pulse: String,
    /// Time unit of a csv:FILE pulse: t* (units of T*) or s (seconds, divided by T*).
    #[arg(long, value_enum, default_value = "t*", help_heading = HEADING)]
    pub time_unit: TimeUnit,
    /// T* in seconds, for --time-unit s (point takes it from the SI inputs when given).
    #[arg(long, value_parser = super::args::positive, help_heading = HEADING)]
    pub time_scale: Option<f64>,
    /// Unloading/reloading slope over the loading slope, >= 1, or inf (no elastic recovery).
    #[arg(long, value_parser = gamma, default_value = "inf", help_heading = HEADING)]
    pub gamma: f64,
    /// closed (rigid hammer, gamma = inf, one pass), transient (time-stepped), or auto.
    #[arg(long, value_enum, default_value = "auto", help_heading = HEADING)]
    pub solver: SolverChoice,
    /// Fixed number of steps over the pulse (with --bit-length: per round trip) instead of the
    /// default choice. Default: steps chosen per case so that eta and ft_max are within 1e-6
    /// relative (absolute below 1e-2), by step doubling (docs/model.md §7).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), help_heading = HEADING)]
    pub steps: Option<u32>,
    /// Node placement by the incident wave instead of the default accuracy: largest linear
    /// interpolation defect per step, relative to the pulse's peak, in (0, 1e-2] (docs/model.md
    /// §7).
    #[arg(long, value_parser = tolerance_tol, help_heading = HEADING)]
    pub tol: Option<f64>,
    /// Bit round trip tau_b = 2 L_b/(c T*), in T*: enables multiple reflections (rigid hammer).
    /// Any positive value: above 100 it runs as 100 (the passes no longer overlap), below 1e-3
    /// without --passes it is the mass-less-link limit; a run is at most 2^22 steps (about a
    /// second). docs/model.md §8.
    #[arg(long, value_parser = super::args::positive, help_heading = HEADING)]
    pub bit_length: Option<f64>,
    /// Round trips to simulate (default with --bit-length: until settled, i.e. until no more
    /// than --residual-tol can still reach the rock, docs/model.md §8).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000), help_heading = HEADING)]
    pub passes: Option<u32>,
    /// The stop rule's tolerance: stop once at most this fraction of the impact energy can
    /// still reach the rock (energy left in bit, interface and hammer, or the hammer gone for
    /// good, docs/model.md §8).
    #[arg(long, value_parser = tolerance, default_value_t = 1e-6, help_heading = HEADING)]
    pub residual_tol: f64,
}

/// `inf` or a finite number >= 1.
pub fn gamma(s: &str) -> Result<f64, String> {
    let t = s.trim();
    if matches!(t, "inf" | "infinity" | "Inf" | "INF") {
        return Ok(f64::INFINITY);
    }
    let v: f64 = t
        .parse()
        .map_err(|_| "is not a number (or inf)".to_string())?;
    if v.is_nan() || v < 1.0 {
        return Err("must be >= 1 (unloading is at least as stiff as loading) or inf".into());
    }
    Ok(v)
}

/// A tolerance in (0, 0.1].
pub fn tolerance(s: &str) -> Result<f64, String> {
    let v = super::args::positive(s)?;
    if v > 0.1 {
        return Err("must be at most 0.1".into());
    }
    Ok(v)
}

/// A `--tol` in (0, 1e-2].
pub fn tolerance_tol(s: &str) -> Result<f64, String> {
    let v = super::args::positive(s)?;
    if v > MAX_TOL {
        return Err(format!("must be at most {MAX_TOL:e}"));
    }
    Ok(v)
}

/// Bytes per node of a table held by the solver and its callers (time and force, and a
/// reflected wave or a second level beside it).
const BYTES_PER_NODE: f64 = 32.0;

impl ModelArgs {
    /// The parsed profile (with `time_scale` from the SI inputs when the flag is absent).
    pub fn pulse_spec(&self, si_time_scale: Option<f64>) -> Result<PulseSpec, InputError> {
        PulseSpec::parse(
            &self.pulse,
            self.time_unit,
            self.time_scale.or(si_time_scale),
        )
    }

    /// The model for the engine; `tau_b` overrides --bit-length (from SI inputs).
    pub fn model(
        &self,
        si_time_scale: Option<f64>,
        tau_b: Option<f64>,
    ) -> Result<(Model, PulseSpec), InputError> {
        let spec = self.pulse_spec(si_time_scale)?;
        let tau_b = tau_b.or(self.bit_length);
        if self.passes.is_some() && tau_b.is_none() {
            return Err(InputError::new(
                "--passes",
                self.passes.unwrap_or(0),
                "needs the bit's round trip: give --bit-length (or the bit length in SI)",
            ));
        }
        let steps = match (self.steps, self.tol) {
            (Some(n), Some(_)) => {
                return Err(InputError::new(
                    "--steps",
                    n,
                    "cannot be combined with --tol: give one of them",
                ))
            }
            (Some(n), None) => Steps::Fixed(n as usize),
            (None, Some(tol)) => Steps::Auto { tol },
            (None, None) => Steps::Accuracy {
                rel: DEFAULT_ACCURACY,
            },
        };
        // The table's memory against what this machine has free.
        let (flag, value) = match (self.steps, self.tol) {
            (Some(n), _) => ("--steps", n.to_string()),
            (_, Some(t)) => ("--tol", format!("{t:e}")),
            _ => ("", String::new()),
        };
        if !flag.is_empty() {
            let bytes = BYTES_PER_NODE * spec.pulse.nodes_estimate(steps);
            if let Some(avail) = crate::engine::available_memory() {
                if bytes > avail as f64 {
                    return Err(InputError::new(
                        flag,
                        value,
                        format!(
                            "needs about {:.3e} bytes for the node table, more than the {} bytes \
                             available",
                            bytes, avail
                        ),
                    ));
                }
            }
        }
        let bit = tau_b.map(|tau_b| Bit {
            tau_b,
            steps_per_trip: self.steps.map(|n| n as usize),
            stop: match self.passes {
                Some(n) => Stop::Passes(n as usize),
                None => Stop::Settled(self.residual_tol),
            },
        });
        let model = Model {
            pulse: spec.pulse.clone(),
            pulse_axis: spec.sweep,
            lambda: 0.0,
            gamma: self.gamma,
            solver: self.solver,
            steps,
            bit,
        };
        model.check()?;
        if self.steps.is_some() && model.uses_closed_form() {
            errln!("warning: --steps has no effect: this case runs on the closed form (give --solver transient to step it)");
        }
        Ok((model, spec))
    }
}

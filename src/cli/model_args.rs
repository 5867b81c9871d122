//! The model options shared by point, map and ridge: impact profile, interface law, solver,
//! steps and multiple reflections.

use clap::Args;

use crate::engine::{Model, ModelOptions, SolverChoice};
use crate::model::pulse::MAX_TOL;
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
    /// Unloading/reloading slope over the loading slope, >= 1, or inf (no elastic recovery);
    /// above 1e16 it is rigid unloading to f64 precision and runs as inf (docs/model.md §3).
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
    /// Bit round trip tau_b = 2 L_b/(c T*), in T*: enables multiple reflections, with the rigid
    /// hammer of --pulse exp or the elastic one of stepped:Z (no other pulse). Any positive
    /// value: above 100 it runs as 100 (the passes no longer overlap; an elastic hammer adds its
    /// own round trip); for the rigid hammer below 1e-3 (0.05 with finite --gamma) without
    /// --passes it is the mass-less-link limit; a run is at most 2^22 steps (seconds).
    /// docs/model.md §8.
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

/// `inf` or a finite number >= 1; above [`GAMMA_RIGID`](crate::model::interface::GAMMA_RIGID)
/// (rigid unloading to f64 precision) it is inf.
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
    if v > crate::model::interface::GAMMA_RIGID {
        return Ok(f64::INFINITY);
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

impl ModelArgs {
    /// The flags as the library's plain options.
    pub fn options(&self) -> ModelOptions {
        ModelOptions {
            pulse: self.pulse.clone(),
            time_unit: self.time_unit,
            time_scale: self.time_scale,
            gamma: self.gamma,
            solver: self.solver,
            steps: self.steps,
            tol: self.tol,
            bit_length: self.bit_length,
            passes: self.passes,
            residual_tol: self.residual_tol,
        }
    }

    /// The parsed profile (with `time_scale` from the SI inputs when the flag is absent).
    pub fn pulse_spec(&self, si_time_scale: Option<f64>) -> Result<PulseSpec, InputError> {
        self.options().pulse_spec(si_time_scale)
    }

    /// The model for the engine; `tau_b` overrides --bit-length (from SI inputs).
    pub fn model(
        &self,
        si_time_scale: Option<f64>,
        tau_b: Option<f64>,
    ) -> Result<(Model, PulseSpec), InputError> {
        let options = self.options();
        let (model, spec) = options.model(si_time_scale, tau_b)?;
        if options.steps_unused(&model) {
            errln!("warning: --steps has no effect: this case runs on the closed form (give --solver transient to step it)");
        }
        Ok((model, spec))
    }
}

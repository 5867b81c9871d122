//! The model options of point, map and ridge as plain values (the CLI's flags and the Python
//! binding's keyword arguments both end here), and the checked `Model` they give.

use super::{Bit, Model, SolverChoice};
use crate::model::pulse::{DEFAULT_ACCURACY, MAX_TOL};
use crate::model::{Steps, Stop};
use crate::sample::pulse_spec::{PulseSpec, TimeUnit};
use crate::InputError;

/// Impact profile, interface law, solver, steps and multiple reflections (docs/model.md §2,
/// §3, §7, §8). Errors name the CLI flag of the field.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOptions {
    /// `exp`, `rect:D`, `texp`, `halfsine:D`, `stepped:R`, `csv:FILE`, or a sweep.
    pub pulse: String,
    pub time_unit: TimeUnit,
    /// T* in seconds, for a csv pulse in seconds.
    pub time_scale: Option<f64>,
    /// Unloading over loading slope (>= 1, or infinity).
    pub gamma: f64,
    pub solver: SolverChoice,
    /// Fixed steps over the pulse (per round trip with a bit) instead of the default accuracy.
    pub steps: Option<u32>,
    /// Node placement by the incident wave's interpolation defect, in (0, 1e-2], instead of
    /// the default accuracy (docs/model.md §7).
    pub tol: Option<f64>,
    /// Bit round trip tau_b in T*: enables multiple reflections.
    pub bit_length: Option<f64>,
    /// Round trips to simulate (default: until settled, docs/model.md §8).
    pub passes: Option<u32>,
    /// The stop rule's tolerance (fraction of the impact energy that can still reach the rock).
    pub residual_tol: f64,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            pulse: "exp".into(),
            time_unit: TimeUnit::TStar,
            time_scale: None,
            gamma: f64::INFINITY,
            solver: SolverChoice::Auto,
            steps: None,
            tol: None,
            bit_length: None,
            passes: None,
            residual_tol: 1e-6,
        }
    }
}

/// A tolerance in (0, `max`].
fn check_tolerance(flag: &str, v: f64, max: f64) -> Result<(), InputError> {
    if !(v.is_finite() && v > 0.0 && v <= max) {
        return Err(InputError::new(flag, v, format!("must be in (0, {max:e}]")));
    }
    Ok(())
}

/// Bytes per node of a table held by the solver and its callers (time and force, and a
/// reflected wave or a second level beside it).
const BYTES_PER_NODE: f64 = 32.0;

impl ModelOptions {
    /// The parsed profile (`time_scale` from the SI inputs when the option is absent).
    pub fn pulse_spec(&self, si_time_scale: Option<f64>) -> Result<PulseSpec, InputError> {
        PulseSpec::parse(
            &self.pulse,
            self.time_unit,
            self.time_scale.or(si_time_scale),
        )
    }

    /// Whether `steps` is given but the model runs on the closed form (the CLI warns).
    pub fn steps_unused(&self, model: &Model) -> bool {
        self.steps.is_some() && model.uses_closed_form()
    }

    /// The model for the engine; `tau_b` overrides `bit_length` (from SI inputs). Values the
    /// CLI's parsers already check (gamma, tolerances, counts) are checked again here for
    /// callers that build the options directly.
    pub fn model(
        &self,
        si_time_scale: Option<f64>,
        tau_b: Option<f64>,
    ) -> Result<(Model, PulseSpec), InputError> {
        if self.gamma.is_nan() || self.gamma < 1.0 {
            return Err(InputError::new(
                "--gamma",
                self.gamma,
                "must be >= 1 (unloading is at least as stiff as loading) or inf",
            ));
        }
        if let Some(t) = self.tol {
            check_tolerance("--tol", t, MAX_TOL)?;
        }
        check_tolerance("--residual-tol", self.residual_tol, 0.1)?;
        if let Some(n) = self.steps {
            if n == 0 {
                return Err(InputError::new("--steps", n, "must be at least 1"));
            }
        }
        if let Some(n) = self.passes {
            if !(1..=10_000).contains(&n) {
                return Err(InputError::new("--passes", n, "must be in 1..=10000"));
            }
        }
        if let Some(b) = self.bit_length {
            crate::sample::axis::check_value(
                "--bit-length",
                b,
                crate::sample::axis::Domain::Positive,
            )?;
        }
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
            if let Some(avail) = super::available_memory() {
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
        Ok((model, spec))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_options_are_the_papers_model() {
        let (model, spec) = ModelOptions::default().model(None, None).unwrap();
        assert_eq!(model, Model::default());
        assert!(spec.sweep.is_none());
    }

    #[test]
    fn values_the_cli_parsers_would_refuse_are_refused_by_name() {
        let bad = |o: ModelOptions| o.model(None, None).unwrap_err().flag;
        let d = ModelOptions::default;
        assert_eq!(bad(ModelOptions { gamma: 0.5, ..d() }), "--gamma");
        assert_eq!(
            bad(ModelOptions {
                gamma: f64::NAN,
                ..d()
            }),
            "--gamma"
        );
        assert_eq!(
            bad(ModelOptions {
                tol: Some(0.0),
                ..d()
            }),
            "--tol"
        );
        assert_eq!(
            bad(ModelOptions {
                tol: Some(0.02),
                ..d()
            }),
            "--tol"
        );
        assert_eq!(
            bad(ModelOptions {
                steps: Some(10),
                tol: Some(1e-4),
                ..d()
            }),
            "--steps"
        );
        assert_eq!(
            bad(ModelOptions {
                residual_tol: f64::NAN,
                ..d()
            }),
            "--residual-tol"
        );
        assert_eq!(
            bad(ModelOptions {
                steps: Some(0),
                ..d()
            }),
            "--steps"
        );
        assert_eq!(
            bad(ModelOptions {
                passes: Some(3),
                ..d()
            }),
            "--passes"
        );
        assert_eq!(
            bad(ModelOptions {
                bit_length: Some(-1.0),
                ..d()
            }),
            "--bit-length"
        );
        assert_eq!(
            bad(ModelOptions {
                pulse: "nope".into(),
                ..d()
            }),
            "--pulse"
        );
        let (m, _) = ModelOptions {
            bit_length: Some(2.0),
            passes: Some(3),
            ..d()
        }
        .model(None, None)
        .unwrap();
        assert_eq!(m.bit.map(|b| b.stop), Some(Stop::Passes(3)));
    }
}

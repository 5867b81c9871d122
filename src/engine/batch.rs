//! What an engine evaluates: the cases and the quantity.

use crate::error::InputError;
use crate::sample::Axis;

pub use crate::model::Quantity;

/// A (kappa, lambda) grid: case `i = row * kappa.n + col`, lambda along rows, kappa fastest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub kappa: Axis,
    pub lambda: Axis,
}

impl Grid {
    pub fn len(&self) -> usize {
        self.kappa.n * self.lambda.n
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One case given explicitly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CasePoint {
    pub kappa: f64,
    pub lambda: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Cases {
    /// Generated from the axes where they are evaluated (no per-case upload).
    Grid(Grid),
    List(Vec<CasePoint>),
}

impl Cases {
    pub fn len(&self) -> usize {
        match self {
            Cases::Grid(g) => g.len(),
            Cases::List(l) => l.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The i-th case.
    pub fn case(&self, i: usize) -> CasePoint {
        match self {
            Cases::Grid(g) => CasePoint {
                kappa: g.kappa.value(i % g.kappa.n),
                lambda: g.lambda.value(i / g.kappa.n),
            },
            Cases::List(l) => l[i],
        }
    }
}

/// A batch: the cases, the quantity to evaluate for each, and the model they use.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    pub cases: Cases,
    pub quantity: Quantity,
    /// Profile, interface law, solver (default: the paper's closed form).
    pub model: Model,
}

impl Batch {
    pub fn grid(kappa: Axis, lambda: Axis, quantity: Quantity) -> Self {
        Batch {
            cases: Cases::Grid(Grid { kappa, lambda }),
            quantity,
            model: Model::default(),
        }
    }

    pub fn list(cases: Vec<CasePoint>, quantity: Quantity) -> Self {
        Batch {
            cases: Cases::List(cases),
            quantity,
            model: Model::default(),
        }
    }

    /// The rows of a map over (kappa, rows): the lambda axis, or, when `model` sweeps its
    /// pulse parameter, that sweep at the one value of `lambda` (which `model` then takes).
    pub fn map_rows(lambda: Axis, model: &mut Model) -> Result<Axis, InputError> {
        match model.pulse_axis {
            Some(axis) => {
                if lambda.n != 1 {
                    return Err(InputError::new(
                        "--lambda",
                        lambda.spec(),
                        "a swept --pulse maps over (kappa, pulse parameter): give one --lambda value",
                    ));
                }
                model.lambda = lambda.lo;
                Ok(axis)
            }
            None => Ok(lambda),
        }
    }

    /// The same cases with another model.
    pub fn with_model(mut self, model: Model) -> Self {
        self.model = model;
        self
    }

    pub fn len(&self) -> usize {
        self.cases.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cases.is_empty()
    }
}

/// Which solver evaluates the cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverChoice {
    /// The closed form (rigid hammer, gamma = inf, one pass only).
    Closed,
    /// The time-stepped solver (any profile, interface law, passes).
    Transient,
    /// The closed form where it applies, else the time-stepped solver.
    Auto,
}

/// The bit, for multiple reflections (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Bit {
    /// Round trip `tau_b = 2 L_b/(c T*)`.
    pub tau_b: f64,
    /// Steps per round trip (None: the default step).
    pub steps_per_trip: Option<usize>,
    pub stop: crate::model::Stop,
}

/// What the cases are evaluated with: the impact profile, the interface law, the solver.
/// The default is the paper's model (rigid hammer, gamma = inf, one pass, closed form).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Model {
    pub pulse: crate::model::Pulse,
    /// When set, the grid's rows are this sweep of the pulse parameter (its `lambda` axis
    /// holds the parameter values) and every case has impedance ratio `lambda`.
    pub pulse_axis: Option<Axis>,
    pub lambda: f64,
    /// Unloading slope over loading slope (`inf`: rigid unloading).
    pub gamma: f64,
    pub solver: SolverChoice,
    pub steps: crate::model::Steps,
    /// Multiple reflections; None: one pass (the paper's model).
    pub bit: Option<Bit>,
}

impl Default for Model {
    fn default() -> Self {
        Model {
            pulse: crate::model::Pulse::Exp,
            pulse_axis: None,
            lambda: 0.0,
            gamma: f64::INFINITY,
            solver: SolverChoice::Auto,
            steps: crate::model::Steps::default(),
            bit: None,
        }
    }
}

impl Model {
    /// Whether the closed form describes this model exactly.
    pub fn closed_form_applies(&self) -> bool {
        self.pulse.is_rigid_hammer()
            && self.pulse_axis.is_none()
            && self.gamma.is_infinite()
            && self.bit.is_none()
    }

    /// Whether the closed form is used (after `check`).
    pub fn uses_closed_form(&self) -> bool {
        match self.solver {
            SolverChoice::Closed => true,
            SolverChoice::Transient => false,
            SolverChoice::Auto => self.closed_form_applies(),
        }
    }

    /// `--solver closed` where it does not apply is an input error.
    pub fn check(&self) -> Result<(), InputError> {
        if self.solver == SolverChoice::Closed && !self.closed_form_applies() {
            return Err(InputError::new(
                "--solver",
                "closed",
                "the closed form holds only for --pulse exp, --gamma inf and one pass; use --solver transient or auto",
            ));
        }
        if self.bit.is_some() && crate::model::Top::of_pulse(&self.pulse).is_none() {
            return Err(InputError::new(
                "--pulse",
                self.pulse.spec(),
                "multiple reflections need the hammer at the top of the bit, and no hammer is known for this pulse: use --pulse exp (rigid hammer) or stepped:Z (elastic hammer) with --bit-length/--passes (docs/model.md §8)",
            ));
        }
        Ok(())
    }

    /// The pulse of row `row` of a grid over (kappa, `rows`): with a swept pulse parameter
    /// (`pulse_axis`, whose values `rows` holds) the profile with that row's value, else the
    /// one pulse. Every engine builds a row's incident wave from this.
    pub fn row_pulse(&self, rows: &Axis, row: usize) -> crate::model::Pulse {
        match self.pulse_axis {
            Some(_) => self.pulse.with_parameter(rows.value(row)),
            None => self.pulse.clone(),
        }
    }

    /// The hammer at the top of the bit for multiple reflections: the one of the pulse
    /// (`check` refuses a pulse without one), rigid by default.
    pub fn top(&self) -> crate::model::Top {
        crate::model::Top::of_pulse(&self.pulse).unwrap_or(crate::model::Top::Rigid)
    }

    /// The accuracy that the default step control holds each case of a one-pass time-stepped
    /// batch to on `backend` (eta and `f_tmax`, relative above 1e-2; docs/model.md §7): the
    /// one asked on the CPU, at least `gpu::ladder::GPU_ACCURACY` on the GPU's f32 kernel for
    /// a smooth profile.
    /// None where there is no such control: the closed form, `--steps`, `--tol` and
    /// multiple reflections (whose runs report their own `accuracy`).
    pub fn step_accuracy(&self, backend: super::Backend) -> Option<f64> {
        match (self.steps, self.bit) {
            (crate::model::Steps::Accuracy { rel }, None) if !self.uses_closed_form() => {
                // (A piecewise-linear profile is exact on one table on either.)
                Some(match backend {
                    super::Backend::Gpu if !self.pulse.is_piecewise_linear() => {
                        super::gpu::ladder::gpu_accuracy(rel)
                    }
                    _ => rel,
                })
            }
            _ => None,
        }
    }

    /// One line for metadata and logs.
    pub fn describe(&self) -> String {
        let solver = if self.uses_closed_form() {
            "closed form (docs/model.md §4)"
        } else {
            "time-stepped solver (docs/model.md §7)"
        };
        let pulse = match &self.pulse_axis {
            Some(a) => format!(
                "{} with {} swept over {}",
                self.pulse.spec(),
                self.pulse.parameter_name().unwrap_or("parameter"),
                a.spec()
            ),
            None => self.pulse.spec(),
        };
        let passes = match self.bit {
            None => "one pass".to_string(),
            Some(b) => format!("bit round trip {} T*, {:?}", b.tau_b, b.stop),
        };
        format!("pulse {pulse}, gamma = {}, {passes}, {solver}", self.gamma)
    }
}

//! The JSON objects that the commands print with `--json` and the Python binding returns as
//! dicts, built in one place so that both give the same values (and the CLI's output stays
//! as it was). Each function takes checked inputs; the checks that name a flag live with them.

use std::path::Path;

use rayon::prelude::*;
use serde_json::{json, Value};

use super::eq16::{eq16, Eq16};
use super::identify::{fit, Fit, FitError, FitOptions};
use super::record::Record;
use super::ridge::{lambda_critical, ridge_of, RidgeRow};
use super::sobol::{
    sobol_outputs, undefined_below, undefined_reason, SaltelliRow, SobolIndex,
    SWEET_SPOT_RESOLUTION,
};
use super::stats::quantile_sorted;
use super::sweetspot::{maximise, window_json, window_of, RangeEnd, SpotSample, Window, WINDOWS};
use super::synth::{synth, SynthSpec};
use crate::config::Config;
use crate::engine::mc::{mc_quantities, McJob, McSummary};
use crate::engine::sobol::{DesignPoint, SobolJob, Vectors};
use crate::engine::{check_host_memory, Engine, Model};
use crate::model::{
    closed_form, reflections, transient, transient_to, BitRing, Ladder, Law, Objective, Physical,
    RockContact, Steps, WobPoint,
};
use crate::sample::space::Space;
use crate::sample::Axis;
use crate::InputError;

// ---------------------------------------------------------------------------------------
// point

/// gamma in JSON, the same in every output: a number, or the string "inf" for rigid
/// unloading (JSON has no infinity; serde would write null).
pub fn gamma_json(gamma: f64) -> Value {
    if gamma.is_finite() {
        json!(gamma)
    } else {
        json!("inf")
    }
}

/// One case's outputs (`point --json`) and the warnings the CLI prints on stderr, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRun {
    pub json: Value,
    pub warnings: Vec<String>,
}

/// Every output for one case under `model` (without the SI part), its peak force and eta, and
/// the solver's warnings: the closed form, the one-pass time-stepped solver with its accuracy
/// estimate, or the multiple-reflection solver (docs/model.md §4, §7, §8). The explorer's
/// pinned case uses the same function.
pub fn point_case(kappa: f64, lambda: f64, model: &Model) -> (Value, f64, f64, Vec<String>) {
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
    let mut warnings = Vec::new();
    let out;
    let (ft_max, eta) = if model.uses_closed_form() {
        let c = closed_form(kappa, lambda);
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "eta": c.eta,
            "eta_frag": c.eta_frag,
            "eta_rad": c.eta_rad,
            "eta_refl": c.eta_refl,
            "ft_max": c.ft_max,
            "tau_p": c.tau_p,
            "gamma": gamma_json(f64::INFINITY),
            "solver": "closed",
        });
        (c.ft_max, c.eta)
    } else if let Some(bit) = model.bit {
        // Default: the step halved per case until the extrapolated results agree to the
        // accuracy (docs/model.md §8); `--steps`: that many steps per round trip.
        let mut ring = BitRing::new();
        let (r, accuracy) = match bit.steps_per_trip {
            Some(_) => {
                let d = reflections::steps_per_trip(bit.tau_b, bit.steps_per_trip);
                let r = reflections::reflections_with(
                    &law,
                    model.top(),
                    bit.tau_b,
                    d,
                    bit.stop,
                    &mut ring,
                );
                (r, None)
            }
            None => {
                let a = reflections::reflections_to_with(
                    &law,
                    model.top(),
                    bit.tau_b,
                    bit.stop,
                    &mut ring,
                    crate::model::pulse::DEFAULT_ACCURACY,
                );
                (a.r, Some(a.accuracy))
            }
        };
        if r.stop == reflections::StopReason::Defect {
            warnings.push(format!(
                "warning: --bit-length {}: stopped after {} passes, the sampling defect ({}) above {} of the impact energy: the step is too coarse for this case (raise --steps)",
                bit.tau_b,
                r.passes.len(),
                r.defect,
                reflections::DEFECT_MAX
            ));
        }
        if r.stop == reflections::StopReason::Cap {
            warnings.push(format!(
                "warning: --bit-length {}: stopped at the cost bound after {} passes ({} steps computed) before the stop rule held; {} of the impact energy is still in the bit and {} with the hammer",
                bit.tau_b,
                r.passes.len(),
                r.stepped,
                r.residual,
                r.rebound
            ));
        }
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "gamma": gamma_json(model.gamma),
            "pulse": model.pulse.spec(),
            "bit_round_trip": bit.tau_b,
            "eta": r.eta_total,
            "eta_frag": r.eta_frag,
            "eta_rad": r.eta_rad,
            "ft_max": r.ft_max,
            "tau_p": r.tau_p,
            "passes": r.passes,
            "eta_total": r.eta_total,
            "rebound": r.rebound,
            "residual": r.residual,
            "sampling_defect": r.defect,
            "hammer_velocity": r.hammer_velocity,
            "separations": r.separations,
            "recontacts": r.recontacts,
            "steps_per_trip": r.steps_per_trip,
            "steps": r.steps,
            "stop": r.stop.name(),
            "round_trip_run": r.tau_b_run,
            "accuracy": accuracy,
            "tol": accuracy.map(|_| crate::model::pulse::DEFAULT_ACCURACY),
            "solver": "transient",
        });
        (r.ft_max, r.eta_total)
    } else {
        // Default: the step doubling per case (docs/model.md §7); `accuracy` is its estimate.
        // --tol: one table, with the estimate from the same run at 4x the tolerance (2x the
        // steps' size; the error is second order). --steps: no estimate.
        let (t, estimate, tol) = match model.steps {
            Steps::Accuracy { rel } => {
                let a = transient_to(&law, &Ladder::new(&model.pulse, rel));
                (a.t, Some(a.error), Some(rel))
            }
            Steps::Auto { tol } => {
                let t = transient(&law, &model.pulse.incident(model.steps), None);
                let coarse = transient(
                    &law,
                    &model.pulse.incident(Steps::Auto { tol: 4.0 * tol }),
                    None,
                );
                let e = Ladder::estimate(&coarse, &t);
                (t, Some(e), None)
            }
            Steps::Fixed(_) => (
                transient(&law, &model.pulse.incident(model.steps), None),
                None,
                None,
            ),
        };
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "gamma": gamma_json(model.gamma),
            "pulse": model.pulse.spec(),
            "eta": t.eta,
            "eta_frag": t.eta_frag,
            "eta_rad": t.eta_rad,
            "eta_refl": t.eta_refl,
            "ft_max": t.ft_max,
            "tau_p": t.tau_p,
            "incident": t.incident,
            "steps": t.steps,
            "tol": tol,
            "accuracy": estimate,
            "solver": "transient",
        });
        (t.ft_max, t.eta)
    };
    (out, ft_max, eta, warnings)
}

/// Every output for one case (`point --json`), with SI inputs their values in SI units, and
/// the warnings to print: the solver's, then one per quantity that is not finite (JSON null),
/// `gamma` and `error_estimate` excepted.
pub fn point(kappa: f64, lambda: f64, physical: Option<&Physical>, model: &Model) -> PointRun {
    let (mut out, ft_max, eta, mut warnings) = point_case(kappa, lambda, model);
    if let Some(p) = physical {
        let s = p.scaled();
        let peak_force = ft_max * s.force_scale;
        let si = json!({
            "time_scale_s": s.time_scale,
            "force_scale_n": s.force_scale,
            "bar_speed_m_per_s": s.bar_speed,
            "impact_energy_j": s.impact_energy,
            "transmitted_energy_j": eta * s.impact_energy,
            "peak_force_n": peak_force,
            "peak_time_s": out["tau_p"].as_f64().unwrap_or(f64::NAN) * s.time_scale,
            // Spring law on loading: the penetration at the peak force.
            "penetration_m": peak_force / p.stiffness,
        });
        if let RockContact::HalfSpace { .. } = p.rock {
            // The column area with the buttons' impedance (docs/model.md §9.2).
            out["rock_effective_area_m2"] = json!(p.rock.effective_area());
        }
        if let (Some(o), Some(si)) = (out.as_object_mut(), si.as_object()) {
            o.extend(si.clone());
        }
    }
    // A quantity that is not finite (JSON null) is said, never left out silently.
    if let Some(obj) = out.as_object() {
        for (key, v) in obj {
            // `tol` and `accuracy` are null where they do not apply (fixed steps, a given
            // interpolation tolerance): not a result.
            if v.is_null()
                && !matches!(
                    key.as_str(),
                    "gamma" | "error_estimate" | "tol" | "accuracy"
                )
            {
                warnings.push(format!("warning: {key} is not finite for this case (null in the JSON, left out of the table)"));
            }
        }
    }
    PointRun {
        json: out,
        warnings,
    }
}

/// `--rock-contact`: the two mappings of model::RockContact (docs/model.md §9.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ContactKind {
    Column,
    HalfSpace,
}

/// The SI inputs of `point`, each optional as its flag is (docs/model.md §9).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SiInputs {
    pub hammer_mass: Option<f64>,
    pub impact_velocity: Option<f64>,
    pub bit_modulus: Option<f64>,
    pub bit_density: Option<f64>,
    pub bit_area: Option<f64>,
    pub rock_modulus: Option<f64>,
    pub rock_density: Option<f64>,
    pub rock_contact: Option<ContactKind>,
    pub rock_area: Option<f64>,
    pub buttons: Option<f64>,
    pub button_radius: Option<f64>,
    pub rock_poisson: Option<f64>,
    pub stiffness: Option<f64>,
    /// Bit length in m: the bit's round trip from c and T*.
    pub bit_length_m: Option<f64>,
}

const SI_FLAGS: &str = "SI inputs need all nine of --hammer-mass --impact-velocity --bit-modulus --bit-density --bit-area --rock-modulus --rock-density --rock-area (or --rock-contact half-space --buttons --button-radius --rock-poisson) --stiffness";

/// The case `point` evaluates: (kappa, lambda) as given or from the SI inputs, those inputs,
/// and the bit's round trip from its length in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointInputs {
    pub kappa: f64,
    pub lambda: f64,
    pub physical: Option<Physical>,
    pub tau_b: Option<f64>,
}

impl SiInputs {
    /// The ranges the CLI's parsers enforce, for callers that fill the fields directly.
    fn check(&self) -> Result<(), InputError> {
        use crate::sample::axis::{check_value, Domain};
        for (flag, v) in [
            ("--hammer-mass", self.hammer_mass),
            ("--impact-velocity", self.impact_velocity),
            ("--bit-modulus", self.bit_modulus),
            ("--bit-density", self.bit_density),
            ("--bit-area", self.bit_area),
            ("--rock-modulus", self.rock_modulus),
            ("--rock-density", self.rock_density),
            ("--rock-area", self.rock_area),
            ("--buttons", self.buttons),
            ("--button-radius", self.button_radius),
            ("--stiffness", self.stiffness),
            ("--bit-length-m", self.bit_length_m),
        ] {
            if let Some(v) = v {
                check_value(flag, v, Domain::Positive)?;
            }
        }
        if let Some(b) = self.buttons {
            if b.fract() != 0.0 {
                return Err(InputError::new(
                    "--buttons",
                    b,
                    "must be a whole number of buttons, at least 1",
                ));
            }
        }
        if let Some(nu) = self.rock_poisson {
            if !(nu > -1.0 && nu < 0.5) {
                return Err(InputError::new(
                    "--rock-poisson",
                    nu,
                    "must lie in (-1, 0.5) (Poisson's ratio of an isotropic solid)",
                ));
            }
        }
        Ok(())
    }

    /// The rock contact of the SI inputs (docs/model.md §9.2), `None` when no rock input was
    /// given; each input belongs to one contact.
    fn contact(&self) -> Result<Option<RockContact>, InputError> {
        let half = [
            ("--buttons", self.buttons),
            ("--button-radius", self.button_radius),
            ("--rock-poisson", self.rock_poisson),
        ];
        match self.rock_contact.unwrap_or(ContactKind::Column) {
            ContactKind::Column => {
                if let Some((flag, Some(v))) = half.iter().find(|(_, v)| v.is_some()) {
                    return Err(InputError::new(
                        *flag,
                        v,
                        "belongs to --rock-contact half-space (the column takes --rock-area)",
                    ));
                }
                Ok(self.rock_area.map(|area| RockContact::Column { area }))
            }
            ContactKind::HalfSpace => {
                if let Some(a) = self.rock_area {
                    return Err(InputError::new(
                        "--rock-area",
                        a,
                        "not used with --rock-contact half-space (--buttons, --button-radius and --rock-poisson set the effective area)",
                    ));
                }
                if let Some((flag, _)) = half.iter().find(|(_, v)| v.is_none()) {
                    return Err(InputError::new(
                        *flag,
                        "(missing)",
                        "--rock-contact half-space needs --buttons, --button-radius and --rock-poisson",
                    ));
                }
                let v = |i: usize| half[i].1.unwrap_or_default();
                Ok(Some(RockContact::HalfSpace {
                    buttons: v(0),
                    button_radius: v(1),
                    poisson: v(2),
                }))
            }
        }
    }

    /// The SI inputs, when any was given: all nine are then required.
    pub fn physical(&self) -> Result<Option<Physical>, InputError> {
        self.check()?;
        let fields = [
            ("--hammer-mass", self.hammer_mass),
            ("--impact-velocity", self.impact_velocity),
            ("--bit-modulus", self.bit_modulus),
            ("--bit-density", self.bit_density),
            ("--bit-area", self.bit_area),
            ("--rock-modulus", self.rock_modulus),
            ("--rock-density", self.rock_density),
            ("--stiffness", self.stiffness),
        ];
        let rock_given = self.rock_contact.is_some()
            || [
                self.rock_area,
                self.buttons,
                self.button_radius,
                self.rock_poisson,
            ]
            .iter()
            .any(Option::is_some);
        if fields.iter().all(|(_, v)| v.is_none()) && !rock_given {
            return Ok(None);
        }
        let rock = self.contact()?;
        if let Some((flag, _)) = fields.iter().find(|(_, v)| v.is_none()) {
            return Err(InputError::new(*flag, "(missing)", SI_FLAGS));
        }
        let Some(rock) = rock else {
            return Err(InputError::new("--rock-area", "(missing)", SI_FLAGS));
        };
        let v = |i: usize| fields[i].1.unwrap_or_default();
        Ok(Some(Physical {
            hammer_mass: v(0),
            impact_velocity: v(1),
            bit_modulus: v(2),
            bit_density: v(3),
            bit_area: v(4),
            rock_modulus: v(5),
            rock_density: v(6),
            rock,
            stiffness: v(7),
        }))
    }
}

/// The case of `point` from --kappa/--lambda or from the SI inputs (not both), and the bit's
/// round trip tau_b = 2 L_b/(c T*) from --bit-length-m (docs/model.md §8).
pub fn point_inputs(
    kappa: Option<f64>,
    lambda: Option<f64>,
    si: &SiInputs,
) -> Result<PointInputs, InputError> {
    use crate::sample::axis::{check_value, Domain};
    if let Some(k) = kappa {
        check_value("--kappa", k, Domain::Positive)?;
    }
    if let Some(l) = lambda {
        check_value("--lambda", l, Domain::NonNegative)?;
    }
    let physical = si.physical()?;
    let (kappa, lambda) = match (&physical, kappa, lambda) {
        (Some(p), None, None) => {
            let s = p.scaled();
            (s.kappa, s.lambda)
        }
        (None, Some(k), Some(l)) => (k, l),
        (None, None, _) => {
            return Err(InputError::new(
                "--kappa",
                "(missing)",
                "give --kappa and --lambda, or the nine SI inputs",
            ))
        }
        (None, Some(_), None) => {
            return Err(InputError::new(
                "--lambda",
                "(missing)",
                "give --kappa and --lambda, or the nine SI inputs",
            ))
        }
        (Some(_), _, _) => {
            return Err(InputError::new(
                "--kappa",
                "(with SI inputs)",
                "give either --kappa/--lambda or the SI inputs, not both",
            ))
        }
    };
    let scaled = physical.map(|p| p.scaled());
    if si.bit_length_m.is_some() && scaled.is_none() {
        return Err(InputError::new(
            "--bit-length-m",
            si.bit_length_m.unwrap_or(0.0),
            "needs the SI inputs (for c and T*); give --bit-length in T* otherwise",
        ));
    }
    let tau_b = match (si.bit_length_m, scaled) {
        (Some(l), Some(s)) => Some(2.0 * l / (s.bar_speed * s.time_scale)),
        _ => None,
    };
    Ok(PointInputs {
        kappa,
        lambda,
        physical,
        tau_b,
    })
}

/// The waves of one pass at the interface, in units of T* and F* (docs/model.md §2, §7):
/// the incident wave's nodes `t`, `f_i` there, the reflected wave `f_r = f_t - f_i` from the
/// time-stepped solver, and the transmitted force `f_t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Waves {
    pub t: Vec<f64>,
    pub f_i: Vec<f64>,
    pub f_r: Vec<f64>,
    pub f_t: Vec<f64>,
}

/// The one-pass waves of a case under `model`; None with multiple reflections (whose waves
/// live in the bit's ring, one pass after another).
pub fn point_waves(kappa: f64, lambda: f64, model: &Model) -> Option<Waves> {
    if model.bit.is_some() {
        return None;
    }
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
    let inc = model.pulse.incident(model.steps);
    let mut f_r = vec![0.0; inc.t.len()];
    transient(&law, &inc, Some(&mut f_r));
    let f_t = inc.f.iter().zip(&f_r).map(|(i, r)| i + r).collect();
    Some(Waves {
        t: inc.t,
        f_i: inc.f,
        f_r,
        f_t,
    })
}

// ---------------------------------------------------------------------------------------
// ridge

/// Tolerance on the critical impedance ratio.
const LAMBDA_TOL: f64 = 1e-6;

/// What `ridge --objective eta_frag` reports in place of a critical ratio.
pub const NO_CRITICAL_RATIO: &str = "none: eta_frag has an interior maximum for every lambda (closed form: kappa = 1/(1+lambda), docs/model.md §6)";

/// The ridge of an objective over `lambdas` and eta's critical impedance ratio (`ridge --json`).
#[derive(Debug, Clone, PartialEq)]
pub struct RidgeRun {
    pub rows: Vec<RidgeRow>,
    /// The critical ratio from the closed form's slope at kappa_max; None for eta_frag (it has
    /// none) and for the time-stepped solver, whose step error is larger than that slope there.
    pub lambda_critical: Option<f64>,
    pub kappa_max: f64,
    pub model: String,
    pub gamma: f64,
    pub objective: Objective,
}

/// The kappa search range of the ridge.
pub fn ridge_range(kappa_min: f64, kappa_max: f64) -> Result<(), InputError> {
    if !(10.0..=1e8).contains(&kappa_max) {
        return Err(InputError::new("--kappa-max", kappa_max, "must be between 10 and 1e8 (beyond 1e8 the slope of eta at kappa_max falls below f64 rounding)"));
    }
    if !(kappa_min > 0.0 && kappa_min.is_finite()) {
        return Err(InputError::new(
            "--kappa-min",
            kappa_min,
            "must be greater than 0",
        ));
    }
    if kappa_min >= kappa_max / 10.0 {
        return Err(InputError::new(
            "--kappa-min",
            kappa_min,
            "must be below --kappa-max / 10",
        ));
    }
    Ok(())
}

/// One row per lambda (the row and its evaluations): refuses what cannot fit, before any work.
pub fn ridge_memory(rows: usize) -> crate::Result<()> {
    check_host_memory(
        &format!("--lambda with {rows} rows"),
        (rows as u64).saturating_mul(256),
    )?;
    Ok(())
}

/// The ridge runs over lambda: one profile, not a sweep of its parameter.
/// `pulse` is the profile as the user gave it.
pub fn ridge_model(model: &Model, pulse: &str) -> Result<(), InputError> {
    if model.pulse_axis.is_some() {
        return Err(InputError::new(
            "--pulse",
            pulse,
            "ridge runs over lambda: give one value of the pulse parameter",
        ));
    }
    Ok(())
}

/// The optimum kappa of `objective` for each lambda of `lambdas` on [kappa_min, kappa_max]
/// (docs/model.md §4, §6); the range is checked first (errors name --kappa-min and
/// --kappa-max).
pub fn ridge(
    engine: &dyn Engine,
    lambdas: Axis,
    kappa_min: f64,
    kappa_max: f64,
    model: &Model,
    objective: Objective,
) -> crate::Result<RidgeRun> {
    ridge_range(kappa_min, kappa_max)?;
    ridge_memory(lambdas.n)?;
    ridge_model(model, &model.pulse.spec())?;
    let rows = ridge_of(engine, lambdas, kappa_min, kappa_max, model, objective)?;
    // The critical ratio is computed from the closed form's slope at kappa_max; the
    // time-stepped solver's step error is larger than that slope there, so it is left out.
    let lambda_critical = (model.uses_closed_form() && objective == Objective::Eta)
        .then(|| lambda_critical(kappa_max, LAMBDA_TOL));
    Ok(RidgeRun {
        rows,
        lambda_critical,
        kappa_max,
        model: model.describe(),
        gamma: model.gamma,
        objective,
    })
}

impl RidgeRun {
    pub fn json(&self) -> Value {
        let gamma = gamma_json(self.gamma);
        match self.objective {
            Objective::Eta => {
                json!({ "rows": self.rows, "lambda_critical": self.lambda_critical, "kappa_max": self.kappa_max, "model": self.model, "gamma": gamma })
            }
            // No lambda_critical key: there is no such ratio (not a value left uncomputed).
            Objective::EtaFrag => {
                let rows: Vec<_> = self
                    .rows
                    .iter()
                    .map(|r| json!({"lambda": r.lambda, "kappa_opt": r.kappa_opt, "eta_frag_max": r.eta_max, "interior": r.interior}))
                    .collect();
                json!({ "objective": "eta_frag", "rows": rows, "critical_ratio": NO_CRITICAL_RATIO, "kappa_max": self.kappa_max, "model": self.model, "gamma": gamma })
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// wob

/// The Monte Carlo part of a WOB sweep: P10/P50/P90 of ROP at each WOB and the sweet-spot
/// WOB of every sample, those censored at an end of the range counted apart.
#[derive(Debug, Clone, PartialEq)]
pub struct WobMc {
    pub n: u64,
    pub bands: Vec<[f64; 3]>,
    pub spots: SpotSample,
}

/// ROP against WOB for a configuration's nominal inputs, the sweet spot, and optionally the
/// Monte Carlo over its uncertain inputs (`wob --json`, docs/model.md §6, §10, §11).
#[derive(Debug, Clone, PartialEq)]
pub struct WobRun {
    pub axis: Axis,
    pub rows: Vec<WobPoint>,
    pub spot: WobPoint,
    /// Whether the sweet spot lies inside the range (false: ROP is largest at its end).
    pub interior: bool,
    /// The WOB intervals of ROP within 1% and 5% of its maximum (`WINDOWS`, docs/model.md §10).
    pub windows: Vec<Window>,
    pub mc: Option<WobMc>,
    pub seed: u64,
    /// Whether the configuration has no uncertain input (the bands are then the nominal curve).
    pub nothing_uncertain: bool,
    /// What counts as useful energy (docs/model.md §6): ROP and the sweet spot come from it.
    pub objective: Objective,
}

/// P10, P50, P90 of sorted values.
pub fn bands(v: &[f64]) -> [f64; 3] {
    [
        quantile_sorted(v, 0.1),
        quantile_sorted(v, 0.5),
        quantile_sorted(v, 0.9),
    ]
}

/// The WOB range of a configuration (any configuration runs: sample::space::Physics picks
/// the solver).
pub fn wob_axis(config: &Config) -> Result<Axis, InputError> {
    config.wob_range.as_ref().map(|r| r.value).ok_or_else(|| {
        InputError::new(
            format!("{}: wob.range", config.file),
            "(missing)",
            "the wob command needs a [wob] section with range = \"LO:HI:N\"",
        )
    })
}

/// The nominal WOB sweep of `config` (which needs a [wob] range) and its
/// sweet spot, under `objective` (None: the configuration's, else eta); no Monte Carlo yet.
pub fn wob_nominal(config: &Config, objective: Option<Objective>) -> crate::Result<WobRun> {
    let axis = wob_axis(config)?;
    // One row per WOB point (the point and its value): refuse what cannot fit first.
    check_host_memory(
        &format!("{}: wob.range with {} points", config.file, axis.n),
        (axis.n as u64).saturating_mul(std::mem::size_of::<WobPoint>() as u64 + 8),
    )?;
    let space = config.space();
    let objective = config.objective_or(objective);
    let wobs = axis.values();
    // The nominal case: every distribution at its mean.
    let point = |v: &[f64], w: f64| space.point(v, w, objective);
    let rows: Vec<WobPoint> = wobs.iter().map(|&w| point(&space.base, w)).collect();
    // Every row finite, or the command says where and why (never a silent NaN or 0).
    if let Some(p) = rows.iter().find(|p| {
        !(p.stiffness > 0.0
            && [p.stiffness, p.kappa, p.lambda, p.eta, p.energy, p.rop]
                .iter()
                .all(|v| v.is_finite()))
    }) {
        return Err(InputError::new(
            format!("{}: [interface]", config.file),
            format!("wob = {} N", crate::error::num(p.wob)),
            format!(
                "gives K = {} N/m, kappa = {}, eta = {}, rop = {}: the stiffness law leaves the f64 range (K must be finite and above 0); change stiffness_ref or exponent, or narrow wob.range",
                crate::error::num(p.stiffness),
                crate::error::num(p.kappa),
                crate::error::num(p.eta),
                crate::error::num(p.rop)
            ),
        )
        .into());
    }
    let spot = maximise(|w| point(&space.base, w), axis.lo, axis.hi);
    // The WOB intervals of ROP within 1% and 5% of the maximum (docs/model.md §10).
    let windows: Vec<Window> = WINDOWS
        .iter()
        .map(|&(frac, _)| window_of(|w| point(&space.base, w).rop, axis.lo, axis.hi, &spot, frac))
        .collect();
    Ok(WobRun {
        axis,
        rows,
        spot: spot.point,
        interior: spot.interior,
        windows,
        mc: None,
        seed: 1,
        nothing_uncertain: space.uncertain.is_empty(),
        objective,
    })
}

/// Adds to `run` the Monte Carlo of `n` samples of the uncertain inputs (sample i is the same
/// rock at every WOB): P10/P50/P90 of ROP at each WOB and the sweet spot of every sample.
pub fn wob_mc(
    engine: &dyn Engine,
    config: &Config,
    run: &mut WobRun,
    n: u64,
    seed: u64,
) -> crate::Result<()> {
    if n == 0 {
        return Err(InputError::new("--mc", n, "must be a whole number of at least 1").into());
    }
    let wobs = run.axis.values();
    // K is monotone in the WOB for every draw: the range's ends bound it.
    config.check_stiffness_draws(&[run.axis.lo, run.axis.hi])?;
    check_host_memory(
        &format!("--mc {n} over {} WOB points", wobs.len()),
        n.saturating_mul(8 * (wobs.len() as u64 + 1)),
    )?;
    let space = config.space();
    let (objective, axis) = (run.objective, run.axis);
    // Each sample's ROP curve and sweet spot from the engine (kernel mc_sobol on A_i alone,
    // with the curve's WOBs), a chunk of samples at a time.
    let job = SobolJob {
        space,
        wob: f64::NAN,
        at_spot: true,
        range: Some(axis),
        seed,
        objective,
        vectors: Vectors::A,
        curve: wobs.clone(),
    };
    let m = wobs.len();
    // Per sample: its ROP curve, and its sweet-spot WOB with the range end it lies on.
    type Sample = (Vec<f64>, (f64, Option<RangeEnd>));
    let mut per: Vec<Sample> = Vec::with_capacity(n as usize);
    let mut start = 0u64;
    while start < n {
        let end = (start + SOBOL_CHUNK).min(n);
        let part = engine.mc_sobol(&job, start..end)?;
        for (t, p) in part.points.iter().enumerate() {
            per.push((part.curve(t, m).to_vec(), (p.spot_wob, p.end)));
        }
        start = end;
    }
    let mut b = Vec::with_capacity(wobs.len());
    let mut col = vec![0.0; per.len()];
    for j in 0..wobs.len() {
        for (c, p) in col.iter_mut().zip(&per) {
            *c = p.0[j];
        }
        col.sort_by(f64::total_cmp);
        b.push(bands(&col));
    }
    let spots = SpotSample::from_ends(per.iter().map(|p| p.1));
    run.mc = Some(WobMc { n, bands: b, spots });
    run.seed = seed;
    Ok(())
}

/// The WOB sweep of `config` with `mc` samples of its uncertain inputs when given
/// (`wob_nominal`, then `wob_mc`).
pub fn wob(
    engine: &dyn Engine,
    config: &Config,
    objective: Option<Objective>,
    mc: Option<u64>,
    seed: u64,
) -> crate::Result<WobRun> {
    let mut run = wob_nominal(config, objective)?;
    run.seed = seed;
    if let Some(n) = mc {
        wob_mc(engine, config, &mut run, n, seed)?;
    }
    Ok(run)
}

fn wob_row(p: &WobPoint, objective: Objective) -> Value {
    let mut r = json!({"wob": p.wob, "stiffness": p.stiffness, "kappa": p.kappa, "lambda": p.lambda, "eta": p.eta, "energy": p.energy, "rop": p.rop});
    if objective != Objective::Eta {
        r["eta_frag"] = json!(p.eta_frag);
    }
    r
}

impl WobRun {
    pub fn json(&self) -> Value {
        let s = &self.spot;
        let objective = self.objective;
        let mut sweet = json!({"wob": s.wob, "rop": s.rop, "eta": s.eta, "kappa": s.kappa});
        if objective != Objective::Eta {
            sweet["eta_frag"] = json!(s.eta_frag);
        }
        sweet["interior"] = json!(self.interior);
        for ((_, key), w) in WINDOWS.iter().zip(&self.windows) {
            let (range, ends) = window_json(w);
            sweet[*key] = range;
            sweet[format!("{key}_at_range_end")] = ends;
        }
        let mut out = json!({"rows": self.rows.iter().map(|p| wob_row(p, objective)).collect::<Vec<_>>(), "sweet_spot": sweet});
        if objective != Objective::Eta {
            out["objective"] = json!(objective.name());
        }
        if let Some(m) = &self.mc {
            out["mc"] = json!({
                "n": m.n, "seed": self.seed,
                "bands": self.axis.values().iter().zip(&m.bands).map(|(w, q)| json!({"wob": w, "p10": q[0], "p50": q[1], "p90": q[2]})).collect::<Vec<_>>(),
                "sweet_spot_wob": m.spots.json(),
            });
        }
        out
    }
}

// ---------------------------------------------------------------------------------------
// mc

/// The WOB of a Monte Carlo run: `wob` checked against the configuration, or its
/// interface.wob_ref.
pub fn mc_wob(config: &Config, wob: Option<f64>) -> Result<f64, InputError> {
    let w = match wob {
        Some(w) => config.check_wob("--wob", w),
        None => config.wob_ref().ok_or_else(|| {
            InputError::new(
                "--wob",
                "(missing)",
                "law = \"table\" without interface.wob_ref: give --wob",
            )
        }),
    }?;
    config.check_stiffness_draws(&[w])?;
    Ok(w)
}

/// The configuration's WOB range, which a Monte Carlo run at each sample's sweet spot needs
/// (`key` names the option that asked for it: `--at` or `at`), checked as `mc_wob` checks a
/// WOB: K is monotone in the WOB for every draw, so the range's ends bound it.
pub fn sweet_range(config: &Config, key: &str) -> Result<crate::sample::Axis, InputError> {
    let range = config.wob_range.as_ref().map(|r| r.value).ok_or_else(|| {
        InputError::new(
            key,
            "sweet-spot",
            format!(
                "{}: needs a [wob] section with range = \"LO:HI:N\" to search each sample's sweet spot in",
                config.file
            ),
        )
    })?;
    config.check_stiffness_draws(&[range.lo, range.hi])?;
    Ok(range)
}

/// What a Monte Carlo report names besides the statistics.
pub struct McMeta {
    pub file: String,
    pub keys: Vec<String>,
    pub seed: u64,
    pub n: u64,
    pub wob: f64,
    /// The first quantity's efficiency (docs/model.md §6).
    pub objective: Objective,
    /// With `--at sweet-spot`: each sample's sweet-spot WOB (then `wob` is not used).
    pub spots: Option<SpotSample>,
}

/// The run's JSON object (`mc --json`, the same from `merge` of its shards).
pub fn mc_json(meta: &McMeta, s: &McSummary) -> Value {
    let mut out = serde_json::Map::new();
    out.insert("n".into(), json!(meta.n));
    out.insert("seed".into(), json!(meta.seed));
    match &meta.spots {
        None => {
            out.insert("wob".into(), json!(meta.wob));
        }
        Some(spots) => {
            out.insert("at".into(), json!("sweet-spot"));
            out.insert("sweet_spot_wob".into(), spots.json());
        }
    }
    out.insert("nonfinite".into(), json!(s.nonfinite));
    out.insert("uncertain".into(), json!(meta.keys));
    if meta.objective != Objective::Eta {
        out.insert("objective".into(), json!(meta.objective.name()));
    }
    for (q, name) in mc_quantities(meta.objective).iter().enumerate() {
        let st = s.stats(q);
        out.insert((*name).into(), json!({"mean": st.mean, "std": st.std, "p5": st.p5, "p10": st.p10, "p50": st.p50, "p90": st.p90, "p95": st.p95}));
    }
    Value::Object(out)
}

/// `mc --at sweet-spot`: each of `n` samples of `space` at the WOB of its largest ROP over
/// `axis` (the optimiser of analysis::sweetspot), on `engine`. The statistics are those of a
/// fixed-WOB run; the sweet-spot WOBs are kept whole for exact, censoring-aware percentiles
/// (docs/model.md §11).
pub fn mc_at_sweet_spot(
    engine: &dyn Engine,
    space: &Space,
    axis: Axis,
    n: u64,
    seed: u64,
    objective: Objective,
) -> crate::Result<(McSummary, SpotSample)> {
    check_host_memory(
        &format!("-n {} with --at sweet-spot", n),
        n.saturating_mul(9),
    )?;
    let point = |v: &[f64], w: f64| space.point(v, w, objective);
    let nominal = maximise(|w| point(&space.base, w), axis.lo, axis.hi);
    // The nominal sweet spot as the job's WOB: the shift of its sums (against cancellation).
    let job = McJob::with_objective(space.clone(), nominal.point.wob, seed, n, objective);
    // Each sample's point at its sweet spot from the engine (kernel mc_sobol on A_i alone), a
    // chunk at a time, reduced in parallel (every merge of the summary is exact).
    let spot_job = SobolJob {
        space: space.clone(),
        wob: f64::NAN,
        at_spot: true,
        range: Some(axis),
        seed,
        objective,
        vectors: Vectors::A,
        curve: Vec::new(),
    };
    let mut summary = job.empty_summary();
    let mut wobs = Vec::with_capacity(n as usize);
    let (mut low, mut high) = (0usize, 0usize);
    let mut start = 0u64;
    while start < n {
        let end = (start + SOBOL_CHUNK).min(n);
        let part = engine.mc_sobol(&spot_job, start..end)?;
        let s = part
            .points
            .par_chunks(1024)
            .map(|c| {
                let mut s = job.empty_summary();
                for p in c {
                    s.push(p.q);
                }
                s
            })
            .reduce(
                || job.empty_summary(),
                |mut a, b| {
                    a.merge(&b);
                    a
                },
            );
        summary.merge(&s);
        for p in &part.points {
            match p.end {
                Some(RangeEnd::Low) => low += 1,
                Some(RangeEnd::High) => high += 1,
                None => {}
            }
            wobs.push(p.spot_wob);
        }
        start = end;
    }
    let mut sorted = wobs;
    sorted.sort_by(f64::total_cmp);
    let spots = SpotSample {
        sorted,
        censored_low: low,
        censored_high: high,
    };
    Ok((summary, spots))
}

/// Samples of a Saltelli design asked of the engine at a time (their design points are held
/// until their rows are made).
const SOBOL_CHUNK: u64 = 1 << 16;

/// One output's Sobol indices (`mc --sobol`, docs/model.md §11).
#[derive(Debug, Clone, PartialEq)]
pub struct SobolOutput {
    /// The output: the objective's efficiency, `energy`, `rop` or `sweet_spot_wob`.
    pub name: &'static str,
    pub mean: f64,
    pub variance: f64,
    /// Why the indices are undefined (the output does not vary), if they are.
    pub undefined: Option<String>,
    pub indices: Vec<SobolIndex>,
}

/// The Sobol indices of every output at one WOB or at each sample's sweet spot
/// (`mc --sobol`, docs/model.md §11).
#[derive(Debug, Clone, PartialEq)]
pub struct SobolRun {
    pub keys: Vec<String>,
    /// The efficiency first, then the energy per blow, the ROP and, with a [wob] range, the
    /// sweet-spot WOB.
    pub outputs: Vec<SobolOutput>,
    /// A and B samples whose sweet spot lies at the low and at the high end of the range.
    pub censored: [usize; 2],
    pub n: u64,
    pub seed: u64,
    /// The WOB of every evaluation (not used when `at_spot`).
    pub wob: f64,
    /// Each sample evaluated at its own sweet spot over the range.
    pub at_spot: bool,
    pub bootstrap: u32,
    pub objective: Objective,
    /// Model evaluations made (each with its sweet-spot search when there is a range).
    pub evaluations: usize,
}

/// Saltelli sampling of `space`: row i has A from stream 0 and B from stream 1 (sample/space.rs
/// layout), evaluated on `engine` (engine::sobol) at `wob` or, with `at_spot`, at each
/// sample's sweet spot over `range`;
/// the indices of every output by Jansen's estimators with `bootstrap` resamples for their
/// 95% intervals.
#[allow(clippy::too_many_arguments)]
pub fn sobol(
    engine: &dyn Engine,
    file: &str,
    space: &Space,
    wob: f64,
    at_spot: bool,
    range: Option<Axis>,
    n: u64,
    seed: u64,
    bootstrap: u32,
    objective: Objective,
) -> crate::Result<SobolRun> {
    let d = space.uncertain.len();
    if d == 0 {
        return Err(InputError::new(
            "--sobol",
            file,
            "the configuration has no distributions: nothing is uncertain",
        )
        .into());
    }
    // The outputs: the efficiency, the energy per blow and the ROP (at `wob`, or at each
    // sample's sweet spot), and with a [wob] range the sweet-spot WOB itself.
    let mut names = vec![objective.name(), "energy", "rop"];
    if range.is_some() {
        names.push("sweet_spot_wob");
    }
    let k = names.len() as u64;
    // f(A), f(B) and f(AB_j) of every output for every row, plus the bootstrap's index
    // vectors (all held at once by analysis::sobol).
    let bytes = n
        .saturating_mul(8 * k * (d as u64 + 3))
        .saturating_add(n.saturating_mul(8 * u64::from(bootstrap)))
        .saturating_add(
            n.min(SOBOL_CHUNK)
                .saturating_mul((d as u64 + 2) * std::mem::size_of::<DesignPoint>() as u64),
        );
    check_host_memory(
        &format!(
            "--sobol with -n {n}, {d} uncertain inputs, {k} outputs and --bootstrap {bootstrap}"
        ),
        bytes,
    )?;
    // The design's vectors from the engine (kernel mc_sobol), a chunk of samples at a time,
    // into one row per sample: f(A_i), f(B_i), f(AB_i^j) of every output.
    let job = SobolJob {
        space: space.clone(),
        wob,
        at_spot,
        range,
        seed,
        objective,
        vectors: Vectors::Saltelli,
        curve: Vec::new(),
    };
    let outputs_of = |p: &DesignPoint| -> Vec<f64> {
        let mut out = vec![p.q[0], p.q[3], p.q[4]];
        if range.is_some() {
            out.push(p.spot_wob);
        }
        out
    };
    let mut design: Vec<SaltelliRow> = Vec::with_capacity(n as usize);
    let mut censored = [0usize; 2];
    let mut spot_resolution = SWEET_SPOT_RESOLUTION;
    let mut start = 0u64;
    while start < n {
        let end = (start + SOBOL_CHUNK).min(n);
        let part = engine.mc_sobol(&job, start..end)?;
        spot_resolution = part.spot_resolution;
        for i in start..end {
            let s = part.sample(i);
            for p in &s[..2] {
                match p.end {
                    Some(RangeEnd::Low) => censored[0] += 1,
                    Some(RangeEnd::High) => censored[1] += 1,
                    None => {}
                }
            }
            design.push(SaltelliRow {
                a: outputs_of(&s[0]),
                b: outputs_of(&s[1]),
                ab: s[2..].iter().map(outputs_of).collect(),
            });
        }
        start = end;
    }
    let per = sobol_outputs(&design, names.len(), bootstrap, seed);
    drop(design);
    let outputs = names
        .iter()
        .zip(per)
        .map(|(&name, (mean, variance, indices))| SobolOutput {
            name,
            mean,
            variance,
            // Indices of an output that does not vary are undefined: null with the reason.
            undefined: if name == "sweet_spot_wob" {
                undefined_below(mean, variance, spot_resolution)
            } else {
                undefined_reason(mean, variance)
            },
            indices,
        })
        .collect();
    Ok(SobolRun {
        keys: space.uncertain_keys(),
        outputs,
        censored,
        n,
        seed,
        wob,
        at_spot,
        bootstrap,
        objective,
        evaluations: n as usize * (d + 2),
    })
}

impl SobolRun {
    fn inputs_json(&self, o: &SobolOutput) -> Vec<Value> {
        self.keys
            .iter()
            .zip(&o.indices)
            .map(|(k, i)| match &o.undefined {
                Some(why) => json!({"key": k, "first": null, "first_ci": null, "total": null, "total_ci": null, "undefined": why}),
                None => json!({"key": k, "first": i.first, "first_ci": i.first_ci, "total": i.total, "total_ci": i.total_ci, "first_above_total": i.first_above_total}),
            })
            .collect()
    }

    /// The first output's fields (the efficiency) at the top level, then every output in
    /// `outputs`.
    pub fn json(&self) -> Value {
        let list: Vec<Value> = self
            .outputs
            .iter()
            .map(|o| {
                let mut e = json!({"quantity": o.name, "mean": o.mean, "variance": o.variance, "undefined": o.undefined, "inputs": self.inputs_json(o)});
                if o.name == "sweet_spot_wob" {
                    e["censored_low"] = json!(self.censored[0]);
                    e["censored_high"] = json!(self.censored[1]);
                }
                e
            })
            .collect();
        let first = &self.outputs[0];
        let wob = if self.at_spot {
            json!(null)
        } else {
            json!(self.wob)
        };
        let mut out = json!({"quantity": first.name, "n": self.n, "seed": self.seed, "wob": wob, "bootstrap": self.bootstrap, "mean": first.mean, "variance": first.variance, "undefined": first.undefined, "inputs": self.inputs_json(first), "outputs": list});
        if self.at_spot {
            out["at"] = json!("sweet-spot");
        }
        out
    }
}

// ---------------------------------------------------------------------------------------
// identify

/// A fit of the interface to a record and the paper's estimate on the aligned waves
/// (docs/model.md §12).
pub struct Identified {
    /// The record on its uniform step, time from 0.
    pub rec: Record,
    pub step: f64,
    /// Whether the record had to be resampled to a uniform step.
    pub resampled: bool,
    pub fit: Fit,
    pub eq16: Eq16,
    /// The paper's pointwise estimate at every node (NaN where undefined).
    pub lambda_eq16: Vec<f64>,
    /// The compared time window, T*.
    pub window: (f64, f64),
    /// What in the record points to a mistake in the data (analysis::record::RecordCheck).
    pub record_warnings: Vec<String>,
    /// The edges of the brute-force box the fit lies on (`kappa low`, `lambda high`, ...).
    pub at_box_edge: Vec<String>,
    /// The warnings the CLI prints on stderr for those edges.
    pub edge_warnings: Vec<String>,
    /// (P 16)'s large-kappa condition at the fit (docs/model.md §12).
    pub eq16_condition: super::eq16::Condition,
}

/// A record made ready for a fit: baseline and window applied, on a uniform step, time from 0,
/// its amplitudes checked.
pub struct Prepared {
    pub rec: Record,
    pub step: f64,
    /// Whether the record had to be resampled to a uniform step.
    pub resampled: bool,
    /// What in the record points to a mistake in the data (the fit still runs).
    pub warnings: Vec<String>,
}

/// Baseline removal and a time window before the fit, in units of T*, with the values as
/// the user gave them for messages.
#[derive(Debug, Clone, Default)]
pub struct Preparation {
    /// (length in T*, as given).
    pub baseline: Option<(f64, f64)>,
    /// ((T0, T1) in T*, as given).
    pub window: Option<((f64, f64), String)>,
}

/// The ranges the CLI's parsers enforce, for callers that build the options directly.
fn check_fit_options(opts: &FitOptions, eq16_threshold: f64) -> Result<(), InputError> {
    use crate::sample::axis::{check_value, Domain};
    if opts.gamma.is_nan() || opts.gamma < 1.0 {
        return Err(InputError::new(
            "--gamma",
            opts.gamma,
            "must be at least 1 (or inf)",
        ));
    }
    check_value("--align", opts.align, Domain::NonNegative)?;
    check_value("--trim", opts.trim, Domain::NonNegative)?;
    check_value("--eq16-threshold", eq16_threshold, Domain::NonNegative)?;
    if !(2..=64).contains(&opts.align_steps) {
        return Err(InputError::new(
            "--align-steps",
            opts.align_steps,
            "must be in 2..=64",
        ));
    }
    if !(8..=100_000).contains(&opts.coarse) {
        return Err(InputError::new(
            "--coarse",
            opts.coarse,
            "must be in 8..=100000",
        ));
    }
    Ok(())
}

/// A sample count as the CLI's parsers take it: at least 1, at most 1e12.
pub fn check_samples(flag: &str, n: u64) -> Result<u64, InputError> {
    if !(1..=1_000_000_000_000).contains(&n) {
        return Err(InputError::new(
            flag,
            n,
            "must be a whole number from 1 to 1e12",
        ));
    }
    Ok(n)
}

/// Applies `prep` to `rec`, puts it on a uniform step from time 0 and checks its amplitudes;
/// errors in the record name `input` (the file as the user gave it).
pub fn prepare(mut rec: Record, prep: &Preparation, input: &str) -> Result<Prepared, InputError> {
    if let Some((b, given)) = prep.baseline {
        rec.remove_baseline(b)
            .map_err(|r| InputError::new("--baseline", given, r))?;
    }
    if let Some(((a, b), given)) = &prep.window {
        rec.window(*a, *b)
            .map_err(|r| InputError::new("--window", given, r))?;
    }
    let (mut rec, h, resampled) = rec.uniform();
    let t_start = rec.t[0];
    rec.t.iter_mut().for_each(|t| *t -= t_start);
    let checked = rec.check_amplitudes();
    if let Some(e) = checked.errors.first() {
        return Err(InputError::new("input", input, e.clone()));
    }
    Ok(Prepared {
        rec,
        step: h,
        resampled,
        warnings: checked.warnings,
    })
}

/// Which edges of the brute-force box (`kappa low`, `lambda high`, ...) the fitted values
/// lie on: within one grid step of a bound, or beyond it.
fn box_edges(f: &Fit, kappa: &Axis, lambda: &Axis) -> Vec<String> {
    let mut edges = Vec::new();
    for (name, v, a) in [
        ("kappa", f.kappa.value, kappa),
        ("lambda", f.lambda.value, lambda),
    ] {
        if a.n < 2 || a.hi <= a.lo {
            continue;
        }
        // Position in grid steps from lo (in log for a log axis).
        let steps = a.position(v);
        if steps < 1.0 {
            edges.push(format!("{name} low"));
        } else if steps > (a.n - 2) as f64 {
            edges.push(format!("{name} high"));
        }
    }
    edges
}

/// Fits a prepared record on `engine`; the paper's estimate uses `eq16_threshold`.
pub fn identify_prepared(
    engine: &dyn Engine,
    prepared: Prepared,
    opts: &FitOptions,
    eq16_threshold: f64,
) -> crate::Result<Identified> {
    check_fit_options(opts, eq16_threshold)?;
    // The brute force holds one misfit (and its case) per grid point.
    let grid = (opts.kappa.n as u64).saturating_mul(opts.lambda.n as u64);
    check_host_memory(
        &format!(
            "--kappa x --lambda brute-force grid of {} x {} cases",
            opts.kappa.n, opts.lambda.n
        ),
        grid.saturating_mul(32),
    )?;
    let Prepared {
        rec,
        step: h,
        resampled,
        warnings,
    } = prepared;
    let f = fit(engine, &rec, h, opts).map_err(|e| match e {
        FitError::Options(i) => crate::Error::Input(i),
        FitError::Engine(e) => crate::Error::Engine(e),
    })?;
    // The paper's estimate on the aligned waves (the measured reflected wave at the fitted
    // shift), where both are defined.
    let ok: Vec<usize> = (0..rec.len())
        .filter(|&k| f.measured[k].is_finite())
        .collect();
    let aligned = Record {
        t: ok.iter().map(|&k| rec.t[k]).collect(),
        fi: ok.iter().map(|&k| rec.fi[k]).collect(),
        fr: ok.iter().map(|&k| f.measured[k]).collect(),
    };
    let e16 = eq16(&aligned, eq16_threshold);
    let mut l16 = vec![f64::NAN; rec.len()];
    for (j, &k) in ok.iter().enumerate() {
        l16[k] = e16.pointwise[j];
    }
    let window = (rec.t[f.compare.0], rec.t[f.compare.1 - 1]);
    let at_box_edge = box_edges(&f, &opts.kappa, &opts.lambda);
    let edge_warnings = at_box_edge
        .iter()
        .map(|e| format!("warning: the fit lies on the {e} edge of its search box (--kappa {}, --lambda {}): widen it; the true value may lie beyond", opts.kappa.spec(), opts.lambda.spec()))
        .collect();
    let eq16_condition = f.eq16_condition(h, eq16_threshold);
    Ok(Identified {
        rec,
        step: h,
        resampled,
        eq16_condition,
        fit: f,
        eq16: e16,
        lambda_eq16: l16,
        window,
        record_warnings: warnings,
        at_box_edge,
        edge_warnings,
    })
}

/// Fits `rec` on `engine` after `prep` (`prepare`, then `identify_prepared`).
pub fn identify(
    engine: &dyn Engine,
    rec: Record,
    prep: &Preparation,
    opts: &FitOptions,
    eq16_threshold: f64,
    input: &str,
) -> crate::Result<Identified> {
    let prepared = prepare(rec, prep, input)?;
    identify_prepared(engine, prepared, opts, eq16_threshold)
}

/// The files and SI scales an identification report names.
#[derive(Debug, Clone, Default)]
pub struct IdentifyContext<'a> {
    pub input: Option<&'a Path>,
    pub waves: Option<&'a Path>,
    pub plot: Option<&'a Path>,
    pub landscape: Option<&'a Path>,
    /// (E A, c, m_h) when the stiffness can be given in N/m.
    pub stiffness: Option<(f64, f64, f64)>,
    pub time_scale: Option<f64>,
    pub force_scale: Option<f64>,
}

/// A number, "inf" for +infinity, null otherwise.
fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else if v > 0.0 {
        json!("inf")
    } else {
        Value::Null
    }
}

fn pair(v: [f64; 2]) -> Value {
    json!([num(v[0]), num(v[1])])
}

impl Identified {
    /// `identify --json`.
    pub fn json(&self, ctx: &IdentifyContext, engine: &str) -> Value {
        let f = &self.fit;
        let e16 = &self.eq16;
        let peak = self.rec.incident_peak();
        let mut out = json!({
            "kappa": f.kappa.value,
            "kappa_ci": pair(f.kappa.ci),
            "lambda": f.lambda.value,
            "lambda_ci": pair(f.lambda.ci),
            "gamma": num(f.gamma.value),
            "gamma_fitted": f.gamma_fitted,
            "residual": f.residual,
            "residual_relative": f.residual / peak,
            "samples": f.samples,
            "fit_window": [self.window.0, self.window.1],
            "lambda_eq16": e16.lambda,
            "lambda_eq16_phase": e16.phase,
            "lambda_eq16_samples": e16.samples,
            "brute_force": {
                "kappa": f.brute.kappa,
                "lambda": f.brute.lambda,
                "shift": f.brute.shift,
                "cases": f.brute.grid.len(),
                "coarse_samples": f.brute.samples,
                "seconds": f.brute.seconds,
                "engine": engine,
            },
            "refinement": {
                "iterations": f.iterations,
                "evaluations": f.evaluations,
                "seconds": f.refine_seconds,
            },
            "input": ctx.input,
            "waves": ctx.waves,
            "plot": ctx.plot,
            "landscape": ctx.landscape,
        });
        let Some(o) = out.as_object_mut() else {
            return out;
        };
        if f.gamma_fitted {
            o.insert("gamma_ci".into(), pair(f.gamma.ci));
        }
        if f.shift_fitted {
            o.insert("shift".into(), json!(f.shift.value));
            o.insert("shift_ci".into(), pair(f.shift.ci));
        }
        if let Some((ea, c, m)) = ctx.stiffness {
            // K = kappa (E A)^2/(m_h c^2) (docs/model.md §1).
            let k = |kappa: f64| kappa * ea * ea / (m * c * c);
            o.insert("stiffness_n_per_m".into(), json!(k(f.kappa.value)));
            o.insert(
                "stiffness_ci_n_per_m".into(),
                pair([k(f.kappa.ci[0]), k(f.kappa.ci[1])]),
            );
            // Z_r = Z/lambda, Z = E A/c.
            if f.lambda.value > 0.0 {
                o.insert(
                    "rock_impedance_kg_per_s".into(),
                    json!(ea / c / f.lambda.value),
                );
            }
        }
        if let Some(t) = ctx.time_scale {
            o.insert("time_scale_s".into(), json!(t));
        }
        if let Some(fs) = ctx.force_scale {
            o.insert("force_scale_n".into(), json!(fs));
        }
        o.insert("at_box_edge".into(), json!(self.at_box_edge));
        // (P 16)'s large-kappa condition at the fit, and the noise levels behind the incident
        // wave's joint estimate (docs/model.md §12).
        let cond = &self.eq16_condition;
        o.insert("lambda_eq16_valid".into(), json!(cond.holds));
        o.insert("lambda_eq16_lag".into(), cond.lag.map_or(Value::Null, num));
        let noise = &self.fit.noise;
        o.insert(
            "noise".into(),
            json!({
                "incident": noise.incident,
                "reflected": noise.reflected,
                "incident_model": noise.model.name(),
                "bootstrap_replicas": noise.replicas,
            }),
        );
        o.insert("record_warnings".into(), json!(self.record_warnings));
        out
    }
}

// ---------------------------------------------------------------------------------------
// synth

/// Synthetic waves and what `synth --json` says of them.
pub struct Synthesised {
    /// The noisy record (what is written or returned).
    pub noisy: Record,
    pub clean: Record,
    pub spec: SynthSpec,
}

/// The profile of a synthetic record: one profile, not a sweep.
pub fn synth_pulse(text: &str) -> Result<crate::model::Pulse, InputError> {
    let spec = crate::sample::pulse_spec::PulseSpec::parse(
        text,
        crate::sample::pulse_spec::TimeUnit::TStar,
        None,
    )?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "--pulse",
            text,
            "synth takes one profile, not a sweep",
        ));
    }
    Ok(spec.pulse)
}

/// Fewest samples of a synthetic record.
pub const SYNTH_MIN_SAMPLES: usize = 16;
/// Memory per sample while a record is made: eight f64 columns (time, incident and reflected
/// waves of the clean and the noisy record, and the solver's copy of the incident wave).
pub const SYNTH_BYTES_PER_SAMPLE: u64 = 8 * 8;

/// Synthesises `spec` after checking it (errors name the flags of `synth`).
pub fn synthesise(spec: SynthSpec) -> Result<Synthesised, InputError> {
    use crate::sample::axis::{check_value, Domain};
    check_value("--kappa", spec.law.kappa, Domain::Positive)?;
    check_value("--lambda", spec.law.lambda, Domain::NonNegative)?;
    if spec.law.gamma.is_nan() || spec.law.gamma < 1.0 {
        return Err(InputError::new(
            "--gamma",
            spec.law.gamma,
            "must be a number >= 1 or inf",
        ));
    }
    if spec.samples < SYNTH_MIN_SAMPLES {
        return Err(InputError::new(
            "--samples",
            spec.samples,
            format!("must be at least {SYNTH_MIN_SAMPLES}"),
        ));
    }
    // The record in memory: the clean and noisy waves and the solver's copy of the incident
    // wave (`SYNTH_BYTES_PER_SAMPLE`); the CSV is streamed to its file.
    crate::engine::check_host_memory(
        &format!("--samples {}", spec.samples),
        (spec.samples as u64).saturating_mul(SYNTH_BYTES_PER_SAMPLE),
    )
    .map_err(|e| InputError::new("--samples", spec.samples, e.to_string()))?;
    if !(spec.duration.is_finite() && spec.duration > 0.0) {
        return Err(InputError::new(
            "--duration",
            spec.duration,
            "must be greater than 0",
        ));
    }
    if !(spec.noise.is_finite() && spec.noise >= 0.0) {
        return Err(InputError::new(
            "--noise",
            spec.noise,
            "must not be negative",
        ));
    }
    if !(spec.pre.is_finite() && spec.pre >= 0.0) {
        return Err(InputError::new("--pre", spec.pre, "must not be negative"));
    }
    if spec.pre >= spec.duration {
        return Err(InputError::new(
            "--pre",
            spec.pre,
            format!("must be below --duration {}", spec.duration),
        ));
    }
    let (clean, noisy) = synth(&spec);
    Ok(Synthesised { noisy, clean, spec })
}

impl Synthesised {
    /// `synth --json`; `output` is the file written, if any.
    pub fn json(&self, output: Option<&Path>) -> Value {
        let s = &self.spec;
        json!({
            "output": output,
            "kappa": s.law.kappa,
            "lambda": s.law.lambda,
            "gamma": gamma_json(s.law.gamma),
            "pulse": s.pulse.spec(),
            "samples": s.samples,
            "step": s.duration / (s.samples - 1) as f64,
            "noise_sigma": s.noise * self.clean.incident_peak(),
            "incident_peak": self.clean.incident_peak(),
            "seed": s.seed,
        })
    }
}

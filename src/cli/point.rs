//! `sweetspot point`: every output for one case.

use clap::Args;
use serde_json::json;

use super::args::{non_negative, positive};
use super::model_args::ModelArgs;
use crate::engine::Model;
use crate::model::{
    closed_form, reflections, transient, transient_to, BitRing, Ladder, Law, Physical, RockContact,
    Steps,
};
use crate::InputError;

#[derive(Debug, Args)]
pub struct PointArgs {
    /// Scaled interface stiffness kappa = K m_h c^2/(E A)^2.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, conflicts_with = "stiffness")]
    pub kappa: Option<f64>,
    /// Bit/rock impedance ratio lambda = Z/Z_r.
    #[arg(long, allow_hyphen_values = true, value_parser = non_negative, conflicts_with = "rock_area")]
    pub lambda: Option<f64>,
    /// Hammer (piston) mass, kg.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub hammer_mass: Option<f64>,
    /// Impact velocity, m/s.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub impact_velocity: Option<f64>,
    /// Bit Young's modulus, Pa.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub bit_modulus: Option<f64>,
    /// Bit density, kg/m^3.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub bit_density: Option<f64>,
    /// Bit cross-section, m^2.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub bit_area: Option<f64>,
    /// Rock Young's modulus, Pa.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub rock_modulus: Option<f64>,
    /// Rock density, kg/m^3.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub rock_density: Option<f64>,
    /// How the rock radiates (docs/model.md §9.2): a column of --rock-area (the default), or
    /// a half-space under --buttons rigid buttons of --button-radius, Poisson's ratio
    /// --rock-poisson (Lysmer's dashpots).
    #[arg(
        long,
        value_enum,
        value_name = "CONTACT",
        help_heading = "SI inputs (all nine, instead of --kappa/--lambda)"
    )]
    pub rock_contact: Option<ContactKind>,
    /// Rock column's cross-section, m^2 (--rock-contact column).
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub rock_area: Option<f64>,
    /// Number of buttons, a whole number >= 1 (--rock-contact half-space).
    #[arg(long, allow_hyphen_values = true, value_parser = buttons, value_name = "N", help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub buttons: Option<f64>,
    /// Radius of each button, m (--rock-contact half-space).
    #[arg(long, allow_hyphen_values = true, value_parser = positive, value_name = "M", help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub button_radius: Option<f64>,
    /// Poisson's ratio of the rock, in (-1, 0.5) (--rock-contact half-space).
    #[arg(long, allow_hyphen_values = true, value_parser = poisson, value_name = "NU", help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub rock_poisson: Option<f64>,
    /// Interface loading pseudo-stiffness K, N/m.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub stiffness: Option<f64>,
    /// Bit length L_b, m (with the SI inputs): the round trip tau_b = 2 L_b/(c T*) for
    /// multiple reflections.
    #[arg(long, value_parser = positive, conflicts_with = "bit_length", help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub bit_length_m: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `--rock-contact`: the two mappings of model::RockContact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ContactKind {
    Column,
    HalfSpace,
}

/// A whole number of buttons, at least 1.
pub fn buttons(s: &str) -> Result<f64, String> {
    let v = positive(s)?;
    if v.fract() != 0.0 {
        return Err("must be a whole number of buttons, at least 1".into());
    }
    Ok(v)
}

/// Poisson's ratio of an isotropic solid, in (-1, 0.5).
pub fn poisson(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| "is not a number".to_string())?;
    if !(v > -1.0 && v < 0.5) {
        return Err("must lie in (-1, 0.5) (Poisson's ratio of an isotropic solid)".into());
    }
    Ok(v)
}

const SI_FLAGS: &str = "SI inputs need all nine of --hammer-mass --impact-velocity --bit-modulus --bit-density --bit-area --rock-modulus --rock-density --rock-area (or --rock-contact half-space --buttons --button-radius --rock-poisson) --stiffness";

impl PointArgs {
    /// The rock contact of the SI inputs (docs/model.md §9.2), `None` when no rock flag was
    /// given; each flag belongs to one contact.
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
    fn physical(&self) -> Result<Option<Physical>, InputError> {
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

pub fn run(args: PointArgs) -> crate::Result<()> {
    let physical = args.physical()?;
    let (kappa, lambda) = match (&physical, args.kappa, args.lambda) {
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
            )
            .into())
        }
        (None, Some(_), None) => {
            return Err(InputError::new(
                "--lambda",
                "(missing)",
                "give --kappa and --lambda, or the nine SI inputs",
            )
            .into())
        }
        (Some(_), _, _) => {
            return Err(InputError::new(
                "--kappa",
                "(with SI inputs)",
                "give either --kappa/--lambda or the SI inputs, not both",
            )
            .into())
        }
    };
    let scaled = physical.map(|p| p.scaled());
    if args.bit_length_m.is_some() && scaled.is_none() {
        return Err(InputError::new(
            "--bit-length-m",
            args.bit_length_m.unwrap_or(0.0),
            "needs the SI inputs (for c and T*); give --bit-length in T* otherwise",
        )
        .into());
    }
    // tau_b = 2 L_b/(c T*) (docs/model.md §8).
    let tau_b = match (args.bit_length_m, scaled) {
        (Some(l), Some(s)) => Some(2.0 * l / (s.bar_speed * s.time_scale)),
        _ => None,
    };
    let (model, spec) = args.model.model(scaled.map(|s| s.time_scale), tau_b)?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "--pulse",
            &args.model.pulse,
            "point evaluates one case: give one parameter value (sweeps are for map)",
        )
        .into());
    }
    let (mut out, ft_max, eta) = case_json(kappa, lambda, &model);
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
        out.as_object_mut()
            .expect("object")
            .extend(si.as_object().expect("object").clone());
    }
    // A quantity that is not finite (JSON null) is said, never left out silently. (gamma is
    // null for its default, infinity; error_estimate where the steps are fixed.)
    if let Some(obj) = out.as_object() {
        for (key, v) in obj {
            if v.is_null() && !matches!(key.as_str(), "gamma" | "error_estimate") {
                errln!("warning: {key} is not finite for this case (null in the JSON, left out of the table)");
            }
        }
    }
    if args.json {
        outln!("{out}");
    } else {
        print_table(&out);
    }
    Ok(())
}

/// Every output for one case under `model` as `point --json` prints it (without the SI
/// part), and its peak force and eta. The explorer's pinned case uses the same function.
pub(crate) fn case_json(kappa: f64, lambda: f64, model: &Model) -> (serde_json::Value, f64, f64) {
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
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
            "gamma": super::args::gamma_json(f64::INFINITY),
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
                let r = reflections::reflections(&law, bit.tau_b, d, bit.stop, &mut ring);
                (r, None)
            }
            None => {
                let a = reflections::reflections_to(
                    &law,
                    bit.tau_b,
                    bit.stop,
                    &mut ring,
                    crate::model::pulse::DEFAULT_ACCURACY,
                );
                (a.r, Some(a.accuracy))
            }
        };
        if r.stop == reflections::StopReason::Defect {
            errln!(
                "warning: --bit-length {}: stopped after {} passes, the sampling defect ({}) above {} of the impact energy: the step is too coarse for this case (raise --steps)",
                bit.tau_b,
                r.passes.len(),
                r.defect,
                reflections::DEFECT_MAX
            );
        }
        if r.stop == reflections::StopReason::Cap {
            errln!(
                "warning: --bit-length {}: stopped at the cost bound after {} passes ({} steps) before the stop rule held; {} of the impact energy is still in the bit and {} with the hammer",
                bit.tau_b,
                r.passes.len(),
                r.steps,
                r.residual,
                r.rebound
            );
        }
        out = json!({
            "kappa": kappa,
            "lambda": lambda,
            "gamma": super::args::gamma_json(model.gamma),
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
            "gamma": super::args::gamma_json(model.gamma),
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
    (out, ft_max, eta)
}

fn print_table(out: &serde_json::Value) {
    let rows: &[(&str, &str)] = &[
        ("kappa", "scaled interface stiffness"),
        ("lambda", "bit/rock impedance ratio"),
        ("eta", "transmission efficiency"),
        ("eta_frag", "  dissipated in the interface"),
        ("eta_rad", "  radiated into the rock"),
        ("eta_refl", "reflected up the bit"),
        ("ft_max", "peak force |f_tmax| / F*"),
        ("tau_p", "peak time / T*"),
        ("eta_total", "delivered to the rock, all passes"),
        ("rebound", "hammer kinetic energy at the end"),
        ("residual", "still in the bit and the interface"),
        ("sampling_defect", "sampling defect of the waves in the bit"),
        ("bit_round_trip", "bit round trip tau_b / T*"),
        ("tol", "accuracy asked of eta and ft_max (relative)"),
        ("accuracy", "estimated error of eta and ft_max (relative)"),
        ("time_scale_s", "T*, s"),
        ("force_scale_n", "F*, N"),
        ("bar_speed_m_per_s", "bar speed c, m/s"),
        ("impact_energy_j", "impact energy, J"),
        ("transmitted_energy_j", "transmitted energy, J"),
        ("peak_force_n", "peak force, N"),
        ("peak_time_s", "peak time, s"),
        ("penetration_m", "penetration per blow, m"),
        ("rock_effective_area_m2", "rock's effective area, m^2"),
    ];
    if let Some(passes) = out.get("passes").and_then(|v| v.as_array()) {
        let list: Vec<String> = passes
            .iter()
            .filter_map(|v| v.as_f64())
            .map(|v| format!("{v:.6}"))
            .collect();
        outln!(
            "{:<22}{:>22}   eta of each round trip:",
            "passes",
            list.len()
        );
        outln!("    {}", list.join(" "));
    }
    for &(key, label) in rows {
        if let Some(v) = out.get(key).and_then(|v| v.as_f64()) {
            outln!("{key:<22}{:>22}   {label}", format_number(v));
        }
    }
}

fn format_number(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.9e}")
    } else {
        format!("{v:.12}")
    }
}

//! `sweetspot point`: every output for one case.

use clap::Args;

use super::args::{non_negative, positive};
use super::model_args::ModelArgs;
use crate::analysis::report::{self, SiInputs};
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
pub use crate::analysis::report::ContactKind;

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

impl PointArgs {
    /// The SI flags as the library's inputs.
    fn si(&self) -> SiInputs {
        SiInputs {
            hammer_mass: self.hammer_mass,
            impact_velocity: self.impact_velocity,
            bit_modulus: self.bit_modulus,
            bit_density: self.bit_density,
            bit_area: self.bit_area,
            rock_modulus: self.rock_modulus,
            rock_density: self.rock_density,
            rock_contact: self.rock_contact,
            rock_area: self.rock_area,
            buttons: self.buttons,
            button_radius: self.button_radius,
            rock_poisson: self.rock_poisson,
            stiffness: self.stiffness,
            bit_length_m: self.bit_length_m,
        }
    }
}

pub fn run(args: PointArgs) -> crate::Result<()> {
    let case = report::point_inputs(args.kappa, args.lambda, &args.si())?;
    let (kappa, lambda, physical) = (case.kappa, case.lambda, case.physical);
    let scaled = physical.map(|p| p.scaled());
    let (model, spec) = args.model.model(scaled.map(|s| s.time_scale), case.tau_b)?;
    if spec.sweep.is_some() {
        return Err(InputError::new(
            "--pulse",
            &args.model.pulse,
            "point evaluates one case: give one parameter value (sweeps are for map)",
        )
        .into());
    }
    let run = report::point(kappa, lambda, physical.as_ref(), &model);
    for w in &run.warnings {
        errln!("{w}");
    }
    if args.json {
        outln!("{}", run.json);
    } else {
        print_table(&run.json);
    }
    Ok(())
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
        (
            "rebound",
            "hammer energy at the end (with its waves if elastic)",
        ),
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
        let shown = runs(&list);
        outln!(
            "{:<22}{:>22}   eta of each round trip{}:",
            "passes",
            list.len(),
            if shown.len() < list.len() {
                " (a run of one value as v xN)"
            } else {
                ""
            }
        );
        outln!("    {}", shown.join(" "));
    }
    for &(key, label) in rows {
        if let Some(v) = out.get(key).and_then(|v| v.as_f64()) {
            outln!("{key:<22}{:>22}   {label}", format_number(v));
        }
    }
}

/// The passes as printed, with each run of four or more equal values as one `v xN` (a bit in
/// free flight delivers nothing for thousands of round trips).
fn runs(list: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < list.len() {
        let n = list[i..].iter().take_while(|v| **v == list[i]).count();
        if n >= 4 {
            out.push(format!("{} x{n}", list[i]));
        } else {
            out.extend(list[i..i + n].iter().cloned());
        }
        i += n;
    }
    out
}

fn format_number(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.9e}")
    } else {
        format!("{v:.12}")
    }
}

//! `sweetspot point`: every output for one case.

use clap::Args;

use super::args::{non_negative, positive};
use super::model_args::ModelArgs;
use crate::model::Physical;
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
    /// Effective radiating area of the rock, m^2.
    #[arg(long, allow_hyphen_values = true, value_parser = positive, help_heading = "SI inputs (all nine, instead of --kappa/--lambda)")]
    pub rock_area: Option<f64>,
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

impl PointArgs {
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
            ("--rock-area", self.rock_area),
            ("--stiffness", self.stiffness),
        ];
        if fields.iter().all(|(_, v)| v.is_none()) {
            return Ok(None);
        }
        if let Some((flag, _)) = fields.iter().find(|(_, v)| v.is_none()) {
            return Err(InputError::new(
                *flag,
                "(missing)",
                "SI inputs need all nine of --hammer-mass --impact-velocity --bit-modulus --bit-density --bit-area --rock-modulus --rock-density --rock-area --stiffness",
            ));
        }
        let v = |i: usize| fields[i].1.unwrap_or_default();
        Ok(Some(Physical {
            hammer_mass: v(0),
            impact_velocity: v(1),
            bit_modulus: v(2),
            bit_density: v(3),
            bit_area: v(4),
            rock_modulus: v(5),
            rock_density: v(6),
            rock_area: v(7),
            stiffness: v(8),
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
    let out = crate::analysis::report::point(kappa, lambda, physical.as_ref(), &model);
    if args.json {
        println!("{out}");
    } else {
        print_table(&out);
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
        ("rebound", "hammer kinetic energy at the end"),
        ("residual", "still in the bit and the interface"),
        ("sampling_defect", "sampling defect of the waves in the bit"),
        ("bit_round_trip", "bit round trip tau_b / T*"),
        ("error_estimate", "estimated error of eta (steps)"),
        ("time_scale_s", "T*, s"),
        ("force_scale_n", "F*, N"),
        ("bar_speed_m_per_s", "bar speed c, m/s"),
        ("impact_energy_j", "impact energy, J"),
        ("transmitted_energy_j", "transmitted energy, J"),
        ("peak_force_n", "peak force, N"),
        ("peak_time_s", "peak time, s"),
        ("penetration_m", "penetration per blow, m"),
    ];
    if let Some(passes) = out.get("passes").and_then(|v| v.as_array()) {
        let list: Vec<String> = passes
            .iter()
            .filter_map(|v| v.as_f64())
            .map(|v| format!("{v:.6}"))
            .collect();
        println!(
            "{:<22}{:>22}   eta of each round trip:",
            "passes",
            list.len()
        );
        println!("    {}", list.join(" "));
    }
    for &(key, label) in rows {
        if let Some(v) = out.get(key).and_then(|v| v.as_f64()) {
            println!("{key:<22}{:>22}   {label}", format_number(v));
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

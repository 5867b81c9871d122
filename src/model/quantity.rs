//! What a case outputs: the quantities of the closed form, of the time-stepped solver and of
//! multiple reflections (docs/model.md §4-§5, §7-§8), by name.

use super::ClosedForm;
use crate::error::InputError;

/// An output of the closed form (docs/model.md §4-5).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum Quantity {
    /// Transmission efficiency eta = eta_frag + eta_rad.
    Eta,
    /// Energy dissipated in the interface, over the incident energy.
    #[value(alias = "eta_frag")]
    EtaFrag,
    /// Energy radiated into the rock, over the incident energy.
    #[value(alias = "eta_rad")]
    EtaRad,
    /// Energy reflected back up the bit, over the incident energy (1 - eta).
    #[value(alias = "eta_refl")]
    EtaRefl,
    /// Magnitude of the peak transmitted force (units of F*).
    #[value(alias = "ft_max")]
    FtMax,
    /// Time of the peak force (units of T*).
    #[value(alias = "tau_p")]
    TauP,
}

impl Quantity {
    /// The efficiency an objective counts as useful (docs/model.md §6).
    pub fn of_objective(objective: super::Objective) -> Quantity {
        match objective {
            super::Objective::Eta => Quantity::Eta,
            super::Objective::EtaFrag => Quantity::EtaFrag,
        }
    }

    pub const ALL: [Quantity; 6] = [
        Quantity::Eta,
        Quantity::EtaFrag,
        Quantity::EtaRad,
        Quantity::EtaRefl,
        Quantity::FtMax,
        Quantity::TauP,
    ];

    /// The snake-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Eta => "eta",
            Quantity::EtaFrag => "eta_frag",
            Quantity::EtaRad => "eta_rad",
            Quantity::EtaRefl => "eta_refl",
            Quantity::FtMax => "ft_max",
            Quantity::TauP => "tau_p",
        }
    }

    /// A label for figures.
    pub fn label(self) -> &'static str {
        match self {
            Quantity::Eta => "transmission efficiency eta",
            Quantity::EtaFrag => "fragmentation efficiency eta_frag",
            Quantity::EtaRad => "radiation efficiency eta_rad",
            Quantity::EtaRefl => "reflected fraction eta_refl",
            Quantity::FtMax => "peak force |f_tmax| / F*",
            Quantity::TauP => "peak time tau_p / T*",
        }
    }

    /// The id the shaders switch on (shaders/common.wgsl `Q_*`).
    pub fn id(self) -> u32 {
        self as u32
    }

    pub fn parse(text: &str) -> Result<Self, InputError> {
        Quantity::ALL
            .into_iter()
            .find(|q| q.name() == text)
            .ok_or_else(|| {
                let names: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
                InputError::new(
                    "--quantity",
                    text,
                    format!("unknown quantity (one of {})", names.join(", ")),
                )
            })
    }

    /// Picks this quantity out of a one-pass time-stepped result.
    pub fn of_transient(self, t: &super::Transient) -> f64 {
        match self {
            Quantity::Eta => t.eta,
            Quantity::EtaFrag => t.eta_frag,
            Quantity::EtaRad => t.eta_rad,
            Quantity::EtaRefl => t.eta_refl,
            Quantity::FtMax => t.ft_max,
            Quantity::TauP => t.tau_p,
        }
    }

    /// Picks this quantity out of a multi-pass result: eta is eta_total, eta_refl what did
    /// not reach the rock (`1 - eta_total`: rebound, residual and sampling defect).
    pub fn of_reflections(self, r: &super::Reflections) -> f64 {
        match self {
            Quantity::Eta => r.eta_total,
            Quantity::EtaFrag => r.eta_frag,
            Quantity::EtaRad => r.eta_rad,
            Quantity::EtaRefl => 1.0 - r.eta_total,
            Quantity::FtMax => r.ft_max,
            Quantity::TauP => r.tau_p,
        }
    }

    /// Picks this quantity out of a closed-form result.
    pub fn of(self, c: &ClosedForm) -> f64 {
        match self {
            Quantity::Eta => c.eta,
            Quantity::EtaFrag => c.eta_frag,
            Quantity::EtaRad => c.eta_rad,
            Quantity::EtaRefl => c.eta_refl,
            Quantity::FtMax => c.ft_max,
            Quantity::TauP => c.tau_p,
        }
    }
}

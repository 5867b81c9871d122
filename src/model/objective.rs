//! What counts as useful energy (docs/model.md, "What counts as useful energy").
//!
//! The paper's transmission efficiency `eta = eta_frag + eta_rad` counts everything that
//! crosses the interface; `eta_frag`, the area of the force-penetration loop, counts only the
//! energy the interface dissipates, which is what breaks rock. The optimum and the critical
//! impedance ratio depend on the choice.

use crate::model::ClosedForm;

/// The efficiency a sweet spot maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum Objective {
    /// Fragmentation plus radiation (the paper's definition).
    #[default]
    Eta,
    /// The interface's loop area alone.
    #[value(alias = "eta_frag")]
    EtaFrag,
}

impl Objective {
    pub const ALL: [Objective; 2] = [Objective::Eta, Objective::EtaFrag];

    /// The snake-case name used on the command line, in configs and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Eta => "eta",
            Objective::EtaFrag => "eta_frag",
        }
    }

    /// The objective from the two efficiencies of a case.
    pub fn pick(self, eta: f64, eta_frag: f64) -> f64 {
        match self {
            Objective::Eta => eta,
            Objective::EtaFrag => eta_frag,
        }
    }

    /// The objective of a closed-form case.
    pub fn of(self, case: &ClosedForm) -> f64 {
        self.pick(case.eta, case.eta_frag)
    }
}

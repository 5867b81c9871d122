//! What counts as useful energy (docs/model.md, "What counts as useful energy").
//!
//! The paper's transmission efficiency `eta = eta_frag + eta_rad` counts everything that
//! crosses the interface; `eta_frag`, the area of the force-penetration loop, counts only the
//! energy the interface dissipates, which is what breaks rock. The optimum and the critical
//! impedance ratio depend on the choice.

use crate::model::ClosedForm;

/// The maximiser `a*` of `g(a) = 4 a^{-(a+1)/(a-1)}` (docs/model.md §6): with the rigid hammer
/// and gamma = inf, `eta_frag(kappa, lambda) = g(kappa (1 + lambda))/(1 + lambda)`, and
/// `d ln g/da = 0` reduces to `a - 1/a = 2 ln a`, whose only positive root is `a = 1`.
pub const ETA_FRAG_A_OPT: f64 = 1.0;

/// The optimum of eta_frag at impedance ratio `lambda` (rigid hammer, gamma = inf,
/// docs/model.md §6): `kappa* = a*/(1 + lambda) = 1/(1 + lambda)` and the maximum
/// `g(1)/(1 + lambda) = 4/(e^2 (1 + lambda))`, interior for every lambda (no critical ratio).
pub fn eta_frag_optimum(lambda: f64) -> (f64, f64) {
    let one_l = 1.0 + lambda;
    (ETA_FRAG_A_OPT / one_l, 4.0 * (-2.0f64).exp() / one_l)
}

/// The efficiency a sweet spot maximises.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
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

    /// Whether this is the paper's eta (the default).
    pub fn is_eta(&self) -> bool {
        *self == Objective::Eta
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::closed_form;

    /// `g(a) = 4 a^{-(a+1)/(a-1)}` straight from its definition (a != 1).
    fn g(a: f64) -> f64 {
        4.0 * a.powf(-(a + 1.0) / (a - 1.0))
    }

    #[test]
    fn eta_frag_is_g_of_a_over_one_plus_lambda() {
        // The reduction of docs/model.md §6, against the closed form's own eta_frag.
        for &(k, l) in &[(0.3, 0.0), (2.0, 0.5), (0.05, 3.0), (7.0, 0.1)] {
            let a: f64 = k * (1.0 + l);
            let want = g(a) / (1.0 + l);
            let got = closed_form(k, l).eta_frag;
            assert!(
                (got / want - 1.0).abs() < 1e-12,
                "kappa {k}, lambda {l}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn g_peaks_at_a_equal_one_with_four_over_e_squared() {
        // g(1) is the limit 4 e^-2 ((a+1) ln(a)/(a-1) -> 2); g is below it on both sides,
        // increasing below a = 1 and decreasing above (the sign of a - 1/a - 2 ln a).
        let peak = 4.0 * (-2.0f64).exp();
        for d in [1e-3, 1e-2, 0.1, 0.5, 2.0, 10.0] {
            assert!(g(1.0 + d) < peak && g(1.0 / (1.0 + d)) < peak, "d = {d}");
            assert!(g(1.0 + 2.0 * d) < g(1.0 + d));
            assert!(g(1.0 / (1.0 + 2.0 * d)) < g(1.0 / (1.0 + d)));
        }
        assert!((g(1.0 + 1e-7) / peak - 1.0).abs() < 1e-6);
        let (k, m) = eta_frag_optimum(0.0);
        assert_eq!(k, 1.0);
        assert!((m - peak).abs() < 1e-15);
    }
}

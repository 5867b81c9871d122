//! The waves of a pinned case: incident `f_i`, transmitted `f_t` and reflected `f_r = f_t - f_i`
//! of the first pass against time (docs/model.md §3, §4 and §7), in units of F* and T*.

use crate::engine::Model;
use crate::model::closed_form::transmitted_force;
use crate::model::{reflected_wave, Law, Pulse};

/// Most points of a wave sent to the page.
pub const MAX_POINTS: usize = 1500;

/// Sampled waves of one pass.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Waves {
    pub t: Vec<f64>,
    pub incident: Vec<f64>,
    pub transmitted: Vec<f64>,
    pub reflected: Vec<f64>,
    /// Which solution they come from.
    pub source: &'static str,
}

/// The first pass of the case: the closed form where the model uses it (rigid hammer,
/// gamma = inf: f_t of §4 on a uniform grid), else the time-stepped solver at the nodes of the
/// incident wave (multiple reflections: the first pass, before the wave returns up the bit).
pub fn first_pass(kappa: f64, lambda: f64, model: &Model) -> Waves {
    if model.uses_closed_form() {
        return closed(kappa, lambda);
    }
    let law = Law {
        kappa,
        lambda,
        gamma: model.gamma,
    };
    // With a bit the hammer is rigid (the exp profile).
    let pulse = if model.bit.is_some() {
        Pulse::Exp
    } else {
        model.pulse.clone()
    };
    let inc = pulse.incident(model.steps);
    let fr = reflected_wave(&law, &inc);
    // Show the pass up to where both waves have died out (1e-4 of the incident peak).
    let peak = inc.f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let last = (0..inc.t.len())
        .rev()
        .find(|&k| inc.f[k].abs().max(fr[k].abs()) > 1e-4 * peak)
        .map_or(inc.t.len(), |k| (k + 2).min(inc.t.len()));
    let stride = last.div_ceil(MAX_POINTS).max(1);
    let mut w = Waves {
        t: Vec::new(),
        incident: Vec::new(),
        transmitted: Vec::new(),
        reflected: Vec::new(),
        source: if model.bit.is_some() {
            "time-stepped solver, first pass (rigid hammer)"
        } else {
            "time-stepped solver"
        },
    };
    for k in (0..last).step_by(stride) {
        w.t.push(inc.t[k]);
        w.incident.push(inc.f[k]);
        w.reflected.push(fr[k]);
        w.transmitted.push(fr[k] + inc.f[k]);
    }
    w
}

/// The closed form's waves on `[0, 8]` (the incident wave `-exp(-tau)` has fallen to 3e-4).
fn closed(kappa: f64, lambda: f64) -> Waves {
    const END: f64 = 8.0;
    let n = 801;
    let t: Vec<f64> = (0..n).map(|i| END * i as f64 / (n - 1) as f64).collect();
    let incident: Vec<f64> = t.iter().map(|&s| -(-s).exp()).collect();
    let transmitted: Vec<f64> = t
        .iter()
        .map(|&s| transmitted_force(kappa, lambda, s))
        .collect();
    let reflected = transmitted
        .iter()
        .zip(&incident)
        .map(|(ft, fi)| ft - fi)
        .collect();
    Waves {
        t,
        incident,
        transmitted,
        reflected,
        source: "closed form",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::closed_form;

    /// `2 int f^2 dt` by the trapezoid rule (the energies' unit: the impact energy).
    fn energy(t: &[f64], f: &[f64]) -> f64 {
        (1..t.len())
            .map(|k| (t[k] - t[k - 1]) * (f[k] * f[k] + f[k - 1] * f[k - 1]))
            .sum()
    }

    #[test]
    fn closed_waves_carry_the_energy_split() {
        // Incident energy 1; lambda int 2 f_t^2 is eta_rad and 2 int f_r^2 is eta_refl (§5),
        // up to the trapezoid's error on 800 steps and the tail after tau = 8 (e^-16).
        for (kappa, lambda) in [(0.5, 0.3), (2.0, 1.0), (10.0, 0.1)] {
            let w = closed(kappa, lambda);
            let c = closed_form(kappa, lambda);
            assert!((energy(&w.t, &w.incident) - 1.0).abs() < 1e-3);
            assert!((lambda * energy(&w.t, &w.transmitted) - c.eta_rad).abs() < 2e-3);
            assert!((energy(&w.t, &w.reflected) - c.eta_refl).abs() < 2e-3);
            // The peak of |f_t| is the closed form's, at tau_p.
            let peak = w.transmitted.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!((peak - c.ft_max).abs() < 1e-3 * c.ft_max);
        }
    }

    #[test]
    fn stepped_waves_meet_the_closed_form_at_gamma_inf() {
        // The time-stepped solver with the exp pulse and gamma = inf is the closed form.
        let model = Model {
            solver: crate::engine::SolverChoice::Transient,
            ..Model::default()
        };
        let w = first_pass(1.5, 0.4, &model);
        assert!(w.t.len() <= MAX_POINTS + 1);
        for (k, &t) in w.t.iter().enumerate() {
            let exact = transmitted_force(1.5, 0.4, t);
            assert!((w.transmitted[k] - exact).abs() < 1e-6, "t = {t}");
            assert!((w.transmitted[k] - w.incident[k] - w.reflected[k]).abs() < 1e-15);
        }
    }
}

//! The paper's estimate of the impedance ratio from measured waves (docs/model.md §12, the paper's
//! 4.1): with a stiff interface the transmitted force follows `f_t = 2 f_i/(1+lambda)`
//! (docs/model.md §3), so `f_r = f_t - f_i = f_i (1-lambda)/(1+lambda)` and
//!
//! `lambda = (f_i - f_r)/(f_i + f_r)`
//!
//! at every instant; its mean over the loading phase is taken in the mean-square sense,
//! `lambda_eq16^2 = int lambda(t)^2 dt / int dt`.
//!
//! The loading phase here: the samples up to the peak of the transmitted force `|f_t|`
//! (where the penetration stops growing on a rigid-unloading interface), where both `f_i` and
//! `f_t = f_i + f_r` are compressive and above `threshold` of their peaks (which keeps the
//! quotient away from a vanishing denominator).

use super::record::Record;
use crate::engine::misfit::reflected_uniform;
use crate::model::Law;

/// Default threshold of the loading phase, relative to the peaks.
pub const THRESHOLD: f64 = 0.1;

/// Relative error of (P 16) up to which its large-kappa condition counts as met.
pub const LAG_TOLERANCE: f64 = 0.1;

/// Whether (P 16)'s large-kappa condition holds for an interface (docs/model.md §12): the
/// estimate on the noise-free waves of the model at the interface's kappa and lambda (the
/// lag of the interface is then its only error) against lambda itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// (P 16) on the model's waves.
    pub lambda_model: Option<f64>,
    /// `(lambda_model - lambda)/lambda` (None for lambda = 0 or an empty loading phase).
    pub lag: Option<f64>,
    /// `|lambda_model - lambda| <= LAG_TOLERANCE lambda`.
    pub holds: bool,
}

/// [`Condition`] for `law`, the model driven by `incident` at the nodes `k h`.
pub fn condition(law: Law, h: f64, incident: &[f64], threshold: f64) -> Condition {
    let n = incident.len();
    let mut fr = vec![0.0; n];
    reflected_uniform(law, h, incident, &mut fr);
    let rec = Record {
        t: (0..n).map(|k| k as f64 * h).collect(),
        fi: incident.to_vec(),
        fr,
    };
    let lambda_model = eq16(&rec, threshold).lambda;
    let lag = lambda_model
        .filter(|_| law.lambda > 0.0)
        .map(|l| (l - law.lambda) / law.lambda);
    let holds = lambda_model.is_some_and(|l| (l - law.lambda).abs() <= LAG_TOLERANCE * law.lambda);
    Condition {
        lambda_model,
        lag,
        holds,
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Eq16 {
    /// The mean-square average over the loading phase (None when the phase is empty).
    pub lambda: Option<f64>,
    /// First and last time of the loading phase (T*).
    pub phase: Option<[f64; 2]>,
    pub samples: usize,
    /// The pointwise estimate at every sample (NaN outside the loading phase).
    #[serde(skip)]
    pub pointwise: Vec<f64>,
}

/// The estimate on a record whose reflected wave is aligned with the incident one.
pub fn eq16(r: &Record, threshold: f64) -> Eq16 {
    let n = r.len();
    let ft: Vec<f64> = (0..n).map(|k| r.fi[k] + r.fr[k]).collect();
    let (mut kp, mut peak_t) = (0, 0.0);
    for (k, &v) in ft.iter().enumerate() {
        if -v > peak_t {
            peak_t = -v;
            kp = k;
        }
    }
    let peak_i = r.fi.iter().fold(0.0, |m: f64, v| m.max(-v));
    let mut pointwise = vec![f64::NAN; n];
    let (mut sum, mut dur, mut count) = (0.0, 0.0, 0usize);
    let mut phase: Option<[f64; 2]> = None;
    for k in 0..=kp.min(n.saturating_sub(1)) {
        let inside = -r.fi[k] >= threshold * peak_i && -ft[k] >= threshold * peak_t;
        if !inside || peak_t <= 0.0 {
            continue;
        }
        let l = (r.fi[k] - r.fr[k]) / ft[k];
        pointwise[k] = l;
        // Trapezoid weight of the sample: half the steps on either side.
        let w = 0.5 * (r.t[(k + 1).min(n - 1)] - r.t[k.saturating_sub(1)]).max(f64::MIN_POSITIVE);
        sum += w * l * l;
        dur += w;
        count += 1;
        phase = Some(match phase {
            None => [r.t[k], r.t[k]],
            Some([a, _]) => [a, r.t[k]],
        });
    }
    Eq16 {
        lambda: (count > 0).then(|| (sum / dur).sqrt()),
        phase,
        samples: count,
        pointwise,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::synth::{synth, SynthSpec};
    use crate::model::{Law, Pulse};

    fn record(kappa: f64, lambda: f64, pulse: Pulse) -> Record {
        synth(&SynthSpec {
            law: Law {
                kappa,
                lambda,
                gamma: f64::INFINITY,
            },
            pulse,
            samples: 4000,
            duration: 8.0,
            pre: 0.5,
            noise: 0.0,
            seed: 0,
        })
        .0
    }

    #[test]
    fn exact_for_a_stiff_interface() {
        // kappa -> inf: f_t = 2 f_i/(1+lambda) once loaded (module doc), so the quotient is
        // lambda itself. With kappa = 1e4 and the paper's texp load the lag of f_t behind g is
        // about g'/(kappa (1+lambda)), relative ~ 1/(kappa tau) ~ 1e-3 where |f_i| is 10% of
        // its peak (tau ~ 0.11).
        for lambda in [0.0, 0.2, 0.5, 1.5] {
            let e = eq16(&record(1e4, lambda, Pulse::Texp), THRESHOLD);
            let got = e.lambda.unwrap();
            assert!((got - lambda).abs() < 5e-3, "lambda {lambda}: {got}");
            // The phase runs from where the load passes 10% to the force peak (near tau = 1,
            // the peak of tau e^-tau, for a stiff interface).
            let [a, b] = e.phase.unwrap();
            assert!(a > 0.0 && a < 0.2 && (b - 1.0).abs() < 0.05, "{a} {b}");
        }
    }

    #[test]
    fn the_condition_holds_for_a_stiff_interface_only() {
        // texp load: the lag of (P 16) is about 2.36/(kappa lambda) relative (docs/model.md §12),
        // so at lambda = 0.13 within 10% for kappa above about 200 and far outside at 10.
        let h = 8.0 / 3999.0;
        let at = |kappa: f64| {
            let r = record(kappa, 0.13, Pulse::Texp);
            let law = Law {
                kappa,
                lambda: 0.13,
                gamma: f64::INFINITY,
            };
            condition(law, h, &r.fi, THRESHOLD)
        };
        let (soft, stiff) = (at(10.0), at(2000.0));
        assert!(!soft.holds && soft.lag.unwrap() > 0.5, "{soft:?}");
        assert!(stiff.holds && stiff.lag.unwrap().abs() < 0.02, "{stiff:?}");
    }

    #[test]
    fn overestimates_on_a_soft_interface() {
        // While loading, |f_t| < |g| = 2|f_i|/(1+lambda), so (2 f_i - f_t)/f_t > lambda: the
        // estimate exceeds lambda when kappa is of order 1 (why the paper needs kappa large).
        let e = eq16(&record(1.0, 0.3, Pulse::Texp), THRESHOLD);
        assert!(e.lambda.unwrap() > 0.3 + 0.05);
        for (k, &l) in e.pointwise.iter().enumerate() {
            if l.is_finite() {
                assert!(l > 0.3, "sample {k}: {l}");
            }
        }
    }
}

//! The WOB sweet spot: the weight on bit that maximises the ROP proxy (docs/model.md §10), found by an
//! optimiser rather than read off the user's grid: a scan of `SCAN_POINTS` points spaced evenly
//! in ln(WOB) brackets the maximum, then golden-section search in ln(WOB) refines it to
//! `WOB_RTOL`.

use crate::model::drilling::{wob_point, Rig, StiffnessLaw, WobPoint};

pub const SCAN_POINTS: usize = 192;
/// Relative accuracy of the sweet-spot WOB.
pub const WOB_RTOL: f64 = 1e-9;

/// The maximiser of `rop` over [lo, hi] and whether it lies strictly inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweetSpot {
    pub point: WobPoint,
    pub interior: bool,
}

/// Maximises `f(wob).rop` over [lo, hi] (lo > 0).
pub fn maximise(f: impl Fn(f64) -> WobPoint, lo: f64, hi: f64) -> SweetSpot {
    if hi <= lo {
        return SweetSpot {
            point: f(lo),
            interior: false,
        };
    }
    let (a, b) = (lo.ln(), hi.ln());
    let at = |i: usize| a + (b - a) * i as f64 / (SCAN_POINTS - 1) as f64;
    let mut best = (0, f64::NEG_INFINITY);
    for i in 0..SCAN_POINTS {
        let r = f(at(i).exp()).rop;
        if r > best.1 {
            best = (i, r);
        }
    }
    let i = best.0;
    let (mut x0, mut x1) = (at(i.saturating_sub(1)), at((i + 1).min(SCAN_POINTS - 1)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = x1 - g * (x1 - x0);
    let mut d = x0 + g * (x1 - x0);
    let obj = |x: f64| f(x.exp()).rop;
    let (mut fc, mut fd) = (obj(c), obj(d));
    // |ln b - ln a| < rtol puts the midpoint within rtol (relative) of the maximiser.
    while x1 - x0 > WOB_RTOL {
        if fc >= fd {
            x1 = d;
            d = c;
            fd = fc;
            c = x1 - g * (x1 - x0);
            fc = obj(c);
        } else {
            x0 = c;
            c = d;
            fc = fd;
            d = x0 + g * (x1 - x0);
            fd = obj(d);
        }
    }
    let mut x = 0.5 * (x0 + x1);
    // A maximum on an end of the range stays there (the scan's end point may beat the search).
    for end in [a, b] {
        if obj(end) > obj(x) {
            x = end;
        }
    }
    let interior = x > a + 2.0 * WOB_RTOL && x < b - 2.0 * WOB_RTOL;
    SweetSpot {
        point: f(x.exp().clamp(lo, hi)),
        interior,
    }
}

/// The ROP curve of a configuration at its nominal inputs (every distribution at its mean):
/// one [`WobPoint`] per WOB of `wobs` (N), on the solver the configuration needs (the closed
/// form for the paper's case; the time-stepped solver for another profile, an elastic hammer or
/// a finite gamma; multiple reflections with a bit length: docs/model.md §4, §7, §8), energy
/// and ROP from `objective`. Every WOB must be positive and, for a table law, inside the
/// table: a WOB that is not is refused, naming it.
pub fn rop_curve(
    config: &crate::config::Config,
    wobs: &[f64],
    objective: crate::model::Objective,
) -> Result<Vec<WobPoint>, crate::InputError> {
    for &w in wobs {
        config.check_wob("wob", w)?;
    }
    let space = config.space();
    Ok(wobs
        .iter()
        .map(|&w| space.point(&space.base, w, objective))
        .collect())
}

/// The ROP curve of one sample `v` of a configuration's space (`Space::base` is the nominal
/// one): [`rop_curve`] for a slot vector.
pub fn rop_curve_of(
    space: &crate::sample::space::Space,
    v: &[f64],
    wobs: &[f64],
    objective: crate::model::Objective,
) -> Vec<WobPoint> {
    wobs.iter().map(|&w| space.point(v, w, objective)).collect()
}

/// The sweet spot of a rig with a stiffness law over [lo, hi].
pub fn sweet_spot(rig: &Rig, law: &StiffnessLaw, lo: f64, hi: f64) -> SweetSpot {
    maximise(|w| wob_point(rig, law, w), lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::ridge;
    use crate::sample::Axis;

    fn rig() -> Rig {
        Rig {
            hammer_mass: 12.0,
            impact_velocity: 9.0,
            frequency: 25.0,
            bit_modulus: 210e9,
            bit_density: 7850.0,
            bit_area: 4.5e-3,
            rock_modulus: 60e9,
            rock_density: 2650.0,
            rock_area: 7.5e-2,
            specific_energy: 2.5e8,
            threshold: 0.0,
            hole_area: 1.04e-2,
        }
    }

    /// For the power law K = K_ref (w/w_ref)^p, kappa(w) = kappa_ref (w/w_ref)^p is monotone,
    /// and ROP is a positive multiple of eta (no threshold), so the sweet spot is where kappa
    /// equals the optimum kappa*(lambda) of eta: w* = w_ref (kappa*/kappa_ref)^(1/p).
    /// kappa* comes from the ridge's own search in kappa (analysis::ridge), a separate
    /// optimisation over a different variable.
    #[test]
    fn power_law_sweet_spot_matches_the_ridge_optimum() {
        let r = rig();
        for (k_ref, w_ref, p) in [(4e9, 8e3, 0.7), (1e9, 2e4, 0.35), (6e9, 5e3, 1.3)] {
            let law = StiffnessLaw::Power {
                stiffness_ref: k_ref,
                wob_ref: w_ref,
                exponent: p,
            };
            let g = r.groups(k_ref);
            let rows = ridge::ridge(
                &crate::engine::CpuEngine,
                Axis::new(g.lambda, g.lambda, 1, false),
                1e-6,
                1e6,
            )
            .unwrap();
            assert!(rows[0].interior);
            let w_star = w_ref * (rows[0].kappa_opt / g.kappa).powf(1.0 / p);
            let s = sweet_spot(&r, &law, w_star / 7.0, w_star * 11.0);
            assert!(s.interior);
            // kappa_opt is good to 1e-6 relative (ridge::KAPPA_RTOL), so w* to 1e-6/p.
            assert!(
                (s.point.wob / w_star - 1.0).abs() < 2e-6 / p,
                "{} vs {w_star}",
                s.point.wob
            );
            assert!((s.point.eta - rows[0].eta_max).abs() < 1e-10);
        }
    }

    #[test]
    fn monotone_rop_peaks_at_the_range_end() {
        // lambda ~ 3.5 (above the critical ratio): eta rises with kappa, so with WOB.
        let mut r = rig();
        r.rock_area = 4.0e-3;
        let law = StiffnessLaw::Power {
            stiffness_ref: 4e9,
            wob_ref: 8e3,
            exponent: 0.7,
        };
        let s = sweet_spot(&r, &law, 1e3, 5e4);
        assert!(!s.interior);
        assert_eq!(s.point.wob, 5e4);
    }
}

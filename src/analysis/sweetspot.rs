//! The WOB sweet spot: the weight on bit that maximises the ROP proxy (docs/model.md §10), found by an
//! optimiser rather than read off the user's grid: a scan of `SCAN_POINTS` points spaced evenly
//! in ln(WOB) brackets the maximum, then golden-section search in ln(WOB) refines it to
//! `WOB_RTOL`.

use crate::model::drilling::{wob_point, Rig, StiffnessLaw, WobPoint};
// The maximiser lives in the engine (its device twin is shaders/mc_sobol.wgsl); its names stay
// here for the analysis.
pub use crate::engine::maximise::{maximise, RangeEnd, SweetSpot, SCAN_POINTS, WOB_RTOL};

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

/// The WOB interval around the optimum where ROP stays at or above `(1 - frac)` times its
/// maximum (docs/model.md §10). `at_low` / `at_high`: ROP is still above that level at the
/// end of the curve, so the window reaches the end of the data and its true edge lies at or
/// beyond it (the edge reported is a bound, not a crossing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub lo: f64,
    pub hi: f64,
    pub at_low: bool,
    pub at_high: bool,
}

/// Where the level is crossed on each side of the peak: `None` = no crossing before the end,
/// `Some(i)` = between points i and i + 1.
fn crossings(rop: &[f64], peak: usize, level: f64) -> (Option<usize>, Option<usize>) {
    let left = (0..peak).rev().find(|&i| rop[i] < level);
    let right = (peak + 1..rop.len())
        .find(|&i| rop[i] < level)
        .map(|i| i - 1);
    (left, right)
}

/// The window of ROP within `frac` (0 < frac < 1; 0.01 is "within 1%") of its largest value,
/// from a WOB -> ROP curve given as data: `wob` strictly increasing, `rop` finite, of the
/// same length (at least 1). The window is the connected interval around the largest sample
/// where `rop >= (1 - frac) max(rop)`; each edge is the linear interpolation between the two
/// samples around the crossing, or the end of the data (`at_low`/`at_high`) when there is
/// none. None when the data break these conditions. Whatever solver produced the curve.
pub fn window(wob: &[f64], rop: &[f64], frac: f64) -> Option<Window> {
    let valid = !wob.is_empty()
        && wob.len() == rop.len()
        && frac > 0.0
        && frac < 1.0
        && wob.iter().chain(rop).all(|v| v.is_finite())
        && wob.windows(2).all(|p| p[1] > p[0]);
    if !valid {
        return None;
    }
    let peak = (0..rop.len()).fold(0, |b, i| if rop[i] > rop[b] { i } else { b });
    let level = (1.0 - frac) * rop[peak];
    let (l, r) = crossings(rop, peak, level);
    // The WOB where the straight line through points i, i + 1 meets the level.
    let cross = |i: usize| {
        let t = (level - rop[i]) / (rop[i + 1] - rop[i]);
        wob[i] + t.clamp(0.0, 1.0) * (wob[i + 1] - wob[i])
    };
    Some(Window {
        lo: l.map_or(wob[0], cross),
        hi: r.map_or(wob[wob.len() - 1], cross),
        at_low: l.is_none(),
        at_high: r.is_none(),
    })
}

/// The window of `rop(wob)` over [lo, hi] around the maximum `spot` (from `maximise`), with
/// edges found as roots: the scan of `maximise` (plus the maximum itself) brackets each
/// crossing of the level `(1 - frac) spot.rop`, bisection in ln(WOB) refines it to `WOB_RTOL`.
pub fn window_of(f: impl Fn(f64) -> f64, lo: f64, hi: f64, spot: &SweetSpot, frac: f64) -> Window {
    let (a, b) = (lo.ln(), hi.ln());
    let mut pts: Vec<(f64, f64)> = if hi > lo {
        (0..SCAN_POINTS)
            .map(|i| {
                // The ends exactly: a window that reaches one reports the range's own end.
                let w = match i {
                    0 => lo,
                    i if i == SCAN_POINTS - 1 => hi,
                    i => (a + (b - a) * i as f64 / (SCAN_POINTS - 1) as f64).exp(),
                };
                (w, f(w))
            })
            .collect()
    } else {
        vec![(lo, f(lo))]
    };
    let best = spot.point.wob;
    pts.retain(|p| p.0 != best);
    pts.push((best, spot.point.rop));
    pts.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (ws, rs): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
    let level = (1.0 - frac) * rs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let peak = (0..rs.len()).fold(0, |k, i| if rs[i] > rs[k] { i } else { k });
    let (l, r) = crossings(&rs, peak, level);
    // Bisection in ln(WOB) between a point below the level and one at or above it.
    let root = |below: f64, above: f64| {
        let (mut x0, mut x1) = (below.ln(), above.ln());
        while (x1 - x0).abs() > WOB_RTOL {
            let m = 0.5 * (x0 + x1);
            if f(m.exp()) >= level {
                x1 = m;
            } else {
                x0 = m;
            }
        }
        (0.5 * (x0 + x1)).exp()
    };
    Window {
        lo: l.map_or(ws[0], |i| root(ws[i], ws[i + 1])),
        hi: r.map_or(ws[ws.len() - 1], |i| root(ws[i + 1], ws[i])),
        at_low: l.is_none(),
        at_high: r.is_none(),
    }
}

/// What a reported percentile of censored sweet spots is: the value itself, or a bound on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Every order statistic it uses is an interior optimum: the percentile of the sample.
    Exact,
    /// It uses a sample censored at the low end (true optimum at or below the end): the true
    /// percentile is at most the value.
    Upper,
    /// It uses a sample censored at the high end: the true percentile is at least the value.
    Lower,
    /// It interpolates between a low-censored and a high-censored sample: no bound either way.
    None,
}

impl Bound {
    pub fn name(self) -> &'static str {
        match self {
            Bound::Exact => "exact",
            Bound::Upper => "upper_bound",
            Bound::Lower => "lower_bound",
            Bound::None => "unbounded",
        }
    }
}

/// The p-quantile (`stats::quantile_sorted`, type 7) of sorted sweet-spot WOBs whose first
/// `low` and last `high` entries are censored at the ends of the range, and what it is. A
/// censored sample's true optimum lies beyond its end, so the ranks stay in order: the low
/// ones are the smallest and the high ones the largest, and a percentile using only interior
/// ranks is exact; one using a censored rank moves, if at all, away from the range.
pub fn censored_quantile(sorted: &[f64], low: usize, high: usize, p: f64) -> (f64, Bound) {
    let n = sorted.len();
    let q = crate::analysis::stats::quantile_sorted(sorted, p);
    if n == 0 {
        return (q, Bound::None);
    }
    let h = (n - 1) as f64 * p;
    let i = h.floor() as usize;
    let j = if h > i as f64 { (i + 1).min(n - 1) } else { i };
    let uses_low = i < low;
    let uses_high = j >= n - high.min(n);
    let bound = match (uses_low, uses_high) {
        (false, false) => Bound::Exact,
        (true, false) => Bound::Upper,
        (false, true) => Bound::Lower,
        (true, true) => Bound::None,
    };
    (q, bound)
}

/// The sweet-spot WOBs of a set of samples (a Monte Carlo), sorted, with those censored at
/// either end of the range counted apart (docs/model.md §11).
#[derive(Debug, Clone, PartialEq)]
pub struct SpotSample {
    /// Every sample's sweet-spot WOB, increasing: the `censored_low` first ones sit on the low
    /// end, the `censored_high` last ones on the high end.
    pub sorted: Vec<f64>,
    pub censored_low: usize,
    pub censored_high: usize,
}

/// The percentiles reported for a sweet-spot WOB sample.
pub const SPOT_PERCENTILES: [(f64, &str); 3] = [(0.1, "p10"), (0.5, "p50"), (0.9, "p90")];

impl SpotSample {
    /// From the sweet spots found over [lo, hi].
    pub fn new(spots: &[SweetSpot], lo: f64, hi: f64) -> SpotSample {
        let mut sorted: Vec<f64> = spots.iter().map(|s| s.point.wob).collect();
        sorted.sort_by(f64::total_cmp);
        let count = |e: RangeEnd| spots.iter().filter(|s| s.end(lo, hi) == Some(e)).count();
        SpotSample {
            sorted,
            censored_low: count(RangeEnd::Low),
            censored_high: count(RangeEnd::High),
        }
    }

    /// From each sample's sweet-spot WOB and the end of the range it lies on (None: inside),
    /// as an engine returns them (engine::sobol::DesignPoint).
    pub fn from_ends(spots: impl Iterator<Item = (f64, Option<RangeEnd>)>) -> SpotSample {
        let (mut low, mut high) = (0, 0);
        let mut sorted: Vec<f64> = spots
            .map(|(w, end)| {
                match end {
                    Some(RangeEnd::Low) => low += 1,
                    Some(RangeEnd::High) => high += 1,
                    None => {}
                }
                w
            })
            .collect();
        sorted.sort_by(f64::total_cmp);
        SpotSample {
            sorted,
            censored_low: low,
            censored_high: high,
        }
    }

    /// The optima inside the range.
    pub fn interior(&self) -> &[f64] {
        let n = self.sorted.len();
        &self.sorted[self.censored_low.min(n)..n - self.censored_high.min(n)]
    }

    /// The mean of the interior optima (None when there are none).
    pub fn interior_mean(&self) -> Option<f64> {
        let v = self.interior();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// The p-quantile over all samples and whether it is exact or a bound.
    pub fn quantile(&self, p: f64) -> (f64, Bound) {
        censored_quantile(&self.sorted, self.censored_low, self.censored_high, p)
    }

    /// The JSON object: `n`, `interior`, `censored_low`, `censored_high`, `interior_mean`
    /// (null when every sample is censored) and for each of p10, p50, p90 the value and
    /// `pXX_bound` (`exact`, `upper_bound`: the true percentile is at most the value,
    /// `lower_bound`: at least, `unbounded`: between a low and a high censored sample).
    pub fn json(&self) -> serde_json::Value {
        let mut o = serde_json::json!({
            "n": self.sorted.len(),
            "interior": self.interior().len(),
            "censored_low": self.censored_low,
            "censored_high": self.censored_high,
            "interior_mean": self.interior_mean(),
        });
        for (p, name) in SPOT_PERCENTILES {
            let (q, b) = self.quantile(p);
            o[name] = serde_json::json!(q);
            o[format!("{name}_bound")] = serde_json::json!(b.name());
        }
        o
    }
}

/// The JSON of a window: `[lo, hi]` in N, and whether each edge is the end of the range
/// (the window reaches it; the true edge lies at or beyond).
pub fn window_json(w: &Window) -> (serde_json::Value, serde_json::Value) {
    (
        serde_json::json!([w.lo, w.hi]),
        serde_json::json!([w.at_low, w.at_high]),
    )
}

/// The windows reported: ROP within 1% and 5% of its maximum, with their JSON key stems.
pub const WINDOWS: [(f64, &str); 2] = [(0.01, "window_1pct"), (0.05, "window_5pct")];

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

    /// For objective eta_frag (threshold 0) ROP is a positive multiple of
    /// `eta_frag = 4 h(a)/(1 + lambda)`, `h(a) = exp(-(a + 1) ln(a)/(a - 1))`, `a = kappa (1 +
    /// lambda)` (docs/model.md §4, §6: `eta_frag = f_tmax^2/kappa`, `f_tmax = 2 exp(-tau_p)/(1 +
    /// lambda)`). Near a = 1, `ln h = -2 - (a - 1)^2/6 + ...`, so the maximum is `h = e^-2` at
    /// a = 1, and the window edges are the two roots of `ln h(a) = -2 + ln(1 - frac)`; with the
    /// power law, `a(w) = a_ref (w/w_ref)^p`, so `w = w_ref (a/a_ref)^(1/p)`. The roots come
    /// from bisection on h here, independently of the model's closed form.
    #[test]
    fn windows_match_the_roots_of_the_analytic_eta_frag_curve() {
        use crate::model::{drilling::wob_point_with, Objective};
        let ln_h = |a: f64| -(a + 1.0) * a.ln() / (a - 1.0);
        let bisect = |mut x0: f64, mut x1: f64, level: f64| {
            // ln h(x0) < level <= ln h(x1).
            for _ in 0..200 {
                let m = 0.5 * (x0 + x1);
                if ln_h(m) >= level {
                    x1 = m;
                } else {
                    x0 = m;
                }
            }
            0.5 * (x0 + x1)
        };
        let r = rig();
        for (k_ref, w_ref, p) in [(4e9, 8e3, 0.7), (1e9, 2e4, 0.35), (6e9, 5e3, 1.3)] {
            let law = StiffnessLaw::Power {
                stiffness_ref: k_ref,
                wob_ref: w_ref,
                exponent: p,
            };
            let g = r.groups(k_ref);
            let a_ref = g.kappa * (1.0 + g.lambda);
            let w_of = |a: f64| w_ref * (a / a_ref).powf(1.0 / p);
            let f = |w: f64| wob_point_with(&r, &law, w, Objective::EtaFrag);
            let (lo, hi) = (w_of(1.0) / 40.0, w_of(1.0) * 40.0);
            let spot = maximise(f, lo, hi);
            assert!((spot.point.wob / w_of(1.0) - 1.0).abs() < 1e-6);
            for frac in [0.01f64, 0.05] {
                let level = -2.0 + (1.0 - frac).ln();
                let (a_lo, a_hi) = (bisect(1e-3, 0.999, level), bisect(1e3, 1.001, level));
                let win = window_of(|w| f(w).rop, lo, hi, &spot, frac);
                assert!(!win.at_low && !win.at_high);
                for (got, want) in [(win.lo, w_of(a_lo)), (win.hi, w_of(a_hi))] {
                    assert!((got / want - 1.0).abs() < 1e-7, "{frac}: {got} vs {want}");
                }
                // The same edges from the curve as data: linear interpolation on a fine grid.
                let ws: Vec<f64> = (0..4001)
                    .map(|i| lo * (hi / lo).powf(i as f64 / 4000.0))
                    .collect();
                let rs: Vec<f64> = ws.iter().map(|&w| f(w).rop).collect();
                let d = window(&ws, &rs, frac).unwrap();
                assert!((d.lo / win.lo - 1.0).abs() < 1e-3 && (d.hi / win.hi - 1.0).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn window_of_data_interpolates_and_says_when_it_reaches_the_end() {
        // A tent 1 - |x - 5|/10 on 0..10: linear pieces, so interpolation is exact.
        let xs: Vec<f64> = (0..=10).map(f64::from).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 1.0 - (x - 5.0).abs() / 10.0).collect();
        let w = window(&xs, &ys, 0.05).unwrap();
        assert!((w.lo - 4.5).abs() < 1e-12 && (w.hi - 5.5).abs() < 1e-12);
        assert!(!w.at_low && !w.at_high);
        // Level 0.4: |x - 5| = 6 lies beyond both ends (ROP there is 0.5).
        let w = window(&xs, &ys, 0.6).unwrap();
        assert_eq!((w.lo, w.hi, w.at_low, w.at_high), (0.0, 10.0, true, true));
        // Only the right half: the peak is the first point, the window starts there.
        let w = window(&xs[5..], &ys[5..], 0.2).unwrap();
        assert!(w.at_low && !w.at_high && w.lo == 5.0 && (w.hi - 7.0).abs() < 1e-12);
        for (x, y, f) in [
            (&xs[..3], &ys[..2], 0.1),
            (&xs[..], &ys[..], 0.0),
            (&xs[..], &ys[..], 1.0),
            (&[1.0, 1.0][..], &[1.0, 2.0][..], 0.1),
            (&[1.0, 2.0][..], &[f64::NAN, 2.0][..], 0.1),
            (&[][..], &[][..], 0.1),
        ] {
            assert!(window(x, y, f).is_none());
        }
    }

    #[test]
    fn a_range_on_one_side_of_the_optimum_is_censored_on_that_side() {
        let r = rig();
        let law = StiffnessLaw::Power {
            stiffness_ref: 4e9,
            wob_ref: 8e3,
            exponent: 0.7,
        };
        let full = sweet_spot(&r, &law, 1e2, 1e7);
        assert!(full.interior && full.end(1e2, 1e7).is_none());
        let w = full.point.wob;
        let f = |x: f64| wob_point(&r, &law, x).rop;
        // Below the optimum ROP rises with WOB: the maximum sits on the high end.
        let s = sweet_spot(&r, &law, w / 50.0, w / 5.0);
        assert_eq!(s.end(w / 50.0, w / 5.0), Some(RangeEnd::High));
        let win = window_of(f, w / 50.0, w / 5.0, &s, 0.01);
        assert!(win.at_high && !win.at_low, "{win:?}");
        assert!((win.hi / (w / 5.0) - 1.0).abs() < 1e-12 && win.lo > w / 50.0);
        let s = sweet_spot(&r, &law, w * 5.0, w * 50.0);
        assert_eq!(s.end(w * 5.0, w * 50.0), Some(RangeEnd::Low));
        let win = window_of(f, w * 5.0, w * 50.0, &s, 0.01);
        assert!(win.at_low && !win.at_high);
    }

    /// Censoring replaces a true optimum below `lo` by `lo` and one above `hi` by `hi`; the
    /// percentile of the censored sample must then equal the true one where it says exact,
    /// lie above it where it says upper bound, below where it says lower bound.
    #[test]
    fn censored_percentiles_bound_the_true_ones() {
        let (lo, hi) = (3.0, 8.0);
        for shift in [-4.0, -1.0, 0.0, 2.0, 5.0] {
            let mut truth: Vec<f64> = (0..101)
                .map(|i| shift + 10.0 * ((i as f64 * 0.618_034) % 1.0))
                .collect();
            truth.sort_by(f64::total_cmp);
            let low = truth.iter().filter(|&&t| t < lo).count();
            let high = truth.iter().filter(|&&t| t > hi).count();
            let cens: Vec<f64> = truth.iter().map(|t| t.clamp(lo, hi)).collect();
            for k in 0..=100 {
                let p = k as f64 / 100.0;
                let t = crate::analysis::stats::quantile_sorted(&truth, p);
                let (q, b) = censored_quantile(&cens, low, high, p);
                match b {
                    Bound::Exact => assert!((q - t).abs() < 1e-12, "{p}: {q} vs {t}"),
                    Bound::Upper => assert!(t <= q + 1e-12, "{p}: {q} vs {t}"),
                    Bound::Lower => assert!(t >= q - 1e-12, "{p}: {q} vs {t}"),
                    Bound::None => assert!(low > 0 && high > 0),
                }
                // A percentile among the interior ranks only is exact.
                let h = 100.0 * p;
                if h.floor() as usize >= low && (h.ceil() as usize) < 101 - high {
                    assert_eq!(b, Bound::Exact);
                }
            }
        }
        // Every sample censored high: every percentile is a lower bound.
        let all = vec![8.0; 20];
        for p in [0.0, 0.1, 0.5, 0.9, 1.0] {
            assert_eq!(censored_quantile(&all, 0, 20, p), (8.0, Bound::Lower));
        }
    }
}

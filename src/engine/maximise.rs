//! The WOB sweet spot's maximiser (docs/model.md §10): a scan of `SCAN_POINTS` points spaced
//! evenly in ln(WOB) brackets the maximum of the ROP, then golden-section search in ln(WOB)
//! refines it to `WOB_RTOL`, in f64. The f32 maximiser of shaders/mc_sobol.wgsl (its twin
//! engine::cpu::mc_sobol calls this one) is described in docs/model.md §11.

use crate::model::drilling::WobPoint;

pub const SCAN_POINTS: usize = 192;
/// The sweet-spot WOB is resolved only to about sqrt(f64 epsilon) ~ 1.5e-8 relative: near a
/// maximum ROP changes by rounding-sized amounts over that distance, so the optimiser cannot
/// tell those WOBs apart. A spread below this fraction of the mean is that noise, not a
/// dependence on the inputs.
pub const SPOT_RESOLUTION: f64 = 1e-6;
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
    // An end is the range's own end, not its round trip through ln and exp.
    let w = if x == a {
        lo
    } else if x == b {
        hi
    } else {
        x.exp().clamp(lo, hi)
    };
    SweetSpot {
        point: f(w),
        interior,
    }
}

/// Which end of the WOB range a maximum lies on (a censored sweet spot: the true optimum of
/// that sample lies at or beyond this end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangeEnd {
    Low,
    High,
}

impl SweetSpot {
    /// The end of [lo, hi] the maximum lies on, or None when it is interior.
    pub fn end(&self, lo: f64, hi: f64) -> Option<RangeEnd> {
        if self.interior {
            return None;
        }
        let w = self.point.wob.ln();
        Some(if (w - lo.ln()).abs() <= (w - hi.ln()).abs() {
            RangeEnd::Low
        } else {
            RangeEnd::High
        })
    }
}

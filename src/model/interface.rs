//! The bit-rock interface law (docs/model.md §3): loading slope kappa on the virgin curve,
//! unloading and reloading slope gamma*kappa below the maximum penetration, no tension.
//!
//! Penetration `p = u_1 - u_2 >= 0` (bit end into the rock surface), force `f_t <= 0`
//! (compression negative). With `g = 2 f_i/(1+lambda)` the penetration rate is
//! `dp/dtau = v_1 - v_2 = (1+lambda)(f_t - g)` (docs/model.md §3: `v_1 = f_t - 2 f_i`,
//! `v_2 = -lambda f_t`). The four regimes:
//! - `Loading` (virgin curve, `p = p_max` growing): `f_t = -kappa p`, so
//!   `df_t/dtau = kappa (2 f_i - (1+lambda) f_t)` (P 9, P 27); it ends when `f_t = g`.
//! - `Elastic` (below the maximum, finite gamma): `f_t = -gamma kappa (p - p_res)` with the
//!   permanent penetration `p_res = p_max (1 - 1/gamma)`; the same equation with
//!   `gamma kappa`; it ends when `f_t` reaches 0 (separation) or the virgin curve
//!   `-kappa p_max` (loading again).
//! - `Locked` (gamma = inf): `p = p_max`, `f_t = g` (docs/model.md §3); it ends when `g` turns
//!   tensile or reaches the virgin curve.
//! - `Separated`: `f_t = 0`, `dp/dtau = -2 f_i`; contact again when `p` returns to `p_res`.
//!
//! Energy: the work on the interface `int -f_t dp` equals the state function
//! `kappa p_max^2 (1 - 1/gamma)/2 + f_t^2/(2 gamma kappa)`: the virgin work up to `p_max`,
//! less what the elastic line returns from `-kappa p_max` to `f_t`. The first term is
//! dissipated (the loop area, fragmentation: `f_tmax^2/(2 kappa)` for gamma = inf, docs/model.md §5),
//! the second is stored and given back on unloading.

/// The interface and rock of one case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    /// Loading pseudo-stiffness (P 11).
    pub kappa: f64,
    /// Bit/rock impedance ratio (P 11).
    pub lambda: f64,
    /// Unloading/reloading slope over the loading slope, `>= 1`; `f64::INFINITY` allowed.
    pub gamma: f64,
}

/// The regime of the interface; the numbers are the GPU twin's (shaders/transient.wgsl `R_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Regime {
    Loading = 0,
    Elastic = 1,
    Locked = 2,
    Separated = 3,
}

/// The interface's state: everything the solver carries from step to step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Transmitted force `f_t` (<= 0).
    pub f: f64,
    /// Penetration (only evolved while separated; otherwise it follows from `f`).
    pub p: f64,
    /// Maximum penetration so far (the interface's memory).
    pub p_max: f64,
    pub regime: Regime,
}

impl Default for Contact {
    /// Untouched interface at zero force, on the virgin curve.
    fn default() -> Self {
        Contact {
            f: 0.0,
            p: 0.0,
            p_max: 0.0,
            regime: Regime::Loading,
        }
    }
}

/// Above this a finite gamma is rigid unloading to f64 precision: the elastic phase changes
/// every result by a relative amount of order `1/gamma` (the permanent penetration
/// `p_max (1 - 1/gamma)`, the stored energy `f^2/(2 gamma kappa)`, an elastic phase of length
/// `1/(gamma kappa (1+lambda))`), below f64's rounding, while `gamma kappa (1+lambda)` may
/// overflow. Inputs above it are taken as gamma = inf (docs/model.md §3).
pub const GAMMA_RIGID: f64 = 1e16;

impl Law {
    /// `2/(1+lambda)`: `g = c f_i` is the force at which penetration stops.
    pub fn c(&self) -> f64 {
        2.0 / (1.0 + self.lambda)
    }

    pub fn rigid_unloading(&self) -> bool {
        self.gamma.is_infinite()
    }

    /// Permanent penetration after full unloading from `p_max`: `p_max (1 - 1/gamma)`.
    pub fn p_res(&self, p_max: f64) -> f64 {
        p_max * (1.0 - 1.0 / self.gamma)
    }

    /// Energy dissipated in the interface, `kappa p_max^2 (1 - 1/gamma)/2` (module doc).
    pub fn dissipated(&self, p_max: f64) -> f64 {
        0.5 * self.kappa * p_max * p_max * (1.0 - 1.0 / self.gamma)
    }

    /// Elastic energy stored at force `f`, `f^2/(2 gamma kappa)` (0 for gamma = inf).
    pub fn stored(&self, f: f64) -> f64 {
        f * f / (2.0 * self.gamma * self.kappa)
    }

    /// Brings `s` into the regime that holds at this instant, for the incident force `fi`
    /// and its slope `di` (`g = c fi`, `g' = c di`). Called at the start of every sub-step:
    /// it also handles the jumps of a discontinuous incident wave. A tie (the force on a
    /// boundary to rounding) is decided by the slope, so that the regime chosen is the one that
    /// holds just after the instant.
    #[inline(always)]
    pub fn resolve(&self, s: &mut Contact, fi: f64, di: f64) {
        let c = self.c();
        let (g, g1) = (c * fi, c * di);
        for _ in 0..4 {
            // The virgin curve's force at the remembered maximum (p_max changes in the loop).
            let virgin = -self.kappa * s.p_max;
            match s.regime {
                Regime::Loading => {
                    // Loading needs dp/dtau >= 0, i.e. f_t >= g (and moving apart on a tie).
                    if (s.f < g && !near(s.f, g)) || (near(s.f, g) && g1 >= 0.0) {
                        s.p_max = s.p_max.max(-s.f / self.kappa);
                        s.p = s.p_max;
                        s.regime = if self.rigid_unloading() {
                            Regime::Locked
                        } else {
                            Regime::Elastic
                        };
                        continue;
                    }
                    return;
                }
                Regime::Elastic => {
                    // At f_t = 0 (p = p_res) with g >= 0 the bit leaves the rock.
                    if s.f >= 0.0 && (g > 0.0 || (g == 0.0 && g1 > 0.0)) {
                        s.f = 0.0;
                        s.p = self.p_res(s.p_max);
                        s.regime = Regime::Separated;
                        continue;
                    }
                    if s.f <= virgin && ((s.f > g && !near(s.f, g)) || (near(s.f, g) && g1 < 0.0)) {
                        s.f = virgin;
                        s.regime = Regime::Loading;
                        continue;
                    }
                    return;
                }
                Regime::Locked => {
                    if g > 0.0 || (g == 0.0 && g1 > 0.0) {
                        s.f = 0.0;
                        s.p = s.p_max;
                        s.regime = Regime::Separated;
                        continue;
                    }
                    if (g < virgin && !near(g, virgin)) || (near(g, virgin) && g1 < 0.0) {
                        s.f = virgin;
                        s.regime = Regime::Loading;
                        continue;
                    }
                    s.f = g;
                    return;
                }
                Regime::Separated => {
                    // Closing (dp/dtau = -2 f_i > 0) at the contact penetration.
                    if s.p >= self.p_res(s.p_max) && (fi < 0.0 || (fi == 0.0 && di < 0.0)) {
                        s.p = self.p_res(s.p_max);
                        s.f = 0.0;
                        s.regime = if self.rigid_unloading() {
                            Regime::Locked
                        } else {
                            Regime::Elastic
                        };
                        continue;
                    }
                    s.f = 0.0;
                    return;
                }
            }
        }
    }
}

/// Equal up to rounding: a switch located inside a step lands on the boundary to a few ulp,
/// and the regime that follows is then decided by the slope, not by the rounding.
#[inline]
pub(crate) fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (a.abs() + b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loop_area_is_the_triangle_between_the_slopes() {
        // Load to p_max on slope kappa, unload on gamma kappa to zero force: the area
        // between the two lines is kappa p_max^2/2 - (kappa p_max)^2/(2 gamma kappa).
        let l = Law {
            kappa: 3.0,
            lambda: 0.0,
            gamma: 4.0,
        };
        let pm: f64 = 0.2;
        let tri = 0.5 * 3.0 * pm * pm - (3.0f64 * pm).powi(2) / (2.0 * 4.0 * 3.0);
        assert!((l.dissipated(pm) - tri).abs() < 1e-15);
        // At the top of the loop everything not yet dissipated is stored.
        assert!((l.dissipated(pm) + l.stored(-3.0 * pm) - 0.5 * 3.0 * pm * pm).abs() < 1e-15);
        assert!((l.p_res(pm) - pm * 0.75).abs() < 1e-15);
    }

    #[test]
    fn regimes_follow_the_sign_of_the_penetration_rate() {
        let elastic = Law {
            kappa: 2.0,
            lambda: 0.5,
            gamma: 3.0,
        };
        let rigid = Law {
            gamma: f64::INFINITY,
            ..elastic
        };
        // Fresh contact, compressive incident: loading.
        let mut s = Contact::default();
        elastic.resolve(&mut s, -1.0, 0.0);
        assert_eq!(s.regime, Regime::Loading);
        // Tensile incident on a fresh contact: separation (through unloading).
        for law in [elastic, rigid] {
            let mut s = Contact::default();
            law.resolve(&mut s, 0.5, 0.0);
            assert_eq!(s.regime, Regime::Separated);
        }
        // Past the peak (f_t below g): unloading.
        let mut s = Contact {
            f: -1.0,
            ..Contact::default()
        };
        elastic.resolve(&mut s, -0.1, 0.0);
        assert_eq!(s.regime, Regime::Elastic);
        assert!((s.p_max - 0.5).abs() < 1e-15);
        let mut s = Contact {
            f: -1.0,
            ..Contact::default()
        };
        rigid.resolve(&mut s, -0.1, 0.0);
        assert_eq!(s.regime, Regime::Locked);
        assert!((s.f + 0.1 * rigid.c()).abs() < 1e-15);
        // Locked with g beyond the virgin curve: loading resumes at the virgin force.
        rigid.resolve(&mut s, -5.0, 0.0);
        assert_eq!(s.regime, Regime::Loading);
        assert_eq!(s.f, -1.0);
    }
}

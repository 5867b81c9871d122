//! The time-stepped solver of docs/model.md §7 for any incident wave and interface law.
//!
//! The incident force is linear between the nodes of an [`Incident`]. On a sub-step of length
//! `L` where the interface is in a smooth regime, the force obeys
//! `df/ds = a (g(s) - f)` with `a = k (1+lambda)`, `k = kappa` (loading) or `gamma kappa`
//! (elastic), and `g(s) = g0 + g1 s = 2 f_i(s)/(1+lambda)` linear. Its exact solution, with
//! `D0 = g0 - f0`, `z = a L` and the exponential-integrator functions
//! `phi_0 = e^-z`, `phi_1 = (1 - e^-z)/z`, `phi_(k+1) = (1/k! - phi_k)/z`, is
//!
//! `f(L) = f0 + D0 z phi_1 + g1 L z phi_2`
//!
//! (the exponential integrator, exact for piecewise-linear `f_i`, stable for any `z`: kappa up
//! to 1e6 costs nothing). The integrals the energies need are exact as well:
//!
//! - `int f = f0 L + D0 L z phi_2 + g1 L^2 z phi_3`
//! - `int s f = f0 L^2/2 + D0 L^2 z (phi_2 - phi_3) + g1 L^3 z (phi_3 - phi_4)`
//! - `int f^2 = int f g - (f(L)^2 - f0^2)/(2a)` (from `d(f^2)/ds = 2a (f g - f^2)`), with
//!   `(f(L) - f0)/a = D0 L phi_1 + g1 L^2 phi_2` so that nothing divides by a small `a`.
//!
//! The switches between regimes are located inside the step, not at step ends:
//! - loading ends where `f = g` (`dp/ds = 0`): `g - f = D0 e^-as + g1 (1 - e^-as)/a = 0` gives
//!   `s* = log1p(-a D0/g1)/a` in closed form;
//! - elastic ends where `f` reaches 0 or the virgin curve: a safeguarded Newton iteration on the
//!   bracket (f is convex or concave on a sub-step, so the bracket is found from the end
//!   value and the interior extremum, which sits at the same closed form as the peak);
//! - locked ends where the linear `g` reaches 0 or the virgin curve, separation ends where the
//!   quadratic penetration returns to contact: both exact.
//!
//! Since the switches are exact and the sub-steps are exact, the only error is the linear
//! interpolation of the incident wave: second order in the node spacing, none at all for a
//! piecewise-linear wave (rectangles, steps, measured records).
//!
//! The solver is written to be ported one-to-one to WGSL (shaders/transient.wgsl): fixed-size
//! state per case ([`Contact`], [`Tally`], two cached phi sets), plain bounded loops, no
//! recursion, no allocation.

use super::interface::{near, Contact, Law, Regime};
use super::pulse::Incident;

/// Most sub-steps inside one step: every switch opens a new sub-step; a linear `g` allows
/// at most three switches (loading -> unloading -> separation, or the reverse), so 8 is a
/// bound that is never reached in practice; the last sub-step then runs to the step's end.
pub const MAX_SUBSTEPS: usize = 8;
/// Iterations of the safeguarded Newton search (bisection alone needs ~60 for f64).
const ROOT_ITERS: usize = 64;

/// 1/3 (a product is cheaper than a division in the per-step integrals).
pub(crate) const THIRD: f64 = 1.0 / 3.0;

/// Terms of the phi_4 series.
pub(crate) const SERIES_TERMS: usize = 22;

/// `1/n!` for n = 0..25.
pub(crate) const INV_FACT: [f64; 26] = {
    let mut t = [1.0; 26];
    let mut n = 1;
    while n < 26 {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

/// The series coefficients `1/(j+4)!`, j < SERIES_TERMS, padded with zeros to 32.
const PHI4_COEF: [f64; 32] = {
    let mut c = [0.0; 32];
    let mut j = 0;
    while j < SERIES_TERMS {
        c[j] = INV_FACT[j + 4];
        j += 1;
    }
    c
};

/// `phi_4(z) = sum_j (-z)^j/(j+4)!` for `z < 2` by Estrin's scheme: pairs `c_2i + w c_2i+1`,
/// then pairs of those with `w^2`, and so on (five levels instead of Horner's chain of 22
/// dependent steps; every term is below 2^j/(j+4)!, so no cancellation is added).
#[inline(always)]
pub(crate) fn phi4_series(z: f64) -> f64 {
    let mut c = PHI4_COEF;
    let mut w = -z;
    let mut len = 32;
    while len > 1 {
        len /= 2;
        for i in 0..len {
            c[i] = c[2 * i] + w * c[2 * i + 1];
        }
        w *= w;
    }
    c[0]
}

/// `[phi_0, phi_1, phi_2, phi_3, phi_4](z)` for `z >= 0` (module doc).
///
/// For `z < 2` the series `phi_4 = sum_j (-z)^j/(j+4)!` (22 terms: the first omitted one is
/// below 2^22/26! ~ 1e-20) and the stable backward recurrence `phi_k = 1/k! - z phi_(k+1)`;
/// above, `e^-z` and the forward recurrence, whose error growth is below 10 ulp for z >= 2.
pub fn phis(z: f64) -> [f64; 5] {
    if z < 2.0 {
        let p4 = phi4_series(z);
        let p3 = 1.0 / 6.0 - z * p4;
        let p2 = 0.5 - z * p3;
        let p1 = 1.0 - z * p2;
        let p0 = 1.0 - z * p1;
        [p0, p1, p2, p3, p4]
    } else {
        let p0 = (-z).exp();
        let p1 = (1.0 - p0) / z;
        let p2 = (1.0 - p1) / z;
        let p3 = (0.5 - p2) / z;
        let p4 = (1.0 / 6.0 - p3) / z;
        [p0, p1, p2, p3, p4]
    }
}

/// The phi functions of the last `z` a regime used: on a uniform grid every full step has
/// the same `z`, so a case computes them once per regime.
#[derive(Debug, Clone, Copy)]
pub struct PhiCache {
    pub(crate) z: f64,
    pub(crate) phi: [f64; 5],
}

impl Default for PhiCache {
    fn default() -> Self {
        PhiCache {
            z: f64::NAN,
            phi: [0.0; 5],
        }
    }
}

impl PhiCache {
    /// Node times of an equal-step table differ from step to step by rounding: a `z` within
    /// 1e-13 relative of the cached one reuses it (a change of the phis below 1e-13 relative).
    #[inline]
    fn get(&mut self, z: f64) -> [f64; 5] {
        // (NaN, the empty cache, compares false: recomputed.)
        let hit = (z - self.z).abs() <= 1e-13 * z;
        if !hit {
            self.z = z;
            self.phi = phis(z);
        }
        self.phi
    }
}

/// Running integrals of one case (energy units `m_h V0^2`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// `int f_i^2`.
    pub i_ii: f64,
    /// `int f_t f_i`.
    pub i_ti: f64,
    /// `int f_t^2`.
    pub i_tt: f64,
    /// Largest `|f_t|` and when.
    pub ft_max: f64,
    pub tau_max: f64,
}

impl Tally {
    /// `int f_r^2 = int (f_t - f_i)^2`: the reflected energy.
    pub fn reflected(&self) -> f64 {
        self.i_ii - 2.0 * self.i_ti + self.i_tt
    }

    /// `int lambda f_t^2`: radiated into the rock (docs/model.md §5).
    pub fn radiated(&self, law: &Law) -> f64 {
        law.lambda * self.i_tt
    }

    /// `int -f_t dp = int f_t (2 f_i - (1+lambda) f_t)`: work on the interface.
    pub fn interface_work(&self, law: &Law) -> f64 {
        2.0 * self.i_ti - (1.0 + law.lambda) * self.i_tt
    }

    /// Adds `int f_i^2` of a step on which `f_i` is linear from `i0` to `i1`:
    /// `h (a^2 + ab + b^2)/3`.
    #[inline(always)]
    pub(crate) fn add_incident(&mut self, h: f64, i0: f64, i1: f64) {
        self.i_ii += h * (i0 * i0 + i0 * i1 + i1 * i1) * THIRD;
    }

    #[inline]
    fn peak(&mut self, f: f64, tau: f64) {
        if -f > self.ft_max {
            self.ft_max = -f;
            self.tau_max = tau;
        }
    }
}

/// Per-case scratch of the solver: the interface, the tallies, the phi caches.
#[derive(Debug, Clone, Copy, Default)]
pub struct Solver {
    pub contact: Contact,
    pub tally: Tally,
    pub(crate) cache_load: PhiCache,
    pub(crate) cache_elastic: PhiCache,
}

/// `f(s)` on a smooth regime with rate `a` (module doc), and its slope.
#[inline]
fn smooth_value(a: f64, f0: f64, d0: f64, g1: f64, s: f64) -> f64 {
    let z = a * s;
    let p = phis(z);
    f0 + d0 * z * p[1] + g1 * s * z * p[2]
}

/// First `s` in `(0, hi]` with `f(s) = target`, `f` starting on the side `sign` of it
/// (`sign = -1`: below). Safeguarded Newton: the bracket shrinks every iteration.
fn smooth_root(a: f64, f0: f64, d0: f64, g0: f64, g1: f64, target: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    let below_at_lo = smooth_value(a, f0, d0, g1, lo) < target;
    let mut s = 0.5 * (lo + hi);
    for _ in 0..ROOT_ITERS {
        let v = smooth_value(a, f0, d0, g1, s) - target;
        if v == 0.0 {
            return s;
        }
        if (v < 0.0) == below_at_lo {
            lo = s;
        } else {
            hi = s;
        }
        // f' = a (g - f)
        let slope = a * (g0 + g1 * s - v - target);
        let newton = s - v / slope;
        s = if slope != 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 1e-15 * hi.max(1e-300) {
            break;
        }
    }
    hi
}

/// The phi cache of the loading or the elastic regime.
#[inline]
fn cache_of<'a>(loading: bool, l: &'a mut PhiCache, e: &'a mut PhiCache) -> &'a mut PhiCache {
    if loading {
        l
    } else {
        e
    }
}

impl Solver {
    pub fn new() -> Self {
        Solver::default()
    }

    /// Advances over one step `[tau0, tau0 + h]` on which `f_i` goes linearly from `i0` to
    /// `i1` (`h > 0`). Returns `f_t` at the step's end.
    #[inline(always)]
    pub fn step(&mut self, law: &Law, tau0: f64, h: f64, i0: f64, i1: f64) -> f64 {
        self.step_noting(law, tau0, h, i0, i1, |_, _, _| {})
    }

    /// As [`Solver::step`], calling `node(s, before, after)` at each switch of the regime
    /// inside the step, `s` into it, with `f_t` just before and just after it: a jump where
    /// rigid unloading meets the rock again and the force takes the value `g` at once
    /// (docs/model.md §3), a kink (`before == after`, the slope of `f_t` changing) at every
    /// other switch. The caller that stores `f_r` as nodes (model::reflections) makes each a
    /// node: a kink stored inside a chord costs an impulse `theta (1 - theta) h^2/2` times the
    /// change of slope, second order but with a factor that moves with the switch's place
    /// `theta` in its step, so that the results of successive steps do not converge smoothly.
    #[inline(always)]
    pub fn step_noting(
        &mut self,
        law: &Law,
        tau0: f64,
        h: f64,
        i0: f64,
        i1: f64,
        mut node: impl FnMut(f64, f64, f64),
    ) -> f64 {
        let di = (i1 - i0) / h;
        let c = law.c();
        let one_l = 1.0 + law.lambda;
        // I_ii for the whole step.
        self.tally.add_incident(h, i0, i1);
        // Fast path, same arithmetic as the Locked arm below.
        if self.locked_through(law, i0, i1) {
            return self.locked_step(law, h, i0, i1);
        }
        let mut s = 0.0;
        for sub in 0..MAX_SUBSTEPS {
            let rem = h - s;
            if rem <= 0.0 {
                break;
            }
            let last = sub + 1 == MAX_SUBSTEPS;
            let fi = i0 + di * s;
            let before = self.contact.f;
            law.resolve(&mut self.contact, fi, di);
            let after = self.contact.f;
            if sub > 0 {
                // Each sub-step after the first starts at a switch: a jump (above rounding) or
                // a kink of f_t.
                let jumped = (after - before).abs() > 1e-12 * (1.0 + before.abs() + after.abs());
                node(s, before, if jumped { after } else { before });
            }
            let st = &mut self.contact;
            let (g0, g1) = (c * fi, c * di);
            let virgin = -law.kappa * st.p_max;
            match st.regime {
                Regime::Loading | Regime::Elastic => {
                    let loading = st.regime == Regime::Loading;
                    let k = if loading {
                        law.kappa
                    } else {
                        law.gamma * law.kappa
                    };
                    let a = k * one_l;
                    let f0 = st.f;
                    let d0 = g0 - f0;
                    // Where the regime ends inside [0, rem], if it does, and what follows.
                    let mut len = rem;
                    let mut switch = false;
                    if !last {
                        if loading {
                            // Peak: g - f = 0 at s* = log1p(-a D0/g1)/a (D0 <= 0 < g1).
                            if g1 > 0.0 {
                                let sp = (-a * d0 / g1).ln_1p() / a;
                                if sp < rem {
                                    len = sp.max(0.0);
                                    switch = true;
                                }
                            }
                        } else {
                            let zr = a * rem;
                            let pr = if s == 0.0 {
                                cache_of(loading, &mut self.cache_load, &mut self.cache_elastic)
                                    .get(zr)
                            } else {
                                phis(zr)
                            };
                            let fend = f0 + d0 * zr * pr[1] + g1 * rem * zr * pr[2];
                            // Interior extremum (f = g), where D0 and g1 differ in sign.
                            let r = -a * d0 / g1;
                            let sm = if g1 != 0.0 && r > 0.0 {
                                r.ln_1p() / a
                            } else {
                                f64::INFINITY
                            };
                            let fm = g0 + g1 * sm;
                            let (target, hi) = if fend > 0.0 {
                                (Some(0.0), rem)
                            } else if fend < virgin && !near(fend, virgin) {
                                // (Not at a force that sits on the virgin curve to rounding:
                                // reloading must cross it, not graze it.)
                                (Some(virgin), rem)
                            } else if sm < rem && fm > 0.0 {
                                (Some(0.0), sm)
                            } else if sm < rem && fm < virgin && !near(fm, virgin) {
                                (Some(virgin), sm)
                            } else {
                                (None, rem)
                            };
                            if let Some(t) = target {
                                len = smooth_root(a, f0, d0, g0, g1, t, hi);
                                switch = true;
                            }
                        }
                    }
                    let z = a * len;
                    // Whole steps share z on an equal-step table: cached; partial ones not.
                    let p = if len == rem && s == 0.0 {
                        cache_of(loading, &mut self.cache_load, &mut self.cache_elastic).get(z)
                    } else {
                        phis(z)
                    };
                    let mut f1 = f0 + d0 * z * p[1] + g1 * len * z * p[2];
                    let int_f = f0 * len + d0 * len * z * p[2] + g1 * len * len * z * p[3];
                    let int_sf = f0 * len * len * 0.5
                        + d0 * len * len * z * (p[2] - p[3])
                        + g1 * len * len * len * z * (p[3] - p[4]);
                    let i_ti = fi * int_f + di * int_sf;
                    let df_over_a = d0 * len * p[1] + g1 * len * len * p[2];
                    self.tally.i_ti += i_ti;
                    self.tally.i_tt += c * i_ti - 0.5 * (f0 + f1) * df_over_a;
                    if switch {
                        // Land exactly on the boundary the root or the peak formula found.
                        if loading {
                            f1 = g0 + g1 * len;
                        } else if f1 > 0.5 * virgin {
                            f1 = 0.0;
                        } else {
                            f1 = virgin;
                        }
                    }
                    st.f = f1.min(0.0);
                    if loading {
                        st.p_max = st.p_max.max(-st.f / law.kappa);
                    }
                    self.tally.peak(st.f, tau0 + s + len);
                    s += len;
                    if switch {
                        // Hand the decision to `resolve` at the new instant: nudge the regime
                        // so that the tie-break by slope picks what follows.
                        match (loading, st.f == 0.0) {
                            (true, _) => {
                                st.p_max = -st.f / law.kappa;
                                st.p = st.p_max;
                                st.regime = if law.rigid_unloading() {
                                    Regime::Locked
                                } else {
                                    Regime::Elastic
                                };
                            }
                            (false, true) => {
                                st.p = law.p_res(st.p_max);
                                st.regime = Regime::Separated;
                            }
                            (false, false) => st.regime = Regime::Loading,
                        }
                    }
                }
                Regime::Locked => {
                    // f = g; ends where g reaches 0 (rising) or the virgin curve (falling).
                    let mut len = rem;
                    let mut next = None;
                    if !last {
                        if g1 > 0.0 && g0 + g1 * rem > 0.0 {
                            len = (-g0 / g1).clamp(0.0, rem);
                            next = Some(Regime::Separated);
                        } else if g1 < 0.0 && g0 + g1 * rem < virgin {
                            len = ((virgin - g0) / g1).clamp(0.0, rem);
                            next = Some(Regime::Loading);
                        }
                    }
                    let ge = match next {
                        Some(Regime::Separated) => 0.0,
                        Some(_) => virgin,
                        None => g0 + g1 * len,
                    };
                    let fe = i0 + di * (s + len);
                    // int g^2 and int g f_i, exact for linear g and f_i.
                    self.tally.i_tt += len * (g0 * g0 + g0 * ge + ge * ge) * THIRD;
                    self.tally.i_ti += c * len * (fi * fi + fi * fe + fe * fe) * THIRD;
                    st.f = ge.min(0.0);
                    self.tally.peak(st.f, tau0 + s + len);
                    if let Some(r) = next {
                        st.regime = r;
                        if r == Regime::Separated {
                            st.f = 0.0;
                            st.p = st.p_max;
                        }
                    }
                    s += len;
                }
                Regime::Separated => {
                    // p(s) = p0 - 2 (fi s + di s^2/2); contact again where q = p - p_res
                    // returns to 0 while rising (q' = -2 f_i > 0).
                    let p_res = law.p_res(st.p_max);
                    let q0 = st.p - p_res;
                    let (b, qa) = (-2.0 * fi, -di);
                    let q = |x: f64| q0 + b * x + qa * x * x;
                    let mut len = rem;
                    if !last {
                        if let Some(r) = first_rise_root(q0, b, qa, rem) {
                            len = r;
                        }
                    }
                    st.p = if len < rem { p_res } else { q(len) + p_res };
                    st.f = 0.0;
                    s += len;
                }
            }
        }
        self.contact.f
    }

    /// Whether a locked interface stays locked over a step of the incident wave from `i0` to
    /// `i1` with no switch in it: its force `c f_i` strictly inside `[virgin, 0]` at both ends.
    #[inline(always)]
    pub(crate) fn locked_through(&self, law: &Law, i0: f64, i1: f64) -> bool {
        if self.contact.regime != Regime::Locked {
            return false;
        }
        let c = law.c();
        let (g0, g1) = (c * i0, c * i1);
        let virgin = -law.kappa * self.contact.p_max;
        g0 < 0.0 && g1 < 0.0 && g0 > virgin && g1 > virgin && !near(g0, virgin)
    }

    /// The step of [`Solver::locked_through`] (its `int f_i^2` already counted): `f_t = c f_i`
    /// throughout; returns `f_t` at its end.
    #[inline(always)]
    pub(crate) fn locked_step(&mut self, law: &Law, h: f64, i0: f64, i1: f64) -> f64 {
        let c = law.c();
        let (g0, g1) = (c * i0, c * i1);
        self.tally.i_tt += h * (g0 * g0 + g0 * g1 + g1 * g1) * THIRD;
        self.tally.i_ti += c * h * (i0 * i0 + i0 * i1 + i1 * i1) * THIRD;
        self.contact.f = g1;
        g1
    }

    /// After the last node `f_i = 0`: an elastic force relaxes as `f0 e^(-a s)` (so
    /// `int f^2 = f0^2/(2a)`, `int f f_i = 0`); a locked or separated interface stays put.
    pub fn tail(&mut self, law: &Law) {
        law.resolve(&mut self.contact, 0.0, 0.0);
        if self.contact.regime == Regime::Elastic {
            let a = law.gamma * law.kappa * (1.0 + law.lambda);
            let f0 = self.contact.f;
            self.tally.i_tt += f0 * f0 / (2.0 * a);
            self.contact.f = 0.0;
            self.contact.p = law.p_res(self.contact.p_max);
        }
    }
}

/// Whether `q0 + b x + qa x^2` (`q0 <= 0`) cannot reach 0 on `[0, h]` by a wide margin:
/// `-q0` more than four times the most `b x + qa x^2` moves there (false for a NaN).
#[inline(always)]
pub(crate) fn out_of_reach(q0: f64, b: f64, qa: f64, h: f64) -> bool {
    -q0 > 4.0 * (b.abs() * h + qa.abs() * h * h)
}

/// Smallest root in `(0, h]` of `q0 + b x + qa x^2` at which it crosses upwards, given
/// `q0 <= 0`; stable quadratic formula.
pub(crate) fn first_rise_root(q0: f64, b: f64, qa: f64, h: f64) -> Option<f64> {
    // Out of reach: on [0, h] `|b x + qa x^2| <= |b| h + |qa| h^2`, a quarter of `-q0` or
    // less, so every root is beyond 2h (`|q0| <= |b| |r| + |qa| r^2`), and so is each one the
    // formula below computes (`|q0/t| > 4h/3`, `|t/qa| >= sqrt|q0/qa|`, rounding far inside
    // the margin): None, as below, without the square root. (A gap far from closing, the
    // common case of a separated hammer or interface.)
    if out_of_reach(q0, b, qa, h) {
        return None;
    }
    let q = |x: f64| q0 + b * x + qa * x * x;
    if qa == 0.0 {
        if b > 0.0 {
            let r = -q0 / b;
            return (r <= h).then_some(r.max(0.0));
        }
        return None;
    }
    let disc = b * b - 4.0 * qa * q0;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t = -0.5 * (b + b.signum() * sq);
    let (mut r1, mut r2) = (t / qa, if t != 0.0 { q0 / t } else { f64::INFINITY });
    if r1 > r2 {
        std::mem::swap(&mut r1, &mut r2);
    }
    // Rising there: q' = b + 2 qa r > 0 (or q just after r above 0).
    [r1, r2].into_iter().find(|&r| {
        (0.0..=h).contains(&r) && (b + 2.0 * qa * r > 0.0 || q((r + 1e-9 * h).min(h)) > 0.0)
    })
}

/// Energies of one pass over the incident wave, in units of the impact energy
/// `m_h V0^2/2` (so the rigid hammer's incident energy is 1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Transient {
    /// `eta_frag + eta_rad` (P 14-15).
    pub eta: f64,
    /// Dissipated in the interface: the loop area `kappa p_max^2 (1 - 1/gamma)/2`.
    pub eta_frag: f64,
    /// Radiated into the rock, `lambda int f_t^2`.
    pub eta_rad: f64,
    /// Left as the reflected wave, `int f_r^2`.
    pub eta_refl: f64,
    /// Incident energy over the impact energy (1, or less for `stepped:r` with r < 1).
    pub incident: f64,
    /// `int -f_t dp` from the time integral, over the impact energy: equals `eta_frag` once the
    /// interface has relaxed (the energy check of the interface law).
    pub interface_work: f64,
    /// Peak `|f_t|` and its time.
    pub ft_max: f64,
    pub tau_p: f64,
    /// Steps taken.
    pub steps: usize,
}

/// Steps `k, k+1, ...` of a locked interface while each is a fast-path step of
/// `Solver::step` (h > 0, g0 and g1 strictly inside (virgin, 0), not near virgin): the same
/// updates of I_ii, I_tt, I_ti and f, with the running totals in registers. Returns the first
/// step that is not one (to be taken by `Solver::step`).
#[inline(always)]
fn locked_run(sv: &mut Solver, law: &Law, t: &[f64], f: &[f64], mut k: usize) -> usize {
    let n = t.len().min(f.len());
    let c = law.c();
    let virgin = -law.kappa * sv.contact.p_max;
    let (mut i_ii, mut i_tt, mut i_ti) = (sv.tally.i_ii, sv.tally.i_tt, sv.tally.i_ti);
    let mut last = sv.contact.f;
    while k < n {
        let h = t[k] - t[k - 1];
        let (i0, i1) = (f[k - 1], f[k]);
        let (g0, g1) = (c * i0, c * i1);
        if !(h > 0.0 && g0 < 0.0 && g1 < 0.0 && g0 > virgin && g1 > virgin && !near(g0, virgin)) {
            break;
        }
        // I_ii, I_tt, I_ti over the step: h (a^2 + ab + b^2)/3 of the linear pieces.
        i_ii += h * (i0 * i0 + i0 * i1 + i1 * i1) * THIRD;
        i_tt += h * (g0 * g0 + g0 * g1 + g1 * g1) * THIRD;
        i_ti += c * h * (i0 * i0 + i0 * i1 + i1 * i1) * THIRD;
        last = g1;
        k += 1;
    }
    sv.tally.i_ii = i_ii;
    sv.tally.i_tt = i_tt;
    sv.tally.i_ti = i_ti;
    sv.contact.f = last;
    k
}

/// One pass of the time-stepped solver over `inc` (the interface starts untouched), run to
/// completion (the analytic tail after the last node). When `fr` is given (length
/// `inc.t.len()`), it receives the reflected wave `f_r = f_t - f_i` at every node.
pub fn transient(law: &Law, inc: &Incident, mut fr: Option<&mut [f64]>) -> Transient {
    let mut sv = Solver::new();
    let n = inc.t.len();
    if let Some(out) = fr.as_deref_mut() {
        if n > 0 {
            out[0] = -inc.f[0];
        }
    }
    let mut k = 1;
    while k < n {
        if fr.is_none() && sv.contact.regime == Regime::Locked {
            // The locked fast path of `Solver::step` as a tight loop with the tallies in
            // locals (the same arithmetic in the same order, so the same numbers): steps whose
            // g stays strictly inside [virgin, 0] leave the regime and the peak unchanged.
            k = locked_run(&mut sv, law, &inc.t, &inc.f, k);
            if k >= n {
                break;
            }
        }
        let h = inc.t[k] - inc.t[k - 1];
        let ft = if h > 0.0 {
            sv.step(law, inc.t[k - 1], h, inc.f[k - 1], inc.f[k])
        } else {
            // A jump: the new regime at the new value (the next step resolves it as well).
            law.resolve(&mut sv.contact, inc.f[k], 0.0);
            sv.contact.f
        };
        if let Some(out) = fr.as_deref_mut() {
            out[k] = ft - inc.f[k];
        }
        k += 1;
    }
    finish(sv, law, inc)
}

/// The analytic tail after the last node of `inc`, and the energies of the pass.
pub(crate) fn finish(mut sv: Solver, law: &Law, inc: &Incident) -> Transient {
    sv.tail(law);
    let t = &sv.tally;
    let frag = law.dissipated(sv.contact.p_max);
    let rad = t.radiated(law);
    Transient {
        eta: 2.0 * (frag + rad),
        eta_frag: 2.0 * frag,
        eta_rad: 2.0 * rad,
        eta_refl: 2.0 * t.reflected(),
        incident: 2.0 * t.i_ii,
        interface_work: 2.0 * t.interface_work(law),
        ft_max: t.ft_max,
        tau_p: t.tau_max,
        steps: inc.steps(),
    }
}

/// Scale below which the accuracy of eta and ft_max is absolute rather than relative: eta is
/// a fraction of the impact energy, ft_max a force in units of the hammer's `Z V0`, both of
/// order 1 (docs/model.md §7).
pub const ACCURACY_FLOOR: f64 = 1e-2;

/// Interpolation tolerance of the coarsest table of a [`Ladder`] (at least 16 steps per
/// smooth segment in any case, `pulse::adaptive_nodes`).
pub const LEVEL0_TOL: f64 = 1e-3;

/// Most halvings of the coarsest table in the step doubling (its defect shrinks 4x per level;
/// 14 levels take an interpolation tolerance of 1e-3 below 1e-11).
pub const MAX_LEVELS: u32 = 14;

/// The nested node tables of one profile for step doubling (docs/model.md §7): level `j` is
/// the coarsest table with every step halved `j` times, built on first use and shared by all
/// cases (and threads). A piecewise-linear profile has one level: the solver is exact on it.
pub struct Ladder {
    pulse: super::pulse::Pulse,
    /// Interpolation tolerance of level 0.
    tol0: f64,
    /// Accuracy asked of eta and ft_max.
    pub rel: f64,
    levels: Vec<std::sync::OnceLock<Incident>>,
}

/// A time-stepped result with the error estimate of the step doubling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accurate {
    /// The finest level's result.
    pub t: Transient,
    /// Estimated error of `t.eta` and `t.ft_max` (`|R_j - R_(j-1)|` plus the bound of the
    /// peak's phase term), each over `max(|value|, ACCURACY_FLOOR)` (the larger of the two);
    /// 0 for a piecewise-linear profile (exact up to rounding).
    /// Above the accuracy asked only where the levels ran out.
    pub error: f64,
    /// Level of `t` (0: the coarsest table).
    pub level: u32,
}

impl Ladder {
    /// The ladder for eta and ft_max within `rel` (0 < rel <= 1e-2). Level 0 places nodes at
    /// the interpolation tolerance `LEVEL0_TOL` (docs/model.md §7).
    pub fn new(pulse: &super::pulse::Pulse, rel: f64) -> Ladder {
        let n = if pulse.is_piecewise_linear() {
            1
        } else {
            MAX_LEVELS as usize + 1
        };
        Ladder {
            pulse: pulse.clone(),
            tol0: LEVEL0_TOL,
            rel,
            levels: (0..n).map(|_| std::sync::OnceLock::new()).collect(),
        }
    }

    /// Number of levels.
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// Never empty (at least one level).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The table of level `j`.
    pub fn level(&self, j: usize) -> &Incident {
        self.levels[j].get_or_init(|| {
            self.pulse
                .incident_halved(super::pulse::Steps::Auto { tol: self.tol0 }, j as u32)
        })
    }

    /// Richardson's extrapolation of two results one level apart: the error is second order
    /// in the step, so `fine - exact ~ (fine - coarse)/3`, and `fine + (fine - coarse)/3`
    /// cancels that term (every energy and force, so the balance `incident = eta + eta_refl`
    /// is kept; the peak's time and the step count are the fine run's).
    pub fn extrapolate(coarse: &Transient, fine: &Transient) -> Transient {
        let r = |c: f64, f: f64| f + (f - c) / 3.0;
        Transient {
            eta: r(coarse.eta, fine.eta),
            eta_frag: r(coarse.eta_frag, fine.eta_frag),
            eta_rad: r(coarse.eta_rad, fine.eta_rad),
            eta_refl: r(coarse.eta_refl, fine.eta_refl),
            incident: r(coarse.incident, fine.incident),
            interface_work: r(coarse.interface_work, fine.interface_work),
            ft_max: r(coarse.ft_max, fine.ft_max),
            tau_p: fine.tau_p,
            steps: fine.steps,
        }
    }

    /// The difference of eta and of ft_max between two results, each over
    /// `max(|value|, ACCURACY_FLOOR)`, the larger of the two.
    pub fn difference(a: &Transient, b: &Transient) -> f64 {
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(ACCURACY_FLOOR);
        rel(a.eta, b.eta).max(rel(a.ft_max, b.ft_max))
    }

    /// The step-doubling estimate of the finer of two plain results: `|fine - coarse|/3`
    /// (second order), relative as in [`Ladder::difference`].
    pub fn estimate(coarse: &Transient, fine: &Transient) -> f64 {
        Ladder::difference(coarse, fine) / 3.0
    }

    /// Continues the doubling of one case from its results at levels `j - 1` and `j`
    /// (`j >= 1`), level by level ([`Ladder::start`], [`Ladder::advance`]) until the accuracy
    /// is met or the levels run out.
    pub fn refine(&self, law: &Law, coarse: Transient, fine: Transient, j: usize) -> Accurate {
        let mut j = j;
        let mut state = Ladder::start(&coarse, &fine);
        while j + 1 < self.len() {
            j += 1;
            let next = transient(law, self.level(j), None);
            match self.advance(law, state, next, j as u32) {
                Advance::Done(a) => return a,
                Advance::More(s) => state = s,
            }
        }
        state.give_up(j as u32)
    }

    /// The state of a case after its levels 0 and 1.
    pub fn start(coarse: &Transient, fine: &Transient) -> Refining {
        Refining {
            last: *fine,
            r: Ladder::extrapolate(coarse, fine),
            error: f64::INFINITY,
        }
    }

    /// The a-priori bound of the peak's phase term in `R_j` on level `j` (docs/model.md §7),
    /// absolute, for `[eta, ft_max]`. While loading, the error `e = f_h - f` of the force obeys
    /// `e' = a (d - e)` with `d = g_h - g` the chord's defect, `s (h - s)/2 |g''|` inside a
    /// step `h`: its mean `h^2 |g''|/12` is a smooth `C h^2` that Richardson removes, its
    /// zero-mean rest depends on where the peak falls inside its step. That rest is at most
    /// `h^2 |g''|/12` and its integral over any span at most `h^3 |g''|/(36 sqrt 3)`, so
    /// (by parts through the kernel `a e^(-a u)`) its share of `f_tmax` on one level is at most
    /// `Phi(h) = |g''| h^2 min(1/12, a h/62)` (`36 sqrt 3 = 62.35`), and in `R_j = (4 e_j - e_(j-1))/3` at most
    /// `(4 Phi(h) + Phi(2 h))/3`. `eta` sees it through the loop area `f_tmax^2 (1 - 1/gamma)
    /// /kappa`. `g'' = 2 f_i''/(1 + lambda)` is the table's largest second difference next to
    /// the peak's step, `a = kappa (1 + lambda)`.
    pub fn peak_phase_bound(&self, law: &Law, t: &Transient, level: usize) -> [f64; 2] {
        let inc = self.level(level);
        let (x, f) = (&inc.t, &inc.f);
        let n = x.len().min(f.len());
        if n < 3 {
            return [0.0; 2];
        }
        // The step [x_(k-1), x_k] that holds the peak (the first of positive length).
        let mut k = x[..n].partition_point(|&v| v < t.tau_p).clamp(1, n - 1);
        while k + 1 < n && x[k] - x[k - 1] <= 0.0 {
            k += 1;
        }
        let h = x[k] - x[k - 1];
        // |f_i''| from the three-point differences on the stencils that share the step.
        let mut fpp = 0.0f64;
        for m in [k - 1, k] {
            if m >= 1 && m + 1 < n {
                let (h1, h2) = (x[m] - x[m - 1], x[m + 1] - x[m]);
                if h1 > 0.0 && h2 > 0.0 {
                    let d = (f[m + 1] - f[m]) / h2 - (f[m] - f[m - 1]) / h1;
                    fpp = fpp.max((2.0 * d / (h1 + h2)).abs());
                }
            }
        }
        let one_l = 1.0 + law.lambda;
        let gpp = law.c() * fpp;
        let a = law.kappa * one_l;
        let phi = |h: f64| gpp * h * h * (1.0 / 12.0f64).min(a * h / 62.0);
        let ft = (4.0 * phi(h) + phi(2.0 * h)) / 3.0;
        let eta = 2.0 * t.ft_max * (1.0 - 1.0 / law.gamma) / law.kappa * ft;
        [eta, ft]
    }

    /// One more level (`next`, the result of `law` on level `level >= 2`): with
    /// `R_j = e_j + (e_j - e_(j-1))/3`, the answer `R_j` where `|R_j - R_(j-1)|` plus the bound
    /// of the peak's phase term ([`Ladder::peak_phase_bound`]), for eta and for ft_max each over
    /// `max(|value|, ACCURACY_FLOOR)`, is at most `rel` (that sum its estimate), else the state
    /// for the next level (docs/model.md §7).
    pub fn advance(&self, law: &Law, s: Refining, next: Transient, level: u32) -> Advance {
        let r = Ladder::extrapolate(&s.last, &next);
        let [b_eta, b_ft] = self.peak_phase_bound(law, &next, level as usize);
        let rel = |x: f64, y: f64, b: f64| ((x - y).abs() + b) / y.abs().max(ACCURACY_FLOOR);
        let error = rel(s.r.eta, r.eta, b_eta).max(rel(s.r.ft_max, r.ft_max, b_ft));
        if error <= self.rel {
            return Advance::Done(Accurate { t: r, error, level });
        }
        Advance::More(Refining {
            last: next,
            r,
            error,
        })
    }
}

/// What one more level of a [`Ladder`] gives: the answer, or the state for the next level.
#[derive(Debug, Clone, Copy)]
pub enum Advance {
    Done(Accurate),
    More(Refining),
}

/// A case of a [`Ladder`] between levels: its last plain result, its last extrapolation and
/// that extrapolation's estimate.
#[derive(Debug, Clone, Copy)]
pub struct Refining {
    last: Transient,
    r: Transient,
    error: f64,
}

impl Refining {
    /// The answer where the levels ran out at `level`: the last extrapolation and its
    /// estimate (above the accuracy asked).
    pub fn give_up(self, level: u32) -> Accurate {
        Accurate {
            t: self.r,
            error: self.error,
            level,
        }
    }
}

/// One case at the accuracy of `ladder`: the solver on levels 0, 1, 2, ... of the ladder
/// until the step-doubling estimate of eta and ft_max, with the bound of the peak's phase term,
/// meets it (docs/model.md §7).
pub fn transient_to(law: &Law, ladder: &Ladder) -> Accurate {
    let t0 = transient(law, ladder.level(0), None);
    if ladder.len() == 1 {
        return Accurate {
            t: t0,
            error: 0.0,
            level: 0,
        };
    }
    let t1 = transient(law, ladder.level(1), None);
    ladder.refine(law, t0, t1, 1)
}

/// The reflected wave `f_r(tau)` at the nodes of `inc` (for identification, docs/model.md §12).
pub fn reflected_wave(law: &Law, inc: &Incident) -> Vec<f64> {
    let mut out = vec![0.0; inc.t.len()];
    transient(law, inc, Some(&mut out));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::closed_form;
    use crate::model::pulse::{Pulse, Steps};

    const INF: f64 = f64::INFINITY;

    fn law(kappa: f64, lambda: f64, gamma: f64) -> Law {
        Law {
            kappa,
            lambda,
            gamma,
        }
    }

    #[test]
    fn phi_functions_meet_their_definitions() {
        // phi_1 = (1 - e^-z)/z, phi_2 = (z - 1 + e^-z)/z^2, phi_3 = (z^2/2 - z + 1 - e^-z)/z^3
        // where these direct forms are well conditioned (z of order 1..100), and the
        // series limits 1, 1/2, 1/6, 1/24 at z -> 0.
        for z in [0.7f64, 1.9, 2.1, 5.0, 40.0] {
            let e = (-z).exp();
            let p = phis(z);
            assert!((p[0] - e).abs() < 1e-15);
            assert!((p[1] - (1.0 - e) / z).abs() < 1e-14);
            assert!((p[2] - (z - 1.0 + e) / (z * z)).abs() < 1e-14);
            assert!((p[3] - (z * z / 2.0 - z + 1.0 - e) / (z * z * z)).abs() < 1e-13);
        }
        let p = phis(0.0);
        assert_eq!(p, [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0]);
        // Continuity across the switch from the series to the recurrence.
        let (a, b) = (phis(2.0 - 1e-12), phis(2.0));
        for k in 0..5 {
            assert!((a[k] - b[k]).abs() < 1e-12, "phi_{k}");
        }
        // Stiff: phi_1 -> 1/z, no overflow or NaN.
        let p = phis(1e8);
        assert!((p[1] * 1e8 - 1.0).abs() < 1e-7 && p.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn rigid_hammer_with_rigid_unloading_is_the_closed_form() {
        let inc = Pulse::Exp.incident(Steps::default());
        for kappa in [1e-3, 0.1, 0.5, 1.0, 1.0 / 1.3, 3.0, 10.0, 1e3, 1e6] {
            for lambda in [0.0, 0.3, 1.0, 2.0] {
                let t = transient(&law(kappa, lambda, INF), &inc, None);
                let c = closed_form(kappa, lambda);
                let what = format!("kappa {kappa} lambda {lambda}");
                assert!((t.eta - c.eta).abs() < 1e-7, "{what}: {} {}", t.eta, c.eta);
                assert!((t.eta_frag - c.eta_frag).abs() < 1e-7, "{what}");
                assert!((t.eta_rad - c.eta_rad).abs() < 1e-7, "{what}");
                assert!((t.ft_max - c.ft_max).abs() < 1e-7, "{what}");
                // The peak is located inside a step: tau_p to the node spacing squared.
                assert!((t.tau_p - c.tau_p).abs() < 1e-5, "{what}");
            }
        }
    }

    /// A wave that is linear between nodes, the same wave with extra nodes inserted:
    /// the solver is exact for it, so both give the same answer to rounding.
    fn refine(inc: &Incident, m: usize) -> Incident {
        let (mut t, mut f) = (vec![inc.t[0]], vec![inc.f[0]]);
        for k in 1..inc.t.len() {
            for j in 1..=m {
                let w = j as f64 / m as f64;
                t.push(inc.t[k - 1] + w * (inc.t[k] - inc.t[k - 1]));
                f.push(inc.f[k - 1] + w * (inc.f[k] - inc.f[k - 1]));
            }
        }
        Incident { t, f }
    }

    /// Compression, tension (separation), compression again (re-contact, reloading).
    fn bumpy() -> Incident {
        Incident {
            t: vec![0.0, 0.3, 1.1, 1.7, 2.5, 3.0, 3.6, 4.5],
            f: vec![-0.2, -1.0, -0.7, 0.4, 0.3, -0.9, -0.5, 0.0],
        }
    }

    #[test]
    fn exact_for_piecewise_linear_waves_in_every_regime() {
        for l in [
            law(1.0, 0.3, INF),
            law(0.3, 0.0, INF),
            law(5.0, 0.5, 3.0),
            law(2.0, 0.3, 1.0),
            law(1e4, 0.2, 2.0),
        ] {
            let base = transient(&l, &bumpy(), None);
            for m in [2, 7, 50] {
                let r = transient(&l, &refine(&bumpy(), m), None);
                assert!((r.eta - base.eta).abs() < 1e-13, "{l:?} m {m}");
                assert!((r.eta_refl - base.eta_refl).abs() < 1e-13, "{l:?} m {m}");
                assert!((r.ft_max - base.ft_max).abs() < 1e-13, "{l:?} m {m}");
            }
        }
    }

    #[test]
    fn convergence_is_second_order_or_better() {
        // Error envelope over 16 stiffnesses (the peak sits at every position inside a step),
        // against a run with 64x finer steps: each halving must shrink it at least 3.5x.
        for (lambda, gamma) in [(0.3, INF), (0.0, INF), (0.5, 3.0), (0.2, 1.0)] {
            for p in [Pulse::Exp, Pulse::HalfSine { duration: 2.0 }, Pulse::Texp] {
                let ks: Vec<f64> = (0..16).map(|i| 0.5 * 4f64.powf(i as f64 / 15.0)).collect();
                let fine = p.incident(Steps::Fixed(200 * 64));
                let refs: Vec<f64> = ks
                    .iter()
                    .map(|&k| transient(&law(k, lambda, gamma), &fine, None).eta)
                    .collect();
                let errs: Vec<f64> = [200, 400, 800]
                    .iter()
                    .map(|&n| {
                        let inc = p.incident(Steps::Fixed(n));
                        ks.iter()
                            .zip(&refs)
                            .map(|(&k, &r)| {
                                (transient(&law(k, lambda, gamma), &inc, None).eta - r).abs()
                            })
                            .fold(0.0, f64::max)
                    })
                    .collect();
                for w in errs.windows(2) {
                    assert!(
                        w[0] / w[1] >= 3.5,
                        "{p:?} lambda {lambda} gamma {gamma}: errors {errs:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn energy_balance_holds_in_every_regime() {
        // incident = frag + rad + refl: refl and rad are time integrals of the solution,
        // frag is the loop area of the final state (interface.rs), so the balance checks the
        // solution, the switch points and the law's memory against each other. Separately,
        // the time integral of the interface work equals the loop area once relaxed.
        let pulses = [
            Pulse::Exp,
            Pulse::Rect { duration: 0.7 },
            Pulse::Texp,
            Pulse::HalfSine { duration: 3.0 },
            Pulse::Stepped { ratio: 3.0 },
            Pulse::Stepped { ratio: 0.5 },
        ];
        let mut incs: Vec<Incident> = pulses
            .iter()
            .map(|p| p.incident(Steps::Fixed(300)))
            .collect();
        incs.push(bumpy());
        for inc in &incs {
            for gamma in [INF, 1.0, 1.5, 10.0, 1e3] {
                for kappa in [0.05, 1.0, 20.0, 1e5] {
                    for lambda in [0.0, 0.4, 3.0] {
                        let t = transient(&law(kappa, lambda, gamma), inc, None);
                        let what = format!("kappa {kappa} lambda {lambda} gamma {gamma}");
                        assert!(
                            (t.incident - t.eta - t.eta_refl).abs() < 1e-9,
                            "{what}: {t:?}"
                        );
                        assert!((t.interface_work - t.eta_frag).abs() < 1e-9, "{what}");
                        assert!(t.eta_frag >= 0.0 && t.eta_rad >= 0.0 && t.eta_refl >= 0.0);
                        if gamma == 1.0 {
                            assert_eq!(t.eta_frag, 0.0, "a linear law dissipates nothing");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn rectangular_pulse_on_rigid_rock_matches_the_analytic_solution() {
        // f_i = -A on [0, D), then 0; lambda = 0, so df/dtau = k (2 f_i - f).
        // Loading (f > g = -2A throughout): f = -2A (1 - e^(-kappa tau)) on [0, D].
        // At D, g jumps to 0 > f: unloading.
        // - Linear law (gamma = 1): f = f_D e^(-kappa (tau - D)), never separating; nothing is
        //   dissipated or radiated, all energy returns: eta = 0, eta_refl = 1.
        // - Rigid unloading (gamma = inf): locked, f = g = 0 at once; dissipated
        //   f_D^2/(2 kappa), i.e. eta = f_D^2/kappa over the impact energy 1/2.
        // The reflected wave f_r = f_t - f_i is A (2 e^(-kappa tau) - 1) while loading.
        let d: f64 = 1.7;
        let a_amp = (0.5 / d).sqrt(); // energy A^2 D = 1/2
        for kappa in [0.2, 1.0, 6.0, 1e4] {
            let inc = Pulse::Rect { duration: d }.incident(Steps::Fixed(17));
            let fd = -2.0 * a_amp * (1.0 - (-kappa * d).exp());
            for gamma in [1.0, INF] {
                let l = law(kappa, 0.0, gamma);
                let mut fr = vec![0.0; inc.t.len()];
                let t = transient(&l, &inc, Some(&mut fr));
                assert!((t.ft_max - fd.abs()).abs() < 1e-12);
                for (k, &tau) in inc.t.iter().enumerate() {
                    let want = if tau < d || (tau == d && inc.f[k] != 0.0) {
                        a_amp * (2.0 * (-kappa * tau).exp() - 1.0)
                    } else if gamma == 1.0 {
                        fd * (-kappa * (tau - d)).exp()
                    } else {
                        0.0
                    };
                    assert!((fr[k] - want).abs() < 1e-12, "kappa {kappa} node {k}");
                }
                if gamma == 1.0 {
                    assert!(t.eta.abs() < 1e-12 && (t.eta_refl - 1.0).abs() < 1e-12);
                } else {
                    assert!((t.eta - fd * fd / kappa).abs() < 1e-12, "kappa {kappa}");
                }
            }
        }
    }

    #[test]
    fn rectangular_pulse_radiates_what_the_analytic_solution_says() {
        // lambda > 0, gamma = 1: f = -(2A/(1+lambda))(1 - e^(-a tau)), a = kappa (1+lambda), on
        // [0, D]; then f_D e^(-a (tau - D)). Radiated: lambda int f^2 =
        // lambda [(2A/(1+lambda))^2 (D - 2(1 - e^(-aD))/a + (1 - e^(-2aD))/(2a)) + f_D^2/(2a)].
        let (d, kappa, lambda): (f64, f64, f64) = (0.9, 2.5, 0.6);
        let amp = (0.5 / d).sqrt();
        let a = kappa * (1.0 + lambda);
        let b = 2.0 * amp / (1.0 + lambda);
        let fd = b * (1.0 - (-a * d).exp());
        let rad = lambda
            * (b * b
                * (d - 2.0 * (1.0 - (-a * d).exp()) / a
                    + (1.0 - (-2.0 * a * d).exp()) / (2.0 * a))
                + fd * fd / (2.0 * a));
        let t = transient(
            &law(kappa, lambda, 1.0),
            &Pulse::Rect { duration: d }.incident(Steps::Fixed(5)),
            None,
        );
        assert!(
            (t.eta_rad - 2.0 * rad).abs() < 1e-12,
            "{} {}",
            t.eta_rad,
            2.0 * rad
        );
        assert_eq!(t.eta_frag, 0.0);
    }

    #[test]
    fn every_switch_inside_a_step_is_reported() {
        // kappa = 1, lambda = 0 (a = 1, g = 2 f_i), a fresh interface and one step of length
        // 1 on which f_i rises from -1 to 1: g = -2 + 4 s. Loading from f = 0,
        // f' = g - f, reaches its peak f = g at s* = ln(1 + 1/2) (docs/model.md §7: ln1p(-a D0/g1)/a
        // with D0 = -2, g1 = 4), where the interface locks (gamma = inf): f = g, until g turns
        // tensile at s = 1/2 and it leaves the rock. Both switches are kinks of f_t, reported
        // with the force on either side equal; with elastic unloading (gamma = 3) the second
        // comes later, where the relaxing force reaches 0 (g already tensile).
        for (gamma, second) in [(INF, Some(0.5)), (3.0, None)] {
            let l = law(1.0, 0.0, gamma);
            let mut sv = Solver::new();
            let mut nodes = Vec::new();
            sv.step_noting(&l, 0.0, 1.0, -1.0, 1.0, |s, a, b| nodes.push((s, a, b)));
            assert_eq!(nodes.len(), 2, "gamma {gamma}: {nodes:?}");
            let peak = 1.5f64.ln();
            assert!((nodes[0].0 - peak).abs() < 1e-12, "{nodes:?}");
            assert!(
                (nodes[0].1 - (-2.0 + 4.0 * peak)).abs() < 1e-12,
                "{nodes:?}"
            );
            match second {
                Some(s) => assert!((nodes[1].0 - s).abs() < 1e-12, "{nodes:?}"),
                None => assert!(nodes[1].0 > 0.5 && nodes[1].0 < 1.0, "{nodes:?}"),
            }
            assert!(nodes[1].1.abs() < 1e-12, "{nodes:?}");
            assert!(nodes.iter().all(|&(_, a, b)| a == b), "{nodes:?}");
        }
    }

    #[test]
    fn separation_and_recontact_with_memory() {
        // f_i = -1 on [0,1), +1 on [1,2), -1 on [2,4), then 0; kappa = 1, lambda = 0,
        // gamma = inf. Loading to f1 = -2 (1 - e^-1) at tau = 1 (p_max = -f1). Tension:
        // separation, the bit end leaves at dp/dtau = -2 f_i = -2 until tau = 2, then comes
        // back at +2: contact again at tau = 3 (located inside a step: 3 is no node).
        // There g = -2 is beyond the virgin force f1, so loading resumes from f1 (memory):
        // f = -2 + (f1 + 2) e^-(tau - 3) up to tau = 4; then the locked interface unloads.
        // Dissipated: f(4)^2/2 (the new maximum), nothing radiated.
        let mut t = vec![0.0];
        let mut f = vec![-1.0];
        let n = 7; // nodes every 4/7 inside each piece, plus the jumps
        let piece = |a: f64, b: f64, v: f64, t: &mut Vec<f64>, f: &mut Vec<f64>| {
            if *f.last().unwrap() != v {
                t.push(a);
                f.push(v);
            }
            for j in 1..=n {
                t.push(a + (b - a) * j as f64 / n as f64);
                f.push(v);
            }
        };
        piece(0.0, 1.0, -1.0, &mut t, &mut f);
        piece(1.0, 2.0, 1.0, &mut t, &mut f);
        piece(2.0, 4.0, -1.0, &mut t, &mut f);
        t.push(4.0);
        f.push(0.0);
        let inc = Incident { t, f };
        let f1 = -2.0 * (1.0 - (-1f64).exp());
        let f4 = -2.0 + (f1 + 2.0) * (-1f64).exp();
        let mut fr = vec![0.0; inc.t.len()];
        let r = transient(&law(1.0, 0.0, INF), &inc, Some(&mut fr));
        for (k, &tau) in inc.t.iter().enumerate() {
            let ft = fr[k] + inc.f[k];
            let want = if tau < 1.0 || (tau == 1.0 && inc.f[k] < 0.0) {
                -2.0 * (1.0 - (-tau).exp())
            } else if tau <= 3.0 || inc.f[k] == 0.0 {
                0.0 // separated (no tension), or unloaded at the end
            } else {
                -2.0 + (f1 + 2.0) * (-(tau - 3.0)).exp()
            };
            assert!((ft - want).abs() < 1e-12, "tau {tau}: {ft} vs {want}");
        }
        assert!((r.ft_max + f4).abs() < 1e-12);
        // Energies over the impact energy 1/2: incident 4, dissipated f4^2/2.
        assert!((r.incident - 8.0).abs() < 1e-12);
        assert!((r.eta_frag - f4 * f4).abs() < 1e-12);
        assert!((r.incident - r.eta - r.eta_refl).abs() < 1e-12);
        // Finite gamma: the same path with elastic unloading, separation and re-contact
        // keeps the balance and never pulls.
        let l = law(1.0, 0.2, 4.0);
        let r = transient(&l, &inc, Some(&mut fr));
        assert!((r.incident - r.eta - r.eta_refl).abs() < 1e-12);
        assert!((r.interface_work - r.eta_frag).abs() < 1e-12);
        for (k, v) in fr.iter().enumerate() {
            assert!(v + inc.f[k] <= 1e-15, "tension at node {k}");
        }
    }
}

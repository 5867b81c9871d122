//! The time-stepped solver (model::transient) for several cases at once: `LANES` cases that
//! share one incident wave are advanced in lock-step, their state in plain arrays (one entry
//! per case), so that the common steps run as vector code and the per-step dependency chains
//! of the cases overlap.
//!
//! Per case the algorithm is `Solver::step`'s, unchanged: the same node table, the same phi
//! caches, the same switches located inside the step. Each step of each case takes one of
//! three exact fast paths when it applies, else `Solver::step` itself on that case:
//! - locked (gamma = inf after the peak): `Solver::step`'s own fast path (g strictly inside
//!   (virgin, 0) over the whole step), as a tight loop while every case is locked;
//! - loading with the peak not inside the step: the exponential-integrator step over the
//!   whole step with the cached phis (docs/model.md §7, transient.rs module doc). The peak lies
//!   inside iff `g - f` changes sign on the step (it is monotone there), so a step whose end
//!   value is below zero by more than rounding has none; the rest go to `Solver::step`;
//! - elastic (finite gamma) with no interior extremum (`-a D0/g1 <= 0`) and an end force
//!   inside [virgin, 0]: likewise.
//!
//! Every fast path evaluates the very expressions `Solver::step` evaluates, in the same order,
//! and Rust contracts nothing into fused multiply-adds, so each case's numbers are those of
//! `model::transient` to the bit, on every instruction set (tested).

// Loops over lane indices are the form that vectorises across the arrays of the state; the
// negated comparisons keep `Solver::step`'s own tests, NaN included.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::model::interface::{near, Contact, Law, Regime};
use crate::model::pulse::Incident;
use crate::model::transient::{
    finish, phi4_series, Accurate, Advance, Ladder, PhiCache, Refining, Solver, Tally, Transient,
    THIRD,
};

use super::lanes::{dispatch_isa, DetectedIsa};

/// Cases advanced together (four AVX-512 vectors of f64: enough independent chains to hide
/// the latency of the per-step sums and of the phi series).
pub const LANES: usize = 32;
/// The group size for the last few cases of a row (less padding).
pub const TAIL_LANES: usize = 8;

const LOADING: u64 = Regime::Loading as u64;
const ELASTIC: u64 = Regime::Elastic as u64;
const LOCKED: u64 = Regime::Locked as u64;

fn regime_of(r: u64) -> Regime {
    match r {
        LOADING => Regime::Loading,
        ELASTIC => Regime::Elastic,
        LOCKED => Regime::Locked,
        _ => Regime::Separated,
    }
}

/// The state of `L` cases, one array entry per case (structure of arrays).
struct Lanes<const L: usize> {
    laws: [Law; L],
    kappa: [f64; L],
    /// `2/(1+lambda)`, and the rates `kappa (1+lambda)`, `gamma kappa (1+lambda)`.
    c: [f64; L],
    a_load: [f64; L],
    a_el: [f64; L],
    f: [f64; L],
    p: [f64; L],
    p_max: [f64; L],
    /// Least force of the loading fast steps not yet folded into `p_max`: the solver's
    /// `p_max = max(p_max, -f/kappa)` after each step equals `max(p_max, -min f/kappa)`
    /// (a correctly rounded division is monotone), folded in before `p_max` is read.
    f_lo: [f64; L],
    regime: [u64; L],
    /// `int f_i^2` is the same for every case (it depends on the wave only).
    i_ii: f64,
    i_ti: [f64; L],
    i_tt: [f64; L],
    ft_max: [f64; L],
    tau_max: [f64; L],
    /// The phi caches of the loading and elastic regimes (`PhiCache`).
    zl: [f64; L],
    pl: [[f64; L]; 5],
    ze: [f64; L],
    pe: [[f64; L]; 5],
    /// Case-steps taken by `Solver::step` itself (no fast path), for the tests.
    slow: usize,
}

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    fn new(laws: &[Law; L]) -> Self {
        let s = Solver::new();
        let cl = s.cache_load;
        let ce = s.cache_elastic;
        Lanes {
            laws: *laws,
            kappa: laws.map(|l| l.kappa),
            c: laws.map(|l| l.c()),
            a_load: laws.map(|l| l.kappa * (1.0 + l.lambda)),
            a_el: laws.map(|l| l.gamma * l.kappa * (1.0 + l.lambda)),
            f: [s.contact.f; L],
            p: [s.contact.p; L],
            p_max: [s.contact.p_max; L],
            f_lo: [f64::INFINITY; L],
            regime: [s.contact.regime as u64; L],
            i_ii: s.tally.i_ii,
            i_ti: [s.tally.i_ti; L],
            i_tt: [s.tally.i_tt; L],
            ft_max: [s.tally.ft_max; L],
            tau_max: [s.tally.tau_max; L],
            zl: [cl.z; L],
            pl: cl.phi.map(|v| [v; L]),
            ze: [ce.z; L],
            pe: ce.phi.map(|v| [v; L]),
            slow: 0,
        }
    }

    /// Case `l` as a `Solver` (with its deferred `p_max` folded in).
    #[inline(always)]
    fn gather(&mut self, l: usize) -> Solver {
        self.p_max[l] = self.p_max[l].max(-self.f_lo[l] / self.kappa[l]);
        self.f_lo[l] = f64::INFINITY;
        Solver {
            contact: Contact {
                f: self.f[l],
                p: self.p[l],
                p_max: self.p_max[l],
                regime: regime_of(self.regime[l]),
            },
            tally: Tally {
                i_ii: self.i_ii,
                i_ti: self.i_ti[l],
                i_tt: self.i_tt[l],
                ft_max: self.ft_max[l],
                tau_max: self.tau_max[l],
            },
            cache_load: PhiCache {
                z: self.zl[l],
                phi: std::array::from_fn(|j| self.pl[j][l]),
            },
            cache_elastic: PhiCache {
                z: self.ze[l],
                phi: std::array::from_fn(|j| self.pe[j][l]),
            },
        }
    }

    /// Back from a `Solver` (all but `i_ii`, which the caller advances for every case).
    #[inline(always)]
    fn scatter(&mut self, l: usize, s: &Solver) {
        self.f[l] = s.contact.f;
        self.p[l] = s.contact.p;
        self.p_max[l] = s.contact.p_max;
        self.regime[l] = s.contact.regime as u64;
        self.i_ti[l] = s.tally.i_ti;
        self.i_tt[l] = s.tally.i_tt;
        self.ft_max[l] = s.tally.ft_max;
        self.tau_max[l] = s.tally.tau_max;
        self.zl[l] = s.cache_load.z;
        self.ze[l] = s.cache_elastic.z;
        for j in 0..5 {
            self.pl[j][l] = s.cache_load.phi[j];
            self.pe[j][l] = s.cache_elastic.phi[j];
        }
    }

    /// Steps `k, k+1, ...` while every case takes the locked fast path of `Solver::step`
    /// (`transient::locked_run` for `L` cases). Returns the first step that is not one.
    #[inline(always)]
    fn locked_run(&mut self, t: &[f64], fv: &[f64], mut k: usize) -> usize {
        let n = t.len().min(fv.len());
        let c = self.c;
        let mut virgin = [0.0; L];
        for l in 0..L {
            virgin[l] = -self.kappa[l] * self.p_max[l];
        }
        let (mut i_ii, mut i_tt, mut i_ti, mut f) = (self.i_ii, self.i_tt, self.i_ti, self.f);
        while k < n {
            let h = t[k] - t[k - 1];
            let (i0, i1) = (fv[k - 1], fv[k]);
            let mut ok = h > 0.0;
            for l in 0..L {
                let (g0, g1) = (c[l] * i0, c[l] * i1);
                let v = virgin[l];
                ok &= (g0 < 0.0) & (g1 < 0.0) & (g0 > v) & (g1 > v) & !near(g0, v);
            }
            if !ok {
                break;
            }
            // I_ii, I_tt, I_ti over the step: h (a^2 + ab + b^2)/3 of the linear pieces.
            let s = i0 * i0 + i0 * i1 + i1 * i1;
            i_ii += h * s * THIRD;
            for l in 0..L {
                let (g0, g1) = (c[l] * i0, c[l] * i1);
                i_tt[l] += h * (g0 * g0 + g0 * g1 + g1 * g1) * THIRD;
                i_ti[l] += c[l] * h * s * THIRD;
                f[l] = g1;
            }
            k += 1;
        }
        (self.i_ii, self.i_tt, self.i_ti, self.f) = (i_ii, i_tt, i_ti, f);
        k
    }

    /// One step `[tau0, tau0 + h]` (`h > 0`, `f_i` linear from `i0` to `i1`) of every case:
    /// `Solver::step` on each, through the fast paths where they apply.
    #[inline(always)]
    fn step(&mut self, tau0: f64, h: f64, i0: f64, i1: f64) {
        // Solver::step's quantities at the step's start (s = 0, rem = len = h).
        let di = (i1 - i0) / h;
        let fi = i0 + di * 0.0;
        let tau_end = tau0 + 0.0 + h;
        let s_ii = i0 * i0 + i0 * i1 + i1 * i1;
        let mut done = [false; L];
        // 1. Locked, g strictly inside (virgin, 0): Solver::step's fast path.
        for l in 0..L {
            let (g0, g1) = (self.c[l] * i0, self.c[l] * i1);
            let v = -self.kappa[l] * self.p_max[l];
            let ok = (self.regime[l] == LOCKED)
                & (g0 < 0.0)
                & (g1 < 0.0)
                & (g0 > v)
                & (g1 > v)
                & !near(g0, v);
            let tt = self.i_tt[l] + h * (g0 * g0 + g0 * g1 + g1 * g1) * THIRD;
            let ti = self.i_ti[l] + self.c[l] * h * s_ii * THIRD;
            self.i_tt[l] = if ok { tt } else { self.i_tt[l] };
            self.i_ti[l] = if ok { ti } else { self.i_ti[l] };
            self.f[l] = if ok { g1 } else { self.f[l] };
            done[l] = ok;
        }
        // 2. Loading or elastic over the whole step, no switch inside.
        if self.regime.iter().any(|&r| r == LOADING || r == ELASTIC) {
            self.smooth(&mut done, h, di, fi, tau_end);
        }
        // 3. Everything else: Solver::step on that case.
        for l in 0..L {
            if !done[l] {
                self.slow += 1;
                let mut sv = self.gather(l);
                let law = self.laws[l];
                sv.step(&law, tau0, h, i0, i1);
                self.scatter(l, &sv);
            }
        }
        self.i_ii += h * s_ii * THIRD;
    }

    /// The loading and elastic fast paths of `step` (module doc): the arithmetic of
    /// `Solver::step`'s smooth arm for a whole step without a switch.
    #[inline(always)]
    fn smooth(&mut self, done: &mut [bool; L], h: f64, di: f64, fi: f64, tau_end: f64) {
        // The phis of z = a h: the regime's cache on a hit (PhiCache::get), else fresh ones,
        // stored only if the fast path is taken (where Solver::step would have stored them).
        let mut z = [0.0; L];
        let mut hit = [false; L];
        let mut ph = [[0.0; L]; 5];
        for l in 0..L {
            let loading = self.regime[l] == LOADING;
            let a = if loading {
                self.a_load[l]
            } else {
                self.a_el[l]
            };
            z[l] = a * h;
            let zc = if loading { self.zl[l] } else { self.ze[l] };
            hit[l] = (z[l] - zc).abs() <= 1e-13 * z[l];
            for j in 0..5 {
                ph[j][l] = if loading {
                    self.pl[j][l]
                } else {
                    self.pe[j][l]
                };
            }
        }
        let mut need = [false; L];
        for l in 0..L {
            let r = self.regime[l];
            need[l] = !hit[l] & !done[l] & ((r == LOADING) | (r == ELASTIC));
        }
        if need.iter().any(|&x| x) {
            let fresh = phis_lanes(&z, &need);
            for j in 0..5 {
                for l in 0..L {
                    ph[j][l] = if need[l] { fresh[j][l] } else { ph[j][l] };
                }
            }
        }
        let (mut ok, mut fnew, mut d_ti, mut d_tt) = ([false; L], [0.0; L], [0.0; L], [0.0; L]);
        for l in 0..L {
            let loading = self.regime[l] == LOADING;
            let elastic = self.regime[l] == ELASTIC;
            let a = if loading {
                self.a_load[l]
            } else {
                self.a_el[l]
            };
            let c = self.c[l];
            let (g0, g1) = (c * fi, c * di);
            let virgin = -self.kappa[l] * self.p_max[l];
            let f0 = self.f[l];
            let d0 = g0 - f0;
            let len = h;
            let z = z[l];
            let p = [ph[0][l], ph[1][l], ph[2][l], ph[3][l], ph[4][l]];
            let f1 = f0 + d0 * z * p[1] + g1 * len * z * p[2];
            let int_f = f0 * len + d0 * len * z * p[2] + g1 * len * len * z * p[3];
            let int_sf = f0 * len * len * 0.5
                + d0 * len * len * z * (p[2] - p[3])
                + g1 * len * len * len * z * (p[3] - p[4]);
            let i_ti = fi * int_f + di * int_sf;
            let df_over_a = d0 * len * p[1] + g1 * len * len * p[2];
            // Loading stays (Law::resolve) and has no peak inside: g - f < 0 at the end,
            // beyond rounding (module doc).
            let tol = 1e-12 * (f0.abs() + g0.abs() + (g1 * len).abs());
            let load_ok =
                loading & (f0 > g0) & !near(f0, g0) & ((g1 <= 0.0) | ((g0 + g1 * len) - f1 < -tol));
            // Elastic stays (Law::resolve: no separation, no return to the virgin curve), its
            // end force is inside [virgin, 0] and it has no interior extremum (-a D0/g1 <= 0).
            let na = -a * d0;
            let no_extremum =
                (g1 == 0.0) | (na == 0.0) | ((na < 0.0) & (g1 > 0.0)) | ((na > 0.0) & (g1 < 0.0));
            let separates = (f0 >= 0.0) & ((g0 > 0.0) | ((g0 == 0.0) & (g1 > 0.0)));
            let tie = near(f0, g0);
            let reloads = (f0 <= virgin) & (((f0 > g0) & !tie) | (tie & (g1 < 0.0)));
            let el_ok = elastic
                & !separates
                & !reloads
                & !(f1 > 0.0)
                & !((f1 < virgin) & !near(f1, virgin))
                & no_extremum;
            ok[l] = !done[l] & (load_ok | el_ok);
            fnew[l] = f1.min(0.0);
            d_ti[l] = i_ti;
            d_tt[l] = c * i_ti - 0.5 * (f0 + f1) * df_over_a;
        }
        // Commit where a fast path was taken (separate loop: plain selects, which vectorise).
        for l in 0..L {
            let ok = ok[l];
            let loading = self.regime[l] == LOADING;
            let elastic = self.regime[l] == ELASTIC;
            let fnew = fnew[l];
            let peak = ok & (-fnew > self.ft_max[l]);
            let ti = self.i_ti[l] + d_ti[l];
            let tt = self.i_tt[l] + d_tt[l];
            self.i_ti[l] = if ok { ti } else { self.i_ti[l] };
            self.i_tt[l] = if ok { tt } else { self.i_tt[l] };
            self.f[l] = if ok { fnew } else { self.f[l] };
            let lo = self.f_lo[l].min(fnew);
            self.f_lo[l] = if ok & loading { lo } else { self.f_lo[l] };
            self.ft_max[l] = if peak { -fnew } else { self.ft_max[l] };
            self.tau_max[l] = if peak { tau_end } else { self.tau_max[l] };
            // The cache Solver::step would have filled.
            let store = ok & !hit[l];
            let (sl, se) = (store & loading, store & elastic);
            self.zl[l] = if sl { z[l] } else { self.zl[l] };
            self.ze[l] = if se { z[l] } else { self.ze[l] };
            for j in 0..5 {
                self.pl[j][l] = if sl { ph[j][l] } else { self.pl[j][l] };
                self.pe[j][l] = if se { ph[j][l] } else { self.pe[j][l] };
            }
            done[l] |= ok;
        }
    }
}

/// `transient::phis(z[l])` for every lane (those with `need[l]` at least; the others may hold
/// anything): the same operations as `phis`, lane by lane, so the same numbers; only
/// `e^-z` (for `z >= 2`) is a call per lane.
#[inline(always)]
fn phis_lanes<const L: usize>(z: &[f64; L], need: &[bool; L]) -> [[f64; L]; 5] {
    // z < 2: the series (Estrin), then the backward recurrence.
    let p4: [f64; L] = std::array::from_fn(|l| phi4_series(z[l]));
    // z >= 2: e^-z and the forward recurrence.
    let mut e = [0.0; L];
    for l in 0..L {
        if need[l] && !(z[l] < 2.0) {
            e[l] = (-z[l]).exp();
        }
    }
    let mut out = [[0.0; L]; 5];
    for l in 0..L {
        let z = z[l];
        let p3 = 1.0 / 6.0 - z * p4[l];
        let p2 = 0.5 - z * p3;
        let p1 = 1.0 - z * p2;
        let p0 = 1.0 - z * p1;
        let q0 = e[l];
        let q1 = (1.0 - q0) / z;
        let q2 = (1.0 - q1) / z;
        let q3 = (0.5 - q2) / z;
        let q4 = (1.0 / 6.0 - q3) / z;
        let series = z < 2.0;
        out[0][l] = if series { p0 } else { q0 };
        out[1][l] = if series { p1 } else { q1 };
        out[2][l] = if series { p2 } else { q2 };
        out[3][l] = if series { p3 } else { q3 };
        out[4][l] = if series { p4[l] } else { q4 };
    }
    out
}

/// `model::transient(law, inc, None)` for `L` cases sharing `inc`.
#[inline(always)]
fn run<const L: usize>(laws: &[Law; L], inc: &Incident) -> [Transient; L] {
    run_counted(laws, inc).0
}

/// `run`, and how many case-steps went through `Solver::step` instead of a fast path.
#[inline(always)]
fn run_counted<const L: usize>(laws: &[Law; L], inc: &Incident) -> ([Transient; L], usize) {
    let mut st = Lanes::<L>::new(laws);
    let (t, fv) = (&inc.t[..], &inc.f[..]);
    let n = t.len().min(fv.len());
    let mut k = 1;
    while k < n {
        if st.regime.iter().all(|&r| r == LOCKED) {
            k = st.locked_run(t, fv, k);
            if k >= n {
                break;
            }
        }
        let h = t[k] - t[k - 1];
        if h > 0.0 {
            st.step(t[k - 1], h, fv[k - 1], fv[k]);
        } else {
            // A jump: the new regime at the new value.
            for l in 0..L {
                let mut sv = st.gather(l);
                laws[l].resolve(&mut sv.contact, fv[k], 0.0);
                st.scatter(l, &sv);
            }
        }
        k += 1;
    }
    let out = std::array::from_fn(|l| finish(st.gather(l), &laws[l], inc));
    (out, st.slow)
}

macro_rules! lanes_kernel {
    ($name:ident, $($feature:literal),*) => {
        #[allow(clippy::missing_safety_doc)]
        $(#[target_feature(enable = $feature)])*
        unsafe fn $name<const L: usize>(laws: &[Law; L], inc: &Incident) -> [Transient; L] {
            run::<L>(laws, inc)
        }
    };
}

lanes_kernel!(lanes_avx512, "avx512f", "avx512dq", "fma");
lanes_kernel!(lanes_avx2, "avx2", "fma");
lanes_kernel!(lanes_plain,);

/// `model::transient(&laws[j], inc, None)` for each `j`, on the best instruction set here.
pub fn transient_lanes<const L: usize>(laws: &[Law; L], inc: &Incident) -> [Transient; L] {
    transient_lanes_on(DetectedIsa::best(), laws, inc)
}

/// As `transient_lanes`, on a given instruction set (one of `DetectedIsa::available()`).
pub fn transient_lanes_on<const L: usize>(
    isa: DetectedIsa,
    laws: &[Law; L],
    inc: &Incident,
) -> [Transient; L] {
    dispatch_isa!(isa,
        avx512: lanes_avx512(laws, inc),
        avx2: lanes_avx2(laws, inc),
        plain: lanes_plain(laws, inc),
    )
}

/// Cases `j0 .. j0 + m` (`m <= L`) in one group of `L` (padded with the last case).
fn group<const L: usize>(
    j0: usize,
    m: usize,
    law_of: &impl Fn(usize) -> Law,
    inc: &Incident,
    put: &mut impl FnMut(usize, &Transient),
) {
    let laws: [Law; L] = std::array::from_fn(|j| law_of(j0 + j.min(m - 1)));
    let r = transient_lanes(&laws, inc);
    for (j, t) in r.iter().enumerate().take(m) {
        put(j0 + j, t);
    }
}

/// Fills `out[j]` with `pick(model::transient(&law_of(j), inc, None))` for every `j`: groups
/// of `LANES` cases, the rest in groups of `TAIL_LANES` (the last one padded with its last
/// case).
pub fn transient_cases(
    n: usize,
    law_of: impl Fn(usize) -> Law,
    inc: &Incident,
    mut put: impl FnMut(usize, &Transient),
) {
    let mut j0 = 0;
    while j0 < n {
        let m = n - j0;
        if m >= LANES {
            group::<LANES>(j0, LANES, &law_of, inc, &mut put);
            j0 += LANES;
        } else {
            let m = m.min(TAIL_LANES);
            group::<TAIL_LANES>(j0, m, &law_of, inc, &mut put);
            j0 += m;
        }
    }
}

/// As [`transient_cases`] at the accuracy of `ladder`: `model::transient_to` per case, every
/// level in lock-step. All cases run levels 0 and 1; at each further level the cases whose
/// estimate does not yet meet the accuracy run together again, packed into groups of `LANES`,
/// so that the fine levels of the stiff cases (the bulk of the work) are vector code too.
/// Per case the levels, the extrapolations and the stopping test are `Ladder::refine`'s, so
/// each result is `transient_to`'s to the bit; `put` is called once per case, in the order
/// in which the cases finish.
pub fn transient_cases_to(
    n: usize,
    law_of: impl Fn(usize) -> Law,
    ladder: &Ladder,
    mut put: impl FnMut(usize, &Accurate),
) {
    let laws: Vec<Law> = (0..n).map(law_of).collect();
    // One level for the cases `js`, in lock-step groups.
    let level_of = |js: &[usize], inc: &Incident| {
        let mut out = vec![None; js.len()];
        transient_cases(js.len(), |i| laws[js[i]], inc, |i, t| out[i] = Some(*t));
        out.into_iter()
            .map(|t| t.expect("transient_cases puts every case"))
            .collect::<Vec<Transient>>()
    };
    let all: Vec<usize> = (0..n).collect();
    let coarse = level_of(&all, ladder.level(0));
    if ladder.len() == 1 {
        for (&j, t) in all.iter().zip(&coarse) {
            let a = Accurate {
                t: *t,
                error: 0.0,
                level: 0,
            };
            put(j, &a);
        }
        return;
    }
    let fine = level_of(&all, ladder.level(1));
    let mut pending: Vec<(usize, Refining)> = all
        .iter()
        .zip(coarse.iter().zip(&fine))
        .map(|(&j, (c, f))| (j, Ladder::start(c, f)))
        .collect();
    let mut level = 1;
    while !pending.is_empty() && level + 1 < ladder.len() {
        level += 1;
        let js: Vec<usize> = pending.iter().map(|p| p.0).collect();
        let next = level_of(&js, ladder.level(level));
        let mut still = Vec::with_capacity(pending.len());
        for ((j, state), t) in pending.into_iter().zip(next) {
            match ladder.advance(&laws[j], state, t, level as u32) {
                Advance::Done(a) => put(j, &a),
                Advance::More(s) => still.push((j, s)),
            }
        }
        pending = still;
    }
    for (j, state) in pending {
        put(j, &state.give_up(level as u32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pulse::{Pulse, Steps};
    use crate::model::transient::{phis, transient};

    #[test]
    fn lane_phis_are_the_phis() {
        let z: [f64; LANES] = std::array::from_fn(|j| [1e-9, 0.3, 1.999, 2.0, 7.5, 1e6][j % 6]);
        let got = phis_lanes(&z, &[true; LANES]);
        for (l, &zl) in z.iter().enumerate() {
            let want = phis(zl);
            for j in 0..5 {
                assert_eq!(got[j][l].to_bits(), want[j].to_bits(), "z {zl} phi_{j}");
            }
        }
    }

    /// A group of laws spread over the regimes: soft and stiff, radiating or not, rigid and
    /// elastic unloading (the group shares gamma in the engine, not here).
    fn laws(gamma: f64, lambda: f64) -> [Law; LANES] {
        std::array::from_fn(|j| Law {
            kappa: 1e-2 * 1e4f64.powf(j as f64 / (LANES - 1) as f64),
            lambda: lambda * (1.0 + 0.1 * j as f64),
            gamma,
        })
    }

    #[test]
    fn each_case_is_the_single_case_solver_to_the_bit_on_every_isa() {
        let mut incs: Vec<Incident> = [
            Pulse::Exp,
            Pulse::Rect { duration: 0.7 },
            Pulse::Texp,
            Pulse::HalfSine { duration: 2.0 },
            Pulse::Stepped { ratio: 3.0 },
        ]
        .iter()
        .flat_map(|p| [p.incident(Steps::Fixed(700)), p.incident(Steps::default())])
        .collect();
        incs.push(Incident {
            t: vec![0.0, 0.3, 1.1, 1.7, 2.5, 3.0, 3.6, 4.5],
            f: vec![-0.2, -1.0, -0.7, 0.4, 0.3, -0.9, -0.5, 0.0],
        });
        for isa in DetectedIsa::available() {
            for inc in &incs {
                for gamma in [f64::INFINITY, 3.0, 1.0, 1e3] {
                    for lambda in [0.0, 0.5] {
                        let ls = laws(gamma, lambda);
                        let got = transient_lanes_on(isa, &ls, inc);
                        let tail: [Law; TAIL_LANES] = std::array::from_fn(|j| ls[3 * j]);
                        let got_tail = transient_lanes_on(isa, &tail, inc);
                        for (l, g) in tail.iter().zip(&got_tail) {
                            assert_eq!(*g, transient(l, inc, None), "{isa:?} {l:?}");
                        }
                        for (l, g) in ls.iter().zip(&got) {
                            let want = transient(l, inc, None);
                            assert_eq!(*g, want, "{isa:?} {l:?} {} nodes", inc.t.len());
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_fast_paths_take_almost_every_step() {
        // Equal steps (with the node times' rounding, so the phi caches miss now and then):
        // per case, only the steps with a switch inside (the peak, the end of the pulse) and
        // the first of each regime need the general step.
        for (p, gamma) in [
            (Pulse::Exp, f64::INFINITY),
            (Pulse::Exp, 3.0),
            (Pulse::HalfSine { duration: 2.0 }, f64::INFINITY),
            (Pulse::HalfSine { duration: 2.0 }, 3.0),
        ] {
            let inc = p.incident(Steps::Fixed(2000));
            let (_, slow) = run_counted(&laws(gamma, 0.3), &inc);
            assert!(
                slow <= 4 * LANES,
                "{p:?} gamma {gamma}: {slow} slow case-steps"
            );
        }
    }

    #[test]
    fn padding_and_order_of_the_cases() {
        let inc = Pulse::Exp.incident(Steps::Fixed(300));
        let law_of = |j: usize| Law {
            kappa: 0.05 * (1 + j) as f64,
            lambda: 0.3,
            gamma: f64::INFINITY,
        };
        let n = 2 * LANES + TAIL_LANES + 3;
        let mut out = vec![f64::NAN; n];
        transient_cases(n, law_of, &inc, |j, t| out[j] = t.eta);
        for (j, &e) in out.iter().enumerate() {
            assert_eq!(e, transient(&law_of(j), &inc, None).eta, "case {j}");
        }
    }
}

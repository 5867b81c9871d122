//! The `misfit` kernel: for every (kappa, lambda) case of a grid, the squared misfit between
//! the model's reflected wave, driven by a measured incident wave, and the measured reflected
//! wave (docs/model.md §12), minimised over a set of candidate time shifts of the latter.
//!
//! The record is uniform: node `k` sits at `tau_k = k h`, the incident force is linear between
//! nodes (the time-stepped solver of model::transient is exact for such a wave). Per case the
//! kernel runs the solver over the nodes and, at every node `k` of the compared range, adds
//! `(f_r,model(tau_k) - y_s[k])^2` to the accumulator of each shift `s` (`y_s` is the measured
//! reflected wave read at `tau_k + shift_s`, prepared by the caller). The case's result is the
//! smallest accumulator and its shift index.
//!
//! Structure of the WGSL twin (shaders/misfit.wgsl, engine::gpu::misfit): one
//! invocation per case, fixed-size state (the solver's [`Contact`], at most [`MAX_SHIFTS`]
//! accumulators, the per-case phi constants), one bounded loop over the nodes, the incident
//! wave and the targets in read-only storage, two outputs per case (misfit f32, shift u32).
//!
//! Speed: the solver's general step (`Solver::step`) locates regime switches inside the step;
//! most steps of a measured record have none. [`Stepper`] takes the three switch-free cases
//! itself (loading that stays loading, locked that stays locked, separated that stays apart:
//! the same exact formulas as the solver, with the phi functions of the case's fixed `a h`
//! computed once) and hands every other step to `Solver::step`. A test checks it against
//! `model::reflected_wave` in every regime.

// Index loops over nodes, cases and shifts, as the WGSL twin writes them.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

use super::lanes::{dispatch_isa, DetectedIsa};
use super::Grid;
use crate::model::interface::{Law, Regime};
use crate::model::transient::{phis, Solver};

/// Most candidate shifts of the reflected wave one kernel call compares.
pub const MAX_SHIFTS: usize = 64;

/// One brute-force evaluation: a grid of cases against one uniform record.
#[derive(Debug, Clone, Copy)]
pub struct MisfitJob<'a> {
    pub grid: Grid,
    /// Unloading slope ratio gamma of every case (`f64::INFINITY`: rigid unloading).
    pub gamma: f64,
    /// Node spacing (T*).
    pub h: f64,
    /// Incident force at the nodes `tau_k = k h`.
    pub incident: &'a [f64],
    /// `shifts x incident.len()`: the measured reflected wave for each candidate shift.
    pub targets: &'a [f64],
    pub shifts: usize,
    /// Nodes `compare.0 .. compare.1` enter the misfit (the others only drive the solver).
    pub compare: (usize, usize),
}

/// The kernel's result: the least misfit of each case and the shift that gave it.
#[derive(Debug, Clone, PartialEq)]
pub struct MisfitMap {
    pub misfit: Vec<f32>,
    pub shift: Vec<u32>,
}

/// Equal up to rounding: the same test as the interface law's (model::interface), so that the
/// steps the fast path declines are exactly the ones where the solver's tie-breaks matter.
#[inline]
fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (a.abs() + b.abs())
}

/// The solver on a uniform grid, with the switch-free steps taken directly (module doc).
#[derive(Debug, Clone, Copy)]
pub struct Stepper {
    pub solver: Solver,
    law: Law,
    h: f64,
    /// `2/(1+lambda)`: `g = c f_i` (docs/model.md §3).
    c: f64,
    /// Loading, `z = kappa (1+lambda) h`: `z phi_1`, `h z phi_2`, `phi_0`, `h phi_1`.
    zp1: f64,
    hzp2: f64,
    p0: f64,
    hp1: f64,
}

impl Stepper {
    pub fn new(law: Law, h: f64) -> Self {
        let a = law.kappa * (1.0 + law.lambda);
        let z = a * h;
        let p = phis(z);
        Stepper {
            solver: Solver::new(),
            law,
            h,
            c: law.c(),
            zp1: z * p[1],
            hzp2: h * z * p[2],
            p0: p[0],
            hp1: h * p[1],
        }
    }

    /// Advances one step on which `f_i` goes linearly from `i0` to `i1`; returns `f_t` at
    /// its end. `tau0` (the step's start) only labels the solver's peak time.
    #[inline(always)]
    pub fn step(&mut self, tau0: f64, i0: f64, i1: f64) -> f64 {
        let h = self.h;
        let di = (i1 - i0) / h;
        let (g0, g1) = (self.c * i0, self.c * di);
        let law = &self.law;
        let st = &mut self.solver.contact;
        match st.regime {
            Regime::Loading => {
                // df/ds = a (g - f) (P 9, P 27); exact: f(h) = f0 + D0 z phi_1 + g1 h z phi_2
                // with D0 = g0 - f0 (model::transient). Loading holds while g - f < 0, and
                // g - f = D0 phi_0 + g1 s phi_1 is monotone in s: negative at both ends means
                // no switch inside.
                let f0 = st.f;
                let d0 = g0 - f0;
                if d0 < 0.0 && !near(f0, g0) {
                    let f1 = f0 + d0 * self.zp1 + g1 * self.hzp2;
                    let gap = d0 * self.p0 + g1 * self.hp1;
                    if gap < 0.0 && !near(f1, g0 + g1 * h) {
                        st.f = f1.min(0.0);
                        st.p_max = st.p_max.max(-st.f / law.kappa);
                        return st.f;
                    }
                }
            }
            Regime::Locked => {
                // gamma = inf below the maximum penetration: f_t = g (docs/model.md §3) while g is
                // compressive and above the virgin curve; g is linear, so both ends inside
                // means the whole step is.
                let virgin = -law.kappa * st.p_max;
                let ge = g0 + g1 * h;
                if g0 < 0.0
                    && ge < 0.0
                    && g0 > virgin
                    && ge > virgin
                    && !near(g0, virgin)
                    && !near(ge, virgin)
                {
                    st.f = ge;
                    return ge;
                }
            }
            Regime::Separated => {
                // Free end: dp/ds = -2 f_i, so q = p - p_res = q0 + b s + qa s^2; contact
                // again only where q rises to 0. An upper bound below 0 on [0, h] means none.
                let p_res = law.p_res(st.p_max);
                let q0 = st.p - p_res;
                let (b, qa) = (-2.0 * i0, -di);
                if q0 < 0.0 && q0 + b.max(0.0) * h + qa.max(0.0) * h * h < 0.0 {
                    st.p = q0 + b * h + qa * h * h + p_res;
                    st.f = 0.0;
                    return 0.0;
                }
            }
            Regime::Elastic => {}
        }
        self.general(tau0, i0, i1)
    }

    /// A step with a switch (or in the elastic regime): the solver's general step.
    #[cold]
    #[inline(never)]
    fn general(&mut self, tau0: f64, i0: f64, i1: f64) -> f64 {
        self.solver.step(&self.law, tau0, self.h, i0, i1)
    }
}

/// The model's reflected wave `f_r = f_t - f_i` at the nodes `k h` of a uniform incident wave
/// (the interface untouched at node 0, so `f_r(0) = -f_i(0)`), into `out`.
pub fn reflected_uniform(law: Law, h: f64, incident: &[f64], out: &mut [f64]) {
    let mut sv = Stepper::new(law, h);
    if let Some(o) = out.first_mut() {
        *o = -incident[0];
    }
    for k in 1..incident.len() {
        let ft = sv.step((k - 1) as f64 * h, incident[k - 1], incident[k]);
        out[k] = ft - incident[k];
    }
}

/// The misfit of one case: the smallest accumulator over the shifts and its index.
#[inline]
pub fn misfit_case(law: Law, job: &MisfitJob) -> (f64, u32) {
    let n = job.incident.len();
    let ns = job.shifts.clamp(1, MAX_SHIFTS);
    let mut acc = [0f64; MAX_SHIFTS];
    let inc = job.incident;
    let mut sv = Stepper::new(law, job.h);
    let (lo, hi) = job.compare;
    let mut add = |k: usize, fr: f64| {
        if k >= lo && k < hi {
            for (s, a) in acc[..ns].iter_mut().enumerate() {
                let r = fr - job.targets[s * n + k];
                *a += r * r;
            }
        }
    };
    add(0, -inc[0]);
    for k in 1..n {
        let ft = sv.step((k - 1) as f64 * job.h, inc[k - 1], inc[k]);
        add(k, ft - inc[k]);
    }
    let mut best = (f64::INFINITY, 0u32);
    for (s, &a) in acc[..ns].iter().enumerate() {
        if a < best.0 {
            best = (a, s as u32);
        }
    }
    best
}

/// Cases advanced together by one CPU thread, in lock-step: the switch-free steps of all of
/// them are one branch-free pass over arrays, which the compiler turns into vector code
/// (two AVX-512 registers of f64), and the dependency chains of the cases overlap. The
/// result of every case is the same as [`misfit_case`]'s, bit for bit (a test checks it).
const BLOCK: usize = 16;

/// Regime codes of the lanes (`Regime as u8`, as f64 so that the masks stay in vector lanes).
const LOADING: f64 = Regime::Loading as u8 as f64;
const LOCKED: f64 = Regime::Locked as u8 as f64;
const SEPARATED: f64 = Regime::Separated as u8 as f64;

/// The solver state of [`BLOCK`] cases as arrays, and each case's constants (as in
/// [`Stepper`]). Lanes past the block's cases repeat its first case.
struct Lanes {
    f: [f64; BLOCK],
    p: [f64; BLOCK],
    p_max: [f64; BLOCK],
    regime: [f64; BLOCK],
    kappa: [f64; BLOCK],
    c: [f64; BLOCK],
    /// `1 - 1/gamma` (`Law::p_res` is `p_max` times this).
    keep: [f64; BLOCK],
    zp1: [f64; BLOCK],
    hzp2: [f64; BLOCK],
    p0: [f64; BLOCK],
    hp1: [f64; BLOCK],
}

impl Lanes {
    fn new(sv: &[Stepper; BLOCK]) -> Lanes {
        let each = |f: &dyn Fn(&Stepper) -> f64| std::array::from_fn(|j| f(&sv[j]));
        Lanes {
            f: each(&|s| s.solver.contact.f),
            p: each(&|s| s.solver.contact.p),
            p_max: each(&|s| s.solver.contact.p_max),
            regime: each(&|s| s.solver.contact.regime as u8 as f64),
            kappa: each(&|s| s.law.kappa),
            c: each(&|s| s.c),
            keep: each(&|s| 1.0 - 1.0 / s.law.gamma),
            zp1: each(&|s| s.zp1),
            hzp2: each(&|s| s.hzp2),
            p0: each(&|s| s.p0),
            hp1: each(&|s| s.hp1),
        }
    }

    /// [`Stepper::step`]'s three switch-free cases for every lane at once (the same
    /// expressions in the same order, so the same numbers); `need[j]` is set where lane `j`
    /// has a switch (or is elastic) and must take the solver's general step instead.
    #[inline(always)]
    fn step(&mut self, h: f64, i0: f64, i1: f64, need: &mut [bool; BLOCK]) {
        let di = (i1 - i0) / h;
        for j in 0..BLOCK {
            let (g0, g1) = (self.c[j] * i0, self.c[j] * di);
            let ge = g0 + g1 * h;
            let (f0, reg, pm) = (self.f[j], self.regime[j], self.p_max[j]);
            // Loading (P 9, P 27): exact exponential step, no switch when g - f < 0 at both
            // ends (it is monotone on the step).
            let d0 = g0 - f0;
            let f1 = f0 + d0 * self.zp1[j] + g1 * self.hzp2[j];
            let gap = d0 * self.p0[j] + g1 * self.hp1[j];
            let ok_load = (reg == LOADING)
                & (d0 < 0.0)
                & !near(f0, g0)
                & (gap < 0.0)
                & !near(f1, g0 + g1 * h);
            let f_load = f1.min(0.0);
            let pm_load = pm.max(-f_load / self.kappa[j]);
            // Locked, gamma = inf (docs/model.md §3): f_t = g while g stays in (virgin, 0).
            let virgin = -self.kappa[j] * pm;
            let ok_lock = (reg == LOCKED)
                & (g0 < 0.0)
                & (ge < 0.0)
                & (g0 > virgin)
                & (ge > virgin)
                & !near(g0, virgin)
                & !near(ge, virgin);
            // Separated: q = p - p_res = q0 + b s + qa s^2 stays below 0 on [0, h].
            let p_res = pm * self.keep[j];
            let q0 = self.p[j] - p_res;
            let (b, qa) = (-2.0 * i0, -di);
            let ok_sep =
                (reg == SEPARATED) & (q0 < 0.0) & (q0 + b.max(0.0) * h + qa.max(0.0) * h * h < 0.0);
            let p_sep = q0 + b * h + qa * h * h + p_res;
            self.f[j] = if ok_load {
                f_load
            } else if ok_lock {
                ge
            } else if ok_sep {
                0.0
            } else {
                f0
            };
            self.p_max[j] = if ok_load { pm_load } else { pm };
            self.p[j] = if ok_sep { p_sep } else { self.p[j] };
            need[j] = !(ok_load | ok_lock | ok_sep);
        }
    }

    fn store(&self, j: usize, sv: &mut Stepper) {
        let c = &mut sv.solver.contact;
        c.f = self.f[j];
        c.p = self.p[j];
        c.p_max = self.p_max[j];
    }

    fn load(&mut self, j: usize, sv: &Stepper) {
        let c = &sv.solver.contact;
        self.f[j] = c.f;
        self.p[j] = c.p;
        self.p_max[j] = c.p_max;
        self.regime[j] = c.regime as u8 as f64;
    }
}

/// [`misfit_case`] for up to [`BLOCK`] cases at once, node by node.
#[inline(always)]
fn misfit_block(laws: &[Law], job: &MisfitJob, out: &mut [(f64, u32)]) {
    let n = job.incident.len();
    let ns = job.shifts.clamp(1, MAX_SHIFTS);
    let m = laws.len().min(BLOCK);
    let inc = job.incident;
    let (lo, hi) = job.compare;
    let h = job.h;
    let mut acc = [[0f64; MAX_SHIFTS]; BLOCK];
    let mut sv: [Stepper; BLOCK] = std::array::from_fn(|j| Stepper::new(laws[j.min(m - 1)], h));
    let mut lanes = Lanes::new(&sv);
    let mut need = [false; BLOCK];
    let mut fr = [0f64; BLOCK];
    for k in 0..n {
        if k == 0 {
            fr.fill(-inc[0]);
        } else {
            let (i0, i1) = (inc[k - 1], inc[k]);
            lanes.step(h, i0, i1, &mut need);
            if need.iter().any(|&x| x) {
                let tau0 = (k - 1) as f64 * h;
                for j in 0..m {
                    if need[j] {
                        lanes.store(j, &mut sv[j]);
                        sv[j].general(tau0, i0, i1);
                        lanes.load(j, &sv[j]);
                    }
                }
            }
            for j in 0..BLOCK {
                fr[j] = lanes.f[j] - i1;
            }
        }
        if k >= lo && k < hi {
            for s in 0..ns {
                let y = job.targets[s * n + k];
                for j in 0..BLOCK {
                    let r = fr[j] - y;
                    acc[j][s] += r * r;
                }
            }
        }
    }
    for j in 0..m {
        let mut best = (f64::INFINITY, 0u32);
        for (s, &a) in acc[j][..ns].iter().enumerate() {
            if a < best.0 {
                best = (a, s as u32);
            }
        }
        out[j] = best;
    }
}

/// `misfit_block` compiled for each instruction set (run-time choice, engine::lanes); no
/// fused multiply-add is introduced, so every path gives the same numbers.
macro_rules! block_for {
    ($name:ident, $($feature:literal),*) => {
        $(#[target_feature(enable = $feature)])*
        unsafe fn $name(laws: &[Law], job: &MisfitJob, out: &mut [(f64, u32)]) {
            misfit_block(laws, job, out)
        }
    };
}
block_for!(block_avx512, "avx512f", "avx512dq");
block_for!(block_avx2, "avx2");

fn misfit_block_on(isa: DetectedIsa, laws: &[Law], job: &MisfitJob, out: &mut [(f64, u32)]) {
    dispatch_isa!(isa,
        avx512: block_avx512(laws, job, out),
        avx2: block_avx2(laws, job, out),
        plain: misfit_block(laws, job, out),
    )
}

/// CPU twin of shaders/misfit.wgsl: every case of `job.grid`, in batch order (kappa fastest).
pub fn misfit(job: &MisfitJob) -> MisfitMap {
    misfit_on(DetectedIsa::best(), job)
}

/// As [`misfit`], on a given instruction set (one of `DetectedIsa::available()`), for tests.
pub fn misfit_on(isa: DetectedIsa, job: &MisfitJob) -> MisfitMap {
    let g = job.grid;
    let kappas = g.kappa.values();
    let mut misfit = vec![0f32; g.len()];
    let mut shift = vec![0u32; g.len()];
    misfit
        .par_chunks_mut(g.kappa.n.max(1))
        .zip(shift.par_chunks_mut(g.kappa.n.max(1)))
        .enumerate()
        .for_each(|(row, (m, s))| {
            let lambda = g.lambda.value(row);
            let mut best = [(0f64, 0u32); BLOCK];
            for (j0, ks) in kappas.chunks(BLOCK).enumerate() {
                let laws: Vec<Law> = ks
                    .iter()
                    .map(|&kappa| Law {
                        kappa,
                        lambda,
                        gamma: job.gamma,
                    })
                    .collect();
                misfit_block_on(isa, &laws, job, &mut best);
                for (j, b) in best[..ks.len()].iter().enumerate() {
                    m[j0 * BLOCK + j] = b.0 as f32;
                    s[j0 * BLOCK + j] = b.1;
                }
            }
        });
    MisfitMap { misfit, shift }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{reflected_wave, Incident};
    use crate::sample::Axis;

    /// A noisy wave: compression, tension (separation), recompression, noise everywhere
    /// (every regime and many switches), on a uniform grid.
    fn wave(n: usize, h: f64) -> Vec<f64> {
        let mut x: u64 = 12345;
        (0..n)
            .map(|k| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = k as f64 * h;
                let s = if t < 2.0 {
                    -(-t).exp() * t.min(0.2) * 5.0
                } else if t < 3.0 {
                    0.3
                } else if t < 5.0 {
                    -0.5
                } else {
                    0.0
                };
                s + 0.04 * u
            })
            .collect()
    }

    #[test]
    fn stepper_is_the_solver() {
        // The fast path only takes steps without a switch, with the solver's own formulas:
        // the reflected wave must equal model::reflected_wave to rounding, in every regime.
        let h = 0.01;
        let f = wave(800, h);
        let inc = Incident {
            t: (0..f.len()).map(|k| k as f64 * h).collect(),
            f: f.clone(),
        };
        for (kappa, lambda, gamma) in [
            (0.1, 0.0, f64::INFINITY),
            (1.0, 0.3, f64::INFINITY),
            (10.0, 0.5, f64::INFINITY),
            (1e3, 0.2, f64::INFINITY),
            (2.0, 0.4, 3.0),
            (0.5, 0.1, 1.0),
        ] {
            let law = Law {
                kappa,
                lambda,
                gamma,
            };
            let want = reflected_wave(&law, &inc);
            let mut got = vec![0.0; f.len()];
            reflected_uniform(law, h, &f, &mut got);
            let worst = want
                .iter()
                .zip(&got)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-12, "{law:?}: {worst}");
        }
    }

    #[test]
    fn lanes_are_the_single_case_kernel_bit_for_bit() {
        // Every instruction set's block kernel against misfit_case, one case at a time, on a
        // noisy wave that switches regime often, with gamma = inf and finite (elastic lanes),
        // a grid whose rows are not a multiple of the block and several shifts.
        let h = 0.02;
        let f = wave(400, h);
        let n = f.len();
        let mut targets = vec![0.0; 3 * n];
        for (k, t) in targets.iter_mut().enumerate() {
            *t = 0.3 * ((k % n) as f64 * h * (1 + k / n) as f64).sin() - 0.2;
        }
        for gamma in [f64::INFINITY, 2.5] {
            let job = MisfitJob {
                grid: Grid {
                    kappa: Axis::new(0.05, 500.0, 37, true),
                    lambda: Axis::new(0.0, 1.2, 5, false),
                },
                gamma,
                h,
                incident: &f,
                targets: &targets,
                shifts: 3,
                compare: (5, n - 5),
            };
            for isa in DetectedIsa::available() {
                let m = misfit_on(isa, &job);
                for i in 0..job.grid.len() {
                    let c = crate::engine::Cases::Grid(job.grid).case(i);
                    let law = Law {
                        kappa: c.kappa,
                        lambda: c.lambda,
                        gamma,
                    };
                    let (v, s) = misfit_case(law, &job);
                    assert_eq!(m.misfit[i], v as f32, "{isa:?} {law:?}");
                    assert_eq!(m.shift[i], s, "{isa:?} {law:?}");
                }
            }
        }
    }

    #[test]
    fn kernel_is_zero_at_the_generating_case_and_picks_the_shift() {
        // Targets made by the model itself at (kappa, lambda) = grid point (3, 2): the misfit
        // there is exactly zero for the matching shift (index 1) and positive elsewhere.
        let h = 0.02;
        let f = wave(300, h);
        let n = f.len();
        let grid = Grid {
            kappa: Axis::new(0.5, 2.0, 5, true),
            lambda: Axis::new(0.0, 0.6, 4, false),
        };
        let law = Law {
            kappa: grid.kappa.value(3),
            lambda: grid.lambda.value(2),
            gamma: f64::INFINITY,
        };
        let mut fr = vec![0.0; n];
        reflected_uniform(law, h, &f, &mut fr);
        let mut targets = vec![0.0; 3 * n];
        for k in 0..n {
            targets[k] = fr[k] + 0.1;
            targets[n + k] = fr[k];
            targets[2 * n + k] = -fr[k];
        }
        let job = MisfitJob {
            grid,
            gamma: f64::INFINITY,
            h,
            incident: &f,
            targets: &targets,
            shifts: 3,
            compare: (0, n),
        };
        let m = misfit(&job);
        let i = 2 * grid.kappa.n + 3;
        assert_eq!(m.misfit[i], 0.0);
        assert_eq!(m.shift[i], 1);
        for (j, &v) in m.misfit.iter().enumerate() {
            if j != i {
                assert!(v > 0.0, "case {j}");
            }
        }
        // Misfit of the offset target alone: n * 0.1^2 over the compared range.
        let only = MisfitJob {
            targets: &targets[..n],
            shifts: 1,
            compare: (10, 110),
            ..job
        };
        let (v, _) = misfit_case(law, &only);
        assert!((v - 100.0 * 0.01).abs() < 1e-12);
    }

    #[test]
    fn the_misfit_scales_with_the_square_of_the_amplitude() {
        // The interface law is linear in force and penetration on each branch, and every
        // regime switch is a sign or a ratio: the model's wave for the incident wave s f_i is
        // s f_r, so every misfit scales as s^2 and the least case and shift do not move.
        // Huge (2^57: sums near 1e37) and tiny (2^-40) records, against the unit record.
        let h = 0.05;
        let f = wave(120, h);
        let n = f.len();
        let grid = Grid {
            kappa: Axis::new(0.2, 20.0, 12, true),
            lambda: Axis::new(0.0, 0.8, 6, false),
        };
        for gamma in [f64::INFINITY, 2.0] {
            let law = Law {
                kappa: 1.7,
                lambda: 0.3,
                gamma,
            };
            let mut fr = vec![0.0; n];
            reflected_uniform(law, h, &f, &mut fr);
            let mut targets = vec![0.0; 2 * n];
            for k in 0..n {
                targets[k] = 0.9 * fr[k];
                targets[n + k] = fr[(k + 1).min(n - 1)];
            }
            let base = MisfitJob {
                grid,
                gamma,
                h,
                incident: &f,
                targets: &targets,
                shifts: 2,
                compare: (2, n - 2),
            };
            let m1 = misfit(&base);
            let argmin = |m: &[f32]| (0..m.len()).min_by(|&a, &b| m[a].total_cmp(&m[b]));
            for e in [57, -40] {
                let s = 2f64.powi(e);
                let fs: Vec<f64> = f.iter().map(|v| v * s).collect();
                let ts: Vec<f64> = targets.iter().map(|v| v * s).collect();
                let ms = misfit(&MisfitJob {
                    incident: &fs,
                    targets: &ts,
                    ..base
                });
                assert_eq!(argmin(&ms.misfit), argmin(&m1.misfit), "2^{e}");
                for i in 0..m1.misfit.len() {
                    let (a, b) = (ms.misfit[i] as f64 / (s * s), m1.misfit[i] as f64);
                    assert!(a.is_finite() && a > 0.0, "2^{e} case {i}: {a}");
                    assert!((a - b).abs() <= 1e-6 * b, "2^{e} case {i}: {a} vs {b}");
                    assert_eq!(ms.shift[i], m1.shift[i], "2^{e} case {i}");
                }
            }
        }
    }
}

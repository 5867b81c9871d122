//! Beyond the first pass (docs/model.md §8): the rigid hammer, the bit as a delay line of round
//! trip `tau_b`, and the bit-rock interface with its memory, stepped together.
//!
//! Time is counted at the interface: the hammer's down-going wave `f_d` reaches the
//! interface `tau_b/2` after it leaves the top, and the reflected wave `f_r` reaches the top
//! `tau_b/2` after it leaves the interface, so with the top's clock shifted by `tau_b/2` the
//! down-going wave arrives at once and the up-going one after the whole round trip:
//! `f_i(tau) = f_d(tau)`, `f_u(tau) = f_r(tau - tau_b)`. One ring buffer of `D + 1` samples of
//! `f_r` (`D` steps per round trip, `h = tau_b/D`) is the bit.
//!
//! At the top (dimensionless hammer mass 1), in contact: `v_h = f_u - f_d`, force
//! `f = f_d + f_u = 2 f_u - v_h`, `dv_h/dtau = f`, hence `df/dtau = 2 f_u' - f`: for a linear
//! `f_u` on a step, `f(s) = f0 + (2 f_u' - f0)(1 - e^-s)` exactly, and separation (`f` turning
//! tensile) at `s* = -log1p(f0/(2 f_u' - f0))`, inside the step. Separated: the top end is free
//! (`f_d = -f_u`, top velocity `2 f_u`), the hammer coasts, and the gap
//! `g(s) = g0 + (2 f_u0 - v_h) s + f_u' s^2` closes at the root of a quadratic: contact again,
//! the force jumping to `2 f_u - v_h < 0`.
//! The first pass, before anything has come back, is `f_i = -e^-tau`: the paper's model.
//!
//! The waves in the bit are kept step by step: linear between the nodes, plus the jumps
//! inside a step at their exact times. Jumps arise where the hammer comes back onto the bit
//! (the down-going force jumps from `-f_u` to `f_u - v_h`) and travel on: the interface passes
//! a jump of `f_i` on to `f_r`, the hammer one of `f_u` to `f_d`. Each is a node of the wave
//! (its time, the value on either side), so a wave is piecewise linear with nodes where
//! it jumps and second-order accurate in the step between them (kinks, such as separation,
//! cost only O(h^2)). Rigid unloading (gamma = inf) re-contacting inside an interface step
//! also makes f_t jump there: the solver reports it (`Solver::step_noting`) and it becomes a
//! node of f_r too.
//!
//! Energy (units of the impact energy `m_h V0^2/2`): the interface is exact for the linear
//! incident pieces it is given ([`super::transient`]) and the hammer is exact for the linear
//! up-going pieces, but the waves they emit are stored as node values, linear in between, so
//! the energy of the wave a boundary emits and that of its stored pieces differ, by O(h^2).
//! That difference is summed exactly, step by step (`defect`), so that
//! `eta_total + rebound + residual + defect = 1` holds to rounding with every term computed
//! on its own: the interface's work from its time integrals and memory, the hammer's kinetic
//! energy from its velocity, the bit's energy from the pieces still in flight.

use std::collections::VecDeque;

use super::interface::Law;
use super::transient::{phis, Solver};

/// Default step: `tau_b/D <= 2e-3` T*, at least 64 steps per round trip.
pub const DEFAULT_STEP: f64 = 2e-3;
/// Most steps per round trip (the bit's ring buffer).
pub const MAX_STEPS_PER_TRIP: usize = 1 << 20;
/// Most passes when running until the bit is empty.
pub const MAX_PASSES: usize = 10_000;

/// When to stop.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Stop {
    /// After this many round trips.
    Passes(usize),
    /// At the end of the first pass after which the energy in the bit and the interface is
    /// below this fraction of the impact energy with the hammer off the bit.
    Residual(f64),
}

/// The hammer at the top of the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hammer {
    /// Velocity (towards the rock, units of V0).
    v: f64,
    /// Gap between the hammer and the bit's top end (>= 0), units of U*.
    gap: f64,
    contact: bool,
    /// Separations and re-contacts so far.
    separations: usize,
    recontacts: usize,
}

/// Result of a multi-pass run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reflections {
    /// Energy delivered to the rock (fragmentation + radiation) in each round trip.
    pub passes: Vec<f64>,
    /// Their sum.
    pub eta_total: f64,
    /// Hammer kinetic energy at the end.
    pub rebound: f64,
    /// Hammer velocity at the end (negative: moving away from the bit).
    pub hammer_velocity: f64,
    /// Whether the hammer is on the bit at the end.
    pub hammer_contact: bool,
    /// How often the hammer left the bit and came back.
    pub separations: usize,
    pub recontacts: usize,
    /// Energy still in the bit (waves in flight) and stored in the interface.
    pub residual: f64,
    /// Sampling defect of the waves in the bit (module doc), O(h^2).
    pub defect: f64,
    /// Radiated and dissipated parts of `eta_total`.
    pub eta_rad: f64,
    pub eta_frag: f64,
    /// Peak `|f_t|` over all passes, and when.
    pub ft_max: f64,
    pub tau_p: f64,
    /// Steps per round trip and in all.
    pub steps_per_trip: usize,
    pub steps: usize,
}

/// Steps per round trip for `tau_b`: `fixed`, or the default step.
pub fn steps_per_trip(tau_b: f64, fixed: Option<usize>) -> usize {
    let d = fixed.unwrap_or_else(|| (tau_b / DEFAULT_STEP).ceil().max(64.0) as usize);
    d.clamp(1, MAX_STEPS_PER_TRIP)
}

/// `h (a^2 + a b + b^2)/3`: energy of a linear wave over a step.
#[inline]
fn lin2(h: f64, a: f64, b: f64) -> f64 {
    h * (a * a + a * b + b * b) / 3.0
}

/// A jump of a wave in the bit inside step `step`, at `s` into the step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Jump {
    step: usize,
    s: f64,
    left: f64,
    right: f64,
}

/// The bit: the up-going wave `f_r` of the last round trip, step by step (module doc).
/// Reuse one across cases to avoid allocation.
#[derive(Debug, Clone, Default)]
pub struct BitRing {
    /// Slot `j % d`: step `j`'s value just after its start and just before its end.
    ends: Vec<f64>,
    /// The jumps inside steps, oldest first (emitted and absorbed in time order).
    jumps: VecDeque<Jump>,
}

impl BitRing {
    pub fn new() -> Self {
        BitRing::default()
    }
}

/// Most pieces of one step of a wave; a jump beyond them is smeared over its piece (the
/// energy defect accounts for it), which never happens with a handful of jumps per trip.
const MAX_PIECES: usize = 8;

/// One step of a wave: linear pieces between jumps. Piece `i` runs over `[s[i], s[i+1]]`
/// (`s[0] = 0`, `s[n] = h`) from `a[i]` (right limit) to `b[i]` (left limit).
#[derive(Debug, Clone, Copy)]
struct Pieces {
    n: usize,
    s: [f64; MAX_PIECES + 1],
    a: [f64; MAX_PIECES],
    b: [f64; MAX_PIECES],
}

impl Pieces {
    /// A wave starting at `a` (its end still to be set with `end`).
    fn start(a: f64) -> Self {
        let mut p = Pieces {
            n: 1,
            s: [0.0; MAX_PIECES + 1],
            a: [0.0; MAX_PIECES],
            b: [0.0; MAX_PIECES],
        };
        p.a[0] = a;
        p
    }

    /// A jump from `left` to `right` at `s` (inside the step).
    fn jump(&mut self, s: f64, left: f64, right: f64) {
        if self.n == MAX_PIECES || s <= self.s[self.n - 1] {
            return;
        }
        self.b[self.n - 1] = left;
        self.s[self.n] = s;
        self.a[self.n] = right;
        self.n += 1;
    }

    /// Ends the step at `h` with the left limit `b`.
    fn end(&mut self, h: f64, b: f64) {
        self.s[self.n] = h;
        self.b[self.n - 1] = b;
    }

    /// `int f^2` over the step, exact for the pieces.
    fn energy(&self) -> f64 {
        (0..self.n)
            .map(|i| lin2(self.s[i + 1] - self.s[i], self.a[i], self.b[i]))
            .sum()
    }
}

/// Runs the hammer, bit and interface for `tau_b` with `d` steps per round trip. `ring` is
/// the caller's scratch (reuse it across cases to avoid allocation).
pub fn reflections(law: &Law, tau_b: f64, d: usize, stop: Stop, ring: &mut BitRing) -> Reflections {
    let h = tau_b / d as f64;
    ring.ends.clear();
    ring.ends.resize(2 * d, 0.0);
    ring.jumps.clear();
    let mut bri = Solver::new();
    let mut hammer = Hammer {
        v: 1.0,
        gap: 0.0,
        contact: true,
        separations: 0,
        recontacts: 0,
    };
    let mut defect = 0.0;
    let mut passes = Vec::new();
    let (mut rad_prev, mut frag_prev) = (0.0, 0.0);
    let max_passes = match stop {
        Stop::Passes(n) => n.max(1),
        Stop::Residual(_) => MAX_PASSES,
    };
    let mut k = 0usize;
    let e_phi = phis(h); // the hammer's rate is 1: full steps share these
    for _ in 0..max_passes {
        for _ in 0..d {
            // The up-going wave at the top over [k, k+1]: step k - d of f_r (nothing before
            // the front, which arrives at node d), with its jumps.
            let slot = k % d;
            let mut up = if k >= d {
                Pieces::start(ring.ends[2 * slot])
            } else {
                Pieces::start(0.0)
            };
            while let Some(j) = ring.jumps.front().copied() {
                if k < d || j.step != k - d {
                    break;
                }
                ring.jumps.pop_front();
                up.jump(j.s, j.left, j.right);
            }
            up.end(h, if k >= d { ring.ends[2 * slot + 1] } else { 0.0 });
            // The hammer: the down-going wave with its jumps (module doc).
            let (down, emitted) = hammer_wave(&mut hammer, h, &up, &e_phi);
            defect += emitted - down.energy();
            // The interface, piece by piece of f_i = f_d: f_r with the same jumps.
            let refl0 = bri.tally.reflected();
            let mut fr = Pieces::start(0.0);
            let mut first = true;
            for i in 0..down.n {
                let (s0, s1) = (down.s[i], down.s[i + 1]);
                let (a, b) = (down.a[i], down.b[i]);
                let len = s1 - s0;
                if len <= 0.0 || len.is_nan() {
                    continue;
                }
                law.resolve(&mut bri.contact, a, (b - a) / len);
                let r0 = bri.contact.f - a;
                // Jumps of f_t inside the piece (rigid unloading meeting the rock again).
                let mut inner = [(0.0, 0.0, 0.0); MAX_PIECES];
                let mut n_inner = 0;
                let ft1 = bri.step_noting(law, k as f64 * h + s0, len, a, b, |s, l, r| {
                    if n_inner < MAX_PIECES {
                        inner[n_inner] = (s, l, r);
                        n_inner += 1;
                    }
                });
                if first {
                    fr.a[0] = r0;
                    first = false;
                } else {
                    let left = fr.b[fr.n - 1];
                    fr.jump(s0, left, r0);
                }
                // f_r = f_t - f_i on either side of each inner jump: nodes of the wave.
                for &(s, l, r) in &inner[..n_inner] {
                    let fi = a + (b - a) * (s / len);
                    fr.jump(s0 + s, l - fi, r - fi);
                }
                fr.b[fr.n - 1] = ft1 - b;
            }
            let last = fr.b[fr.n - 1];
            fr.end(h, last);
            defect += (bri.tally.reflected() - refl0) - fr.energy();
            ring.ends[2 * slot] = fr.a[0];
            ring.ends[2 * slot + 1] = fr.b[fr.n - 1];
            for i in 1..fr.n {
                ring.jumps.push_back(Jump {
                    step: k,
                    s: fr.s[i],
                    left: fr.b[i - 1],
                    right: fr.a[i],
                });
            }
            k += 1;
        }
        let rad = bri.tally.radiated(law);
        let frag = law.dissipated(bri.contact.p_max);
        passes.push(2.0 * ((rad - rad_prev) + (frag - frag_prev)));
        (rad_prev, frag_prev) = (rad, frag);
        if let Stop::Residual(tol) = stop {
            let left = 2.0 * (bit_energy(ring, k, d, h) + law.stored(bri.contact.f));
            if left < tol && !hammer.contact {
                break;
            }
        }
    }
    let rad = bri.tally.radiated(law);
    let frag = law.dissipated(bri.contact.p_max);
    Reflections {
        eta_total: passes.iter().sum(),
        passes,
        rebound: hammer.v * hammer.v,
        hammer_velocity: hammer.v,
        hammer_contact: hammer.contact,
        separations: hammer.separations,
        recontacts: hammer.recontacts,
        residual: 2.0 * (bit_energy(ring, k, d, h) + law.stored(bri.contact.f)),
        defect: 2.0 * defect,
        eta_rad: 2.0 * rad,
        eta_frag: 2.0 * frag,
        ft_max: bri.tally.ft_max,
        tau_p: bri.tally.tau_max,
        steps_per_trip: d,
        steps: k,
    }
}

/// Energy of the up-going steps not yet absorbed at the top, `k - d .. k`, with their jumps.
fn bit_energy(ring: &BitRing, k: usize, d: usize, h: f64) -> f64 {
    let mut e = 0.0;
    let mut jumps = ring.jumps.iter().peekable();
    for j in k.saturating_sub(d)..k {
        let slot = j % d;
        let mut p = Pieces::start(ring.ends[2 * slot]);
        while let Some(x) = jumps.next_if(|x| x.step <= j) {
            if x.step == j {
                p.jump(x.s, x.left, x.right);
            }
        }
        p.end(h, ring.ends[2 * slot + 1]);
        e += p.energy();
    }
    e
}

/// The down-going wave the hammer emits over a step, given the up-going pieces `up`: right
/// limit `u - v_h` in contact, `-u` separated (or separating at once, `2u - v_h > 0`).
fn down_of(hm: &Hammer, u: f64) -> f64 {
    if hm.contact && 2.0 * u - hm.v <= 0.0 {
        u - hm.v
    } else {
        -u
    }
}

/// The hammer over one step of the up-going wave `up`: the down-going wave, with a jump where
/// `up` jumps and where the hammer comes back onto the bit, and the exact energy it carried
/// into the bit, `int f_d^2`. `full` holds the phi functions of `z = h`.
fn hammer_wave(hm: &mut Hammer, h: f64, up: &Pieces, full: &[f64; 5]) -> (Pieces, f64) {
    let mut down = Pieces::start(down_of(hm, up.a[0]));
    let mut emitted = 0.0;
    let mut left = down.a[0];
    for i in 0..up.n {
        let (s0, s1) = (up.s[i], up.s[i + 1]);
        if i > 0 {
            down.jump(s0, left, down_of(hm, up.a[i]));
        }
        if s1 > s0 {
            emitted += hammer_step(hm, s0, s1 - s0, h, up.a[i], up.b[i], full, &mut down);
        }
        left = if hm.contact { up.b[i] - hm.v } else { -up.b[i] };
    }
    down.end(h, left);
    (down, emitted)
}

/// Advances the hammer over `[off, off + h]` of a step of length `step` with the up-going
/// wave linear from `u0` to `u1`; re-contacts go into `down` as jumps. Returns the exact
/// energy the down-going wave carried into the bit over it, `int f_d^2` (module doc).
#[allow(clippy::too_many_arguments)]
fn hammer_step(
    hm: &mut Hammer,
    off: f64,
    h: f64,
    step: f64,
    u0: f64,
    u1: f64,
    full: &[f64; 5],
    down: &mut Pieces,
) -> f64 {
    let du = (u1 - u0) / h;
    let mut s = 0.0;
    let mut emitted = 0.0;
    for sub in 0..super::transient::MAX_SUBSTEPS {
        let rem = h - s;
        if rem <= 0.0 {
            break;
        }
        let last = sub + 1 == super::transient::MAX_SUBSTEPS;
        let u = u0 + du * s;
        if hm.contact {
            let f0 = 2.0 * u - hm.v;
            if f0 > 0.0 {
                hm.contact = false;
                hm.separations += 1;
                continue;
            }
            // f(s) = f0 + (2u' - f0)(1 - e^-s); separation where it reaches 0 (2u' > f0).
            let drive = 2.0 * du - f0;
            let mut len = rem;
            let mut sep = false;
            if !last && drive > 0.0 && f0 <= 0.0 {
                let sp = -(f0 / drive).ln_1p();
                if sp < rem {
                    len = sp.max(0.0);
                    sep = true;
                }
            }
            let p = if len == step { *full } else { phis(len) };
            let f1 = if sep { 0.0 } else { f0 + drive * len * p[1] };
            let u_end = u0 + du * (s + len);
            let v1 = 2.0 * u_end - f1;
            // d(v^2/2)/ds = v f = u^2 - f_d^2, so int f_d^2 = int u^2 - [v^2/2].
            emitted += lin2(len, u, u_end) - 0.5 * (v1 * v1 - hm.v * hm.v);
            hm.v = v1;
            if sep {
                hm.contact = false;
                hm.separations += 1;
            }
            s += len;
        } else {
            // Free top end: f_d = -f_u, gap' = 2 f_u - v_h; closes where the gap returns to 0.
            let b = 2.0 * u - hm.v;
            let mut len = rem;
            let mut touch = false;
            if !last {
                // Roots of -(g0 + b s + u' s^2) rising from -g0 <= 0.
                if let Some(r) = super::transient::first_rise_root(-hm.gap, -b, -du, rem) {
                    len = r;
                    touch = true;
                }
            }
            let u_end = u0 + du * (s + len);
            hm.gap = if touch {
                0.0
            } else {
                (hm.gap + b * len + du * len * len).max(0.0)
            };
            emitted += lin2(len, u, u_end);
            if touch && 2.0 * u_end - hm.v <= 0.0 {
                hm.contact = true;
                hm.recontacts += 1;
                // The down-going force jumps from -f_u to f_u - v_h: a node of the wave.
                if off + s + len < step {
                    down.jump(off + s + len, -u_end, u_end - hm.v);
                }
            }
            s += len;
        }
    }
    emitted
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pulse::{Pulse, Steps};
    use crate::model::transient::transient;

    const INF: f64 = f64::INFINITY;

    fn law(kappa: f64, lambda: f64, gamma: f64) -> Law {
        Law {
            kappa,
            lambda,
            gamma,
        }
    }

    #[test]
    fn energy_balances_across_passes() {
        // eta_total (interface: time integrals + memory) + rebound (hammer velocity) +
        // residual (ring samples + stored) + defect (summed sampling difference) = 1.
        let mut ring = BitRing::new();
        for (kappa, lambda, gamma) in [
            (1.0, 0.0, INF),
            (0.2, 0.3, INF),
            (5.0, 0.1, 3.0),
            (50.0, 0.05, 1.2),
            (1e4, 0.5, INF),
        ] {
            for tau_b in [0.5, 3.0, 12.0] {
                let r = reflections(
                    &law(kappa, lambda, gamma),
                    tau_b,
                    steps_per_trip(tau_b, None),
                    Stop::Passes(6),
                    &mut ring,
                );
                let sum = r.eta_total + r.rebound + r.residual + r.defect;
                assert!(
                    (sum - 1.0).abs() < 1e-9,
                    "kappa {kappa} lambda {lambda} gamma {gamma} tau_b {tau_b}: {r:?}"
                );
                assert!(r.passes.len() == 6 && r.passes.iter().all(|&e| e >= -1e-12));
                assert!((r.eta_rad + r.eta_frag - r.eta_total).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_efficiency_converges_at_second_order_across_passes() {
        // Every piece of the stepping is exact or second order in h (module doc: the jumps
        // of the waves are nodes, kinks cost h^2), so eta_total(h) = E + C h^2 + O(h^3).
        // The reference removes the h^2 term from two fine runs (Richardson):
        // E ~ (4 eta(h_f) - eta(2 h_f))/3 with h_f 32x finer than the finest run tested, whose
        // own error, O(h_f^3), is negligible beside C h^2. Halving h must then shrink the
        // error at least 3.5x (4x asymptotically). In each case the hammer separates and
        // comes back onto the bit, and the jump at re-contact reaches the rock within the
        // passes: smeared over a step (no node), these errors shrink only 0.2x to 2.5x per
        // halving, at 10 to 100 times the size. With rigid unloading (gamma = inf) on a short
        // bit the interface meets the rock again inside a step and f_t jumps there too: without
        // that node the second case shrinks only 2.6x per halving.
        let mut ring = BitRing::new();
        for (l, tau_b) in [
            (law(2.0, 0.2, f64::INFINITY), 2.5),
            (law(5.0, 0.3, f64::INFINITY), 1.0),
            (law(2.0, 0.2, 3.0), 2.5),
            (law(5.0, 0.5, 1.5), 4.0),
            (law(20.0, 0.05, 1.2), 2.5),
            (law(0.5, 0.3, 1.0), 1.0),
            (law(1.0, 0.1, 2.0), 2.5),
        ] {
            let run =
                |d: usize, ring: &mut BitRing| reflections(&l, tau_b, d, Stop::Passes(10), ring);
            let reference =
                (4.0 * run(12_800, &mut ring).eta_total - run(6_400, &mut ring).eta_total) / 3.0;
            let runs: Vec<Reflections> =
                [100, 200, 400].iter().map(|&d| run(d, &mut ring)).collect();
            assert!(
                runs.iter().all(|r| r.recontacts >= 1 && r.separations >= 1),
                "{l:?}: separation and re-contact exercised"
            );
            let errs: Vec<f64> = runs
                .iter()
                .map(|r| (r.eta_total - reference).abs())
                .collect();
            for w in errs.windows(2) {
                assert!(w[0] / w[1] >= 3.5, "{l:?} tau_b {tau_b}: errors {errs:?}");
            }
            for r in &runs {
                let sum = r.eta_total + r.rebound + r.residual + r.defect;
                assert!((sum - 1.0).abs() < 1e-9, "{l:?}: {r:?}");
            }
        }
    }

    #[test]
    fn the_sampling_defect_is_second_order() {
        // The defect (energy emitted less energy of the stored pieces) of each step is
        // O(h^3) for piecewise-linear storage with the jumps as nodes, O(h^2) per jump
        // without: summed over the steps, second order.
        let mut ring = BitRing::new();
        for l in [law(2.0, 0.2, 3.0), law(5.0, 0.5, 1.5), law(0.5, 0.3, 1.0)] {
            let runs: Vec<Reflections> = [100, 200, 400, 800]
                .iter()
                .map(|&d| reflections(&l, 4.0, d, Stop::Passes(4), &mut ring))
                .collect();
            assert!(runs.iter().all(|r| r.recontacts >= 1), "{l:?}");
            for w in runs.windows(2) {
                let q = w[0].defect.abs() / w[1].defect.abs();
                assert!(q >= 3.5, "{l:?}: defect ratio {q}");
            }
        }
    }

    #[test]
    fn first_pass_of_a_long_bit_is_the_single_pass_model() {
        // Until the reflected wave returns (tau < tau_b) the hammer sees nothing and emits
        // -e^-tau: pass 1 is the paper's model truncated at tau_b, whose remainder for a long
        // bit is below e^-tau_b of the energy. Same steps on both sides: h = tau_b/D.
        let mut ring = BitRing::new();
        let tau_b = 30.0;
        let d = 15_000;
        for (kappa, lambda) in [(1.0, 0.0), (0.3, 0.5), (10.0, 0.2)] {
            let l = law(kappa, lambda, INF);
            let r = reflections(&l, tau_b, d, Stop::Passes(1), &mut ring);
            let single = transient(&l, &Pulse::Exp.incident(Steps::Fixed(20_000)), None);
            let cf = crate::model::closed_form(kappa, lambda);
            assert!(
                (r.passes[0] - cf.eta).abs() < 1e-6,
                "{} {}",
                r.passes[0],
                cf.eta
            );
            assert!((single.eta - cf.eta).abs() < 1e-6);
        }
    }

    #[test]
    fn the_hammer_separates_and_comes_back() {
        // A stiff, rigid rock (lambda = 0, kappa large) reflects the wave almost unchanged
        // in sign: f_r = f_t - f_i ~ -f_i (a fixed end doubles the force). Back at the top it
        // pushes the hammer away: the top force 2 f_u - v_h turns tensile and the hammer
        // separates with an upward velocity: a rebound. With lambda = 0 and gamma = 1 nothing is
        // lost at the interface, so all energy ends as rebound and bit residual.
        let mut ring = BitRing::new();
        let l = law(1e3, 0.0, 1.0);
        let r = reflections(&l, 2.0, 1000, Stop::Passes(3), &mut ring);
        assert!(r.eta_total.abs() < 1e-12, "{r:?}");
        assert!(r.hammer_velocity < 0.0 && !r.hammer_contact, "{r:?}");
        assert!((r.rebound + r.residual + r.defect - 1.0).abs() < 1e-9);
        // A soft, radiating rock keeps the hammer in contact longer; across many passes
        // it takes almost everything and the run stops when the bit is empty.
        let l = law(0.5, 1.0, INF);
        let r = reflections(&l, 2.0, 200, Stop::Residual(1e-6), &mut ring);
        assert!(r.residual < 1e-6 && r.passes.len() > 1, "{r:?}");
        assert!((r.eta_total + r.rebound + r.residual + r.defect - 1.0).abs() < 1e-9);
    }
}

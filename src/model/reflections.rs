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
//! also makes f_t jump there, and every other switch of the interface's regime makes its
//! slope jump: the solver reports each (`Solver::step_noting`) and it becomes a node of f_r
//! too. (A kink left inside a chord costs O(h^2) as well, but with a factor that depends on
//! where in its step the switch falls, which changes with the step: the levels of the step
//! ladder then do not converge smoothly, docs/model.md §8.)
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

use super::interface::{Contact, Law, Regime};
use super::transient::{out_of_reach, phis, Solver};

mod bar;

/// What strikes the top of the bit (docs/model.md §8), its mass the unit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Top {
    /// The rigid hammer (the paper's), whose wave on a long bit is `exp`.
    Rigid,
    /// An elastic hammer: a uniform bar of impedance `z = Z_h/Z` times the bit's, round trip
    /// `2/z` T*, whose wave on a long bit is `stepped:z` (docs/model.md §2).
    Bar { z: f64 },
}

impl Top {
    /// The hammer that makes `pulse`, at the top of a bit of finite length: `exp` the rigid
    /// one, `stepped:z` the elastic bar of impedance ratio `z`; for the other profiles no
    /// hammer is known.
    pub fn of_pulse(pulse: &super::Pulse) -> Option<Top> {
        match *pulse {
            super::Pulse::Exp => Some(Top::Rigid),
            super::Pulse::Stepped { ratio } => Some(Top::Bar { z: ratio }),
            _ => None,
        }
    }
}

/// The top boundary while it runs.
enum TopState {
    Mass(Hammer),
    Bar(bar::Bar),
}

/// Default step: `tau_b/D <= DEFAULT_STEP` T*, at least [`MIN_STEPS_PER_TRIP`] steps per
/// round trip.
pub const DEFAULT_STEP: f64 = 2e-3;
/// Fewest steps per round trip with the default step.
pub const MIN_STEPS_PER_TRIP: usize = 64;
/// Most steps per round trip (the bit's ring buffer).
pub const MAX_STEPS_PER_TRIP: usize = 1 << 20;
/// Most passes stepped in one run (`--passes` is bounded by it too).
pub const MAX_PASSES: usize = 10_000;
/// Most passes in one run until settled, the round trips of a free flight taken at once
/// ([`skip_free_flight`]) included: the bound of the passes' list (8 MB). A bit that leaves
/// the rock and drifts back at almost no speed can take 10^5 round trips to settle.
pub const MAX_ALL_PASSES: usize = 1_000_000;
/// Most steps in one run, all passes together: the cost bound (about half a second on one
/// core of the reference machine, at some 100 ns a step). The round trips of a free flight
/// taken at once ([`skip_free_flight`]) cost nothing and do not count.
/// A run that has not settled by then stops with [`StopReason::Cap`].
pub const MAX_STEPS: usize = 1 << 22;
/// Largest sampling defect (fraction of the impact energy) a run until settled may
/// accumulate: beyond it the run stops with [`StopReason::Defect`], its step too coarse for
/// the case (a slow, nearly periodic state of bit and interface can pump O(h^2) per pass
/// into the waves; a stiff interface, kappa (1+lambda) h >> 1, costs O(h) per pulse front).
pub const DEFECT_MAX: f64 = 1e-3;
/// Round trips longer than this are run as this one (docs/model.md §8): the passes of such a
/// bit are isolated events separated by silence, and the silence changes nothing.
pub const TAU_B_LONG: f64 = 100.0;
/// Round trips shorter than this, run until settled, take the short-bit limit
/// ([`short_bit_limit`], docs/model.md §8): the bit is a mass-less link.
pub const TAU_B_SHORT: f64 = 1e-3;
/// The same with finite gamma, whose elastic interface reflects the bit's fast waves without
/// loss: below this round trip a light bit chatters between hammer and interface (the
/// separations grow about as tau_b^-3), the waves it rings with have more jumps than a step
/// holds, and a time-stepped run no longer converges in its steps (docs/model.md §8).
pub const TAU_B_SHORT_ELASTIC: f64 = 0.05;

/// The round trip below which a run until settled returns [`short_bit_limit`].
pub fn short_bit_threshold(gamma: f64) -> f64 {
    if gamma.is_finite() {
        TAU_B_SHORT_ELASTIC
    } else {
        TAU_B_SHORT
    }
}

/// When to stop.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Stop {
    /// After this many round trips.
    Passes(usize),
    /// At the end of the first pass after which at most this fraction of the impact energy
    /// can still reach the rock (the stop rule, docs/model.md §8).
    Settled(f64),
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The number of passes asked for.
    Passes,
    /// The stop rule: no more than the tolerance can still reach the rock.
    Settled,
    /// The cost bound ([`MAX_STEPS`], [`MAX_PASSES`] or [`MAX_ALL_PASSES`]) was hit before the
    /// rule held.
    Cap,
    /// The sampling defect passed [`DEFECT_MAX`] before the rule held (runs until settled).
    Defect,
    /// The short-bit limit was evaluated instead of the passes ([`short_bit_threshold`]).
    ShortBitLimit,
}

impl StopReason {
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Passes => "passes",
            StopReason::Settled => "settled",
            StopReason::Cap => "cap",
            StopReason::Defect => "defect",
            StopReason::ShortBitLimit => "short_bit_limit",
        }
    }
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
    /// Hammer energy at the end: its kinetic energy; an elastic hammer's, the energy of its
    /// waves (its rigid motion included).
    pub rebound: f64,
    /// Hammer velocity at the end (negative: moving away from the bit); an elastic hammer's
    /// mean velocity (its momentum).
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
    /// The steps the solver computed: `steps` less the round trips of free flight taken at
    /// once ([`skip_free_flight`]); the cost bound counts these.
    #[serde(skip)]
    pub stepped: usize,
    /// Why the run stopped.
    pub stop: StopReason,
    /// The round trip the passes were run with: `tau_b`, or [`TAU_B_LONG`] for a longer bit.
    pub tau_b_run: f64,
}

/// The round trip a run uses for `tau_b`: `tau_b` itself up to [`TAU_B_LONG`].
pub fn run_round_trip(tau_b: f64) -> f64 {
    tau_b.min(TAU_B_LONG)
}

/// Steps per round trip for `tau_b`: `fixed`, or the default step.
pub fn steps_per_trip(tau_b: f64, fixed: Option<usize>) -> usize {
    let tau = run_round_trip(tau_b);
    let d = fixed.unwrap_or_else(|| ((tau / DEFAULT_STEP).ceil() as usize).max(MIN_STEPS_PER_TRIP));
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
    /// Slot `j % d`: `int f^2` and `int f` of step `j` as stored (its pieces are those the top
    /// reads back a round trip later, so these are their energy and impulse there too).
    held: Vec<[f64; 2]>,
    /// The jumps inside steps, oldest first (emitted and absorbed in time order).
    jumps: VecDeque<Jump>,
    /// An elastic hammer's wave, nodes in time order ([`bar`]).
    bar: VecDeque<bar::Node>,
}

impl BitRing {
    pub fn new() -> Self {
        BitRing::default()
    }
}

/// Most pieces of one step of a wave. A contact that chatters under a steep front adds one
/// jump per re-contact, all inside the step of the front (kappa = 0.01, lambda = 0.97,
/// tau_b = 4 needs dozens; test `no_energy_is_created_pass_by_pass`). A jump beyond them first
/// merges the step's pieces so far into one linear piece with the same impulse and energy
/// ([`Pieces::merge`]): no energy is lost or made, and the cost of a step stays bounded when a
/// light bit chatters (with finite gamma no jump ever dies out, docs/model.md §8).
const MAX_PIECES: usize = 64;

/// One step of a wave: linear pieces between jumps. Piece `i` runs over `[s[i], s[i+1]]`
/// (`s[0] = 0`, `s[n] = h`) from `a[i]` (right limit) to `b[i]` (left limit). One is
/// scratch reused step after step (`reset`), never copied.
#[derive(Debug, Clone)]
struct Pieces {
    n: usize,
    s: [f64; MAX_PIECES + 1],
    a: [f64; MAX_PIECES],
    b: [f64; MAX_PIECES],
}

impl Pieces {
    /// Empty scratch.
    fn new() -> Self {
        Pieces {
            n: 1,
            s: [0.0; MAX_PIECES + 1],
            a: [0.0; MAX_PIECES],
            b: [0.0; MAX_PIECES],
        }
    }

    /// Restarts as a wave starting at `a` (its end still to be set with `end`).
    #[inline]
    fn reset(&mut self, a: f64) {
        self.n = 1;
        self.s[0] = 0.0;
        self.a[0] = a;
    }

    /// A jump from `left` to `right` at `s` (inside the step). A jump at the time of the last
    /// one (or at the step's start) is one jump to `right`; with all pieces in use, those so
    /// far are merged first.
    fn jump(&mut self, s: f64, left: f64, right: f64) {
        if s <= self.s[self.n - 1] {
            self.a[self.n - 1] = right;
            return;
        }
        self.b[self.n - 1] = left;
        if self.n == MAX_PIECES {
            self.merge(s);
        }
        self.s[self.n] = s;
        self.a[self.n] = right;
        self.n += 1;
    }

    /// The pieces over `[0, len]` (all of them, the last ending at `len` with its `b` set) as
    /// one linear piece from `a` to `b` with the same `int f` (`len m`) and `int f^2` (`E`):
    /// `a + b = 2 m` and `(a^2 + a b + b^2) len/3 = E` give `(a - b)^2 = 12 (E/len - m^2)`,
    /// real by Cauchy-Schwarz. The sign of `a - b` follows the first moment `int s f`
    /// (`len^2 (m/2 - (a - b)/12)` for a line).
    fn merge(&mut self, len: f64) {
        let (mut i0, mut i1, mut e) = (0.0, 0.0, 0.0);
        for i in 0..self.n {
            let (s0, a, b) = (self.s[i], self.a[i], self.b[i]);
            // The last piece ends at `len` (its end is not set yet).
            let s1 = if i + 1 == self.n { len } else { self.s[i + 1] };
            let l = s1 - s0;
            i0 += 0.5 * l * (a + b);
            i1 += l * (s0 * 0.5 * (a + b) + l * (a + 2.0 * b) / 6.0);
            e += lin2(l, a, b);
        }
        let m = i0 / len;
        let spread = (12.0 * (e / len - m * m)).max(0.0).sqrt();
        let want = 6.0 * m - 12.0 * i1 / (len * len);
        let d = if want < 0.0 { -spread } else { spread };
        self.n = 1;
        self.a[0] = m + 0.5 * d;
        self.b[0] = m - 0.5 * d;
        self.s[1] = len;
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

    /// [`Pieces::energy`] and the impulse `int f` over the step, in one pass.
    fn energy_impulse(&self) -> (f64, f64) {
        // (-0.0: the start of a float `sum`, so that the results are the same to the bit.)
        let (mut e, mut u) = (-0.0, -0.0);
        for i in 0..self.n {
            let (len, a, b) = (self.s[i + 1] - self.s[i], self.a[i], self.b[i]);
            e += lin2(len, a, b);
            u += 0.5 * len * (a + b);
        }
        (e, u)
    }
}

/// Runs the hammer, bit and interface for `tau_b` with `d` steps per round trip. `ring` is
/// the caller's scratch (reuse it across cases to avoid allocation). A round trip above
/// [`TAU_B_LONG`] runs as that one; below [`short_bit_threshold`], run until settled, the
/// result is the short-bit limit (docs/model.md §8).
pub fn reflections(law: &Law, tau_b: f64, d: usize, stop: Stop, ring: &mut BitRing) -> Reflections {
    reflections_with(law, Top::Rigid, tau_b, d, stop, ring)
}

/// [`reflections`] with the hammer `top` at the top of the bit. An elastic hammer has no
/// short-bit limit (the passes are run), runs a long bit as [`TAU_B_LONG`] plus its own round
/// trip, and takes at least one step per its round trip (docs/model.md §8).
pub fn reflections_with(
    law: &Law,
    top: Top,
    tau_b: f64,
    d: usize,
    stop: Stop,
    ring: &mut BitRing,
) -> Reflections {
    run(law, top, tau_b, d, stop, ring, true)
}

/// [`reflections_with`]; `shortcuts` takes the steps and round trips of a free flight at once
/// ([`free_steps`], [`skip_free_flight`]) and a locked step in one piece ([`locked_step`]):
/// the same results to rounding (without: every step in full, the reference of the tests).
fn run(
    law: &Law,
    top: Top,
    tau_b: f64,
    d: usize,
    stop: Stop,
    ring: &mut BitRing,
    shortcuts: bool,
) -> Reflections {
    let (tau_b, d, mut top) = match top {
        Top::Rigid => {
            if let Stop::Settled(tol) = stop {
                if tau_b < short_bit_threshold(law.gamma) {
                    return short_bit_limit(law, tol);
                }
            }
            let hammer = Hammer {
                v: 1.0,
                gap: 0.0,
                contact: true,
                separations: 0,
                recontacts: 0,
            };
            (run_round_trip(tau_b), d.max(1), TopState::Mass(hammer))
        }
        Top::Bar { z } => {
            let b = bar::Bar::new(z, &mut ring.bar);
            let tau_b = bar::round_trip(tau_b, b.tau_h);
            (tau_b, bar::steps_for(d, tau_b, b.tau_h), TopState::Bar(b))
        }
    };
    let h = tau_b / d as f64;
    ring.ends.clear();
    ring.ends.resize(2 * d, 0.0);
    ring.held.clear();
    ring.held.resize(d, [0.0; 2]);
    ring.jumps.clear();
    let mut bri = Solver::new();
    let mut defect = 0.0;
    let mut passes = Vec::new();
    let (mut rad_prev, mut frag_prev) = (0.0, 0.0);
    let max_passes = match stop {
        Stop::Passes(n) => n.clamp(1, MAX_PASSES),
        Stop::Settled(_) => MAX_ALL_PASSES,
    };
    let mut stepped_passes = 0;
    let mut reason = StopReason::Cap;
    let mut k = 0usize;
    let mut stepped = 0usize;
    let e_phi = phis(h); // the hammer's rate is 1: full steps share these
                         // One step of the up-going wave at the top, the down-going one it makes there, and the
                         // reflected one at the interface: scratch reused every step.
    let (mut up, mut down, mut fr) = (Pieces::new(), Pieces::new(), Pieces::new());
    // An elastic hammer's wave at the joint, down and up: scratch too.
    let (mut gd, mut gu) = (Pieces::new(), Pieces::new());
    // Energy and impulse of the waves in the bit, `int f_u^2` and `int f_u` over the next
    // round trip, kept step by step: a cheap filter before the stop rule scans the bit.
    let (mut held_e, mut held_i) = (0.0f64, 0.0f64);
    let mut pass = 0;
    while pass < max_passes {
        if stepped + d > MAX_STEPS || stepped_passes == MAX_PASSES {
            break;
        }
        stepped_passes += 1;
        let pass_end = k + d;
        while k < pass_end {
            // Steps that need none of the pieces below: free at both ends, or in one piece on
            // a locked interface.
            if let (TopState::Mass(hammer), true) = (&mut top, shortcuts) {
                if !hammer.contact && bri.contact.regime == Regime::Separated && k >= d {
                    let next = free_steps(law, hammer, &mut bri, ring, k, pass_end, d, h);
                    stepped += next - k;
                    k = next;
                    if k == pass_end {
                        break;
                    }
                }
                if bri.contact.regime == Regime::Locked
                    && locked_step(
                        law,
                        hammer,
                        &mut bri,
                        ring,
                        (k, d, h),
                        &e_phi,
                        &mut defect,
                        [&mut held_e, &mut held_i],
                    )
                {
                    k += 1;
                    stepped += 1;
                    continue;
                }
            }
            // The up-going wave at the top over [k, k+1]: step k - d of f_r (nothing before
            // the front, which arrives at node d), with its jumps.
            let slot = k % d;
            up.reset(if k >= d { ring.ends[2 * slot] } else { 0.0 });
            while let Some(j) = ring.jumps.front().copied() {
                if k < d || j.step != k - d {
                    break;
                }
                ring.jumps.pop_front();
                up.jump(j.s, j.left, j.right);
            }
            up.end(h, if k >= d { ring.ends[2 * slot + 1] } else { 0.0 });
            if k >= d {
                // `up` is step k - d as stored: its energy and impulse were kept then.
                let [e, u] = ring.held[slot];
                (held_e, held_i) = (held_e - e, held_i - u);
            }
            // The hammer: the down-going wave with its jumps (module doc).
            match &mut top {
                TopState::Mass(hammer) => {
                    let emitted = hammer_wave(hammer, h, &up, &e_phi, &mut down);
                    defect += emitted - down.energy();
                }
                TopState::Bar(b) => {
                    defect += b.step(&mut ring.bar, k, h, &up, &mut gd, &mut gu, &mut down);
                }
            }
            // The interface, piece by piece of f_i = f_d: f_r with the same jumps.
            let refl0 = bri.tally.reflected();
            fr.reset(0.0);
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
                if first {
                    fr.a[0] = r0;
                    first = false;
                } else {
                    let left = fr.b[fr.n - 1];
                    fr.jump(s0, left, r0);
                }
                // The switches of the interface inside the piece, jumps of f_t (rigid
                // unloading meeting the rock again) and kinks (every other switch): f_r =
                // f_t - f_i on either side of each, nodes of the wave (docs/model.md §8).
                let frp = &mut fr;
                let ft1 = bri.step_noting(law, k as f64 * h + s0, len, a, b, |s, l, r| {
                    let fi = a + (b - a) * (s / len);
                    frp.jump(s0 + s, l - fi, r - fi);
                });
                fr.b[fr.n - 1] = ft1 - b;
            }
            let last = fr.b[fr.n - 1];
            fr.end(h, last);
            let (stored, impulse) = fr.energy_impulse();
            defect += (bri.tally.reflected() - refl0) - stored;
            (held_e, held_i) = (held_e + stored, held_i + impulse);
            ring.held[slot] = [stored, impulse];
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
            stepped += 1;
        }
        let rad = bri.tally.radiated(law);
        let frag = law.dissipated(bri.contact.p_max);
        passes.push(2.0 * ((rad - rad_prev) + (frag - frag_prev)));
        (rad_prev, frag_prev) = (rad, frag);
        if matches!(stop, Stop::Settled(_)) && 2.0 * defect.abs() > DEFECT_MAX {
            reason = StopReason::Defect;
            break;
        }
        match stop {
            Stop::Passes(_) if pass + 1 == max_passes => {
                reason = StopReason::Passes;
                break;
            }
            Stop::Settled(tol)
                if top_settled(
                    &top,
                    law,
                    (held_e, held_i),
                    &bri.contact,
                    ring,
                    k,
                    d,
                    h,
                    tol,
                ) =>
            {
                reason = StopReason::Settled;
                break;
            }
            _ => {}
        }
        pass += 1;
        // A free flight's whole round trips, taken at once: one pass is left to step before
        // the bound on passes, and the stop rule (whose outcome the skipped trips cannot
        // change unless the bit is nearly empty) is checked again after it.
        if let (TopState::Mass(hammer), true) = (&mut top, shortcuts) {
            let most = (max_passes - pass).saturating_sub(1);
            let tol = match stop {
                Stop::Settled(tol) => tol,
                Stop::Passes(_) => 0.0,
            };
            let m = skip_free_flight(law, hammer, &mut bri, ring, k, d, h, most, tol);
            if m > 0 {
                k += m * d;
                pass += m;
                passes.resize(passes.len() + m, 0.0);
            }
        }
    }
    let rad = bri.tally.radiated(law);
    let frag = law.dissipated(bri.contact.p_max);
    let (rebound, hammer) = match &top {
        TopState::Mass(hammer) => (hammer.v * hammer.v, *hammer),
        TopState::Bar(b) => {
            let st = b.state(&ring.bar, k as f64 * h);
            (2.0 * st.energy, b.as_mass(&st))
        }
    };
    Reflections {
        eta_total: passes.iter().sum(),
        passes,
        rebound,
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
        stepped,
        stop: reason,
        tau_b_run: tau_b,
    }
}

/// First level of the default step control: `h <= LADDER_STEP` T*, at least
/// [`MIN_STEPS_PER_TRIP`] steps per round trip.
pub const LADDER_STEP: f64 = 1.0 / 32.0;
/// Most halvings of the step after the first level (the finest level has 2^LADDER_LEVELS
/// times its steps: 2048 per round trip for `tau_b = 4`, the fixed default's step).
pub const LADDER_LEVELS: usize = 4;

/// A run of the default step control and its error estimate (docs/model.md §8).
#[derive(Debug, Clone, PartialEq)]
pub struct AccurateReflections {
    /// The extrapolated result (steps and counts those of the finest level run).
    pub r: Reflections,
    /// `|R_j - R_(j-1)|` of `eta_total` and `ft_max` (relative above 1e-2), the estimate.
    pub accuracy: f64,
    /// Levels run.
    pub levels: usize,
}

/// Richardson's extrapolation of two runs one halving apart, the error second order in the
/// step: `e + (e - e_coarse)/3` for every energy (so the balance still closes) and for the
/// peak force; per pass where both runs have as many passes. Counts are the fine run's.
fn extrapolate(coarse: &Reflections, fine: &Reflections) -> Reflections {
    let x = |c: f64, f: f64| f + (f - c) / 3.0;
    let mut r = fine.clone();
    // Across a change of the hammer's events the error is not a power of the step: no
    // extrapolation (the ladder restarts there once, `reflections_to_with`).
    if !same_events(coarse, fine) {
        return r;
    }
    if coarse.passes.len() == fine.passes.len() {
        for (p, &c) in r.passes.iter_mut().zip(&coarse.passes) {
            *p = x(c, *p);
        }
        r.eta_total = r.passes.iter().sum();
    } else {
        r.eta_total = x(coarse.eta_total, fine.eta_total);
    }
    r.rebound = x(coarse.rebound, fine.rebound);
    r.hammer_velocity = x(coarse.hammer_velocity, fine.hammer_velocity);
    r.residual = x(coarse.residual, fine.residual);
    r.defect = x(coarse.defect, fine.defect);
    r.eta_rad = x(coarse.eta_rad, fine.eta_rad);
    r.eta_frag = x(coarse.eta_frag, fine.eta_frag);
    r.ft_max = x(coarse.ft_max, fine.ft_max);
    r
}

/// Whether two runs of one case have the same hammer events: as many separations and
/// re-contacts of the hammer. Where a grazing hammer leaves the bit once more at one step than
/// at the next, the two runs follow different histories, and their difference is no error
/// term that Richardson's extrapolation could remove.
fn same_events(a: &Reflections, b: &Reflections) -> bool {
    a.separations == b.separations && a.recontacts == b.recontacts
}

/// The larger of the differences of `eta_total` and `ft_max` between two results, each over
/// `max(|value|, 1e-2)`.
fn rel_difference(a: &Reflections, b: &Reflections) -> f64 {
    let d = |x: f64, y: f64| (x - y).abs() / x.abs().max(y.abs()).max(1e-2);
    d(a.eta_total, b.eta_total).max(d(a.ft_max, b.ft_max))
}

/// The default step control of the multiple reflections (docs/model.md §8), per case: runs
/// `D_0, 2 D_0, 4 D_0, ...` steps per round trip (`D_0` from [`LADDER_STEP`]), extrapolates
/// each pair one halving apart ([`extrapolate`]) and stops at the first level `j >= 2` whose
/// extrapolation agrees with the previous one to `rel`, where a further halving does not at
/// least halve that difference (stalled), or after [`LADDER_LEVELS`] halvings (in the last
/// two, the accuracy reported is what was reached). A level stopped by the sampling defect
/// is too coarse: the ladder goes on from the next one. Below [`TAU_B_SHORT`], run until
/// settled, this is the short-bit limit, exact (accuracy 0).
pub fn reflections_to(
    law: &Law,
    tau_b: f64,
    stop: Stop,
    ring: &mut BitRing,
    rel: f64,
) -> AccurateReflections {
    reflections_to_with(law, Top::Rigid, tau_b, stop, ring, rel)
}

/// [`reflections_to`] with the hammer `top`; an elastic hammer's first level has at least
/// one step per its round trip ([`reflections_with`]).
pub fn reflections_to_with(
    law: &Law,
    top: Top,
    tau_b: f64,
    stop: Stop,
    ring: &mut BitRing,
    rel: f64,
) -> AccurateReflections {
    if let (Stop::Settled(tol), Top::Rigid) = (stop, top) {
        if tau_b < TAU_B_SHORT {
            return AccurateReflections {
                r: short_bit_limit(law, tol),
                accuracy: 0.0,
                levels: 0,
            };
        }
    }
    let d0 = match top {
        Top::Rigid => first_level_steps(law, tau_b),
        Top::Bar { z } => {
            let run = bar::round_trip(tau_b, 2.0 / z);
            bar::steps_for(first_level_steps(law, run), run, 2.0 / z)
        }
    };
    let mut coarse: Option<Reflections> = None;
    let mut extra: Option<Reflections> = None;
    let mut accuracy = f64::INFINITY;
    let mut levels = 0;
    let mut last = None;
    // The halvings are counted from the first level the defect bound did not stop, or from
    // the level where the hammer's events changed (once).
    let mut first = 0;
    let mut restarted = false;
    let mut across = f64::INFINITY;
    let mut j = 0;
    while j <= first + LADDER_LEVELS {
        let d = d0 << j;
        if d > MAX_STEPS_PER_TRIP {
            break;
        }
        // A level that would pass the cost bound (twice the steps of the last, which settled
        // or ran its passes) is not run: its run would stop short of the stop rule.
        if let Some(c) = &coarse {
            if c.stop != StopReason::Cap && 2 * c.stepped > MAX_STEPS {
                break;
            }
        }
        let fine = reflections_with(law, top, tau_b, d, stop, ring);
        j += 1;
        levels = j;
        if fine.stop == StopReason::Defect {
            (coarse, extra) = (None, None);
            last = Some(fine);
            first = j;
            continue;
        }
        // The hammer's events changed from the previous level: the levels before are on
        // another history; the ladder starts again from this one, once.
        // Its halvings end where the first chain's would, or two levels after the restart
        // (an extrapolation and its estimate), whichever is later; until it has its own
        // estimate, the two histories' difference stands for one.
        if let (Some(c), false) = (&coarse, restarted) {
            if !same_events(c, &fine) {
                restarted = true;
                across = rel_difference(&fine, c);
                (extra, accuracy) = (None, f64::INFINITY);
                last = Some(fine.clone());
                coarse = Some(fine);
                first = first.max((j + 1).saturating_sub(LADDER_LEVELS));
                continue;
            }
        }
        let e = coarse.as_ref().map(|c| extrapolate(c, &fine));
        if let (Some(e), Some(p)) = (&e, &extra) {
            let previous = accuracy;
            accuracy = rel_difference(e, p);
            // Converged; or stalled: a halving that does not halve the estimate is not in
            // the asymptotic range (a chattering contact whose re-contacts move with the
            // step), and finer levels would only cost more.
            if accuracy <= rel || (previous.is_finite() && accuracy > 0.5 * previous) {
                return AccurateReflections {
                    r: e.clone(),
                    accuracy: accuracy.max(if accuracy <= rel { 0.0 } else { previous }),
                    levels,
                };
            }
        }
        last = Some(e.clone().unwrap_or_else(|| fine.clone()));
        extra = e;
        coarse = Some(fine);
    }
    // One extrapolation only (the finest levels allowed): its correction is the estimate;
    // none since a restart: the difference across the change of events.
    if !accuracy.is_finite() {
        if let (Some(e), Some(c)) = (&extra, &coarse) {
            accuracy = rel_difference(e, c);
        } else {
            accuracy = across;
        }
    }
    AccurateReflections {
        r: last.expect("at least one level runs"),
        accuracy,
        levels,
    }
}

/// Fastest rate of the interface, `k (1 + lambda)` with `k` the larger of `kappa` and
/// `gamma kappa` (rigid unloading: `kappa`; docs/model.md §7).
fn interface_rate(law: &Law) -> f64 {
    let k = if law.gamma.is_finite() {
        law.kappa * law.gamma.max(1.0)
    } else {
        law.kappa
    };
    k * (1.0 + law.lambda)
}

/// Steps per round trip of the first level of [`reflections_to`]: `h <= LADDER_STEP`, at
/// least [`MIN_STEPS_PER_TRIP`], and `h <= 1/A` with `A` the interface's fastest rate
/// ([`interface_rate`]). A coarser step cannot follow the interface at a front of the
/// incident wave: the reflected wave starts there with a layer `e^(-A s)` thinner than a
/// step, its stored line carries more energy than the interface emitted (`O(h^2)` with a
/// constant that grows as `A^2`: a sampling defect of -0.016 of the impact energy at
/// `kappa = 100, lambda = 1, tau_b = 4` with 128 steps per trip, -5e-4 with 1024), and the
/// levels are not yet in the range where the extrapolation removes it (docs/model.md §8).
pub fn first_level_steps(law: &Law, tau_b: f64) -> usize {
    let tau = run_round_trip(tau_b);
    let by_step = (tau / LADDER_STEP).ceil();
    let by_rate = (tau * interface_rate(law)).ceil();
    let d = by_step.max(by_rate).min(MAX_STEPS_PER_TRIP as f64);
    (d as usize).clamp(MIN_STEPS_PER_TRIP, MAX_STEPS_PER_TRIP)
}

/// The up-going steps not yet absorbed at the top, `k - d .. k`, with their jumps, in the
/// order in which they reach it: calls `piece(len, a, b)` for each linear piece.
fn for_each_piece(
    ring: &BitRing,
    k: usize,
    d: usize,
    h: f64,
    mut piece: impl FnMut(f64, f64, f64),
) {
    let mut jumps = ring.jumps.iter().peekable();
    let mut p = Pieces::new();
    for j in k.saturating_sub(d)..k {
        let slot = j % d;
        p.reset(ring.ends[2 * slot]);
        while let Some(x) = jumps.next_if(|x| x.step <= j) {
            if x.step == j {
                p.jump(x.s, x.left, x.right);
            }
        }
        p.end(h, ring.ends[2 * slot + 1]);
        for i in 0..p.n {
            piece(p.s[i + 1] - p.s[i], p.a[i], p.b[i]);
        }
    }
}

/// Energy of the waves in the bit, `int f_u^2` over the next round trip (module doc: with
/// the top's clock shifted, the up-going wave of the last round trip is all the bit holds).
fn bit_energy(ring: &BitRing, k: usize, d: usize, h: f64) -> f64 {
    let mut e = 0.0;
    for_each_piece(ring, k, d, h, |len, a, b| e += lin2(len, a, b));
    e
}

/// The stop rule (docs/model.md §8), in the solver's units (energies in `m_h V0^2`, half the
/// impact energy): true when no more than `tol` of the impact energy can still reach the
/// rock, whatever happens next. With `e` the energy in the bit and the interface and the
/// hammer's kinetic energy `v_h^2/2`, any of
/// 1. `e + v_h^2/2 < tol/2`: everything left, wherever it goes, is below the tolerance;
/// 2. the hammer can never strike the bit again ([`hammer_gone`]) and `e < tol/2`;
/// 3. hammer and bit are both in free flight away from the rock, for ever ([`free_flight`]):
///    nothing more reaches the rock (the bit's energy stays in it, the residual).
#[allow(clippy::too_many_arguments)]
fn settled(
    law: &Law,
    hm: &Hammer,
    hammer_energy: f64,
    bri: &Contact,
    ring: &BitRing,
    k: usize,
    d: usize,
    h: f64,
    tol: f64,
) -> bool {
    let e = bit_energy(ring, k, d, h) + law.stored(bri.f);
    if 2.0 * (e + hammer_energy) < tol {
        return true;
    }
    if hm.contact {
        return false;
    }
    let tau_b = h * d as f64;
    (2.0 * e < tol && hammer_gone(hm, e, tau_b)) || free_flight(law, hm, bri, ring, k, d, h)
}

/// The stop rule for either hammer. A rigid one: [`may_settle`] and [`settled`]. An elastic
/// one: the same with its energy in rule 1 and, off the bit, a mass coasting at its mean
/// velocity whose gap is its own less the reach of its bottom end beyond the mean motion
/// ([`bar::Bar::as_mass`]): free, its waves are periodic over its round trip, so the end is
/// never further down than that (docs/model.md §8); with no room left, rule 1 alone.
#[allow(clippy::too_many_arguments)]
fn top_settled(
    top: &TopState,
    law: &Law,
    (held_e, held_i): (f64, f64),
    bri: &Contact,
    ring: &BitRing,
    k: usize,
    d: usize,
    h: f64,
    tol: f64,
) -> bool {
    match top {
        TopState::Mass(hm) => {
            may_settle(hm, held_e, held_i, h * d as f64, tol)
                && settled(law, hm, 0.5 * hm.v * hm.v, bri, ring, k, d, h, tol)
        }
        TopState::Bar(b) => {
            let st = b.state(&ring.bar, k as f64 * h);
            let hm = b.as_mass(&st);
            if !hm.contact && (hm.gap.is_nan() || hm.gap <= 0.0) {
                // No room for rules 2 and 3: rule 1 alone.
                let e = bit_energy(ring, k, d, h) + law.stored(bri.f);
                return 2.0 * (e + st.energy) < tol;
            }
            may_settle(&hm, held_e, held_i, h * d as f64, tol)
                && settled(law, &hm, st.energy, bri, ring, k, d, h, tol)
        }
    }
}

/// A necessary condition of [`settled`] from the bit's energy `e` and impulse `u` kept step
/// by step (the hammer's and interface's parts exact; `e` and `u` drift by rounding only,
/// far below the margins): rules 1 and 2 need `e < tol/2`, rule 3 needs a separated hammer
/// and `v_h tau_b/2 <= u <= 0` (the drifts of [`free_flight`], `2 u` its `U(tau_b)`). Where it fails, the scan of the bit in [`settled`] is skipped;
/// where it holds, [`settled`] decides from the stored waves as before.
fn may_settle(hm: &Hammer, e: f64, u: f64, tau_b: f64, tol: f64) -> bool {
    let slack = 1e-9 * (1.0 + e.abs() + u.abs());
    2.0 * e < 2.0 * tol + slack || (!hm.contact && u <= slack && 2.0 * u - hm.v * tau_b >= -slack)
}

/// Whether a separated hammer can never come back onto the bit, with energy `e` (waves and
/// interface) left below it. The hammer coasts at `v_h < 0`; the top end, free, moves at
/// `2 f_u`, so the gap is `g(t) = g0 - v_h t + 2 int_0^t f_u`. No round trip brings more
/// than `e` up to the top (the interface and the rock only absorb or give back what they
/// stored), so `int_0^t f_u^2 <= e (1 + t/tau_b)` and, by Cauchy-Schwarz,
/// `2 int_0^t f_u >= -2 sqrt(e t) - 2 sqrt(e/tau_b) t`. With `w = -v_h - 2 sqrt(e/tau_b) > 0`
/// the bound `g0 + w t - 2 sqrt(e t)` is smallest at `sqrt t = sqrt(e)/w`, where it is
/// `g0 - e/w`: the gap stays open for ever when `g0 w > e` (or `e = 0`).
fn hammer_gone(hm: &Hammer, e: f64, tau_b: f64) -> bool {
    let w = -hm.v - 2.0 * (e / tau_b).sqrt();
    !hm.contact && w > 0.0 && (e == 0.0 || hm.gap * w > e)
}

/// Whether the hammer and the bit are both separated, the bit from the rock too, and stay
/// so for ever. Free at both ends, the bit's waves are periodic: the top reflects
/// `f_d = -f_u`, the bottom `f_r = -f_i`, so the up-going wave of the next round trip, `u`,
/// comes back unchanged every `tau_b`. With `U(s) = int_0^s u`, the hammer's gap is
/// `g0 + 2 U(s) - v_h s` and the bottom's gap to the rock (`p_res - p`, `dp/dtau = -2 f_i =
/// 2 u`) is `gb0 - 2 U(s)`; a round trip adds `2 U(tau_b) - v_h tau_b` and `-2 U(tau_b)` to
/// them. Both stay open for ever when these drifts are not negative and both gaps are
/// positive over one round trip (quadratic on each linear piece: checked at the piece ends
/// and at the vertex).
fn free_flight(
    law: &Law,
    hm: &Hammer,
    bri: &Contact,
    ring: &BitRing,
    k: usize,
    d: usize,
    h: f64,
) -> bool {
    if hm.contact || bri.regime != Regime::Separated {
        return false;
    }
    let (mut g, mut gb) = (hm.gap, law.p_res(bri.p_max) - bri.p);
    let mut open = g > 0.0 && gb > 0.0;
    let mut big_u = 0.0;
    // q(s) = q0 + q1 s + q2 s^2 positive on [0, len]?
    let positive = |q0: f64, q1: f64, q2: f64, len: f64| {
        let end = q0 + q1 * len + q2 * len * len;
        let vertex = if q2 > 0.0 { -q1 / (2.0 * q2) } else { -1.0 };
        let mid = if vertex > 0.0 && vertex < len {
            q0 + q1 * vertex + q2 * vertex * vertex
        } else {
            end
        };
        end > 0.0 && mid > 0.0
    };
    for_each_piece(ring, k, d, h, |len, a, b| {
        if !open || len <= 0.0 {
            return;
        }
        // 2 int_0^s u = 2 a s + (b - a) s^2/len on the piece.
        let (u1, u2) = (2.0 * a, (b - a) / len);
        open = positive(g, u1 - hm.v, u2, len) && positive(gb, -u1, -u2, len);
        let du = u1 * len + u2 * len * len;
        g += du - hm.v * len;
        gb -= du;
        big_u += du;
    });
    let tau_b = h * d as f64;
    open && big_u - hm.v * tau_b >= 0.0 && big_u <= 0.0
}

/// The steps `k..` (to `end` at most) of a free flight, taken without building their pieces:
/// with the hammer off the bit and the bit off the rock, a step that holds no jump and in
/// which neither gap can close (the bound of `first_rise_root`, so that the full step would
/// find no root either) stores `f_r = -f_i = f_u`, the very values the ring holds, and moves
/// the gaps by the quadratics of [`hammer_step`] and the solver's separated regime, with the
/// same arithmetic. (The full step also adds its rounding to the sampling defect and to the
/// bit's kept energy; these are left out.) Returns the first step not taken.
#[allow(clippy::too_many_arguments)]
fn free_steps(
    law: &Law,
    hm: &mut Hammer,
    bri: &mut Solver,
    ring: &BitRing,
    mut k: usize,
    end: usize,
    d: usize,
    h: f64,
) -> usize {
    let p_res = law.p_res(bri.contact.p_max);
    while k < end {
        if ring.jumps.front().is_some_and(|j| j.step == k - d) {
            break;
        }
        let slot = k % d;
        let (a, b) = (ring.ends[2 * slot], ring.ends[2 * slot + 1]);
        // The hammer's gap: g' = 2 f_u - v_h (its root search's terms: -g, -g', -u').
        let du = (b - a) / h;
        let bh = 2.0 * a - hm.v;
        // The bottom's: q = p - p_res, q' = -2 f_i, with f_i = f_d = -f_u.
        let (i0, i1) = (-a, -b);
        let di = (i1 - i0) / h;
        let q0 = bri.contact.p - p_res;
        let (bq, qa) = (-2.0 * i0, -di);
        if !(out_of_reach(-hm.gap, -bh, -du, h) && out_of_reach(q0, bq, qa, h)) {
            break;
        }
        hm.gap = (hm.gap + bh * h + du * h * h).max(0.0);
        bri.tally.add_incident(h, i0, i1);
        bri.contact.p = (q0 + bq * h + qa * h * h) + p_res;
        k += 1;
    }
    k
}

/// Step `k` in one piece with the bit locked on the rock: the up-going wave has no jump in
/// it, the hammer does not change its state within it (on the bit and staying compressive,
/// or off it with its gap clear of closing by the bound of `first_rise_root`), and the
/// interface stays locked (rigid unloading, `f_t = c f_i` above the deepest penetration's
/// force). The full step's arithmetic ([`hammer_step`] on one piece, the solver's locked
/// regime) without building its pieces. `held` is the bit's kept energy and impulse, `full`
/// the phi functions of `h`. Returns false, having changed nothing, where the full step is
/// needed (a hammer on the bit whose force ends within 1e-9 of zero is among them, so that
/// no separation the full step would find can lie inside the step).
#[allow(clippy::too_many_arguments)]
fn locked_step(
    law: &Law,
    hm: &mut Hammer,
    bri: &mut Solver,
    ring: &mut BitRing,
    (k, d, h): (usize, usize, f64),
    full: &[f64; 5],
    defect: &mut f64,
    [held_e, held_i]: [&mut f64; 2],
) -> bool {
    let slot = k % d;
    let (u0, u1) = if k >= d {
        if ring.jumps.front().is_some_and(|j| j.step == k - d) {
            return false;
        }
        (ring.ends[2 * slot], ring.ends[2 * slot + 1])
    } else {
        (0.0, 0.0)
    };
    let du = (u1 - u0) / h;
    let u_end = u0 + du * h;
    // The hammer, on a copy.
    let mut top = *hm;
    let (i0, i1, emitted) = if hm.contact {
        // f(s) = f0 + (2u' - f0)(1 - e^-s) is monotone: compressive at both ends, throughout.
        let f0 = 2.0 * u0 - hm.v;
        if f0 > 0.0 {
            return false;
        }
        let drive = 2.0 * du - f0;
        let f1 = f0 + drive * h * full[1];
        if drive > 0.0 && f1 > -1e-9 * (f0.abs() + drive * h) {
            return false;
        }
        top.v = 2.0 * u_end - f1;
        let emitted = lin2(h, u0, u_end) - 0.5 * (top.v * top.v - hm.v * hm.v);
        // f_d = f_u - v_h.
        (u0 - hm.v, u1 - top.v, emitted)
    } else {
        let b = 2.0 * u0 - hm.v;
        if !out_of_reach(-hm.gap, -b, -du, h) {
            return false;
        }
        top.gap = (hm.gap + b * h + du * h * h).max(0.0);
        // f_d = -f_u.
        (-u0, -u1, lin2(h, u0, u_end))
    };
    // The interface (`Law::resolve` leaves a locked one as it is and sets f_t = c f_i).
    if !bri.locked_through(law, i0, i1) {
        return false;
    }
    *hm = top;
    *defect += emitted - lin2(h, i0, i1);
    let refl0 = bri.tally.reflected();
    bri.tally.add_incident(h, i0, i1);
    let ft1 = bri.locked_step(law, h, i0, i1);
    // f_r = f_t - f_i at both ends.
    let (r0, r1) = (law.c() * i0 - i0, ft1 - i1);
    // (-0.0 + x: the sums of `Pieces::energy_impulse` over one piece, to the bit.)
    let stored = -0.0 + lin2(h, r0, r1);
    let impulse = -0.0 + 0.5 * h * (r0 + r1);
    *defect += (bri.tally.reflected() - refl0) - stored;
    if k >= d {
        let [e, u] = ring.held[slot];
        (*held_e, *held_i) = (*held_e - e, *held_i - u);
    }
    (*held_e, *held_i) = (*held_e + stored, *held_i + impulse);
    ring.held[slot] = [stored, impulse];
    ring.ends[2 * slot] = r0;
    ring.ends[2 * slot + 1] = r1;
    true
}

/// Whole round trips of a free flight (docs/model.md §8, *Free flight*), taken in one go.
/// With the hammer off the bit and the bit off the rock, the top reflects `f_d = -f_u` and
/// the bottom `f_r = -f_i`, so the waves in the bit come back unchanged every round trip
/// (the stepped solver stores them again bit for bit) and only the two gaps move: trip `m`
/// sees the hammer's gap `g0 + m dg + G(s)` and the bottom's `gb0 + m db + B(s)`, with
/// `G(s) = 2 U(s) - v_h s` and `B(s) = -2 U(s)` over one trip (`U(s) = int_0^s f_u`,
/// quadratic on each linear piece). The trips in which both stay open by 1e-9 of their size,
/// at most `most`, are skipped (the trip in which a gap closes is left to the steps): the
/// gaps, the penetration and `int f_i^2` advance by their drifts times the trips, the jumps
/// in the bit move on with the clock, and each pass delivers nothing. Not where the bit holds
/// less than `tol` (the stop rule's second case, which the gap's growth could satisfy in a
/// skipped trip). Returns the trips skipped.
#[allow(clippy::too_many_arguments)]
fn skip_free_flight(
    law: &Law,
    hm: &mut Hammer,
    bri: &mut Solver,
    ring: &mut BitRing,
    k: usize,
    d: usize,
    h: f64,
    most: usize,
    tol: f64,
) -> usize {
    if most == 0 || hm.contact || bri.contact.regime != Regime::Separated || k < d {
        return 0;
    }
    let (mut g, mut b) = (0.0f64, 0.0f64);
    let (mut g_min, mut b_min) = (0.0f64, 0.0f64);
    let (mut e, mut big_u) = (0.0, 0.0);
    // Least of q0 + q1 s + q2 s^2 over [0, len]: at an end or the vertex.
    let least = |q0: f64, q1: f64, q2: f64, len: f64| {
        let mut m = q0.min(q0 + q1 * len + q2 * len * len);
        if q2 > 0.0 {
            let x = -q1 / (2.0 * q2);
            if x > 0.0 && x < len {
                m = m.min(q0 + q1 * x + q2 * x * x);
            }
        }
        m
    };
    for_each_piece(ring, k, d, h, |len, a, bb| {
        if len <= 0.0 {
            return;
        }
        // 2 int_0^s u = 2 a s + (bb - a) s^2/len on the piece.
        let (u1, u2) = (2.0 * a, (bb - a) / len);
        g_min = g_min.min(least(g, u1 - hm.v, u2, len));
        b_min = b_min.min(least(b, -u1, -u2, len));
        let du = u1 * len + u2 * len * len;
        g += du - hm.v * len;
        b -= du;
        big_u += du;
        e += lin2(len, a, bb);
    });
    if 2.0 * e < tol {
        return 0;
    }
    let gb0 = law.p_res(bri.contact.p_max) - bri.contact.p;
    // Trips m = 0, 1, .. with x0 + m drift + least > 0 (clear of rounding): how many.
    let open = |x0: f64, least: f64, drift: f64| -> f64 {
        let clear = x0 + least - 1e-9 * (x0.abs() + least.abs());
        if clear.is_nan() || clear <= 0.0 {
            0.0
        } else if drift >= 0.0 {
            f64::INFINITY
        } else {
            (clear / -drift).ceil()
        }
    };
    let trips = open(hm.gap, g_min, g).min(open(gb0, b_min, b));
    if trips.is_nan() || trips < 1.0 {
        return 0;
    }
    let m = if trips >= most as f64 {
        most
    } else {
        trips as usize
    };
    let mf = m as f64;
    hm.gap += mf * g;
    bri.contact.p += mf * big_u;
    bri.tally.i_ii += mf * e;
    for j in ring.jumps.iter_mut() {
        j.step += m * d;
    }
    m
}

/// The short-bit limit (docs/model.md §8): as `tau_b -> 0` the bit's mass, `tau_b/2` of the
/// hammer's, vanishes and it becomes a rigid, mass-less link. The hammer (velocity `v`)
/// then pushes the interface directly: `dv/dtau = f`, the bit end moves with the hammer and
/// the rock surface at `-lambda f`, so the penetration rate is `dp/dtau = v + lambda f`, and
/// on a branch of slope `k` (`kappa` loading, `gamma kappa` elastic) `df/dtau = -k (v +
/// lambda f)`. On each branch `v'' + k lambda v' + k v = 0`, solved exactly
/// ([`LinearBranch`]); the switches (`dp/dtau = 0` ends loading, `f = 0` or the virgin curve
/// ends the elastic branch) are located by bisection. On a branch `d/dtau (v^2/2 + f^2/(2k))
/// = -lambda f^2`, so the radiated energy is the drop of that sum. Rigid unloading locks the
/// penetration: `v = -lambda f`, the hammer's remaining energy all radiates (`v` decays as
/// `e^(-tau/lambda)`), or, with `lambda = 0`, the hammer stops at the turn.
pub fn short_bit_limit(law: &Law, tol: f64) -> Reflections {
    let (kappa, lambda, gamma) = (law.kappa, law.lambda, law.gamma);
    let (mut v, mut f) = (1.0f64, 0.0f64);
    let mut p_max = 0.0f64;
    let mut rad = 0.0;
    let mut tau = 0.0;
    let (mut ft_max, mut tau_p) = (0.0f64, 0.0);
    let mut separated = false;
    let mut loading = true;
    for _ in 0..64 {
        let k = if loading { kappa } else { gamma * kappa };
        let branch = LinearBranch::new(k, lambda);
        let e0 = 0.5 * v * v + 0.5 * f * f / k;
        // The event that ends the branch, as a function that turns negative there.
        let virgin = -kappa * p_max;
        let event = |x: (f64, f64)| -> f64 {
            if loading {
                x.0 + lambda * x.1 // dp/dtau >= 0
            } else {
                (-x.1).min(x.1 - virgin) // virgin <= f <= 0
            }
        };
        let (s, x) = branch.first_event(v, f, &event, tol);
        (v, f) = x;
        if !loading && s.is_finite() {
            // Land on the boundary the branch ended at: f = 0 (separation) or the virgin curve.
            f = if -f < f - virgin { 0.0 } else { virgin };
        }
        tau += s;
        rad += e0 - (0.5 * v * v + 0.5 * f * f / k);
        if loading {
            p_max = p_max.max(-f / kappa);
            if -f > ft_max {
                ft_max = -f;
                tau_p = tau;
            }
        }
        if !s.is_finite() {
            break; // decayed on the branch: v, f -> 0 (first_event returns them as 0)
        }
        if loading {
            if law.rigid_unloading() {
                // Locked: v = -lambda f decays; all of v^2/2 is radiated (lambda > 0) or
                // v = 0 already (lambda = 0).
                rad += 0.5 * v * v;
                v = 0.0;
                f = 0.0;
                break;
            }
            loading = false;
        } else if f == 0.0 {
            separated = true;
            break;
        } else {
            loading = true;
        }
    }
    let frag = law.dissipated(p_max);
    let stored = law.stored(f);
    Reflections {
        passes: Vec::new(),
        eta_total: 2.0 * (rad + frag),
        rebound: v * v,
        hammer_velocity: v,
        hammer_contact: !separated && v != 0.0,
        separations: usize::from(separated),
        recontacts: 0,
        residual: 2.0 * stored,
        defect: 0.0,
        eta_rad: 2.0 * rad,
        eta_frag: 2.0 * frag,
        ft_max,
        tau_p,
        steps_per_trip: 0,
        steps: 0,
        stepped: 0,
        stop: StopReason::ShortBitLimit,
        tau_b_run: 0.0,
    }
}

/// `v'' + m v' + k v = 0` (`m = k lambda`) with `f = v'`: the hammer on a mass-less link, one
/// branch of the interface law (docs/model.md §8), solved exactly. The characteristic roots
/// are `r = -m/2 +- q`, `q^2 = m^2/4 - k`.
struct LinearBranch {
    k: f64,
    m: f64,
    /// `q^2`.
    q2: f64,
}

impl LinearBranch {
    fn new(k: f64, lambda: f64) -> Self {
        let m = k * lambda;
        LinearBranch {
            k,
            m,
            q2: 0.25 * m * m - k,
        }
    }

    /// `(v, f)` after `s` from `(v0, f0)`: `e^(-m s/2) [C(s) x0 + S(s) (A + m/2) x0]` with
    /// `A = [[0, 1], [-k, -m]]`, `C = cosh(q s)`, `S = sinh(q s)/q` (their circular forms for
    /// `q^2 < 0`, `1` and `s` for `q = 0`). For real `q` the products with `e^(-m s/2)` are
    /// taken as sums of the two decaying exponentials, which neither overflow nor cancel.
    fn at(&self, v0: f64, f0: f64, s: f64) -> (f64, f64) {
        let half = 0.5 * self.m;
        let (c, sn) = if self.q2 > 0.0 {
            let q = self.q2.sqrt();
            let (ep, em) = ((-(half - q) * s).exp(), (-(half + q) * s).exp());
            (0.5 * (ep + em), 0.5 * (ep - em) / q)
        } else if self.q2 < 0.0 {
            let w = (-self.q2).sqrt();
            let e = (-half * s).exp();
            (e * (w * s).cos(), e * (w * s).sin() / w)
        } else {
            let e = (-half * s).exp();
            (e, e * s)
        };
        // (A + m/2) x0 = (f0 + m/2 v0, -k v0 - m/2 f0)
        let (ax_v, ax_f) = (f0 + half * v0, -self.k * v0 - half * f0);
        (c * v0 + sn * ax_v, c * f0 + sn * ax_f)
    }

    /// The first `s > 0` at which `event(v, f)` turns negative, and the state there; scanned
    /// in steps of a tenth of the branch's fastest time scale (growing by 5 % once each
    /// crossing can only be single), then bisected. If the state
    /// decays (`v^2 + f^2/k` below `tol * 1e-6`) first: `s = inf` and the state `(0, 0)`.
    fn first_event(
        &self,
        v0: f64,
        f0: f64,
        event: &dyn Fn((f64, f64)) -> f64,
        tol: f64,
    ) -> (f64, (f64, f64)) {
        let rate = (self.m.abs() + self.k.sqrt()).max(1.0);
        let ds = 0.1 / rate;
        let mut s0 = 0.0;
        // Real roots: v and f are sums of two exponentials (or e^(rs) times a line), so each
        // of them crosses a level at most once and the scan may lengthen its steps.
        let one_crossing = self.q2 >= 0.0;
        for _ in 0..10_000_000u64 {
            let s1 = s0 + if one_crossing { ds.max(0.05 * s0) } else { ds };
            let x = self.at(v0, f0, s1);
            if event(x) < 0.0 {
                let (mut lo, mut hi) = (s0, s1);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if event(self.at(v0, f0, mid)) < 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return (hi, self.at(v0, f0, hi));
            }
            if x.0 * x.0 + x.1 * x.1 / self.k < 1e-6 * tol {
                return (f64::INFINITY, (0.0, 0.0));
            }
            s0 = s1;
        }
        (f64::INFINITY, (0.0, 0.0))
    }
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
fn hammer_wave(hm: &mut Hammer, h: f64, up: &Pieces, full: &[f64; 5], down: &mut Pieces) -> f64 {
    down.reset(down_of(hm, up.a[0]));
    let mut emitted = 0.0;
    let mut left = down.a[0];
    for i in 0..up.n {
        let (s0, s1) = (up.s[i], up.s[i + 1]);
        if i > 0 {
            down.jump(s0, left, down_of(hm, up.a[i]));
        }
        if s1 > s0 {
            emitted += hammer_step(hm, s0, s1 - s0, h, up.a[i], up.b[i], full, down);
        }
        left = if hm.contact { up.b[i] - hm.v } else { -up.b[i] };
    }
    down.end(h, left);
    emitted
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
        // Tensile at once (an up-going jump): the hammer leaves here and this same sub-step
        // runs separated, so that no sub-step is spent on the switch alone and the last one
        // always takes the rest of the step.
        if hm.contact && 2.0 * u - hm.v > 0.0 {
            hm.contact = false;
            hm.separations += 1;
        }
        if hm.contact {
            let f0 = 2.0 * u - hm.v;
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
                // f_d turns from u - v_h (slope about u') to -u (slope -u') here: a kink of
                // the down-going wave, so a node of it (continuous, f_d = -u), and each side is
                // stored as its own line. Stored as one chord, a steep up-going piece that the
                // hammer leaves halfway carried up to 10% more energy than the hammer emitted.
                if off + s + len < step {
                    down.jump(off + s + len, -u_end, -u_end);
                }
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

    /// The interface law of a case (also the elastic hammer's tests').
    pub(super) fn law(kappa: f64, lambda: f64, gamma: f64) -> Law {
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
        let r = reflections(&l, 2.0, 200, Stop::Settled(1e-6), &mut ring);
        assert!(r.residual < 1e-6 && r.passes.len() > 1, "{r:?}");
        assert!((r.eta_total + r.rebound + r.residual + r.defect - 1.0).abs() < 1e-9);
    }

    #[test]
    fn the_settled_result_is_the_long_run_s_total() {
        // The stop rule (docs/model.md §8) stops when at most `tol` of the impact energy can
        // still reach the rock. The long run is the same run continued (same steps, same
        // arithmetic), and the work on the rock only grows, so the settled total may fall
        // short of the long run's by no more than tol: 0 <= eta_long - eta_settled <= tol.
        // The grid has gamma = inf with lambda >= 1, where the hammer, off the bit with an
        // empty bit, still moves towards it (the rule that looked at the bit alone stopped
        // there), and lambda = 0, where the bit leaves the rock and rings for ever.
        let tol = 1e-6;
        let mut ring = BitRing::new();
        let mut reasons = Vec::new();
        for gamma in [INF, 3.0] {
            for kappa in [0.3, 3.0] {
                for lambda in [0.0, 0.3, 1.0, 2.0] {
                    for tau_b in [1.0, 4.0] {
                        let l = law(kappa, lambda, gamma);
                        let d = steps_per_trip(tau_b, None);
                        let r = reflections(&l, tau_b, d, Stop::Settled(tol), &mut ring);
                        let what =
                            format!("kappa {kappa} lambda {lambda} gamma {gamma} tau_b {tau_b}");
                        assert_eq!(r.stop, StopReason::Settled, "{what}: {r:?}");
                        let long = reflections(&l, tau_b, d, Stop::Passes(300), &mut ring);
                        assert_eq!(long.stop, StopReason::Passes, "{what}");
                        let gap = long.eta_total - r.eta_total;
                        assert!(gap >= -1e-12 && gap <= tol, "{what}: {gap:e}");
                        // The passes listed are the passes run, no trailing zeros.
                        assert_eq!(r.passes.len() * d, r.steps, "{what}");
                        assert!(r.passes.len() < 300, "{what}");
                        let sum = r.eta_total + r.rebound + r.residual + r.defect;
                        assert!((sum - 1.0).abs() < 1e-9, "{what}");
                        reasons.push((lambda, r.residual > tol));
                    }
                }
            }
        }
        // Both kinds of ending happen: everything delivered, and a bit left ringing in flight.
        assert!(reasons.iter().any(|&(_, ringing)| ringing));
        assert!(reasons.iter().any(|&(l, ringing)| l >= 1.0 && !ringing));
    }

    #[test]
    fn a_hammer_moving_towards_the_bit_is_not_settled() {
        // kappa 1, lambda 1, gamma inf, tau_b 2: after the first passes the bit is nearly empty
        // and the hammer off it but still moving towards the rock with v_h = e^-2 (its
        // kinetic energy 1.8 % of the impact energy): it strikes again, and the run must
        // go on until that energy has been delivered too.
        let mut ring = BitRing::new();
        let l = law(1.0, 1.0, INF);
        let r = reflections(&l, 2.0, 1000, Stop::Settled(1e-6), &mut ring);
        assert_eq!(r.stop, StopReason::Settled);
        assert!(r.rebound + r.residual < 1e-6, "{r:?}");
        assert!((r.eta_total - 1.0).abs() < 1e-5, "{r:?}");
    }

    #[test]
    fn a_long_bit_is_run_as_the_longest_round_trip_and_its_first_pass_is_the_closed_form() {
        // Beyond TAU_B_LONG every wave has died out (below e^-100) before the next arrives:
        // the passes are isolated events and the silence between them changes nothing. Pass 1
        // is the paper's single pass; any longer bit gives the same run.
        let mut ring = BitRing::new();
        for (kappa, lambda) in [(1.0, 0.0), (0.3, 0.5), (10.0, 0.2)] {
            let l = law(kappa, lambda, INF);
            let cf = crate::model::closed_form(kappa, lambda);
            for tau_b in [TAU_B_LONG, 1e3, 1e10, f64::MAX] {
                let d = steps_per_trip(tau_b, None);
                assert_eq!(d, (TAU_B_LONG / DEFAULT_STEP).ceil() as usize);
                let r = reflections(&l, tau_b, d, Stop::Passes(1), &mut ring);
                assert_eq!(r.tau_b_run, TAU_B_LONG);
                assert!(
                    (r.passes[0] - cf.eta).abs() < 1e-6,
                    "{tau_b}: {} {}",
                    r.passes[0],
                    cf.eta
                );
            }
            // Settled totals agree with a round trip well below the longest one (40 T*).
            let a = reflections(
                &l,
                1e10,
                steps_per_trip(1e10, None),
                Stop::Settled(1e-6),
                &mut ring,
            );
            let b = reflections(
                &l,
                40.0,
                steps_per_trip(40.0, None),
                Stop::Settled(1e-6),
                &mut ring,
            );
            assert!((a.eta_total - b.eta_total).abs() < 1e-6, "{a:?} {b:?}");
        }
    }

    #[test]
    fn the_short_bit_limit_has_the_analytic_rigid_rock_values() {
        // lambda = 0: loading is the undamped v'' + kappa v = 0, v = cos(sqrt(kappa) tau),
        // f = -sqrt(kappa) sin(...): the turn at tau_p = pi/(2 sqrt kappa) with f = -sqrt(kappa).
        // Elastic unloading on gamma kappa gives back f^2/(2 gamma kappa) = 1/(2 gamma): the
        // hammer leaves at v = -1/sqrt(gamma), eta = 1 - 1/gamma, all of it dissipated.
        // gamma = inf keeps everything: eta = 1.
        for kappa in [0.04, 1.0, 25.0] {
            for gamma in [1.0, 4.0, 100.0, INF] {
                let r = short_bit_limit(&law(kappa, 0.0, gamma), 1e-6);
                let what = format!("kappa {kappa} gamma {gamma}");
                assert_eq!(r.stop, StopReason::ShortBitLimit);
                assert!(
                    (r.tau_p - std::f64::consts::FRAC_PI_2 / kappa.sqrt()).abs() < 1e-9,
                    "{what}: {r:?}"
                );
                assert!(
                    (r.ft_max - kappa.sqrt()).abs() < 1e-9 * kappa.sqrt(),
                    "{what}"
                );
                assert!(
                    (r.eta_total - (1.0 - 1.0 / gamma)).abs() < 1e-9,
                    "{what}: {r:?}"
                );
                assert!(
                    (r.hammer_velocity + (1.0 / gamma).sqrt()).abs() < 1e-9,
                    "{what}"
                );
                assert!(r.eta_rad.abs() < 1e-12);
            }
        }
        // lambda > 0, gamma = inf: the locked interface turns the hammer's remaining energy
        // into radiation; the dissipated part is the peak force squared over kappa.
        for (kappa, lambda) in [(1.0, 0.3), (0.05, 2.0), (400.0, 0.1)] {
            let r = short_bit_limit(&law(kappa, lambda, INF), 1e-6);
            assert!(
                (r.eta_total - 1.0).abs() < 1e-12 && r.rebound == 0.0,
                "{r:?}"
            );
            assert!((r.eta_frag - r.ft_max * r.ft_max / kappa).abs() < 1e-12);
        }
    }

    #[test]
    fn the_short_bit_limit_branch_solves_its_equation() {
        // LinearBranch::at against a fine classical Runge-Kutta integration of
        // v' = f, f' = -k (v + lambda f), in the three cases of the roots.
        for (k, lambda) in [(1.0, 0.3), (4.0, 1.0), (100.0, 0.5)] {
            let b = LinearBranch::new(k, lambda);
            let rhs = |v: f64, f: f64| (f, -k * (v + lambda * f));
            let (mut v, mut f) = (0.7, -0.2);
            let n = 200_000;
            let s = 1.3;
            let h = s / n as f64;
            for _ in 0..n {
                let k1 = rhs(v, f);
                let k2 = rhs(v + 0.5 * h * k1.0, f + 0.5 * h * k1.1);
                let k3 = rhs(v + 0.5 * h * k2.0, f + 0.5 * h * k2.1);
                let k4 = rhs(v + h * k3.0, f + h * k3.1);
                v += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                f += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            }
            let (ve, fe) = b.at(0.7, -0.2, s);
            assert!(
                (ve - v).abs() < 1e-10 && (fe - f).abs() < 1e-9,
                "k {k}: {ve} {v} {fe} {f}"
            );
        }
    }

    #[test]
    fn short_bits_approach_the_limit_with_rigid_unloading() {
        // The bit's mass is tau_b/2 of the hammer's: as it vanishes the time-stepped run
        // tends to the mass-less link, which delivers everything for gamma = inf (η = 1).
        let mut ring = BitRing::new();
        for (kappa, lambda) in [(1.0, 0.3), (5.0, 1.0)] {
            let l = law(kappa, lambda, INF);
            let lim = short_bit_limit(&l, 1e-6);
            for tau_b in [0.05, 0.02] {
                let r = reflections(
                    &l,
                    tau_b,
                    steps_per_trip(tau_b, None),
                    Stop::Settled(1e-6),
                    &mut ring,
                );
                assert_eq!(r.stop, StopReason::Settled);
                assert!(
                    (r.eta_total - lim.eta_total).abs() < 2e-5,
                    "tau_b {tau_b}: {r:?}"
                );
            }
            // Below TAU_B_SHORT the limit itself is returned.
            let r = reflections(&l, 1e-6, 64, Stop::Settled(1e-6), &mut ring);
            assert_eq!(r.stop, StopReason::ShortBitLimit);
            assert_eq!(r.eta_total, lim.eta_total);
        }
    }

    #[test]
    fn the_shortcuts_change_the_results_by_rounding_only() {
        // The reference is every step in full. Soft interfaces whose bit flies free for
        // dozens of round trips between contacts, or chatters on the rock, stiffer ones
        // whose hammer leaves and strikes again, and stiff ones locked under the hammer.
        let mut ring = BitRing::new();
        let (mut full_steps, mut fast_steps) = (0, 0);
        for (kappa, lambda) in [
            (0.01, 0.66),
            (0.048, 0.447),
            (0.0122, 0.255),
            (0.02, 0.3),
            (0.1, 0.5),
            (1.0, 0.7),
            (10.0, 0.5),
            (100.0, 0.2),
            // lambda > 1: a locked interface reflects tension, which pulls the bit off the
            // hammer.
            (10.0, 2.0),
            (1.0, 3.0),
        ] {
            for gamma in [INF, 3.0] {
                for (d, stop) in [
                    (128, Stop::Settled(1e-6)),
                    (512, Stop::Settled(1e-6)),
                    (128, Stop::Passes(200)),
                ] {
                    let what =
                        format!("kappa {kappa} lambda {lambda} gamma {gamma} D {d} {stop:?}");
                    let l = law(kappa, lambda, gamma);
                    let fast = run(&l, Top::Rigid, 4.0, d, stop, &mut ring, true);
                    let full = run(&l, Top::Rigid, 4.0, d, stop, &mut ring, false);
                    let counts = |r: &Reflections| {
                        (r.passes.len(), r.steps, r.separations, r.recontacts, r.stop)
                    };
                    assert_eq!(counts(&fast), counts(&full), "{what}");
                    for (x, y) in [
                        (fast.eta_total, full.eta_total),
                        (fast.eta_frag, full.eta_frag),
                        (fast.eta_rad, full.eta_rad),
                        (fast.rebound, full.rebound),
                        (fast.residual, full.residual),
                        (fast.ft_max, full.ft_max),
                        (fast.hammer_velocity, full.hammer_velocity),
                    ] {
                        assert!((x - y).abs() < 1e-9, "{what}: {x} against {y}");
                    }
                    // Rounding moves the late, grazing contacts of (0.02, 0.3) a little in
                    // time (their split between two passes by 7e-9 at D = 512).
                    for (x, y) in fast.passes.iter().zip(&full.passes) {
                        assert!((x - y).abs() < 1e-7, "{what}: pass {x} against {y}");
                    }
                    assert!((fast.defect - full.defect).abs() < 1e-10, "{what}");
                    assert_eq!(full.stepped, full.steps, "{what}");
                    (full_steps, fast_steps) = (full_steps + full.steps, fast_steps + fast.stepped);
                }
            }
        }
        // Most of these runs' steps are free flight: far fewer are computed.
        assert!(4 * fast_steps < full_steps, "{fast_steps} of {full_steps}");
    }

    #[test]
    fn a_locked_step_leaves_a_hammer_that_separates_in_it_to_the_full_step() {
        // The up-going wave rises within the step so that the hammer's force turns tensile
        // (the hammer leaves the bit) while the incident wave, and so the locked interface,
        // stays compressive: only the hammer's guard sends this step to the full one.
        let l = law(10.0, 0.5, INF);
        let (d, h) = (64, 4.0 / 64.0);
        let mut ring = BitRing::new();
        ring.ends = vec![0.0; 2 * d];
        ring.held = vec![[0.0; 2]; d];
        let k = d + 3;
        ring.ends[2 * (k % d) + 1] = 0.3;
        let hammer = Hammer {
            v: 0.55,
            gap: 0.0,
            contact: true,
            separations: 0,
            recontacts: 0,
        };
        let mut bri = Solver::new();
        bri.contact = Contact {
            f: -0.7,
            p: 1.0,
            p_max: 1.0,
            regime: Regime::Locked,
        };
        let full = phis(h);
        // The full step: the hammer leaves, and f_i stays compressive.
        let (mut hm, mut up, mut down) = (hammer, Pieces::new(), Pieces::new());
        up.reset(0.0);
        up.end(h, 0.3);
        hammer_wave(&mut hm, h, &up, &full, &mut down);
        assert!(!hm.contact && down.a[0] < 0.0 && down.b[down.n - 1] < 0.0);
        // Past the hammer's guard, the step in one piece would end at f1 > 0 with f_i
        // compressive, which the interface's check lets through.
        let f0 = -hammer.v;
        let f1 = f0 + (2.0 * 0.3 / h - f0) * h * full[1];
        assert!(f1 > 0.0 && bri.locked_through(&l, f0, 0.3 - (2.0 * 0.3 - f1)));
        let mut hm = hammer;
        let (mut defect, mut e, mut u) = (0.0, 0.0, 0.0);
        let before = bri;
        let taken = locked_step(
            &l,
            &mut hm,
            &mut bri,
            &mut ring,
            (k, d, h),
            &full,
            &mut defect,
            [&mut e, &mut u],
        );
        assert!(!taken);
        assert_eq!(
            (hm, bri.contact, defect, e, u),
            (hammer, before.contact, 0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn a_bit_that_drifts_back_for_many_round_trips_settles() {
        // A soft interface whose bit leaves the rock and comes back at almost no speed, again
        // and again: more round trips than may be stepped, most of them free flight taken at
        // once (142 665 passes at 2 048 steps per trip, a point of the 48 x 48 map). It settles
        // (the bit flies free for ever), and its energy balance closes.
        let mut ring = BitRing::new();
        let r = reflections(
            &law(0.01, 31.0 / 47.0, INF),
            4.0,
            2048,
            Stop::Settled(1e-6),
            &mut ring,
        );
        assert_eq!(r.stop, StopReason::Settled, "{} passes", r.passes.len());
        assert!(r.passes.len() > MAX_PASSES && r.stepped < MAX_PASSES * 512 / 10);
        let sum = r.eta_total + r.rebound + r.residual + r.defect;
        assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        assert!(r.residual > 1e-3 && r.passes.iter().all(|&e| e >= -1e-12));
    }

    #[test]
    fn runs_are_bounded() {
        // Every run stops within MAX_STEPS computed steps and MAX_PASSES passes: a fixed
        // number of passes on the longest ring, and a case that never settles. Step by step
        // it stops on the steps; its free flights taken at once, it can run all its passes.
        let mut ring = BitRing::new();
        let l = law(1.0, 0.0, 1.0); // no dissipation, no radiation: it rings for ever
        let stop = Stop::Passes(MAX_PASSES);
        for free in [false, true] {
            let r = run(
                &l,
                Top::Rigid,
                2.0,
                MAX_STEPS_PER_TRIP,
                stop,
                &mut ring,
                free,
            );
            assert!(r.stepped <= MAX_STEPS && r.passes.len() <= MAX_PASSES);
            assert!(r.stepped < r.steps || !free);
            let expected = if free {
                StopReason::Passes
            } else {
                StopReason::Cap
            };
            assert_eq!(r.stop, expected, "free flights at once: {free}");
        }
    }
}

//! The elastic hammer at the top of the bit (docs/model.md §8): a uniform bar of impedance
//! `z = Z_h/Z` times the bit's, its mass `m_h` the unit, so that its round trip
//! `2 L_h/c_h` is `tau_h = 2/z` T* (`T* = m_h/Z = Z_h L_h/(c_h Z)`, docs/model.md §2).
//!
//! The hammer is a second delay line. Its state is the down-going wave `g` it brings to the
//! joint over the next round trip (the down-going wave in the bar now, and the up-going one,
//! which comes back from the free top end with its sign changed): the joint sends `g_u` up,
//! and `-g_u` arrives back `tau_h` later. It starts as the unstressed bar moving at `V0`:
//! `g = -z/2` (force `g + g_u = 0`, velocity `(g_u - g)/z = 1`). Its energy is `int g^2/z`
//! and its momentum `-int g`, over the next round trip: its rigid motion (the mean velocity) is
//! part of its waves.
//!
//! At the joint, in contact (force and velocity continuous, `f_u` the bit's up-going wave):
//! `f_d = ((z - 1) f_u + 2 g)/(1 + z)` (down the bit), `g_u = (2 z f_u + (1 - z) g)/(1 + z)`
//! (up the hammer), force `2 (z f_u + g)/(1 + z)`; `f_d^2 + g_u^2/z = f_u^2 + g^2/z` exactly.
//! The contact carries no tension: where `z f_u + g` turns positive the two ends are free,
//! `f_d = -f_u` and `g_u = -g`, and the gap opens at `2 f_u + 2 g/z` (bit end `2 f_u`, hammer
//! end `-2 g/z`), a quadratic on a linear piece, until its rising root: contact again, both
//! outgoing waves jumping to their contact values (nodes of the waves).
//!
//! The joint is memoryless and linear, so the waves it emits are exact on the linear pieces it
//! is given. The hammer's wave is kept as nodes at their exact times; a step of the bit then
//! takes it over its own window `[k h, (k+1) h]`, which `tau_h` shifts against the steps the
//! wave was emitted on: the jumps stay nodes, kinks inside the window are resampled by the
//! chord between the nodes kept (second order; none at all where `tau_h/h` is a whole
//! number), and the energy that changes is added to the sampling defect.

use std::collections::VecDeque;

use super::{lin2, Hammer, Pieces};
use crate::model::transient::{first_rise_root, MAX_SUBSTEPS};

/// A node of the hammer's wave: its time and the values on either side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Node {
    t: f64,
    left: f64,
    right: f64,
}

/// Two limits further apart than this (relative to their size) are a jump of the wave, kept
/// as a node; closer, a kink that the next window resamples.
const JUMP_REL: f64 = 1e-9;

fn is_jump(left: f64, right: f64) -> bool {
    (left - right).abs() > JUMP_REL * (left.abs() + right.abs())
}

/// The elastic hammer's contact state (its waves are in the ring, [`Node`]s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Bar {
    pub z: f64,
    pub tau_h: f64,
    /// Gap between the hammer's bottom end and the bit's top end, units of U*.
    pub gap: f64,
    pub contact: bool,
    pub separations: usize,
    pub recontacts: usize,
}

/// The hammer's state read from its wave: energy `int g^2/z`, momentum `-int g` (its mean
/// velocity, the mass being 1), and the reach `max_s int_0^s (v_e - p)` of its bottom end,
/// free, beyond its mean motion (`v_e = -2 g/z`, periodic over the round trip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BarState {
    pub energy: f64,
    pub momentum: f64,
    pub reach: f64,
}

/// The round trip a bit of round trip `tau_b` is run with under a hammer of round trip
/// `tau_h`: as for the rigid hammer ([`super::TAU_B_LONG`]) but plus the hammer's round trip,
/// for the wave of a long hammer (`z < 1`: one step `2/z` long) to end before it comes back;
/// and at least `tau_h` over [`super::MAX_STEPS_PER_TRIP`] (a bit shorter than that, less than
/// 2^-21 of the hammer's mass, is run as that one).
pub(super) fn round_trip(tau_b: f64, tau_h: f64) -> f64 {
    tau_b
        .min(super::TAU_B_LONG + tau_h)
        .max(tau_h / super::MAX_STEPS_PER_TRIP as f64)
}

/// Fewest and most steps per bit round trip for a hammer of round trip `tau_h` on a bit of
/// round trip `tau_b`, asked `d`: at least one step per hammer round trip (a step's window of
/// the hammer's wave was emitted before it), at most [`super::MAX_STEPS_PER_TRIP`] steps per
/// hammer round trip (the hammer's delay line is bounded as the bit's).
pub(super) fn steps_for(d: usize, tau_b: f64, tau_h: f64) -> usize {
    let most = ((tau_b / tau_h) * super::MAX_STEPS_PER_TRIP as f64).floor();
    let least = (tau_b / tau_h).ceil();
    (d as f64).min(most).max(least).max(1.0) as usize
}

impl Bar {
    /// The hammer at impact: in contact, moving at V0, unstressed (`g = -z/2`).
    pub fn new(z: f64, nodes: &mut VecDeque<Node>) -> Self {
        let tau_h = 2.0 / z;
        nodes.clear();
        let g = -0.5 * z;
        nodes.push_back(Node {
            t: 0.0,
            left: g,
            right: g,
        });
        nodes.push_back(Node {
            t: tau_h,
            left: g,
            right: g,
        });
        Bar {
            z,
            tau_h,
            gap: 0.0,
            contact: true,
            separations: 0,
            recontacts: 0,
        }
    }

    /// One step `k` of the bit (length `h`): the hammer's wave over the step into `gd`, the
    /// joint with the up-going wave `up` into `down` (and the hammer's up-going wave `gu`,
    /// stored back). Returns the step's sampling defect (energy of the hammer's stored wave
    /// over the window less that of its resampled pieces).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        nodes: &mut VecDeque<Node>,
        k: usize,
        h: f64,
        up: &Pieces,
        gd: &mut Pieces,
        gu: &mut Pieces,
        down: &mut Pieces,
    ) -> f64 {
        let t0 = k as f64 * h;
        let defect = window(nodes, t0, h, gd) / self.z;
        self.joint(h, up, gd, down, gu);
        // -g_u comes back after tau_h.
        let base = t0 + self.tau_h;
        for i in 0..gu.n {
            let left = if i == 0 { -gu.a[0] } else { -gu.b[i - 1] };
            push(nodes, base + gu.s[i], left, -gu.a[i]);
        }
        let end = -gu.b[gu.n - 1];
        push(nodes, (k + 1) as f64 * h + self.tau_h, end, end);
        defect
    }

    /// The joint over one step, on the union of the nodes of `up` and `gd`.
    fn joint(&mut self, h: f64, up: &Pieces, gd: &Pieces, down: &mut Pieces, gu: &mut Pieces) {
        let mut out = Out {
            started: false,
            d: 0.0,
            g: 0.0,
        };
        let (mut i, mut j) = (0, 0);
        let mut s = 0.0;
        while i < up.n && j < gd.n {
            let e = up.s[i + 1].min(gd.s[j + 1]);
            if e > s {
                let u = |x: f64| at(up, i, x);
                let g = |x: f64| at(gd, j, x);
                self.span(s, e, (u(s), u(e)), (g(s), g(e)), &mut out, down, gu);
                s = e;
            }
            if up.s[i + 1] <= s {
                i += 1;
            }
            if gd.s[j + 1] <= s {
                j += 1;
            }
        }
        if !out.started {
            down.reset(0.0);
            gu.reset(0.0);
        }
        down.end(h, out.d);
        gu.end(h, out.g);
    }

    /// The joint over `[sa, sb]`, `f_u` and `g` linear on it (module doc).
    #[allow(clippy::too_many_arguments)]
    fn span(
        &mut self,
        sa: f64,
        sb: f64,
        (ua, ub): (f64, f64),
        (ga, gb): (f64, f64),
        out: &mut Out,
        down: &mut Pieces,
        gu: &mut Pieces,
    ) {
        let z = self.z;
        let len = sb - sa;
        let (du, dg) = ((ub - ua) / len, (gb - ga) / len);
        // Contact: f_d and g_u from f_u and g.
        let fd = |u: f64, g: f64| ((z - 1.0) * u + 2.0 * g) / (1.0 + z);
        let fg = |u: f64, g: f64| (2.0 * z * u + (1.0 - z) * g) / (1.0 + z);
        let mut x = 0.0;
        for sub in 0..MAX_SUBSTEPS {
            let rem = len - x;
            if rem <= 0.0 {
                break;
            }
            let last = sub + 1 == MAX_SUBSTEPS;
            let (u, g) = (ua + du * x, ga + dg * x);
            if self.contact {
                // The joint force, 2 (z f_u + g)/(1 + z), compressive while <= 0.
                let f0 = z * u + g;
                if f0 > 0.0 {
                    self.contact = false;
                    self.separations += 1;
                    continue;
                }
                let f1 = z * (u + du * rem) + g + dg * rem;
                let (mut l, mut sep) = (rem, false);
                if !last && f1 > 0.0 {
                    l = (rem * (-f0 / (f1 - f0))).clamp(0.0, rem);
                    sep = true;
                }
                let (ue, ge) = (u + du * l, g + dg * l);
                let (d1, g1) = if sep {
                    (-ue, -ge)
                } else {
                    (fd(ue, ge), fg(ue, ge))
                };
                out.emit(sa + x, (fd(u, g), d1), (fg(u, g), g1), down, gu);
                if sep {
                    self.contact = false;
                    self.separations += 1;
                }
                x += l;
            } else {
                // Both ends free; the gap opens at 2 f_u + 2 g/z.
                let b = 2.0 * (u + g / z);
                let c = du + dg / z;
                let (mut l, mut touch) = (rem, false);
                if !last {
                    if let Some(r) = first_rise_root(-self.gap, -b, -c, rem) {
                        l = r;
                        touch = true;
                    }
                }
                let (ue, ge) = (u + du * l, g + dg * l);
                self.gap = if touch {
                    0.0
                } else {
                    (self.gap + b * l + c * l * l).max(0.0)
                };
                out.emit(sa + x, (-u, -ue), (-g, -ge), down, gu);
                if touch && z * ue + ge <= 0.0 {
                    // Contact again: the next piece starts at the contact values, a jump.
                    self.contact = true;
                    self.recontacts += 1;
                }
                x += l;
            }
        }
    }

    /// Energy, momentum and reach of the hammer from time `t` on ([`BarState`]).
    pub fn state(&self, nodes: &VecDeque<Node>, t: f64) -> BarState {
        let (mut e, mut imp) = (0.0, 0.0);
        for_each(nodes, t, |len, a, b| {
            e += lin2(len, a, b);
            imp += 0.5 * len * (a + b);
        });
        let p = -imp;
        // int_0^s (v_e - p) with v_e = -2 g/z: a quadratic on each piece, largest at an end
        // or where v_e = p.
        let z = self.z;
        let (mut i0, mut reach) = (0.0f64, 0.0f64);
        for_each(nodes, t, |len, a, b| {
            let (w0, w1) = (-2.0 * a / z - p, -2.0 * b / z - p);
            if w0 > 0.0 && w1 < 0.0 {
                let xs = len * w0 / (w0 - w1);
                reach = reach.max(i0 + 0.5 * w0 * xs);
            }
            i0 += 0.5 * len * (w0 + w1);
            reach = reach.max(i0);
        });
        BarState {
            energy: e / z,
            momentum: p,
            reach,
        }
    }

    /// The hammer as the stop rule sees it (docs/model.md §8): a mass coasting at its mean
    /// velocity, its gap less the reach of its bottom end.
    pub fn as_mass(&self, st: &BarState) -> Hammer {
        Hammer {
            v: st.momentum,
            gap: self.gap - st.reach,
            contact: self.contact,
            separations: self.separations,
            recontacts: self.recontacts,
        }
    }
}

/// Where the joint's outgoing waves are: each span a linear piece of both.
struct Out {
    started: bool,
    d: f64,
    g: f64,
}

impl Out {
    fn emit(
        &mut self,
        s: f64,
        (d0, d1): (f64, f64),
        (g0, g1): (f64, f64),
        down: &mut Pieces,
        gu: &mut Pieces,
    ) {
        if self.started {
            down.jump(s, self.d, d0);
            gu.jump(s, self.g, g0);
        } else {
            down.reset(d0);
            gu.reset(g0);
            self.started = true;
        }
        (self.d, self.g) = (d1, g1);
    }
}

/// Piece `i` of `p` at `x` (linear).
fn at(p: &Pieces, i: usize, x: f64) -> f64 {
    let (s0, s1) = (p.s[i], p.s[i + 1]);
    if s1 > s0 {
        p.a[i] + (p.b[i] - p.a[i]) * ((x - s0) / (s1 - s0))
    } else {
        p.a[i]
    }
}

/// Appends a node; one at the time of the last is a jump to `right` there.
fn push(nodes: &mut VecDeque<Node>, t: f64, left: f64, right: f64) {
    if let Some(last) = nodes.back_mut() {
        if t <= last.t {
            last.right = right;
            return;
        }
    }
    nodes.push_back(Node { t, left, right });
}

/// The stored wave between nodes `a` and `b` at `t`.
fn lerp(a: &Node, b: &Node, t: f64) -> f64 {
    if b.t > a.t {
        a.right + (b.left - a.right) * ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0)
    } else {
        b.left
    }
}

/// The hammer's wave over `[t0, t0 + h]` into `p`: its jumps as nodes, linear between them
/// (module doc). Drops the nodes before the window. Returns `int g^2` of the stored wave over
/// the window less that of `p`.
fn window(nodes: &mut VecDeque<Node>, t0: f64, h: f64, p: &mut Pieces) -> f64 {
    while nodes.len() > 2 && nodes[1].t <= t0 {
        nodes.pop_front();
    }
    let t1 = t0 + h;
    let start = if nodes[0].t >= t0 {
        nodes[0].right
    } else {
        lerp(&nodes[0], &nodes[1], t0)
    };
    p.reset(start);
    let (mut tp, mut vp) = (t0, start);
    let mut exact = 0.0;
    let mut i = 1;
    loop {
        let Some(nd) = nodes.get(i).copied() else {
            // Not reached (the wave is stored a round trip ahead, tau_h >= h): held level.
            exact += lin2(t1 - tp, vp, vp);
            p.end(h, vp);
            break;
        };
        if nd.t >= t1 {
            let end = lerp(&nodes[i - 1], &nd, t1);
            exact += lin2(t1 - tp, vp, end);
            p.end(h, end);
            break;
        }
        if nd.t > tp {
            exact += lin2(nd.t - tp, vp, nd.left);
        }
        if is_jump(nd.left, nd.right) {
            p.jump((nd.t - t0).max(0.0), nd.left, nd.right);
        }
        (tp, vp) = (nd.t.max(t0), nd.right);
        i += 1;
    }
    exact - p.energy()
}

/// The linear pieces of the stored wave from `t` on, in order: `piece(len, a, b)`.
fn for_each(nodes: &VecDeque<Node>, t: f64, mut piece: impl FnMut(f64, f64, f64)) {
    let mut prev: Option<(f64, f64)> = None;
    for w in 0..nodes.len().saturating_sub(1) {
        let (a, b) = (nodes[w], nodes[w + 1]);
        if b.t <= t {
            continue;
        }
        let (t0, v0) = match prev {
            Some(x) => x,
            None if a.t >= t => (a.t, a.right),
            None => (t, lerp(&a, &b, t)),
        };
        piece(b.t - t0, v0, b.left);
        prev = Some((b.t, b.right));
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::law;
    use super::super::{
        reflections, reflections_with, steps_per_trip, BitRing, Pieces, Reflections, Stop, Top,
        MAX_STEPS_PER_TRIP,
    };
    use super::*;
    use crate::model::pulse::{Pulse, Steps};
    use crate::model::transient::transient;

    const INF: f64 = f64::INFINITY;

    fn balance(r: &Reflections) -> f64 {
        r.eta_total + r.rebound + r.residual + r.defect - 1.0
    }

    /// The stepped:z staircase of docs/model.md §2 at `t` (inside a step): `-z/(1+z) R^k` on
    /// `[2k/z, 2(k+1)/z]`, `R = (z-1)/(z+1)`; for `z <= 1` the first step only.
    fn staircase(z: f64, t: f64) -> f64 {
        let k = (t * z / 2.0).floor();
        let r = (z - 1.0) / (z + 1.0);
        if z <= 1.0 && k >= 1.0 {
            0.0
        } else {
            -z / (1.0 + z) * r.powf(k)
        }
    }

    /// A piece of a wave: `(t0, t1, a, b)`.
    type Piece = (f64, f64, f64, f64);

    /// The hammer's down-going wave onto a bit from which nothing returns, `n` steps of `h`:
    /// pieces `(t0, t1, a, b)`, and the hammer at the end.
    fn on_an_endless_bit(z: f64, h: f64, n: usize) -> (Vec<Piece>, Bar, BarState) {
        let mut nodes = VecDeque::new();
        let mut bar = Bar::new(z, &mut nodes);
        let (mut up, mut gd, mut gu, mut down) =
            (Pieces::new(), Pieces::new(), Pieces::new(), Pieces::new());
        let mut wave = Vec::new();
        let mut defect = 0.0;
        for k in 0..n {
            up.reset(0.0);
            up.end(h, 0.0);
            defect += bar.step(&mut nodes, k, h, &up, &mut gd, &mut gu, &mut down);
            for i in 0..down.n {
                let t = k as f64 * h;
                wave.push((t + down.s[i], t + down.s[i + 1], down.a[i], down.b[i]));
            }
        }
        // A piecewise-constant wave is resampled exactly.
        assert!(defect.abs() < 1e-12, "z {z}: defect {defect}");
        let st = bar.state(&nodes, n as f64 * h);
        (wave, bar, st)
    }

    #[test]
    fn on_an_endless_bit_the_hammer_sends_the_stepped_staircase() {
        // Nothing comes back up the bit (f_u = 0): the joint must send down exactly the
        // staircase of docs/model.md §2, steps 2/z long, first -z/(1+z), each later one R
        // times the one before (z > 1), or one step and the hammer leaving at (z-1)/(z+1)
        // (z <= 1) with all the energy the step did not carry, ((1-z)/(1+z))^2 of the
        // impact energy. Both with steps that divide the hammer's round trip and with steps
        // that do not (the jumps fall inside steps). Momentum: the impulse sent down plus the
        // hammer's momentum is the initial 1 (m_h V0).
        for (z, h) in [
            (4.0f64, 0.01f64),
            (4.0, 0.0123),
            (1.7, 0.007),
            (50.0, 0.001),
            (1.0, 0.01),
            (0.5, 0.03),
            (0.25, 0.0171),
        ] {
            let tau_h = 2.0 / z;
            let n = ((12.0 * tau_h).max(30.0) / h) as usize;
            let (wave, bar, st) = on_an_endless_bit(z, h, n);
            let mut impulse = 0.0;
            let mut energy = 0.0;
            for &(t0, t1, a, b) in &wave {
                if t1 - t0 < 1e-12 {
                    continue;
                }
                let want = staircase(z, 0.5 * (t0 + t1));
                assert!(
                    (a - want).abs() < 1e-12 && (b - want).abs() < 1e-12,
                    "z {z} h {h} [{t0}, {t1}]: {a} {b}, want {want}"
                );
                impulse -= 0.5 * (t1 - t0) * (a + b);
                energy += lin2(t1 - t0, a, b);
            }
            assert!(
                (impulse + st.momentum - 1.0).abs() < 1e-12,
                "z {z}: {impulse}"
            );
            assert!((energy + st.energy - 0.5).abs() < 1e-12, "z {z}: {energy}");
            if z <= 1.0 {
                let r = (z - 1.0) / (z + 1.0);
                assert!((st.momentum - r).abs() < 1e-12, "z {z}: {st:?}");
                assert!((2.0 * st.energy - r * r).abs() < 1e-12, "z {z}: {st:?}");
                assert!(
                    z == 1.0 || (!bar.contact && bar.separations == 1),
                    "{bar:?}"
                );
            } else {
                assert!(bar.contact && bar.separations == 0, "{bar:?}");
            }
        }
    }

    #[test]
    fn the_step_bounds_keep_both_delay_lines_finite() {
        // At least one step per hammer round trip, at most the ring's bound per hammer trip.
        assert_eq!(steps_for(64, 4.0, 1.0), 64);
        assert_eq!(steps_for(64, 100.0, 0.01), 10_000);
        let tau_b = round_trip(1e-9, 2.0);
        let d = steps_for(64, tau_b, 2.0);
        assert!(d >= 1 && 2.0 / (tau_b / d as f64) <= MAX_STEPS_PER_TRIP as f64 * 1.000001);
        assert_eq!(round_trip(1e9, 2.0), 102.0);
    }

    #[test]
    fn energy_balances_with_an_elastic_hammer() {
        // eta_total (interface) + rebound (the hammer's waves) + residual (bit and interface)
        // + defect (the summed sampling differences) = 1, each computed on its own; hammers
        // heavier and lighter than the bit's impedance, steps that do and do not divide the
        // hammer's round trip, a fixed number of passes and runs until settled.
        let mut ring = BitRing::new();
        for (kappa, lambda, gamma) in [(1.0, 0.0, INF), (0.2, 0.3, INF), (5.0, 0.1, 3.0)] {
            for z in [0.3, 1.0, 2.0, 7.3, 50.0] {
                for tau_b in [0.7, 3.0, 12.0] {
                    let l = law(kappa, lambda, gamma);
                    let what =
                        format!("kappa {kappa} lambda {lambda} gamma {gamma} z {z} tau_b {tau_b}");
                    let d = steps_per_trip(tau_b, None);
                    let r =
                        reflections_with(&l, Top::Bar { z }, tau_b, d, Stop::Passes(6), &mut ring);
                    assert!(balance(&r).abs() < 1e-9, "{what}: {r:?}");
                    assert!(r.passes.iter().all(|&e| e >= -1e-12), "{what}");
                    assert!(r.defect.abs() < 1e-3, "{what}: {r:?}");
                    let r = reflections_with(
                        &l,
                        Top::Bar { z },
                        tau_b,
                        d,
                        Stop::Settled(1e-6),
                        &mut ring,
                    );
                    assert!(balance(&r).abs() < 1e-9, "{what}: {r:?}");
                    assert!(r.eta_total <= 1.0 + 1e-6, "{what}: {r:?}");
                }
            }
        }
    }

    #[test]
    fn the_first_pass_on_a_long_bit_is_the_single_pass_of_the_stepped_wave() {
        // Until the reflected wave returns the hammer sends stepped:z (docs/model.md §2), so
        // pass 1 on a long bit is the single pass over that wave; at z = 1 it is the
        // rectangle rect:2 normalised to the impact energy (amplitude 1/2). Same interface
        // solver on both sides, its steps set by the runs: both second order.
        let mut ring = BitRing::new();
        let tau_b = 30.0;
        for (kappa, lambda, gamma) in [(1.0, 0.0, INF), (0.3, 0.5, INF), (2.0, 0.2, 3.0)] {
            let l = law(kappa, lambda, gamma);
            for z in [1.0, 3.0, 0.5] {
                let r = reflections_with(
                    &l,
                    Top::Bar { z },
                    tau_b,
                    30_000,
                    Stop::Passes(1),
                    &mut ring,
                );
                let single = transient(
                    &l,
                    &Pulse::Stepped { ratio: z }.incident(Steps::Fixed(20_000)),
                    None,
                );
                assert!(
                    (r.passes[0] - single.eta).abs() < 1e-6,
                    "z {z}: {} {}",
                    r.passes[0],
                    single.eta
                );
                if z == 1.0 {
                    let rect = transient(
                        &l,
                        &Pulse::Rect { duration: 2.0 }.incident(Steps::Fixed(20_000)),
                        None,
                    );
                    assert!(
                        (r.passes[0] - rect.eta).abs() < 1e-6,
                        "{} {}",
                        r.passes[0],
                        rect.eta
                    );
                }
            }
        }
    }

    #[test]
    fn a_stiff_heavy_hammer_tends_to_the_rigid_one() {
        // z -> inf at fixed mass: the staircase tends to exp (docs/model.md §2) and the bar to
        // the rigid mass, over all the passes. Steps of 1e-3 divide every round trip here.
        let mut ring = BitRing::new();
        for (l, tau_b) in [
            (law(1.0, 0.3, INF), 4.0),
            (law(2.0, 0.2, 3.0), 2.5),
            (law(0.5, 1.0, INF), 3.0),
        ] {
            let d = (tau_b / 1e-3) as usize;
            let rigid = reflections(&l, tau_b, d, Stop::Passes(8), &mut ring);
            let mut last = f64::INFINITY;
            for z in [12.5, 50.0, 200.0, 1000.0] {
                let r = reflections_with(&l, Top::Bar { z }, tau_b, d, Stop::Passes(8), &mut ring);
                let diff = (r.eta_total - rigid.eta_total)
                    .abs()
                    .max((r.rebound - rigid.rebound).abs());
                assert!(diff < last, "z {z}: {diff} after {last}");
                last = diff;
            }
            assert!(last < 1e-2, "{last}");
        }
    }

    #[test]
    fn the_defect_and_the_efficiency_converge_at_second_order() {
        // The defect (energy emitted less energy of the stored pieces, bit and hammer) is
        // O(h^2), and so is the error of eta_total: 4x smaller per halving of the step
        // (>= 3.5x asserted; eta by the differences of successive runs). For the defect this
        // holds where the hammer's round trip is a whole number of steps (z = 2, 3 on
        // tau_b = 4: its wave is never resampled) and the interface is elastic. Where it is
        // not (z = 7.3) the hammer's wave is resampled each round trip by a fraction of a step
        // that changes with the step, and the defect is O(h^2) in size only (within 100x the
        // finest at the coarsest, 4^3 for exact ratios of 4: -4.9e-3, -2.4e-3, -4.8e-4,
        // -2.0e-4 at gamma = 3), as is that of rigid unloading, whose locked contact leaves a
        // defect that changes sign (-1.3e-5, 1.2e-5, 7.7e-6, 1.7e-6 at z = 2); eta converges
        // at second order in every case.
        let mut ring = BitRing::new();
        let ds = [120, 240, 480, 960];
        for (l, z) in [
            (law(2.0, 0.2, 3.0), 2.0),
            (law(5.0, 0.5, 1.5), 3.0),
            (law(1.0, 0.3, INF), 2.0),
            (law(1.0, 0.3, INF), 7.3),
            (law(2.0, 0.2, 3.0), 7.3),
        ] {
            let runs: Vec<Reflections> = ds
                .iter()
                .map(|&d| reflections_with(&l, Top::Bar { z }, 4.0, d, Stop::Passes(4), &mut ring))
                .collect();
            let defects: Vec<f64> = runs.iter().map(|r| r.defect).collect();
            let etas: Vec<f64> = runs.iter().map(|r| r.eta_total).collect();
            assert!(runs.iter().all(|r| balance(r).abs() < 1e-9));
            let finest = defects[3].abs();
            assert!(
                defects.iter().all(|d| d.abs() <= 100.0 * finest.max(1e-7)),
                "{defects:?}"
            );
            if z != 7.3 && l.gamma.is_finite() {
                for w in defects.windows(2) {
                    assert!(w[0].abs() / w[1].abs() >= 3.5, "{l:?} z {z}: {defects:?}");
                }
            }
            let steps: Vec<f64> = etas.windows(2).map(|w| (w[0] - w[1]).abs()).collect();
            for w in steps.windows(2) {
                assert!(w[0] / w[1] >= 3.5, "{l:?} z {z}: {etas:?}");
            }
        }
    }
}

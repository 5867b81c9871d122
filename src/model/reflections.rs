//! Beyond the first pass (MODEL.md §5): the rigid hammer, the bit as a delay line of round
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
//! Energy (units of the impact energy `m_h V0^2/2`): the interface is exact for the linear
//! incident wave it is given ([`super::transient`]) and the hammer is exact for the linear
//! up-going wave, but the waves in the bit are kept as node samples, linear in between, so the
//! energy of the wave a boundary emits and that of its samples differ: by O(h^2) for smooth
//! waves, by O(h) where the hammer comes back onto the bit inside a step (the force jumps
//! there and node samples smear the jump over one step; so do jumps of a rigid-unloading
//! interface, gamma = inf, at re-contact).
//! That difference is summed exactly, step by step (`defect`), so that
//! `eta_total + rebound + residual + defect = 1` holds to rounding with every term computed
//! on its own: the interface's work from its time integrals and memory, the hammer's kinetic
//! energy from its velocity, the bit's energy from the samples still in the ring. The defect
//! vanishes as the steps shrink (first order where there are such jumps). Keeping the jump
//! position in the ring (one more breakpoint per step) would make it second order throughout.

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

/// Runs the hammer, bit and interface for `tau_b` with `d` steps per round trip. `ring` is
/// the caller's scratch (resized to `2 d`; reuse it across cases to avoid allocation).
pub fn reflections(
    law: &Law,
    tau_b: f64,
    d: usize,
    stop: Stop,
    ring: &mut Vec<f64>,
) -> Reflections {
    let h = tau_b / d as f64;
    // Slot j % d holds interval j of f_r: (right limit at node j, left limit at node j+1).
    ring.clear();
    ring.resize(2 * d, 0.0);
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
            // The up-going wave at the top over [k, k+1]: interval k - d of f_r (nothing
            // before the front, which arrives at node d).
            let slot = k % d;
            let (u0, u1) = if k >= d {
                (ring[2 * slot], ring[2 * slot + 1])
            } else {
                (0.0, 0.0)
            };
            // Right limits at node k: the waves may jump at a node (the front's arrival).
            let fd0 = if hammer.contact { u0 - hammer.v } else { -u0 };
            let (fd1, emitted) = hammer_step(&mut hammer, h, u0, u1, &e_phi);
            defect += emitted - lin2(h, fd0, fd1);
            // The interface over [k, k+1] with f_i linear from fd0 to fd1.
            law.resolve(&mut bri.contact, fd0, (fd1 - fd0) / h);
            let fr0 = bri.contact.f - fd0;
            let refl0 = bri.tally.reflected();
            let ft1 = bri.step(law, k as f64 * h, h, fd0, fd1);
            let fr1 = ft1 - fd1;
            defect += (bri.tally.reflected() - refl0) - lin2(h, fr0, fr1);
            ring[2 * slot] = fr0;
            ring[2 * slot + 1] = fr1;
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

/// Energy of the up-going intervals not yet absorbed at the top: `k - d .. k`.
fn bit_energy(ring: &[f64], k: usize, d: usize, h: f64) -> f64 {
    let mut e = 0.0;
    for j in k.saturating_sub(d)..k {
        let slot = j % d;
        e += lin2(h, ring[2 * slot], ring[2 * slot + 1]);
    }
    e
}

/// Advances the hammer over one step with the up-going wave linear from `u0` to `u1`.
/// Returns the down-going wave at the step's end and the exact energy it carried into the
/// bit over the step, `int f_d^2` (module doc). `full` holds the phi functions of `z = h`.
fn hammer_step(hm: &mut Hammer, h: f64, u0: f64, u1: f64, full: &[f64; 5]) -> (f64, f64) {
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
            let p = if len == h { *full } else { phis(len) };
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
            }
            s += len;
        }
    }
    let u1 = u0 + du * h;
    let fd1 = if hm.contact { u1 - hm.v } else { -u1 };
    (fd1, emitted)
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
        let mut ring = Vec::new();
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
    fn the_sampling_defect_and_the_efficiency_converge_with_the_step() {
        // Smooth waves are sampled at second order; a re-contact of the hammer inside a
        // step puts a jump into the down-going wave that node samples smear over one step,
        // which is first order: halving the step must shrink the defect and
        // the change in eta_total 2.5x over two halvings (first order: 2x and 4x, less a
        // pre-asymptotic spread).
        let mut ring = Vec::new();
        for l in [law(2.0, 0.2, 3.0), law(5.0, 0.5, 1.5), law(0.5, 0.3, 1.0)] {
            let runs: Vec<Reflections> = [100, 200, 400, 800]
                .iter()
                .map(|&d| reflections(&l, 4.0, d, Stop::Passes(4), &mut ring))
                .collect();
            assert!(
                runs.iter().all(|r| r.recontacts >= 1),
                "{l:?}: re-contact exercised"
            );
            for w in runs.windows(2) {
                assert!(w[0].defect.abs() / w[1].defect.abs() >= 1.5, "{l:?}");
            }
            let d: Vec<f64> = runs
                .windows(2)
                .map(|w| (w[1].eta_total - w[0].eta_total).abs())
                .collect();
            assert!(d[0] / d[2] >= 2.5, "{l:?}: {d:?}");
        }
    }

    #[test]
    fn first_pass_of_a_long_bit_is_the_single_pass_model() {
        // Until the reflected wave returns (tau < tau_b) the hammer sees nothing and emits
        // -e^-tau: pass 1 is the paper's model truncated at tau_b, whose remainder for a long
        // bit is below e^-tau_b of the energy. Same steps on both sides: h = tau_b/D.
        let mut ring = Vec::new();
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
        let mut ring = Vec::new();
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

//! The energy balance of the multiple reflections, pass by pass (docs/model.md §8).
//!
//! After any number of passes the impact energy (1) is what the rock received, the hammer's
//! kinetic energy, what is still in the bit and the interface, and the sampling defect. The
//! solver computes each term on its own, so the balance is a check; and since the waves are
//! stored second-order accurately, the defect is O(h^2): energy appears or vanishes in the
//! bit only by that much. A run must never deliver more than the impact energy, and a bit
//! that rings for a hundred passes must not feed the rock from energy it does not have.

use sweetspot::model::reflections::{reflections, steps_per_trip, BitRing, Stop, StopReason};
use sweetspot::model::Law;

const INF: f64 = f64::INFINITY;

fn law(kappa: f64, lambda: f64, gamma: f64) -> Law {
    Law {
        kappa,
        lambda,
        gamma,
    }
}

/// Soft interfaces ringing for many passes, among them the one where a chattering contact
/// under a steep front overflowed the per-step jumps (kappa = 0.01, lambda = 0.97): no
/// energy created beyond the O(h^2) defect, after any number of passes.
#[test]
fn no_energy_is_created_pass_by_pass() {
    let mut ring = BitRing::new();
    for (kappa, lambda, gamma) in [
        (0.01, 0.97, INF),
        (0.01, 0.7, INF),
        (0.1, 0.5, INF),
        (0.3, 0.3, INF),
        (0.05, 0.5, 3.0),
    ] {
        let tau_b = 4.0;
        let d = steps_per_trip(tau_b, None);
        let l = law(kappa, lambda, gamma);
        for n in [1, 3, 10, 30, 60, 100, 150, 200] {
            let r = reflections(&l, tau_b, d, Stop::Passes(n), &mut ring);
            let held = r.eta_total + r.rebound + r.residual;
            let case = format!("kappa {kappa} lambda {lambda} gamma {gamma} after {n} passes");
            // The balance closes with the defect (each term computed on its own).
            assert!(
                (held + r.defect - 1.0).abs() < 1e-9,
                "{case}: {held} + defect {} != 1",
                r.defect
            );
            // No energy created: what is accounted for is at most the impact energy, to the
            // O(h^2) defect of the default step (h = 2e-3).
            assert!(
                held <= 1.0 + 2e-5,
                "{case}: {held} > 1 (defect {})",
                r.defect
            );
            assert!(r.defect.abs() < 2e-5, "{case}: defect {}", r.defect);
            // Every pass only adds to the rock's energy.
            assert!(
                r.passes.iter().all(|&p| p >= -1e-12),
                "{case}: {:?}",
                r.passes
            );
        }
    }
}

/// Ringing cases run until settled: the stop rule holds (energy created in the bit would
/// end them on the defect bound), and the total stays below the impact energy.
#[test]
fn ringing_bits_settle_without_created_energy() {
    let mut ring = BitRing::new();
    for (kappa, lambda) in [(0.01, 0.97), (0.01, 0.5), (0.02, 0.9)] {
        let tau_b = 4.0;
        let r = reflections(
            &law(kappa, lambda, INF),
            tau_b,
            steps_per_trip(tau_b, None),
            Stop::Settled(1e-6),
            &mut ring,
        );
        let case = format!("kappa {kappa} lambda {lambda}");
        assert_eq!(r.stop, StopReason::Settled, "{case}: {:?}", r.stop);
        assert!(
            r.eta_total <= 1.0 + 2e-5,
            "{case}: eta_total {}",
            r.eta_total
        );
        assert!(r.defect.abs() < 2e-5, "{case}: defect {}", r.defect);
    }
}

/// The default step control (docs/model.md §8): where the results converge at second order,
/// the extrapolated answer is within the accuracy 1e-6 of a converged reference, the same
/// solver at 8192 and 16384 steps per round trip extrapolated alike, and the estimate it
/// reports is at most the accuracy.
#[test]
fn the_default_steps_reach_the_stated_accuracy() {
    use sweetspot::model::reflections::reflections_to;
    let mut ring = BitRing::new();
    let tau_b = 4.0;
    for (kappa, lambda) in [(3.0, 0.8), (1.0, 0.5)] {
        let l = law(kappa, lambda, INF);
        let a = reflections_to(&l, tau_b, Stop::Settled(1e-6), &mut ring, 1e-6);
        let c = reflections(&l, tau_b, 8192, Stop::Settled(1e-6), &mut ring);
        let f = reflections(&l, tau_b, 16384, Stop::Settled(1e-6), &mut ring);
        let reference = f.eta_total + (f.eta_total - c.eta_total) / 3.0;
        let case = format!("kappa {kappa} lambda {lambda}");
        assert_eq!(a.r.stop, StopReason::Settled, "{case}");
        assert!(a.accuracy <= 1e-6, "{case}: estimate {}", a.accuracy);
        assert!(
            (a.r.eta_total - reference).abs() <= 1e-6,
            "{case}: {} against {reference}",
            a.r.eta_total
        );
        // The balance still closes after the extrapolation.
        let total = a.r.eta_total + a.r.rebound + a.r.residual + a.r.defect;
        assert!((total - 1.0).abs() < 1e-9, "{case}: {total}");
        // Fewer steps than the fixed default's 2000 per round trip at each of its levels.
        assert!(a.r.steps_per_trip <= 2048, "{case}: {}", a.r.steps_per_trip);
    }
}

/// Soft interfaces (docs/model.md §8): the rock loads the interface, which locks and leaves
/// the rock a dozen times; then bit and hammer part, the bit rings free for a hundred passes
/// and comes back onto the rock. Every switch of the interface's regime inside a step is a
/// node of the stored wave (a jump of `f_t`, or a kink), so the errors are second order in the
/// step and smooth in it, and Richardson's extrapolation applies: the differences of
/// `eta_total` between successive halvings fall 4x each (3.5x to 6x asserted), with the same
/// passes at every level and the balance closed; and the default step control reaches its
/// accuracy 1e-6, within 1e-6 of the same solver at 4096 and 8192 steps per round trip,
/// extrapolated alike. (With the kinks inside chords, an impulse error `theta (1 - theta)
/// h^2/2` times the change of slope, `theta` where in its step the switch falls, the
/// differences changed sign from level to level, and the ladder reported 1e-4 where it
/// stalled.)
#[test]
fn soft_interfaces_converge_at_second_order() {
    use sweetspot::model::reflections::reflections_to;
    let mut ring = BitRing::new();
    let tau_b = 4.0;
    for (kappa, lambda) in [
        (0.01, 0.0),
        (0.01, 0.3),
        (0.01, 0.7),
        (0.1, 0.0),
        (0.1, 0.7),
    ] {
        let l = law(kappa, lambda, INF);
        let case = format!("kappa {kappa} lambda {lambda}");
        let runs: Vec<_> = [1024, 2048, 4096, 8192]
            .into_iter()
            .map(|d| reflections(&l, tau_b, d, Stop::Settled(1e-6), &mut ring))
            .collect();
        for r in &runs {
            assert_eq!(r.stop, StopReason::Settled, "{case}");
            assert_eq!(r.passes.len(), runs[0].passes.len(), "{case}");
            let total = r.eta_total + r.rebound + r.residual + r.defect;
            assert!((total - 1.0).abs() < 1e-9, "{case}: {total}");
        }
        let etas: Vec<f64> = runs.iter().map(|r| r.eta_total).collect();
        let steps: Vec<f64> = etas.windows(2).map(|w| w[0] - w[1]).collect();
        for w in steps.windows(2) {
            let ratio = w[0] / w[1];
            assert!((3.5..=6.0).contains(&ratio), "{case}: {etas:?}");
        }
        let reference = etas[3] + (etas[3] - etas[2]) / 3.0;
        let a = reflections_to(&l, tau_b, Stop::Settled(1e-6), &mut ring, 1e-6);
        assert!(a.accuracy <= 1e-6, "{case}: estimate {}", a.accuracy);
        assert!(
            (a.r.eta_total - reference).abs() <= 1e-6,
            "{case}: {} against {reference}",
            a.r.eta_total
        );
    }
}

/// A grazing hammer (docs/model.md §8): on a soft interface the hammer leaves the bit 4
/// times at 128 to 512 steps per round trip and 3 times from 1024 on, so the coarse levels
/// follow another history, and Richardson's extrapolation across the change (0.99489 at 512,
/// 0.99910 at 1024) gave `eta_total = 1.0005`, more than the impact energy. The step control
/// extrapolates only between levels with the same events and starts again where they change:
/// its answer is at most 1, within 1e-6 and within its estimate (7e-6: two levels after the
/// restart) of the same solver at 4096 and 8192 steps per round trip extrapolated (levels
/// with the events of the finest), with the balance closed.
#[test]
fn a_grazing_hammer_s_levels_are_not_extrapolated_across_its_events() {
    use sweetspot::model::reflections::reflections_to;
    let mut ring = BitRing::new();
    let tau_b = 4.0;
    // A node of the 256 x 256 map: kappa = 10^(-2 + 4 * 18/255), lambda = 188/255.
    let l = law(10f64.powf(-2.0 + 4.0 * 18.0 / 255.0), 188.0 / 255.0, INF);
    let runs: Vec<_> = [512, 1024, 4096, 8192]
        .into_iter()
        .map(|d| reflections(&l, tau_b, d, Stop::Settled(1e-6), &mut ring))
        .collect();
    // The events change between 512 and 1024 steps per trip, and not after.
    assert_ne!(runs[0].separations, runs[1].separations);
    assert!(runs[1..]
        .iter()
        .all(|r| r.separations == runs[3].separations));
    let reference = runs[3].eta_total + (runs[3].eta_total - runs[2].eta_total) / 3.0;
    let a = reflections_to(&l, tau_b, Stop::Settled(1e-6), &mut ring, 1e-6);
    assert!(a.r.eta_total <= 1.0, "{}", a.r.eta_total);
    // Within its estimate (which is below 1e-5) of the reference, and closer still.
    let err = (a.r.eta_total - reference).abs();
    assert!(a.accuracy < 1e-5, "estimate {}", a.accuracy);
    assert!(err <= a.accuracy, "{} against {reference}", a.r.eta_total);
    assert!(err <= 1e-6, "{} against {reference}", a.r.eta_total);
    let total = a.r.eta_total + a.r.rebound + a.r.residual + a.r.defect;
    assert!((total - 1.0).abs() < 1e-9, "{total}");
}

/// Stiff interfaces (docs/model.md §8, the first level of the step control): at each front
/// of the incident wave the reflected one starts with a layer `e^(-A s)`, `A = kappa (1 +
/// lambda)`, that a coarser step than `1/A` stores with more energy than the interface
/// emitted, and the next pass delivers that energy to the rock. Over a grid of `kappa` and
/// `lambda` up to `kappa = 100, lambda = 1` (where a ladder from 128 steps per trip, the
/// finest levels all it had left, returns `eta = 1.000004`), no run gives more than the impact energy: after every pass at the first
/// level's step the balance closes, each pass delivers at most what was held at its start
/// (hammer and bit), to the defect of that step; and the default step control's answer is at
/// most `1 + tol`, its balance closes, the energy its defect creates is within its reported accuracy, and it lies within
/// its reported accuracy (plus the tolerance) of a converged reference: the same solver at
/// 16 and 32 times the first level's steps, extrapolated alike.
#[test]
fn no_pass_creates_energy_at_a_stiff_interface() {
    use sweetspot::model::reflections::{first_level_steps, reflections_to};
    let mut ring = BitRing::new();
    let tau_b = 4.0;
    let tol = 1e-6;
    for kappa in [0.3, 3.0, 30.0, 100.0] {
        for lambda in [0.0, 0.5, 1.0] {
            let l = law(kappa, lambda, INF);
            let case = format!("kappa {kappa} lambda {lambda}");
            let d = first_level_steps(&l, tau_b);
            assert!(
                kappa * (1.0 + lambda) * tau_b / d as f64 <= 1.0,
                "{case}: first level {d} steps per trip"
            );
            // Pass by pass at the first level's step.
            let (mut held_before, mut defect_before) = (1.0, 0.0);
            for n in 1..=4 {
                let r = reflections(&l, tau_b, d, Stop::Passes(n), &mut ring);
                let held = r.rebound + r.residual;
                assert!(
                    (r.eta_total + held + r.defect - 1.0).abs() < 1e-9,
                    "{case}, {n} passes: balance {} + {held} + {}",
                    r.eta_total,
                    r.defect
                );
                if r.passes.len() == n {
                    let pass = r.passes[n - 1];
                    let created = (r.defect - defect_before).abs();
                    assert!(
                        pass <= held_before + created + 1e-12,
                        "{case}: pass {n} delivers {pass} of {held_before} held"
                    );
                }
                assert!(
                    r.eta_total <= 1.0 + r.defect.abs() + 1e-12,
                    "{case}, {n} passes: eta_total {} (defect {})",
                    r.eta_total,
                    r.defect
                );
                (held_before, defect_before) = (held, r.defect);
            }
            // The default step control, against the reference.
            let a = reflections_to(&l, tau_b, Stop::Settled(tol), &mut ring, tol);
            assert!(a.r.eta_total <= 1.0 + tol, "{case}: eta {}", a.r.eta_total);
            let total = a.r.eta_total + a.r.rebound + a.r.residual + a.r.defect;
            assert!((total - 1.0).abs() < 1e-9, "{case}: balance {total}");
            // No energy created in the bit beyond the error the run reports (a positive
            // defect is energy lost).
            assert!(
                a.r.defect >= -(a.accuracy + tol),
                "{case}: defect {} (accuracy {})",
                a.r.defect,
                a.accuracy
            );
            let c = reflections(&l, tau_b, 16 * d, Stop::Settled(tol), &mut ring);
            let f = reflections(&l, tau_b, 32 * d, Stop::Settled(tol), &mut ring);
            let reference = f.eta_total + (f.eta_total - c.eta_total) / 3.0;
            assert!(
                (a.r.eta_total - reference).abs() <= a.accuracy + tol,
                "{case}: {} against {reference} (accuracy {})",
                a.r.eta_total,
                a.accuracy
            );
        }
    }
}

/// A light bit on an elastic interface chatters against the hammer (thousands of
/// separations, several inside one step), and each separation inside a step is a kink of
/// the down-going wave. At tau_b = 0.004 and 0.01 (64 to 256 steps per trip, passes 1 to
/// past the blow's end) the balance closes, the sampling defect stays far below the stop
/// rule's bound, falls under every halving of the step and to at most half of itself over
/// two (it is first order here: each of the separations, whose number grows as the step
/// shrinks, leaves a defect of O(h^2)), and eta_total agrees across the levels. (Stored as one chord per piece, the kinks gave defects of -0.12 to -0.08 that
/// hardly fell with the step, and eta_total 0.943, 0.933, 0.932 at 64, 128, 256 steps.)
#[test]
fn a_chattering_light_bit_converges_in_the_step() {
    use sweetspot::model::reflections::DEFECT_MAX;
    let mut ring = BitRing::new();
    for (kappa, gamma) in [(1.0, 3.0), (1.0, 1.0), (3.0, 3.0)] {
        let l = law(kappa, 0.3, gamma);
        for tau_b in [0.004, 0.01] {
            let past = (6.4 / tau_b) as usize;
            for n in [1, 10, 50, past] {
                let runs: Vec<_> = [64, 128, 256]
                    .iter()
                    .map(|&d| reflections(&l, tau_b, d, Stop::Passes(n), &mut ring))
                    .collect();
                let what = format!("kappa {kappa} gamma {gamma} tau_b {tau_b} passes {n}");
                for r in &runs {
                    let sum = r.eta_total + r.rebound + r.residual + r.defect;
                    assert!((sum - 1.0).abs() < 1e-9, "{what}: {r:?}");
                    assert!(r.defect.abs() < 0.1 * DEFECT_MAX, "{what}: {r:?}");
                }
                let (c, f) = (runs[0].defect.abs(), runs[2].defect.abs());
                assert!(
                    f <= 0.5 * c + 1e-12,
                    "{what}: defect {c:e} then {f:e} at 4x the steps"
                );
                for w in runs.windows(2) {
                    let (c, f) = (w[0].defect.abs(), w[1].defect.abs());
                    assert!(f < c + 1e-12, "{what}: defect {c:e} then {f:e}");
                    let de = (w[0].eta_total - w[1].eta_total).abs();
                    assert!(
                        de < 1e-3,
                        "{what}: eta_total {} then {}",
                        w[0].eta_total,
                        w[1].eta_total
                    );
                }
            }
        }
    }
}

/// With finite gamma a short bit keeps some energy ringing when it leaves the rock and the
/// hammer for good (the residual), so the rock gets less than the mass-less link gives
/// (docs/model.md §8). The shortfall is that ringing, not a defect of the step: as tau_b
/// goes from 0.05 to 0.00625 it shrinks to at most 0.6 of itself for every case, the rock
/// never gets more than the link, and the hammer's rebound approaches the link's.
#[test]
fn short_elastic_bits_tend_to_the_link_as_the_ringing_dies_out() {
    use sweetspot::model::reflections::short_bit_limit;
    let mut ring = BitRing::new();
    for (kappa, gamma) in [(0.3, 1.0), (3.0, 1.0), (0.3, 3.0), (1.0, 3.0), (3.0, 3.0)] {
        let l = law(kappa, 0.3, gamma);
        let link = short_bit_limit(&l, 1e-6);
        let what = format!("kappa {kappa} gamma {gamma}");
        let mut gaps = Vec::new();
        for tau_b in [0.05, 0.025, 0.0125, 0.00625] {
            // Eight T*: the blow is over and the hammer gone well before.
            let n = (8.0 / tau_b) as usize;
            let r = reflections(&l, tau_b, 64, Stop::Passes(n), &mut ring);
            let gap = link.eta_total - r.eta_total;
            assert!(gap > -1e-5, "{what} {tau_b}: {r:?}");
            // The balance: what the link gives the rock and this run does not is the ringing
            // left in the bit and the rebound's excess (both link terms sum to 1).
            let sum = r.eta_total + r.rebound + r.residual + r.defect;
            assert!((sum - 1.0).abs() < 1e-9, "{what} {tau_b}: {r:?}");
            gaps.push((tau_b, gap, r.rebound - link.rebound));
        }
        let (first, last) = (gaps[0], gaps[gaps.len() - 1]);
        assert!(last.1 < 0.6 * first.1, "{what}: {gaps:?}");
        assert!(last.2.abs() < first.2.abs().max(5e-3), "{what}: {gaps:?}");
    }
}

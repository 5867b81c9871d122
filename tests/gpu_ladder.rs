//! The default step control of the one-pass time-stepped solver on the GPU
//! (engine/gpu/ladder.rs): the per-case step doubling of docs/model.md §7 with its levels on
//! the f32 kernel. Run on an adapter (lavapipe here): these tests fail, not skip, when there
//! is none.
//!
//! The reference is the f64 solver on one table at an interpolation defect of 1e-9 of the
//! peak (24 860 nodes for exp), whose eta lies within about 3e-8 of the exact one (docs §7,
//! `--tol`). The GPU's results hold `GPU_ACCURACY` = 1e-5 (relative above 1e-2): the
//! step doubling's estimate asks that, and the kernel's f32 rounding adds a few 1e-6 at most
//! on the tables it runs.

mod common;

use std::sync::OnceLock;

use sweetspot::engine::gpu::ladder::GPU_ACCURACY;
use sweetspot::engine::gpu::{GpuEngine, GpuOptions};
use sweetspot::engine::{Batch, CasePoint, Engine, Model, Quantity, SolverChoice};
use sweetspot::model::{self, Law, Pulse, Steps};
use sweetspot::sample::Axis;

fn gpu() -> &'static GpuEngine {
    static ENGINE: OnceLock<GpuEngine> = OnceLock::new();
    ENGINE.get_or_init(|| common::open_adapter(GpuOptions::default()))
}

fn transient_model(pulse: Pulse, gamma: f64) -> Model {
    Model {
        pulse,
        gamma,
        solver: SolverChoice::Transient,
        ..Model::default()
    }
}

/// `|got - want|` over `max(|want|, 1e-2)`, the accuracy's measure.
fn rel(got: f32, want: f64) -> f64 {
    (got as f64 - want).abs() / want.abs().max(1e-2)
}

/// The reference of `q` at `law` for `pulse`: the f64 solver on its 1e-9 table.
fn reference(law: &Law, inc: &model::Incident, q: Quantity) -> f64 {
    q.of_transient(&model::transient(law, inc, None))
}

/// Every smooth profile, gamma 1, 3 and inf, kappa 1e-2..1e3, lambda 0..1, for eta, the
/// dissipated part (a quantity the kernel is run for besides eta and the peak force) and the
/// peak force: within 1e-5 of the reference. (Level 2's plain result, with no extrapolation
/// and no estimate, is 2.4e-4 off for exp at gamma 1.)
#[test]
fn the_gpu_step_doubling_holds_its_accuracy_for_every_smooth_profile() {
    let gpu = gpu();
    let kappa = Axis::new(1e-2, 1e3, 16, true);
    let lambda = Axis::new(0.0, 1.0, 4, false);
    let mut worst_all = 0.0f64;
    for pulse in [Pulse::Exp, Pulse::Texp, Pulse::HalfSine { duration: 2.0 }] {
        let inc = pulse.incident(Steps::Auto { tol: 1e-9 });
        for gamma in [1.0, 3.0, f64::INFINITY] {
            for q in [Quantity::Eta, Quantity::EtaFrag, Quantity::FtMax] {
                let batch =
                    Batch::grid(kappa, lambda, q).with_model(transient_model(pulse.clone(), gamma));
                let got = gpu.evaluate(&batch).unwrap();
                let mut worst = (0.0f64, 0usize);
                for (i, &g) in got.iter().enumerate() {
                    let c = batch.cases.case(i);
                    let law = Law {
                        kappa: c.kappa,
                        lambda: c.lambda,
                        gamma,
                    };
                    let e = rel(g, reference(&law, &inc, q));
                    assert!(e.is_finite(), "case {i}: {g}");
                    if e > worst.0 {
                        worst = (e, i);
                    }
                }
                let c = batch.cases.case(worst.1);
                eprintln!(
                    "{} gamma {gamma} {}: worst {:.2e} at kappa {:.4} lambda {:.2}",
                    pulse.spec(),
                    q.name(),
                    worst.0,
                    c.kappa,
                    c.lambda
                );
                assert!(
                    worst.0 <= GPU_ACCURACY,
                    "{} gamma {gamma} {}: {:.2e} at {c:?}",
                    pulse.spec(),
                    q.name(),
                    worst.0
                );
                worst_all = worst_all.max(worst.0);
            }
        }
    }
    eprintln!("worst over every profile, gamma and quantity: {worst_all:.2e}");
}

/// A map whose rows sweep the pulse parameter runs each row's cases on that row's ladder,
/// the levels from 2 on as one list over all rows: every row is within 1e-5 of the
/// reference of its own pulse.
#[test]
fn a_swept_map_at_default_accuracy_holds_the_accuracy_on_every_row() {
    let gpu = gpu();
    let kappa = Axis::new(1e-2, 1e2, 12, true);
    let rows = Axis::new(0.5, 4.0, 5, false);
    let model = Model {
        pulse_axis: Some(rows),
        lambda: 0.3,
        ..transient_model(Pulse::HalfSine { duration: 1.0 }, 3.0)
    };
    let batch = Batch::grid(kappa, rows, Quantity::Eta).with_model(model.clone());
    let got = gpu.evaluate(&batch).unwrap();
    for r in 0..rows.n {
        let inc = model
            .row_pulse(&rows, r)
            .incident(Steps::Auto { tol: 1e-9 });
        for c in 0..kappa.n {
            let law = Law {
                kappa: kappa.value(c),
                lambda: 0.3,
                gamma: 3.0,
            };
            let e = rel(got[r * kappa.n + c], reference(&law, &inc, Quantity::Eta));
            assert!(e <= GPU_ACCURACY, "row {r} column {c}: {e:.2e}");
        }
    }
}

/// A list batch (as `curve` and the ridge send) takes the same step doubling: each case as
/// it is in a grid of one.
#[test]
fn a_list_at_default_accuracy_is_each_case_alone() {
    let gpu = gpu();
    let cases = vec![
        CasePoint {
            kappa: 0.02,
            lambda: 0.1,
        },
        CasePoint {
            kappa: 3.0,
            lambda: 0.7,
        },
        CasePoint {
            kappa: 400.0,
            lambda: 0.0,
        },
    ];
    let model = transient_model(Pulse::Texp, 3.0);
    let all = gpu
        .evaluate(&Batch::list(cases.clone(), Quantity::FtMax).with_model(model.clone()))
        .unwrap();
    for (i, c) in cases.iter().enumerate() {
        let one = gpu
            .evaluate(&Batch::list(vec![*c], Quantity::FtMax).with_model(model.clone()))
            .unwrap();
        assert_eq!(one[0], all[i], "case {c:?}");
    }
}

/// Blocks of cases through the levels, chunks of the lists and segments of the tables change
/// nothing, to the bit: blocks of 7 cases, chunks of 16 and segments of 7 steps against the
/// defaults, on a grid and on a swept grid.
#[test]
fn blocks_chunks_and_segments_change_nothing() {
    let small = common::open_adapter(GpuOptions {
        ladder_block: 7,
        chunk_cases: 16,
        transient_segment: Some(7),
        ..GpuOptions::default()
    });
    let kappa = Axis::new(1e-2, 1e3, 11, true);
    let rows = Axis::new(0.5, 4.0, 3, false);
    for model in [
        transient_model(Pulse::Exp, 3.0),
        Model {
            pulse_axis: Some(rows),
            lambda: 0.3,
            ..transient_model(Pulse::HalfSine { duration: 1.0 }, f64::INFINITY)
        },
    ] {
        for q in [Quantity::Eta, Quantity::TauP] {
            let batch = Batch::grid(kappa, rows, q).with_model(model.clone());
            let a = small.evaluate(&batch).unwrap();
            let b = gpu().evaluate(&batch).unwrap();
            assert_eq!(a, b, "{} {}", model.pulse.spec(), q.name());
        }
    }
}

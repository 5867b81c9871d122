//! Criterion benchmarks of the engine kernels (`cargo bench`). The figures we report live in
//! BENCHMARKS.md; `sweetspot bench` gives the same numbers without criterion.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sweetspot::engine::{Batch, CpuEngine, Engine, Quantity};
use sweetspot::sample::Axis;

fn closed_form(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_form_cpu");
    for side in [512usize, 2048] {
        let batch = Batch::grid(
            Axis::new(1e-2, 1e2, side, true),
            Axis::new(0.0, 1.0, side, false),
            Quantity::Eta,
        );
        g.throughput(Throughput::Elements(batch.len() as u64));
        g.bench_with_input(BenchmarkId::from_parameter(side), &batch, |b, batch| {
            b.iter(|| CpuEngine.evaluate(batch).unwrap())
        });
    }
    g.finish();
}

/// Each instruction-set path of the lane kernel on one thread.
fn closed_form_isa(c: &mut Criterion) {
    use sweetspot::engine::lanes::{closed_form_row_on, DetectedIsa, Lambdas};
    let kappas: Vec<f64> = (0..65536)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 65535.0))
        .collect();
    let mut out = vec![0f32; kappas.len()];
    let mut g = c.benchmark_group("closed_form_row");
    g.throughput(Throughput::Elements(kappas.len() as u64));
    for isa in DetectedIsa::available() {
        g.bench_function(format!("{isa:?}"), |b| {
            b.iter(|| closed_form_row_on(isa, Quantity::Eta, &kappas, Lambdas::Row(0.3), &mut out))
        });
    }
    g.finish();
}

criterion_group!(benches, closed_form, closed_form_isa);
criterion_main!(benches);

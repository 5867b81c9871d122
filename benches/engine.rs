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

criterion_group!(benches, closed_form);
criterion_main!(benches);

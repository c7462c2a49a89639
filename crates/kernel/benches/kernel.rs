//! `cargo bench -p rotorsweep-kernel`: criterion measurements of one batch on every engine the
//! CPU offers (throughput in point-steps per second: 1e9 / that is ns per point-step), of the
//! parallel path and of the Lyapunov mode; then the same one-run summary table as
//! `cargo run --release -p rotorsweep-kernel --example perf` (ns per point-step scalar and
//! SIMD, points per second on 1 and on all cores, Lyapunov overhead), on the paper's numerics.

use criterion::{BenchmarkId, Criterion, Throughput};
use rotorsweep_kernel::{
    available_engines, compute_batch_with, compute_points_parallel, Engine, LyapunovOptions,
    Numerics, PointParams,
};

#[allow(dead_code)]
#[path = "../examples/perf.rs"]
mod perf;

/// `len` points of fig. 1's acceptance sweep (alpha 0.5, s from 0.5 step 0.001, f = 0) with
/// the paper's N = 500 and operator but a short run (2 + 4 periods), so that one iteration
/// takes milliseconds.
fn points(len: usize) -> Vec<PointParams> {
    (0..len)
        .map(|i| {
            let mut p = PointParams::paper(0.5, 0.5 + 0.001 * i as f64);
            p.model.f = 0.0;
            p.numerics = Numerics {
                discard: 2,
                keep: 4,
                ..Numerics::PAPER
            };
            p
        })
        .collect()
}

fn point_steps(points: &[PointParams]) -> u64 {
    points.iter().map(|p| p.numerics.total_steps() as u64).sum()
}

fn engines(c: &mut Criterion) {
    let batch = points(32);
    let mut g = c.benchmark_group("batch-32-points");
    g.throughput(Throughput::Elements(point_steps(&batch)));
    g.sample_size(20);
    for engine in available_engines() {
        g.bench_with_input(
            BenchmarkId::from_parameter(engine.name()),
            &batch,
            |b, batch| b.iter(|| compute_batch_with(engine, batch)),
        );
    }
    g.finish();
}

fn parallel_and_lyapunov(c: &mut Criterion) {
    let batch = points(64);
    let lyap: Vec<PointParams> = batch
        .iter()
        .map(|p| PointParams {
            lyapunov: Some(LyapunovOptions::default()),
            ..*p
        })
        .collect();
    let mut g = c.benchmark_group("batch-64-points");
    g.throughput(Throughput::Elements(point_steps(&batch)));
    g.sample_size(20);
    g.bench_function("auto-1-thread", |b| {
        b.iter(|| compute_batch_with(Engine::Auto, &batch))
    });
    g.bench_function("auto-all-threads", |b| {
        b.iter(|| compute_points_parallel(&batch))
    });
    g.bench_function("auto-1-thread-lyapunov", |b| {
        b.iter(|| compute_batch_with(Engine::Auto, &lyap))
    });
    g.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    engines(&mut c);
    parallel_and_lyapunov(&mut c);
    c.final_summary();
    perf::report(&perf::Args {
        reps: 3,
        points: 200,
    });
}

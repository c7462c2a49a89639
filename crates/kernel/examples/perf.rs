//! Prints the kernel's performance figures in one run: ns per point-step of the scalar path and
//! of every SIMD engine the CPU offers, points per second on 1 thread and on all cores, the
//! parallel speed-up, and the Lyapunov mode's overhead.
//!
//! ```text
//! cargo run --release -p rotorsweep-kernel --example perf [-- --reps 5 --points 200]
//! ```
//!
//! Workloads (paper numerics: CFE-Euler n = 10, N = 500, discard 50, keep 100, so 75,000 RK4
//! steps a point):
//! - "fig1-head": the issue's acceptance sweep, alpha 0.5, s = 0.5 .. 0.699 step 0.001, f = 0
//!   (200 points);
//! - "fig1-spread": alpha 0.5, s spread over fig. 1's range 0.1 .. 4.5, default f (rub, chaos,
//!   quasi-periodic motion and divergence mixed);
//! - "no-contact": fig1-head with beta 0.1 and G 0, never touching the stator;
//! - "fig1 sweep": the whole of fig. 1 (s 0.1 .. 4.5 step 0.003, 1,467 points), 1 thread and all
//!   cores.
//!
//! Each figure is the median of `--reps` runs (default 5); the spread (min..max) is printed too,
//! because the machine may be shared.

use std::time::Instant;

use rotorsweep_kernel::{
    available_engines, compute_batch_with, compute_points_parallel_with, Engine, LyapunovOptions,
    PointParams, PointResult, Status,
};

/// What to run: `reps` timed runs of each figure, `points` points a workload.
pub struct Args {
    /// Timed runs per figure (the median is printed).
    pub reps: usize,
    /// Points per workload.
    pub points: usize,
}

fn parse_args() -> Args {
    let mut args = Args {
        reps: 5,
        points: 200,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || {
            it.next()
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{a} needs a number"))
        };
        match a.as_str() {
            "--reps" => args.reps = value(),
            "--points" => args.points = value(),
            other => panic!("unknown argument {other}"),
        }
    }
    args
}

fn fig1_head(points: usize) -> Vec<PointParams> {
    (0..points)
        .map(|i| {
            let mut p = PointParams::paper(0.5, 0.5 + 0.001 * i as f64);
            p.model.f = 0.0;
            p
        })
        .collect()
}

/// fig1-head's points without unbalance-driven rub: beta 0.1, G 0, so no lane ever touches the
/// stator (no square root, no division).
fn no_contact(points: usize) -> Vec<PointParams> {
    let mut p = fig1_head(points);
    for q in &mut p {
        q.model.beta = 0.1;
        q.model.big_g = 0.0;
    }
    p
}

/// Fig. 1's sweep: alpha 0.5, s = 0.1 .. 4.5 step 0.003 (1,467 points), default f.
fn fig1_full() -> Vec<PointParams> {
    (0..1467)
        .map(|i| PointParams::paper(0.5, 0.1 + 0.003 * i as f64))
        .collect()
}

fn fig1_spread(points: usize) -> Vec<PointParams> {
    (0..points)
        .map(|i| PointParams::paper(0.5, 0.1 + 4.4 * (i as f64 + 0.5) / points as f64))
        .collect()
}

/// RK4 steps the points actually ran (a diverged point stops early).
fn steps_run(points: &[PointParams], results: &[PointResult]) -> f64 {
    points
        .iter()
        .zip(results)
        .map(|(p, r)| match r.status {
            Status::Ok => p.numerics.total_steps(),
            Status::Diverged { period } => (period + 1) * p.numerics.steps_per_period,
        } as f64)
        .sum()
}

/// Nanoseconds the calling thread has spent on a CPU (`CLOCK_THREAD_CPUTIME_ID`), so that
/// single-thread figures are not inflated by other processes competing for the cores; `None`
/// off Linux.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
fn thread_cpu_ns() -> Option<u64> {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // Safety: clock_gettime writes one `struct timespec` (two 64-bit fields on the 64-bit Linux
    // targets this project builds for) to a valid, exclusively borrowed pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (rc == 0).then(|| t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64)
}

#[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
fn thread_cpu_ns() -> Option<u64> {
    None
}

/// One timed figure: median, min and max over the runs.
struct Timing {
    median: f64,
    min: f64,
    max: f64,
}

impl Timing {
    fn of(mut secs: Vec<f64>) -> Timing {
        secs.sort_by(f64::total_cmp);
        Timing {
            median: secs[secs.len() / 2],
            min: secs[0],
            max: secs[secs.len() - 1],
        }
    }
}

/// Wall-clock and calling-thread CPU seconds of `reps` runs of `f`, and the last run's results.
fn time(
    reps: usize,
    mut f: impl FnMut() -> Vec<PointResult>,
) -> (Timing, Timing, Vec<PointResult>) {
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    let mut last = Vec::new();
    for _ in 0..reps.max(1) {
        let c = thread_cpu_ns();
        let t = Instant::now();
        last = f();
        let w = t.elapsed().as_secs_f64();
        wall.push(w);
        cpu.push(match (c, thread_cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
            _ => w,
        });
    }
    (Timing::of(wall), Timing::of(cpu), last)
}

fn main() {
    report(&parse_args());
}

/// Runs the workloads and prints the figures (also called by `benches/kernel.rs`).
pub fn report(args: &Args) {
    let cores = rayon::current_num_threads();
    println!(
        "rotorsweep-kernel perf: engines {:?}, auto = {}, {} rayon threads, median of {} runs",
        available_engines()
            .iter()
            .map(|e| e.name())
            .collect::<Vec<_>>(),
        Engine::Auto.resolve().name(),
        cores,
        args.reps
    );
    for (name, points) in [
        ("fig1-head", fig1_head(args.points)),
        ("fig1-spread", fig1_spread(args.points)),
        ("no-contact", no_contact(args.points)),
    ] {
        println!("\n{name}: {} points, paper numerics", points.len());
        println!(
            "  {:<10} {:>14} {:>20} {:>14} {:>10} {:>9}",
            "1 thread", "ns/pt-step cpu", "(min..max)", "ns/pt-step wall", "points/s", "vs scalar"
        );
        let mut scalar_ns = None;
        for engine in available_engines() {
            // The scalar path is slow: time it on a quarter of the points.
            let subset = if engine == Engine::Scalar {
                &points[..(points.len() / 4).max(1)]
            } else {
                &points[..]
            };
            let (wall, cpu, res) = time(args.reps, || compute_batch_with(engine, subset));
            let steps = steps_run(subset, &res);
            let ns = |s: f64| s * 1e9 / steps;
            if engine == Engine::Scalar {
                scalar_ns = Some(ns(cpu.median));
            }
            println!(
                "  {:<10} {:>14.2} {:>20} {:>15.2} {:>10.0} {:>9}",
                engine.name(),
                ns(cpu.median),
                format!("({:.2}..{:.2})", ns(cpu.min), ns(cpu.max)),
                ns(wall.median),
                subset.len() as f64 / cpu.median,
                scalar_ns.map_or(String::new(), |s| format!("x{:.1}", s / ns(cpu.median)))
            );
        }
        let (one, one_cpu, res) = time(args.reps, || compute_batch_with(Engine::Auto, &points));
        let (all, _, _) = time(args.reps, || {
            compute_points_parallel_with(Engine::Auto, &points)
        });
        let steps = steps_run(&points, &res);
        println!(
            "  auto, wall clock: 1 thread {:.0} points/s ({:.2} ns/pt-step; cpu {:.2}), \
             {} threads {:.0} points/s ({:.2} ns/pt-step, {:.2}..{:.2}): speed-up x{:.2}",
            points.len() as f64 / one.median,
            one.median * 1e9 / steps,
            one_cpu.median * 1e9 / steps,
            cores,
            points.len() as f64 / all.median,
            all.median * 1e9 / steps,
            all.min * 1e9 / steps,
            all.max * 1e9 / steps,
            one.median / all.median
        );
        let lyap: Vec<PointParams> = points
            .iter()
            .map(|p| PointParams {
                lyapunov: Some(LyapunovOptions::default()),
                ..*p
            })
            .collect();
        let (_, ly, _) = time(args.reps, || compute_batch_with(Engine::Auto, &lyap));
        println!(
            "  auto, Lyapunov mode: {:.3} s cpu vs plain {:.3} s on 1 thread: overhead x{:.2}",
            ly.median,
            one_cpu.median,
            ly.median / one_cpu.median
        );
    }
    let full = fig1_full();
    let reps = args.reps.min(3);
    println!(
        "\nfig1 sweep: {} points, paper numerics, auto, wall clock",
        full.len()
    );
    let (one, _, res) = time(reps, || compute_batch_with(Engine::Auto, &full));
    let (all, _, _) = time(reps, || compute_points_parallel_with(Engine::Auto, &full));
    let steps = steps_run(&full, &res);
    println!(
        "  1 thread {:.2} s ({:.2} ns/pt-step); {} threads {:.2} s ({:.2}..{:.2}): speed-up x{:.2}",
        one.median,
        one.median * 1e9 / steps,
        cores,
        all.median,
        all.min,
        all.max,
        one.median / all.median
    );
}

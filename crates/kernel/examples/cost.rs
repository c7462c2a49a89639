//! The cost model (`rotorsweep_kernel::cost`) against measured time and peak memory, for a
//! spread of specs:
//!
//! ```sh
//! cargo run --release -p rotorsweep-kernel --example cost
//! ```
//!
//! Each spec runs in a child process of its own (this program, `--one I`), so that its peak
//! resident memory (VmHWM, Linux) is its own; the table gives the model's work and bytes, the
//! measured seconds and peak bytes above the child's idle baseline, the work per second and the
//! ratio of measured to modelled bytes. The model is meant to bound memory from above and to
//! rank work within a stated factor of the measured time.

use std::process::Command;
use std::time::Instant;

use rotorsweep_kernel::cost::{point_cost, spectrum_cost};
use rotorsweep_kernel::{
    compute_point, power_spectrum, trajectory, LyapunovOptions, Operator, PointParams,
};

/// A named case: the point, and whether to take its spectrum (stride 1) instead.
struct Case {
    name: &'static str,
    params: PointParams,
    spectrum: bool,
}

fn cases() -> Vec<Case> {
    let paper = PointParams::paper(0.5, 1.3);
    let with = |f: &dyn Fn(&mut PointParams)| {
        let mut p = paper;
        f(&mut p);
        p
    };
    let case = |name, params| Case {
        name,
        params,
        spectrum: false,
    };
    vec![
        case("paper cfe-10 N=500 50+100", paper),
        case(
            "paper + lyapunov",
            with(&|p| p.lyapunov = Some(LyapunovOptions::default())),
        ),
        case(
            "cfe-40 N=1000 50+200 (diverges at once)",
            with(&|p| {
                p.numerics.operator = Operator::CfeEuler { order: 40 };
                p.numerics.steps_per_period = 1000;
                p.numerics.keep = 200;
            }),
        ),
        case(
            "gl memory 1000, paper numerics",
            with(&|p| p.numerics.operator = Operator::Gl { memory: Some(1000) }),
        ),
        case(
            "gl full memory N=200 50+100",
            with(&|p| {
                p.numerics.operator = Operator::Gl { memory: None };
                p.numerics.steps_per_period = 200;
            }),
        ),
        case(
            "gl memory 1e15 N=8 1+1",
            with(&|p| {
                p.numerics.operator = Operator::Gl {
                    memory: Some(1_000_000_000_000_000),
                };
                p.numerics.steps_per_period = 8;
                p.numerics.discard = 1;
                p.numerics.keep = 1;
            }),
        ),
        case(
            "gl memory 10000 N=200 0+100 + lyapunov",
            with(&|p| {
                p.numerics.operator = Operator::Gl {
                    memory: Some(10_000),
                };
                p.numerics.discard = 0;
                p.numerics.keep = 100;
                p.numerics.steps_per_period = 200;
                p.lyapunov = Some(LyapunovOptions::default());
            }),
        ),
        case(
            "keep 30000 N=8 (classification)",
            with(&|p| {
                p.numerics.steps_per_period = 8;
                p.numerics.discard = 0;
                p.numerics.keep = 30_000;
            }),
        ),
        Case {
            name: "spectrum, paper point, stride 1",
            params: paper,
            spectrum: true,
        },
        Case {
            name: "spectrum, N=20000 0+100, stride 1",
            params: with(&|p| {
                p.numerics.steps_per_period = 20_000;
                p.numerics.discard = 0;
            }),
            spectrum: true,
        },
    ]
}

fn vm_kb(key: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1).map(str::to_owned))
        })
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

/// Runs case `i` and prints "seconds peak_bytes" (peak above the baseline).
fn run_one(i: usize) {
    let case = &cases()[i];
    let baseline = vm_kb("VmHWM:");
    let t = Instant::now();
    if case.spectrum {
        let (tr, _) = trajectory(&case.params, 1);
        let s = power_spectrum(&tr.x, case.params.numerics.steps_per_period, 3.0);
        std::hint::black_box(s);
    } else {
        std::hint::black_box(compute_point(&case.params));
    }
    let secs = t.elapsed().as_secs_f64();
    let peak = vm_kb("VmHWM:").saturating_sub(baseline) * 1024;
    println!("{secs} {peak}");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 3 && args[1] == "--one" {
        run_one(args[2].parse().expect("a case index"));
        return;
    }
    let exe = std::env::current_exe().expect("this program's path");
    println!(
        "| spec | model work | seconds | work/s | model bytes | measured peak bytes | measured/model |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut rates = Vec::new();
    for (i, case) in cases().iter().enumerate() {
        let (work, bytes) = if case.spectrum {
            let c = spectrum_cost(&case.params, 1);
            (c.work(), c.bytes())
        } else {
            let c = point_cost(&case.params);
            (c.work(), c.bytes())
        };
        let out = Command::new(&exe)
            .args(["--one", &i.to_string()])
            .output()
            .expect("the child runs");
        let text = String::from_utf8_lossy(&out.stdout);
        let mut it = text.split_whitespace();
        let secs: f64 = it.next().and_then(|v| v.parse().ok()).unwrap_or(f64::NAN);
        let peak: u64 = it.next().and_then(|v| v.parse().ok()).unwrap_or(0);
        let rate = work as f64 / secs;
        // Runs shorter than this are mostly process and timer noise (or a point that diverged
        // at once, which the model bounds from above): not counted in the factor.
        if secs >= 0.05 {
            rates.push(rate);
        }
        println!(
            "| {} | {:.2e} | {:.3} | {:.2e} | {:.2e} | {:.2e} | {:.2} |",
            case.name,
            work as f64,
            secs,
            rate,
            bytes as f64,
            peak as f64,
            peak as f64 / bytes as f64
        );
    }
    let max = rates.iter().cloned().fold(0.0f64, f64::max);
    let min = rates.iter().cloned().fold(f64::INFINITY, f64::min);
    println!();
    println!(
        "work/s over the runs of 50 ms or more spans {:.2e} .. {:.2e}: a factor of {:.1}",
        min,
        max,
        max / min
    );
}

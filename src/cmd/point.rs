//! `rotorsweep point`: one point, computed locally.
//!
//! The flags are turned into a one-point job spec and expanded by `rotorsweep-spec`, exactly as
//! a sweep's points are, so that `point` and the same point of a sweep are bitwise equal.

use clap::Args;
use rotorsweep_spec::{output, JobSpec};
use serde_json::{json, Map, Value};

use super::{fmt_num, CliError};

/// Flags of `rotorsweep point`; every numeric flag defaults to docs/model.md's paper value.
#[derive(Args, Debug)]
pub struct PointArgs {
    /// Speed ratio s = omega / omega_n.
    #[arg(long)]
    s: f64,
    /// Fractional order of the damping, in (0, 2).
    #[arg(long)]
    alpha: f64,
    /// Eccentricity ratio beta (default: from the paper's physical set, 0.5).
    #[arg(long)]
    beta: Option<f64>,
    /// Damping ratio zeta (default: from the paper's physical set).
    #[arg(long)]
    zeta: Option<f64>,
    /// Friction coefficient f (default: the documented project default).
    #[arg(long)]
    f: Option<f64>,
    /// CFE-Euler order n (default 10).
    #[arg(long)]
    order: Option<u32>,
    /// Steps per forcing period N (default 500).
    #[arg(long)]
    steps_per_period: Option<u32>,
    /// Periods discarded (default 50).
    #[arg(long)]
    discard: Option<u32>,
    /// Periods kept (default 100).
    #[arg(long)]
    keep: Option<u32>,
    /// Also compute the largest Lyapunov exponent (about 1.7x the cost).
    #[arg(long)]
    lyapunov: bool,
    /// Print the point object of docs/api.md as JSON.
    #[arg(long)]
    json: bool,
}

/// The one-point job spec that these flags describe.
fn spec_json(a: &PointArgs) -> Value {
    let mut model = Map::new();
    model.insert("alpha".into(), json!(a.alpha));
    for (k, v) in [("beta", a.beta), ("zeta", a.zeta), ("f", a.f)] {
        if let Some(v) = v {
            model.insert(k.into(), json!(v));
        }
    }
    let mut numerics = Map::new();
    for (k, v) in [
        ("order", a.order),
        ("steps_per_period", a.steps_per_period),
        ("discard", a.discard),
        ("keep", a.keep),
    ] {
        if let Some(v) = v {
            numerics.insert(k.into(), json!(v));
        }
    }
    json!({
        "model": model,
        "numerics": numerics,
        "outputs": { "lyapunov": a.lyapunov },
        "sweep": [ { "param": "s", "values": [a.s] } ],
    })
}

/// Runs `rotorsweep point`.
pub fn run(args: PointArgs) -> Result<(), CliError> {
    let spec = JobSpec::parse(&spec_json(&args).to_string())?;
    let params = spec.point(0);
    let result = rotorsweep_kernel::compute_point(&params);
    if args.json {
        let v = output::point_json(0, &params, &result);
        println!(
            "{}",
            serde_json::to_string(&v).map_err(anyhow::Error::from)?
        );
        return Ok(());
    }
    let m = &params.model;
    println!(
        "point  s = {}  alpha = {}  beta = {}  zeta = {}  f = {}",
        m.s, m.alpha, m.beta, m.zeta, m.f
    );
    let status = match result.status {
        rotorsweep_kernel::Status::Ok => "ok".to_string(),
        rotorsweep_kernel::Status::Diverged { period } => format!("diverged in period {period}"),
    };
    println!("status       {status}");
    println!("regime       {}", result.regime.kind.label());
    match result.lle {
        Some(l) => println!("LLE          {}", fmt_num(l)),
        None if args.lyapunov => println!("LLE          (none: diverged)"),
        None => println!("LLE          (not computed; add --lyapunov)"),
    }
    if let Some(st) = result.regime.stretching {
        println!("stretching   {}", fmt_num(st));
    }
    println!("max R        {}", fmt_num(result.max_r));
    println!("rub fraction {}", fmt_num(result.rub_fraction));
    let p = &result.poincare;
    let shown = p.len().min(8);
    println!(
        "Poincare     {} rows; last {shown} (X, X', Y, Y'):",
        p.len()
    );
    for i in p.len() - shown..p.len() {
        let r = p.row(i);
        println!(
            "  {:>12} {:>12} {:>12} {:>12}",
            fmt_num(r[0]),
            fmt_num(r[1]),
            fmt_num(r[2]),
            fmt_num(r[3])
        );
    }
    Ok(())
}

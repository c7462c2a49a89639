use rotorsweep_kernel::*;
fn main() {
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap_or(1.0)).collect();
    let (alpha, s, f) = (args[0], args[1], args[2]);
    let mut p = PointParams::paper(alpha, s);
    p.model.f = f;
    if args.len() > 3 { p.lyapunov = Some(LyapunovOptions::default()); }
    let t = std::time::Instant::now();
    let r = compute_point(&p);
    let el = t.elapsed();
    println!("{:?} lle={:?} max_r={:.4} rub={:.3} {:?} stretch={:?} best={:?} x0={:?} time={:?} ns/step={:.1}", r.regime.kind, r.lle, r.max_r, r.rub_fraction, r.status, r.regime.stretching, r.regime.best_period, r.poincare.x.first(), el, el.as_nanos() as f64 / p.numerics.total_steps() as f64);
}

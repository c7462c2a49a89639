//! Bitwise equality of results: what determinism, the cache and spot checks promise.

use rotorsweep_kernel::PointResult;

fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn same_opt(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => same_f64(a, b),
        (None, None) => true,
        _ => false,
    }
}

fn same_vec(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_f64(*x, *y))
}

/// True when two results are bitwise the same (every f64 compared by `to_bits`, so -0.0 differs
/// from 0.0 and a NaN equals the same NaN), unlike `PartialEq`.
pub fn results_bitwise_eq(a: &PointResult, b: &PointResult) -> bool {
    a.status == b.status
        && same_vec(&a.poincare.x, &b.poincare.x)
        && same_vec(&a.poincare.xdot, &b.poincare.xdot)
        && same_vec(&a.poincare.y, &b.poincare.y)
        && same_vec(&a.poincare.ydot, &b.poincare.ydot)
        && a.regime.kind == b.regime.kind
        && match (a.regime.best_period, b.regime.best_period) {
            (Some((p, r)), Some((q, s))) => p == q && same_f64(r, s),
            (None, None) => true,
            _ => false,
        }
        && same_opt(a.regime.stretching, b.regime.stretching)
        && same_opt(a.regime.lle, b.regime.lle)
        && same_opt(a.lle, b.lle)
        && same_f64(a.max_r, b.max_r)
        && same_f64(a.rub_fraction, b.rub_fraction)
        && match (a.convergence, b.convergence) {
            (Some(x), Some(y)) => {
                x.periods == y.periods
                    && x.converged == y.converged
                    && same_opt(x.residual, y.residual)
            }
            (None, None) => true,
            _ => false,
        }
}

//! A sweep against the paper's statements about it: an interval statement compared with our
//! sweep points inside it, a statement at one value with a point computed exactly there. The
//! main report scores every diagram this way, and every study that recomputes a diagram scores
//! its variant the same way, so that the scores stand side by side.

use rayon::ThreadPool;
use rotorsweep_kernel::{PointParams, PointResult, RegimeKind};

use crate::paper::Statement;
use crate::regimes::{compare_interval, compare_kinds, score, Comparison, Score};
use crate::run::{compute, Sweep};

/// How our sweep compares with the paper's statements about it.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The statements.
    pub statements: Vec<&'static Statement>,
    /// One comparison per statement.
    pub comparisons: Vec<Comparison>,
    /// For statements at one value: the point computed there (None for interval statements).
    pub at_points: Vec<Option<PointResult>>,
    /// The score over all statements.
    pub score: Score,
}

/// Compares `sweep` with `statements`: an interval statement with our sweep points inside it,
/// a statement at one value with a point computed exactly there (the sweep's other parameters).
pub fn evaluate(pool: &ThreadPool, sweep: &Sweep, statements: &[&'static Statement]) -> Evaluation {
    let base = sweep.params.first().copied();
    let mut extra: Vec<PointParams> = Vec::new();
    for st in statements.iter().filter(|s| s.is_point()) {
        if let Some(mut p) = base {
            sweep.param.apply(&mut p.model, st.lo);
            extra.push(p);
        }
    }
    let mut extra_results = compute(pool, &extra).into_iter();
    let kinds = sweep.kinds();
    let mut comparisons = Vec::new();
    let mut at_points = Vec::new();
    for st in statements {
        if st.is_point() {
            let r = extra_results.next();
            let k: Vec<RegimeKind> = r.iter().map(|r| r.regime.kind).collect();
            comparisons.push(compare_kinds(st, &k));
            at_points.push(r);
        } else {
            comparisons.push(compare_interval(st, &sweep.xs, &kinds));
            at_points.push(None);
        }
    }
    let score = score(&comparisons);
    Evaluation {
        statements: statements.to_vec(),
        comparisons,
        at_points,
        score,
    }
}

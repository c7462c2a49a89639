//! A whole job computed on this machine, every sweep kind included: the grid (or the basin
//! samples) in parallel, continuation chains in parallel and each in order, then refinement
//! rounds until no bracket of a change (of regime, or with `refine.jump` of attractor) between
//! converged points is wider than the tolerance. `rotorsweep sweep` and the reproduction report run jobs through it; the
//! server's store applies the same [`refinement_round`] to its stored results, so a job gives
//! the same points and results either way.
//!
//! Parallelism is rayon's: run it inside a pool (`pool.install(|| local::run(&spec))`) to choose
//! the threads. Results never depend on the thread count (the kernel's determinism).

use rayon::prelude::*;
use rotorsweep_kernel::{
    compute_chain, compute_points_parallel, PointParams, PointResult, RegimeKind, StateError,
};
use rotorsweep_spec::JobSpec;

use crate::boundary::{is_jump, Orbit};

/// One computed point of a job: its index (grid, chain or refined) and result.
pub type IndexedResult = (u64, PointResult);

/// Computes every point of `spec`, refinement included; sorted by index.
pub fn run(spec: &JobSpec) -> Result<Vec<IndexedResult>, StateError> {
    run_with_progress(spec, |_| {})
}

/// [`run`], calling `progress(points computed so far)` after each stage (the grid, each
/// chain, each refinement round).
pub fn run_with_progress(
    spec: &JobSpec,
    progress: impl Fn(usize) + Sync,
) -> Result<Vec<IndexedResult>, StateError> {
    let mut done: Vec<IndexedResult> = if spec.continuation().is_some() {
        let counter = std::sync::atomic::AtomicUsize::new(0);
        let chains: Vec<Vec<IndexedResult>> = (0..spec.chain_count())
            .into_par_iter()
            .map(|c| {
                let indices = spec.chain(c);
                let params: Vec<PointParams> =
                    indices.iter().map(|&i| spec.point(i as usize)).collect();
                let results = compute_chain(&params, None)?;
                let n = counter.fetch_add(indices.len(), std::sync::atomic::Ordering::Relaxed);
                progress(n + indices.len());
                Ok(indices
                    .into_iter()
                    .zip(results.into_iter().map(|(r, _)| r))
                    .collect())
            })
            .collect::<Result<_, StateError>>()?;
        chains.into_iter().flatten().collect()
    } else {
        let indices: Vec<u64> = (0..spec.point_count() as u64).collect();
        let results = compute_indices(spec, &indices);
        progress(results.len());
        results
    };
    if spec.refine().is_some() {
        // What a round compares of each point, kept from round to round (a point's orbit is
        // derived once).
        let mut compared: Vec<RefinePoint> = done
            .iter()
            .map(|(i, r)| RefinePoint::of(spec, *i, r))
            .collect();
        loop {
            let new = refinement_round(spec, compared.clone());
            if new.is_empty() {
                break;
            }
            let computed = compute_indices(spec, &new);
            compared.extend(computed.iter().map(|(i, r)| RefinePoint::of(spec, *i, r)));
            done.extend(computed);
            progress(done.len());
        }
    }
    done.sort_by_key(|(i, _)| *i);
    Ok(done)
}

fn compute_indices(spec: &JobSpec, indices: &[u64]) -> Vec<IndexedResult> {
    let params: Vec<PointParams> = indices.iter().map(|&i| spec.point(i as usize)).collect();
    indices
        .iter()
        .copied()
        .zip(compute_points_parallel(&params))
        .collect()
}

/// What a refinement round compares of one computed point: its index, its regime, whether it
/// reached its convergence cap unconverged, and for a job that refines on jumps
/// (`refine.jump`) its [`Orbit`].
#[derive(Clone, Debug)]
pub struct RefinePoint {
    /// The point's index (grid or refined).
    pub index: u64,
    /// Its regime (`PointResult::regime.kind`).
    pub kind: RegimeKind,
    /// Its max R and Poincare set; None for a job without `refine.jump` (nothing reads it).
    pub orbit: Option<Orbit>,
    /// A point of the convergence mode still on its transient at its cap
    /// ([`crate::identity::is_unconverged`]): its regime and set say where the transient was,
    /// not which attractor it goes to, so a round compares its neighbours across it.
    pub unconverged: bool,
}

impl RefinePoint {
    /// What a round of `spec` compares of point `index`'s result `r`: the orbit only when the
    /// job refines on jumps.
    pub fn of(spec: &JobSpec, index: u64, r: &PointResult) -> RefinePoint {
        let jumps = spec.refine().is_some_and(|f| f.jump.is_some());
        RefinePoint {
            index,
            kind: r.regime.kind,
            orbit: jumps.then(|| Orbit::of(r)),
            unconverged: crate::identity::is_unconverged(r),
        }
    }

    /// A point of the fixed discard compared by its regime alone (all a job without
    /// `refine.jump` or `numerics.converge` needs).
    pub fn regime(index: u64, kind: RegimeKind) -> RefinePoint {
        RefinePoint {
            index,
            kind,
            orbit: None,
            unconverged: false,
        }
    }
}

/// Whether the bracket between neighbours `a` and `b` is still to be bisected: their regimes
/// differ, or (with `refine.jump` J) they are of one regime but jump by more than J
/// ([`is_jump`]; a point without its orbit is compared by regime only).
fn brackets_a_change(a: &RefinePoint, b: &RefinePoint, jump: Option<f64>) -> bool {
    if a.kind != b.kind {
        return true;
    }
    match (jump, &a.orbit, &b.orbit) {
        (Some(j), Some(oa), Some(ob)) => is_jump(a.kind, oa, ob, j),
        _ => false,
    }
}

/// One round of boundary refinement of a `refine` job: `points` are its computed points
/// (failed points left out, so that their neighbours bracket across them), in any order.
/// Returns the indices to compute next, ascending: for each pair of neighbours in axis order
/// whose regimes differ, or (with `refine.jump`) that are one regime but jump
/// ([`crate::boundary`] module docs), the lattice point between them, unless the bracket is
/// already one lattice step (at most the tolerance) or that point is already computed.
///
/// Unconverged points ([`RefinePoint::unconverged`]) are no side of a bracket: a transient's
/// regime or set says nothing of the attractor it goes to. A bracket is between neighbouring
/// converged points, across the unconverged ones between them; a bracket that changes and
/// holds unconverged points is bisected at its two ends (between its lower side and the first
/// point inside, and between the last point inside and its upper side), so that each side
/// closes in on the unconverged points by bisection, a logarithmic number of points whatever
/// the lattice, and the bracket ends one lattice step from its first and last unconverged
/// points (`/boundaries` counts the unconverged points inside it). Bisecting every gap inside
/// instead would fill the whole bracket to the lattice where the transients outlast the cap.
///
/// The final set of points does not depend on how rounds are cut (the store runs a round
/// whenever a job has nothing queued, the local runner after each batch): the only point ever
/// inserted between two neighbours is their midpoint, so the set grows towards one fixed point
/// whatever the order.
pub fn refinement_round(spec: &JobSpec, mut points: Vec<RefinePoint>) -> Vec<u64> {
    let Some(refine) = spec.refine() else {
        return Vec::new();
    };
    points.sort_by_key(|p| spec.axis_position(p.index));
    let mut have: Vec<u64> = points.iter().map(|p| p.index).collect();
    have.sort_unstable();
    let mut new = Vec::new();
    // The last converged point: a bracket's lower side.
    let mut lower: Option<usize> = None;
    for (j, b) in points.iter().enumerate() {
        if b.unconverged {
            continue;
        }
        if let Some(i) = lower {
            if brackets_a_change(&points[i], b, refine.jump) {
                // The bracket's two ends (one gap when nothing is inside).
                let ends = [(i, i + 1), (j - 1, j)];
                new.extend(
                    ends[..if j == i + 1 { 1 } else { 2 }]
                        .iter()
                        .filter_map(|&(l, h)| {
                            spec.refine_midpoint(points[l].index, points[h].index)
                        })
                        .filter(|m| have.binary_search(m).is_err()),
                );
            }
        }
        lower = Some(j);
    }
    new.sort_unstable();
    new.dedup();
    new
}

//! The JSON answers of the analyses, built from a job's points fed in index order: one home for
//! their shape, so that the server's routes (`/attractors`, `/basins`, `/boundaries`,
//! `/branches`) and `rotorsweep sweep --summary` write the same bytes from the same results.
//!
//! Each summary is a [`Summary`]: made from a validated spec ([`AttractorMap::new`] ...), which
//! refuses a job of the wrong kind or above [`MAX_SUMMARY_POINTS`] with a [`SummaryError`], then
//! fed every finished point in ascending index order ([`Summary::add`], `None` for a point
//! that failed), then [`Summary::finish`]ed into its JSON. Points not fed are "not done".
//!
//! Memory: [`AttractorMap`] keeps one attractor id a point and a representative an
//! attractor; [`BasinSummary`] one value's samples at a time and the fractions per value;
//! [`BoundarySummary`] an (axis position, regime) pair a point; [`BranchSummary`] both
//! branches' signatures (a cycle's p rows, a set's 64). The limit bounds all four.

use rotorsweep_kernel::{PointResult, RegimeKind, Status};
use rotorsweep_spec::{AxisParam, Branch, Continuation, JobSpec};
use serde_json::{json, Value};

use crate::boundary::boundaries;
use crate::branches::branch_differences;
use crate::fractions::{basin_fractions, EventKind};
use crate::identity::{same_attractor, Attractors, Signature, Tolerance};

/// The most points a job may have (its index bound, [`JobSpec::max_index`]) for a summary: a
/// per-point answer of 250,000 entries is a few MB of JSON.
pub const MAX_SUMMARY_POINTS: u64 = 250_000;

/// Why a summary does not apply to a job.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SummaryError {
    /// The machine-readable code: `not_a_basins_job`, `not_a_continuation_both_job`,
    /// `not_one_axis`, `too_many_points`.
    pub code: &'static str,
    /// What is wrong, in a sentence.
    pub message: String,
}

impl std::fmt::Display for SummaryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SummaryError {}

/// A summary of a job's points, fed in ascending index order.
pub trait Summary {
    /// Point `index` finished with `result` (None: it failed).
    fn add(&mut self, index: u64, result: Option<&PointResult>);
    /// The answer.
    fn finish(self) -> Value;
}

fn too_large(spec: &JobSpec) -> Result<(), SummaryError> {
    let n = spec.max_index();
    if n > MAX_SUMMARY_POINTS {
        return Err(SummaryError {
            code: "too_many_points",
            message: format!(
                "the job numbers {n} points; its summaries are limited to {MAX_SUMMARY_POINTS}"
            ),
        });
    }
    Ok(())
}

/// The regime a summary names: the point's, or diverged for a point that diverged.
fn kind_of(r: &PointResult) -> RegimeKind {
    match r.status {
        Status::Diverged { .. } => RegimeKind::Diverged,
        Status::Ok => r.regime.kind,
    }
}

fn rows_json(s: &Signature) -> Value {
    Value::Array(s.rows().iter().map(|r| json!(r)).collect())
}

fn axis_json(p: AxisParam) -> Value {
    json!(p.name())
}

// ---- attractors ----------------------------------------------------------------------------

/// `{"attractors": [{"id", "regime", "count", "poincare": [[X, X', Y, Y'], ...]}], "points":
/// [id | null, ...]}`: every finished point's attractor ([`Attractors`], in index order), one
/// entry per index below the job's index bound (null: not done or failed). For a two-axis sweep
/// over initial conditions this is the basin map.
pub struct AttractorMap {
    groups: Attractors,
    points: Vec<Option<u32>>,
}

impl AttractorMap {
    /// Any job up to [`MAX_SUMMARY_POINTS`].
    pub fn new(spec: &JobSpec) -> Result<AttractorMap, SummaryError> {
        too_large(spec)?;
        Ok(AttractorMap {
            groups: Attractors::new(Tolerance::default()),
            points: vec![None; spec.point_count()],
        })
    }
}

impl Summary for AttractorMap {
    fn add(&mut self, index: u64, result: Option<&PointResult>) {
        let Some(r) = result else { return };
        let i = index as usize;
        if i >= self.points.len() {
            // A refined point beyond the grid (bounded by the index bound checked in `new`).
            self.points.resize(i + 1, None);
        }
        self.points[i] = Some(self.groups.assign(Signature::of(r)) as u32);
    }

    fn finish(self) -> Value {
        let attractors: Vec<Value> = self
            .groups
            .list()
            .iter()
            .map(|a| {
                json!({
                    "id": a.id,
                    "regime": a.representative.kind().label(),
                    "count": a.count,
                    "poincare": rows_json(&a.representative),
                })
            })
            .collect();
        json!({ "attractors": attractors, "points": self.points })
    }
}

// ---- basins --------------------------------------------------------------------------------

/// `{"param", "samples": K, "values": [{"value", "attractors": [{"id", "share", "count",
/// "regime", "poincare"}], "failed", "pending"}], "events": [{"value", "attractor", "kind":
/// "born" | "vanished" | "merged", "into": id | null}]}`: [`basin_fractions`] of a `basins`
/// job. `failed` samples failed to compute, `pending` have not finished; neither counts in a
/// share.
pub struct BasinSummary {
    param: AxisParam,
    samples: u32,
    values: Vec<f64>,
    /// Signatures by value, sample j at position j.
    signatures: Vec<Vec<Option<Signature>>>,
    failed: Vec<usize>,
    done: Vec<usize>,
}

impl BasinSummary {
    /// A `basins` job only.
    pub fn new(spec: &JobSpec) -> Result<BasinSummary, SummaryError> {
        let Some(b) = spec.basins() else {
            return Err(SummaryError {
                code: "not_a_basins_job",
                message: "basin fractions need a job with `basins`".into(),
            });
        };
        too_large(spec)?;
        let axis = &spec.sweep[0];
        let n = axis.len();
        Ok(BasinSummary {
            param: axis.param,
            samples: b.samples,
            values: (0..n).map(|i| axis.value(i)).collect(),
            signatures: vec![vec![None; b.samples as usize]; n],
            failed: vec![0; n],
            done: vec![0; n],
        })
    }
}

impl Summary for BasinSummary {
    fn add(&mut self, index: u64, result: Option<&PointResult>) {
        let k = u64::from(self.samples);
        let (i, j) = ((index / k) as usize, (index % k) as usize);
        if i >= self.values.len() {
            return;
        }
        self.done[i] += 1;
        match result {
            Some(r) => self.signatures[i][j] = Some(Signature::of(r)),
            None => self.failed[i] += 1,
        }
    }

    fn finish(self) -> Value {
        let k = self.samples as usize;
        let fractions = basin_fractions(
            self.values.iter().copied().zip(self.signatures),
            &Tolerance::default(),
        );
        let values: Vec<Value> = fractions
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let attractors: Vec<Value> = v
                    .attractors
                    .iter()
                    .map(|a| {
                        json!({
                            "id": a.id,
                            "share": a.share,
                            "count": a.count,
                            "regime": a.kind.label(),
                            "poincare": rows_json(&a.representative),
                        })
                    })
                    .collect();
                json!({
                    "value": v.value,
                    "attractors": attractors,
                    "failed": self.failed[i],
                    "pending": k - self.done[i],
                })
            })
            .collect();
        let events: Vec<Value> = fractions
            .events
            .iter()
            .map(|e| {
                let (kind, into) = match e.kind {
                    EventKind::Born => ("born", None),
                    EventKind::Vanished { into } => ("vanished", into),
                    EventKind::Merged { into } => ("merged", Some(into)),
                };
                json!({"value": e.value, "attractor": e.attractor, "kind": kind, "into": into})
            })
            .collect();
        json!({
            "param": axis_json(self.param),
            "samples": self.samples,
            "values": values,
            "events": events,
        })
    }
}

// ---- boundaries ----------------------------------------------------------------------------

/// `{"param", "points": n, "boundaries": [{"from", "to", "lo", "hi"}]}`: the regime
/// [`boundaries`] of a one-axis job's finished points in axis order (a refinement job's refined
/// points included; failed points left out, so that their neighbours bracket across them).
/// For a continuation "both" job each boundary also names its `"branch"` (the up branch's
/// first, then the down branch's).
pub struct BoundarySummary {
    spec: JobSpec,
    /// (branch, axis position, value, regime) of each finished point.
    points: Vec<(Option<Branch>, u64, f64, RegimeKind)>,
}

impl BoundarySummary {
    /// A one-axis job that is not a `basins` job (whose points share their values).
    pub fn new(spec: &JobSpec) -> Result<BoundarySummary, SummaryError> {
        if spec.sweep.len() != 1 {
            return Err(SummaryError {
                code: "not_one_axis",
                message: "boundaries need a one-axis sweep".into(),
            });
        }
        if spec.basins().is_some() {
            return Err(SummaryError {
                code: "not_one_axis",
                message: "a basins job's samples share their values: see /basins".into(),
            });
        }
        too_large(spec)?;
        Ok(BoundarySummary {
            spec: spec.clone(),
            points: Vec::new(),
        })
    }
}

impl Summary for BoundarySummary {
    fn add(&mut self, index: u64, result: Option<&PointResult>) {
        let Some(r) = result else { return };
        if index >= self.spec.max_index() {
            return;
        }
        let value = self.spec.axis_values(index as usize)[0].1;
        let branch = self.spec.branch(index);
        let position = self.spec.axis_position(index);
        self.points.push((branch, position, value, kind_of(r)));
    }

    fn finish(mut self) -> Value {
        let both = matches!(self.spec.continuation(), Some((_, Continuation::Both)));
        let n = self.points.len();
        // Up before down (Branch's order is its declaration's), axis order within each.
        self.points
            .sort_by_key(|(b, q, _, _)| (b.map(|b| b == Branch::Down), *q));
        let mut out = Vec::new();
        let branches: &[Option<Branch>] = if both {
            &[Some(Branch::Up), Some(Branch::Down)]
        } else {
            &[None]
        };
        for &branch in branches {
            let run: Vec<(f64, RegimeKind)> = self
                .points
                .iter()
                .filter(|(b, ..)| !both || *b == branch)
                .map(|&(_, _, v, k)| (v, k))
                .collect();
            for b in boundaries(&run) {
                let mut v = json!({
                    "from": b.from.label(),
                    "to": b.to.label(),
                    "lo": b.lo,
                    "hi": b.hi,
                });
                if let Some(branch) = branch {
                    v["branch"] = json!(branch.name());
                }
                out.push(v);
            }
        }
        json!({
            "param": axis_json(self.spec.sweep[0].param),
            "points": n,
            "boundaries": out,
        })
    }
}

// ---- branches ------------------------------------------------------------------------------

/// `{"param", "other": null | {"param"}, "pairs": [{"value", "other", "up", "down", "same"}],
/// "intervals": [{"first", "last", "other", "same_regime", "pairs": [{"value", "up",
/// "down"}]}]}` of a continuation "both" job: every grid point once, with the regimes of its
/// two branches (null where a branch's point has not finished or failed) and whether they went
/// to the same attractor; and [`branch_differences`] (hysteresis) along the continuation axis,
/// for each value of the other axis (`other`: its value, null for a one-axis sweep).
pub struct BranchSummary {
    spec: JobSpec,
    grid: u64,
    /// The up branch's signatures by grid index, until the down branch pairs them.
    up: Vec<Option<Signature>>,
    down: Vec<Option<Signature>>,
}

impl BranchSummary {
    /// A continuation "both" job only.
    pub fn new(spec: &JobSpec) -> Result<BranchSummary, SummaryError> {
        if !matches!(spec.continuation(), Some((_, Continuation::Both))) {
            return Err(SummaryError {
                code: "not_a_continuation_both_job",
                message: "branches need a job with `\"continuation\": \"both\"`".into(),
            });
        }
        too_large(spec)?;
        let grid = spec.grid_count();
        Ok(BranchSummary {
            spec: spec.clone(),
            grid: grid as u64,
            up: vec![None; grid],
            down: vec![None; grid],
        })
    }
}

impl Summary for BranchSummary {
    fn add(&mut self, index: u64, result: Option<&PointResult>) {
        let Some(r) = result else { return };
        let (g, list) = if index < self.grid {
            (index, &mut self.up)
        } else if index < 2 * self.grid {
            (index - self.grid, &mut self.down)
        } else {
            return;
        };
        list[g as usize] = Some(Signature::of(r));
    }

    fn finish(self) -> Value {
        let tol = Tolerance::default();
        let (axis, _) = self.spec.continuation().expect("checked in new");
        let other_axis = (self.spec.sweep.len() == 2).then(|| 1 - axis);
        // The grid point's continuation value and other-axis value.
        let coords = |g: u64| {
            let values = self.spec.axis_values(g as usize);
            (values[axis].1, other_axis.map(|o| values[o].1))
        };
        let label = |s: &Option<Signature>| s.as_ref().map(|s| s.kind().label());
        let pairs: Vec<Value> = (0..self.grid)
            .map(|g| {
                let (value, other) = coords(g);
                let (u, d) = (&self.up[g as usize], &self.down[g as usize]);
                let same = match (u, d) {
                    (Some(u), Some(d)) => Some(same_attractor(u, d, &tol)),
                    _ => None,
                };
                json!({"value": value, "other": other, "up": label(u), "down": label(d), "same": same})
            })
            .collect();
        // One run of the continuation axis per value of the other axis: chain c of the up
        // branch (c < chain_count / 2) lists its grid indices in ascending value order.
        let mut intervals = Vec::new();
        for c in 0..self.spec.chain_count() / 2 {
            let chain = self.spec.chain(c);
            let values: Vec<f64> = chain.iter().map(|&g| coords(g).0).collect();
            let up: Vec<Option<Signature>> =
                chain.iter().map(|&g| self.up[g as usize].clone()).collect();
            let down: Vec<Option<Signature>> = chain
                .iter()
                .map(|&g| self.down[g as usize].clone())
                .collect();
            let other = chain.first().and_then(|&g| coords(g).1);
            for run in branch_differences(&values, &up, &down, &tol) {
                let pairs: Vec<Value> = run
                    .pairs
                    .iter()
                    .map(|p| json!({"value": p.value, "up": p.up.label(), "down": p.down.label()}))
                    .collect();
                intervals.push(json!({
                    "first": run.first,
                    "last": run.last,
                    "other": other,
                    "same_regime": run.same_regime_count(),
                    "pairs": pairs,
                }));
            }
        }
        json!({
            "param": axis_json(self.spec.sweep[axis].param),
            "other": other_axis.map(|o| json!({"param": axis_json(self.spec.sweep[o].param)})),
            "pairs": pairs,
            "intervals": intervals,
        })
    }
}

/// The summary `rotorsweep sweep --summary` writes for a job: basins for a `basins` job,
/// branches for a continuation "both", boundaries for any other one-axis job, attractors for a
/// two-axis job (its basin map when it sweeps initial conditions).
pub fn summary_for(spec: &JobSpec) -> Result<Box<dyn DynSummary>, SummaryError> {
    if spec.basins().is_some() {
        return Ok(Box::new(BasinSummary::new(spec)?));
    }
    if matches!(spec.continuation(), Some((_, Continuation::Both))) {
        return Ok(Box::new(BranchSummary::new(spec)?));
    }
    if spec.sweep.len() == 1 {
        return Ok(Box::new(BoundarySummary::new(spec)?));
    }
    Ok(Box::new(AttractorMap::new(spec)?))
}

/// A [`Summary`] behind a box (its `finish` takes the box).
pub trait DynSummary {
    /// [`Summary::add`].
    fn add(&mut self, index: u64, result: Option<&PointResult>);
    /// [`Summary::finish`].
    fn finish_boxed(self: Box<Self>) -> Value;
}

impl<S: Summary> DynSummary for S {
    fn add(&mut self, index: u64, result: Option<&PointResult>) {
        Summary::add(self, index, result)
    }

    fn finish_boxed(self: Box<Self>) -> Value {
        (*self).finish()
    }
}

//! The JSON answers of the analyses, built from a job's points fed in index order: one home for
//! their shape, so that the server's routes (`/attractors`, `/basins`, `/boundaries`,
//! `/branches`) and `rotorsweep sweep --summary` write the same bytes from the same results.
//!
//! Each summary is a [`Summary`]: made from a validated spec ([`AttractorMap::new`] ...), which
//! refuses a job of the wrong kind or above [`MAX_SUMMARY_POINTS`] with a [`SummaryError`], then
//! fed every finished point in ascending index order ([`Summary::add`], `None` for a point
//! that failed), then [`Summary::finish`]ed into its JSON. Points not fed are "not done".
//!
//! Memory: [`AttractorMap`] keeps every finished point's Poincare set until it groups them
//! all at the end (a grouping that does not depend on the order of the points needs them
//! all), cut to fewer rows for a map too large for whole sets ([`AttractorMap::with_rows`],
//! `crate::cost::attractor_set_rows`); [`BasinSummary`] one value's samples at a time and the fractions per value;
//! [`BoundarySummary`] an (axis position, regime) pair a point; [`BranchSummary`] the up
//! branch's signatures (its last 64 rows) until the down branch pairs them. The point limit
//! bounds all four, and `crate::cost` models each one's work and bytes: the server plans an
//! answer with it and gives the groupings a cap on their attractors
//! ([`AttractorMap::with_cap`], [`BasinSummary::with_cap`]); a grouping past the cap is a
//! [`SummaryError`] `too_many_attractors`.

use rotorsweep_kernel::{PointResult, RegimeKind, Status};
use rotorsweep_spec::{AxisParam, Branch, Continuation, JobSpec, Limits};
use serde_json::{json, Value};

use crate::boundary::boundaries;
use crate::branches::{differences_of, restarted as restarted_of, Compared};
use crate::cost::{attractor_set_rows, set_rows};
use crate::fractions::{BasinTracker, EventKind};
use crate::grouping::Attractors;
use crate::identity::{same_attractor, Signature, Tolerance, MIN_SET_ROWS, SET_ROWS};

/// The most points a job may have (its index bound, [`JobSpec::max_index`]) for a summary: a
/// per-point answer of 250,000 entries is a few MB of JSON.
pub const MAX_SUMMARY_POINTS: u64 = 250_000;

pub use crate::error::SummaryError;

/// A summary of a job's points, fed in ascending index order.
pub trait Summary {
    /// Point `index` finished with `result` (None: it failed). An error
    /// (`too_many_attractors`) ends the summary.
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError>;
    /// The answer.
    fn finish(self) -> Result<Value, SummaryError>;

    /// [`Summary::finish`], asking `stop` as it works where finishing is long (the grouping of
    /// [`AttractorMap`]): Ok(None) once it says true.
    fn finish_until(self, stop: &dyn Fn() -> bool) -> Result<Option<Value>, SummaryError>
    where
        Self: Sized,
    {
        if stop() {
            return Ok(None);
        }
        self.finish().map(Some)
    }
}

/// The error of a grouping that would form more than `cap` attractors.
fn too_many_attractors(cap: usize, what: &str) -> SummaryError {
    SummaryError {
        code: "too_many_attractors",
        message: format!(
            "{what} form more than {cap} attractors, the most this analysis may form (the \
             server's --max-attractors, or fewer where the job's size leaves room for fewer \
             within --max-analysis-work and --max-analysis-bytes)"
        ),
    }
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
/// [id | null, ...], "unconverged": n}`: every finished point's attractor ([`Attractors`]: the
/// same groups in any order of the points; `regime` is a group's most common regime), one
/// entry per index below the job's index bound (null: not done, failed, or unconverged). A
/// point of the convergence mode that did not converge is in no attractor and counts in
/// `unconverged` (`crate::identity`, "Unconverged points"). For a two-axis sweep over initial
/// conditions this is the basin map.
pub struct AttractorMap {
    groups: Attractors,
    /// The index of each set pushed to `groups`, in order.
    indices: Vec<u32>,
    points: usize,
    /// Rows each set keeps ([`Signature::kept`]).
    rows: usize,
    /// Points of the convergence mode that did not converge (grouped nowhere).
    unconverged: usize,
}

impl AttractorMap {
    /// Any job up to [`MAX_SUMMARY_POINTS`], its sets cut to the rows the default limits allow
    /// (`crate::cost::attractor_set_rows`: whole sets up to about 110,000 points), as a server
    /// with the default limits does.
    pub fn new(spec: &JobSpec) -> Result<AttractorMap, SummaryError> {
        AttractorMap::grouped(spec, Attractors::new(Tolerance::default()))
    }

    /// [`AttractorMap::new`] forming at most `cap` attractors.
    pub fn with_cap(spec: &JobSpec, cap: usize) -> Result<AttractorMap, SummaryError> {
        AttractorMap::grouped(spec, Attractors::with_cap(Tolerance::default(), cap))
    }

    /// This map keeping `rows` rows a set (at least one; a plan's
    /// [`set_rows`](crate::cost::AnalysisCost::set_rows)).
    pub fn with_rows(mut self, rows: usize) -> AttractorMap {
        self.rows = rows.max(1);
        self
    }

    fn grouped(spec: &JobSpec, groups: Attractors) -> Result<AttractorMap, SummaryError> {
        too_large(spec)?;
        let rows = attractor_set_rows(spec, &Limits::default())
            .unwrap_or(MIN_SET_ROWS as u64)
            .min(set_rows(spec));
        Ok(AttractorMap {
            groups,
            indices: Vec::new(),
            points: spec.point_count(),
            rows: usize::try_from(rows).unwrap_or(SET_ROWS).max(1),
            unconverged: 0,
        })
    }
}

impl Summary for AttractorMap {
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError> {
        let Some(r) = result else { return Ok(()) };
        // A refined point may lie beyond the grid (bounded by the index bound checked in
        // `new`, so the index fits).
        self.points = self.points.max(index as usize + 1);
        let s = Signature::kept(r, self.rows);
        if s.is_unconverged() {
            self.unconverged += 1;
            return Ok(());
        }
        self.indices.push(index as u32);
        self.groups.push(s);
        Ok(())
    }

    fn finish(self) -> Result<Value, SummaryError> {
        Ok(self
            .finish_until(&|| false)?
            .expect("a summary never stopped finishes"))
    }

    fn finish_until(self, stop: &dyn Fn() -> bool) -> Result<Option<Value>, SummaryError> {
        let Some(grouping) = self
            .groups
            .finish_until(stop)
            .map_err(|e| too_many_attractors(e.cap, "the job's points"))?
        else {
            return Ok(None);
        };
        let mut points: Vec<Option<u32>> = vec![None; self.points];
        for (&i, &id) in self.indices.iter().zip(&grouping.ids) {
            points[i as usize] = Some(id as u32);
        }
        let attractors: Vec<Value> = grouping
            .attractors
            .iter()
            .map(|a| {
                json!({
                    "id": a.id,
                    "regime": a.kind.label(),
                    "count": a.count,
                    "poincare": rows_json(&a.representative),
                })
            })
            .collect();
        Ok(Some(json!({
            "attractors": attractors,
            "points": points,
            "unconverged": self.unconverged,
        })))
    }
}

// ---- basins --------------------------------------------------------------------------------

/// `{"param", "samples": K, "values": [{"value", "attractors": [{"id", "share", "count",
/// "regime", "poincare"}], "failed", "pending", "unconverged"}], "events": [{"value",
/// "attractor", "kind": "born" | "vanished" | "merged", "into": id | null}]}`:
/// [`basin_fractions`](crate::fractions::basin_fractions) of a `basins` job. `failed` samples
/// failed to compute, `pending` have not finished, `unconverged` ran the convergence mode to
/// its cap without converging; none of them counts in a share.
pub struct BasinSummary {
    param: AxisParam,
    samples: u32,
    values: Vec<f64>,
    /// The value whose samples are being fed, and its samples (sample j at position j); the
    /// values before it are in `tracker`.
    current: usize,
    signatures: Vec<Option<Signature>>,
    tracker: BasinTracker,
    failed: Vec<usize>,
    done: Vec<usize>,
}

impl BasinSummary {
    /// A `basins` job only.
    pub fn new(spec: &JobSpec) -> Result<BasinSummary, SummaryError> {
        BasinSummary::capped(spec, None)
    }

    /// [`BasinSummary::new`] forming at most `cap` attractors at each value.
    pub fn with_cap(spec: &JobSpec, cap: usize) -> Result<BasinSummary, SummaryError> {
        BasinSummary::capped(spec, Some(cap))
    }

    fn capped(spec: &JobSpec, cap: Option<usize>) -> Result<BasinSummary, SummaryError> {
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
            current: 0,
            signatures: vec![None; b.samples as usize],
            tracker: BasinTracker::new(Tolerance::default(), cap),
            failed: vec![0; n],
            done: vec![0; n],
        })
    }

    /// Hands every value before `value` to the tracker.
    fn flush_to(&mut self, value: usize) -> Result<(), SummaryError> {
        while self.current < value.min(self.values.len()) {
            let v = self.values[self.current];
            self.tracker.push(v, &self.signatures).map_err(|cap| {
                too_many_attractors(cap, &format!("the samples at {} = {v}", self.param.name()))
            })?;
            self.signatures.iter_mut().for_each(|s| *s = None);
            self.current += 1;
        }
        Ok(())
    }
}

impl Summary for BasinSummary {
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError> {
        let k = u64::from(self.samples);
        let (i, j) = ((index / k) as usize, (index % k) as usize);
        // Past the values, or before the current one (the points come in index order).
        if i >= self.values.len() || i < self.current {
            return Ok(());
        }
        self.flush_to(i)?;
        self.done[i] += 1;
        match result {
            Some(r) => self.signatures[j] = Some(Signature::of(r)),
            None => self.failed[i] += 1,
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Value, SummaryError> {
        self.flush_to(self.values.len())?;
        let k = self.samples as usize;
        let fractions = self.tracker.finish();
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
                    "unconverged": v.unconverged,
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
        Ok(json!({
            "param": axis_json(self.param),
            "samples": self.samples,
            "values": values,
            "events": events,
        }))
    }
}

// ---- boundaries ----------------------------------------------------------------------------

/// `{"param", "points": n, "unconverged": u, "boundaries": [{"from", "to", "lo", "hi",
/// "unconverged"}]}`: the regime [`boundaries`] of a one-axis job's finished points in axis
/// order (a refinement job's refined points included; failed points left out, so that their
/// neighbours bracket across them). For a continuation "both" job each boundary also names its
/// `"branch"` (the up branch's first, then the down branch's).
///
/// A point of the convergence mode that reached its cap unconverged
/// ([`crate::identity::is_unconverged`]) is no side of a boundary: its regime is its
/// transient's. It is counted in `unconverged` (of `points`), and the bracket of converged
/// neighbours across it counts it in its own `unconverged` (the points inside `lo .. hi`
/// whose regime is unknown; 0 for a bracket of converged neighbours).
pub struct BoundarySummary {
    spec: JobSpec,
    /// (branch, axis position, value, regime, unconverged) of each finished point.
    points: Vec<(Option<Branch>, u64, f64, RegimeKind, bool)>,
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
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError> {
        let Some(r) = result else { return Ok(()) };
        if index >= self.spec.max_index() {
            return Ok(());
        }
        let value = self.spec.axis_values(index as usize)[0].1;
        let branch = self.spec.branch(index);
        let position = self.spec.axis_position(index);
        let unconverged = crate::identity::is_unconverged(r);
        self.points
            .push((branch, position, value, kind_of(r), unconverged));
        Ok(())
    }

    fn finish(mut self) -> Result<Value, SummaryError> {
        let both = matches!(self.spec.continuation(), Some((_, Continuation::Both)));
        let n = self.points.len();
        // Up before down (Branch's order is its declaration's), axis order within each.
        self.points
            .sort_by_key(|(b, q, ..)| (b.map(|b| b == Branch::Down), *q));
        let mut out = Vec::new();
        let branches: &[Option<Branch>] = if both {
            &[Some(Branch::Up), Some(Branch::Down)]
        } else {
            &[None]
        };
        for &branch in branches {
            let on_branch = || {
                self.points
                    .iter()
                    .filter(move |(b, ..)| !both || *b == branch)
            };
            // The converged points, each with the unconverged ones since the previous.
            let mut run: Vec<(f64, RegimeKind)> = Vec::new();
            let mut inside: Vec<u64> = Vec::new();
            let mut skipped = 0u64;
            for &(_, _, v, k, unconverged) in on_branch() {
                if unconverged {
                    skipped += 1;
                    continue;
                }
                run.push((v, k));
                inside.push(skipped);
                skipped = 0;
            }
            // `boundaries` of the converged run, each beside the unconverged points inside it
            // (inside[k] counts those between run[k - 1] and run[k]).
            let within = run
                .windows(2)
                .zip(inside.get(1..).unwrap_or(&[]))
                .filter(|(w, _)| w[0].1 != w[1].1)
                .map(|(_, u)| *u);
            for (b, u) in boundaries(&run).into_iter().zip(within) {
                let mut v = json!({
                    "from": b.from.label(),
                    "to": b.to.label(),
                    "lo": b.lo,
                    "hi": b.hi,
                    "unconverged": u,
                });
                if let Some(branch) = branch {
                    v["branch"] = json!(branch.name());
                }
                out.push(v);
            }
        }
        let unconverged = self.points.iter().filter(|p| p.4).count();
        Ok(json!({
            "param": axis_json(self.spec.sweep[0].param),
            "points": n,
            "unconverged": unconverged,
            "boundaries": out,
        }))
    }
}

// ---- branches ------------------------------------------------------------------------------

/// `{"param", "other": null | {"param"}, "pairs": [{"value", "other", "up", "down", "same",
/// "up_restarted", "down_restarted"}], "intervals": [{"first", "last", "other", "same_regime",
/// "pairs": [{"value", "up", "down"}]}], "lost": [{"branch", "value", "other", "cause":
/// "diverged" | "failed"}]}` of a continuation "both" job: every grid point once, with the
/// regimes of its two branches (null where a branch's point has not finished or failed),
/// whether they went to the same attractor, and whether either branch's point is on a
/// restarted segment (after its chain lost the branch, `crate::branches`);
/// [`branch_differences`](crate::branches::branch_differences) (hysteresis) along the
/// continuation axis, for each value of the other axis (`other`: its value, null for a one-axis
/// sweep), restarted pairs left out; and every point where a chain lost its branch, in chain
/// order (the up chains first).
pub struct BranchSummary {
    spec: JobSpec,
    grid: u64,
    /// The up branch's signatures by grid index, until the down branch pairs them.
    up: Vec<Option<Signature>>,
    /// Each grid point's up and down regimes (None: not finished or failed) and, once both
    /// finished, whether they went to the same attractor.
    up_kind: Vec<Option<RegimeKind>>,
    down_kind: Vec<Option<RegimeKind>>,
    same: Vec<Option<bool>>,
    /// Per point of both branches (by index): it failed or diverged, so its chain's next
    /// point restarted.
    lost: Vec<bool>,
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
            up_kind: vec![None; grid],
            down_kind: vec![None; grid],
            same: vec![None; grid],
            lost: vec![false; 2 * grid],
        })
    }
}

impl Summary for BranchSummary {
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError> {
        if index < 2 * self.grid {
            self.lost[index as usize] = result.is_none_or(|r| kind_of(r) == RegimeKind::Diverged);
        }
        let Some(r) = result else { return Ok(()) };
        let s = Signature::of(r);
        if index < self.grid {
            let g = index as usize;
            self.up_kind[g] = Some(s.kind());
            self.up[g] = Some(s);
        } else if index < 2 * self.grid {
            // The up branch's point came first (index order): compare now, keep the answer.
            let g = (index - self.grid) as usize;
            self.down_kind[g] = Some(s.kind());
            if let Some(u) = self.up[g].take() {
                // A branch point still on its transient (the convergence mode's cap reached)
                // is compared with nothing: `same` stays null, the pair out of the intervals.
                if !u.is_unconverged() && !s.is_unconverged() {
                    self.same[g] = Some(same_attractor(&u, &s, &Tolerance::default()));
                }
            }
        }
        Ok(())
    }

    fn finish(self) -> Result<Value, SummaryError> {
        let (axis, _) = self.spec.continuation().expect("checked in new");
        let other_axis = (self.spec.sweep.len() == 2).then(|| 1 - axis);
        // The grid point's continuation value and other-axis value.
        let coords = |g: u64| {
            let values = self.spec.axis_values(g as usize);
            (values[axis].1, other_axis.map(|o| values[o].1))
        };
        let label = |k: &Option<RegimeKind>| k.map(|k| k.label());
        // Each chain in its computation order: where it lost its branch, and the points after
        // that (restarted from their initial conditions, `crate::branches`).
        let mut restarted = vec![false; self.lost.len()];
        let mut lost = Vec::new();
        for c in 0..self.spec.chain_count() {
            let chain = self.spec.chain(c);
            let flags = restarted_of(chain.iter().map(|&i| self.lost[i as usize]));
            for (&i, r) in chain.iter().zip(flags) {
                restarted[i as usize] = r;
                if self.lost[i as usize] {
                    let g = i % self.grid;
                    let (value, other) = coords(g);
                    let branch = self.spec.branch(i).map(|b| b.name());
                    let kind = if i < self.grid {
                        self.up_kind[g as usize]
                    } else {
                        self.down_kind[g as usize]
                    };
                    let cause = if kind.is_some() { "diverged" } else { "failed" };
                    lost.push(json!({"branch": branch, "value": value, "other": other,
                                     "cause": cause}));
                }
            }
        }
        let grid = self.grid as usize;
        let pairs: Vec<Value> = (0..self.grid)
            .map(|g| {
                let (value, other) = coords(g);
                let g = g as usize;
                let (u, d) = (&self.up_kind[g], &self.down_kind[g]);
                json!({"value": value, "other": other, "up": label(u), "down": label(d),
                       "same": self.same[g], "up_restarted": restarted[g],
                       "down_restarted": restarted[grid + g]})
            })
            .collect();
        let compared = |g: u64| {
            let g = g as usize;
            if restarted[g] || restarted[grid + g] {
                return None;
            }
            match (self.up_kind[g], self.down_kind[g], self.same[g]) {
                (Some(up), Some(down), Some(same)) => Some(Compared { up, down, same }),
                _ => None,
            }
        };
        // One run of the continuation axis per value of the other axis: chain c of the up
        // branch (c < chain_count / 2) lists its grid indices in ascending value order.
        let mut intervals = Vec::new();
        for c in 0..self.spec.chain_count() / 2 {
            let chain = self.spec.chain(c);
            let values: Vec<f64> = chain.iter().map(|&g| coords(g).0).collect();
            let pairs: Vec<Option<Compared>> = chain.iter().map(|&g| compared(g)).collect();
            let other = chain.first().and_then(|&g| coords(g).1);
            for run in differences_of(&values, &pairs) {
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
        Ok(json!({
            "param": axis_json(self.spec.sweep[axis].param),
            "other": other_axis.map(|o| json!({"param": axis_json(self.spec.sweep[o].param)})),
            "pairs": pairs,
            "intervals": intervals,
            "lost": lost,
        }))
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
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError>;
    /// [`Summary::finish`].
    fn finish_boxed(self: Box<Self>) -> Result<Value, SummaryError>;
    /// [`Summary::finish_until`].
    fn finish_boxed_until(
        self: Box<Self>,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Value>, SummaryError>;
}

impl<S: Summary> DynSummary for S {
    fn add(&mut self, index: u64, result: Option<&PointResult>) -> Result<(), SummaryError> {
        Summary::add(self, index, result)
    }

    fn finish_boxed(self: Box<Self>) -> Result<Value, SummaryError> {
        (*self).finish()
    }

    fn finish_boxed_until(
        self: Box<Self>,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Value>, SummaryError> {
        (*self).finish_until(stop)
    }
}

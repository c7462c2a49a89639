//! The job spec ([`JobSpec`]): its serde form and its expansion into indexed points. It is
//! read in crate::parse, checked in crate::check; its sections are crate::sections and
//! crate::axis, its sweep kinds crate::sweeps (numbered in crate::indexing).

use rotorsweep_kernel::PointParams;
use serde::{Deserialize, Serialize};

use crate::axis::{Axis, AxisParam};
use crate::sections::{Converge, ConvergeSpec, ModelSpec, NumericsSpec, OutputsSpec};
use crate::sweeps::{Basins, Refine};

/// A job spec, docs/api.md: the body of POST /api/v1/jobs and the file of `rotorsweep sweep --spec`.
/// A parsed `JobSpec` is validated and has its preset (if any) resolved into the fields.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobSpec {
    /// Optional label.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A named preset (docs/model.md section 6) whose fields the rest of the spec overrides.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// The model.
    #[serde(default)]
    pub model: ModelSpec,
    /// The numerics.
    #[serde(default)]
    pub numerics: NumericsSpec,
    /// The outputs.
    #[serde(default)]
    pub outputs: OutputsSpec,
    /// One or two axes.
    #[serde(default)]
    pub sweep: Vec<Axis>,
    /// Leasing order among the jobs of one user: higher first (default 0, within
    /// [`PRIORITY_RANGE`]). Between users, leasing stays round robin, so a priority never lets
    /// one user take another's turn.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub priority: i32,
    /// Adaptive refinement of the regime boundaries of a one-axis grid sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<Refine>,
    /// Basin fractions along a one-axis sweep: K sampled initial conditions at every value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basins: Option<Basins>,
}

/// The priorities a spec may give.
pub const PRIORITY_RANGE: std::ops::RangeInclusive<i32> = -1000..=1000;

fn is_zero(v: &i32) -> bool {
    *v == 0
}

impl JobSpec {
    /// The number of grid points as u128 (the product of the axes' lengths; never wraps).
    pub(crate) fn grid_count_u128(&self) -> u128 {
        self.sweep
            .iter()
            .try_fold(1u128, |acc, a| acc.checked_mul(a.len_u128()))
            .unwrap_or(u128::MAX)
    }

    /// The number of points as u128: the grid's, twice for a continuation "both" (one per
    /// branch), K times for basins (one per sample); never wraps.
    pub(crate) fn point_count_u128(&self) -> u128 {
        self.grid_count_u128()
            .saturating_mul(u128::from(self.points_per_grid_point()))
    }

    /// Number of points of the job as submitted: the product of the axes' lengths, times 2
    /// for a continuation "both", times `basins.samples` for basins. The points that
    /// refinement adds later are not counted (see [`JobSpec::max_index`]).
    pub fn point_count(&self) -> usize {
        if self.sweep.is_empty() {
            return 0;
        }
        usize::try_from(self.point_count_u128()).unwrap_or(usize::MAX)
    }

    /// The number of grid points (the product of the axes' lengths).
    pub fn grid_count(&self) -> usize {
        if self.sweep.is_empty() {
            return 0;
        }
        usize::try_from(self.grid_count_u128()).unwrap_or(usize::MAX)
    }

    /// Calls `visit(axis, i)` with the index along each axis of grid point `grid` (row-major:
    /// the first axis outermost, the last varying fastest), last axis first. Allocates nothing.
    fn for_each_axis_index<'a>(&'a self, grid: usize, mut visit: impl FnMut(&'a Axis, usize)) {
        let mut rest = grid;
        for axis in self.sweep.iter().rev() {
            let n = axis.len();
            visit(axis, rest % n);
            rest /= n;
        }
    }

    /// Calls `visit(param, value)` for each swept parameter of point `index`, last axis
    /// first. Panics if the index is not one of the spec's (see [`JobSpec::max_index`]).
    fn for_each_axis_value(&self, index: usize, mut visit: impl FnMut(AxisParam, f64)) {
        let limit = self.max_index();
        assert!(
            (index as u64) < limit,
            "point index {index} out of range (the spec has {limit} points)"
        );
        if let Some(q) = self.refined_position(index as u64) {
            let axis = &self.sweep[0];
            visit(axis.param, self.lattice_value(q));
            return;
        }
        let grid = self.grid_index(index);
        self.for_each_axis_index(grid, |a, i| visit(a.param, a.value(i)));
    }

    /// The swept parameters' values at point `index`, one per axis, in axis order (for a
    /// refined point, its lattice value; for a basin sample, the value it samples at).
    /// Panics if `index >= max_index()`.
    pub fn axis_values(&self, index: usize) -> Vec<(AxisParam, f64)> {
        let mut out = Vec::with_capacity(self.sweep.len());
        self.for_each_axis_value(index, |p, v| out.push((p, v)));
        out.reverse();
        out
    }

    /// The parameters of point `index` (first axis outermost), computed directly: the model,
    /// the swept values over it, and for a basin sample its sampled initial conditions.
    /// Panics if `index >= max_index()`.
    pub fn point(&self, index: usize) -> PointParams {
        let mut model = self.model.resolve();
        // The axes sweep distinct parameters, so the order they are applied in does not matter.
        self.for_each_axis_value(index, |p, v| p.apply(&mut model, v));
        if let (Some(b), Some((_, j))) = (&self.basins, self.sample_of(index as u64)) {
            model.initial = b.initial(model.initial, j);
        }
        PointParams {
            model,
            numerics: self.numerics.resolve(),
            lyapunov: self.outputs.resolve(),
        }
    }

    /// Every point in index order.
    pub fn points(&self) -> impl Iterator<Item = PointParams> + '_ {
        (0..self.point_count()).map(|i| self.point(i))
    }

    /// True for a job whose answer is about attractors: basins (`basins`), a basin map (an
    /// axis over an initial condition) or a continuation. What these say needs the orbits
    /// settled (issue 19: 50 discarded periods leave the model's slow transients visible), so
    /// a new one converges by default ([`JobSpec::with_new_job_defaults`]); a plain sweep over
    /// model parameters, refined or not, keeps the paper's fixed discard.
    pub fn is_analysis(&self) -> bool {
        self.basins.is_some()
            || self
                .sweep
                .iter()
                .any(|a| a.param.is_initial() || a.continuation.is_some())
    }

    /// The spec with the defaults a job gets when it is created: an analysis job
    /// ([`JobSpec::is_analysis`]) without `numerics.converge` gets `{}` (the mode with its
    /// defaults), written into the spec so that the stored spec says it. A spec that states
    /// `converge` (an object or `false`), and every other job, is returned as it is.
    pub fn with_new_job_defaults(mut self) -> JobSpec {
        if self.is_analysis() && self.numerics.converge.is_none() {
            self.numerics.converge = Some(Converge::On(ConvergeSpec::default()));
        }
        self
    }

    /// The canonical JSON of this spec (round-trips through [`JobSpec::parse`]).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a spec always serialises")
    }
}

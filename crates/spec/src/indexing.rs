//! Where a point index lies in a spec beyond the plain grid (crate::sweeps says what each kind
//! is): its grid point, its continuation branch and chain, its place on the refinement lattice,
//! its basin sample, and the tag its point object carries.

use crate::axis::Continuation;
use crate::output::PointTag;
use crate::spec::JobSpec;
use crate::sweeps::{Basins, Branch, Refine};

impl JobSpec {
    /// How many points each grid point stands for: 2 for a continuation "both", K for basins,
    /// else 1.
    pub(crate) fn points_per_grid_point(&self) -> u64 {
        if let Some(b) = &self.basins {
            return u64::from(b.samples);
        }
        match self.continuation() {
            Some((_, Continuation::Both)) => 2,
            _ => 1,
        }
    }

    /// The grid point of a point that is not a refined one.
    pub(crate) fn grid_index(&self, index: usize) -> usize {
        let k = self.points_per_grid_point() as usize;
        if self.basins.is_some() {
            index / k
        } else {
            index % self.grid_count().max(1)
        }
    }

    /// The bound of the indices a job's points may have: [`JobSpec::point_count`], or for a
    /// refinement job `n + (n-1)(M-1)` (every lattice position). Indices that come back from
    /// workers are checked against it.
    pub fn max_index(&self) -> u64 {
        let n = self.point_count() as u64;
        match self.refine_steps() {
            Some(m) if n > 0 => n + (n - 1) * (m - 1),
            _ => n,
        }
    }

    // ---- continuation ----------------------------------------------------------------------

    /// The continuation axis and its direction(s), if the sweep has one.
    pub fn continuation(&self) -> Option<(usize, Continuation)> {
        self.sweep
            .iter()
            .enumerate()
            .find_map(|(i, a)| a.continuation.map(|c| (i, c)))
    }

    /// The branches of a continuation job in chain order: [Up], [Down] or [Up, Down].
    fn branches(c: Continuation) -> &'static [Branch] {
        match c {
            Continuation::Up => &[Branch::Up],
            Continuation::Down => &[Branch::Down],
            Continuation::Both => &[Branch::Up, Branch::Down],
        }
    }

    /// (continuation axis, its length L, the other axis's length O).
    fn chain_shape(&self) -> Option<(usize, u64, u64, Continuation)> {
        let (axis, c) = self.continuation()?;
        let len = self.sweep[axis].len() as u64;
        let other = (self.grid_count() as u64).checked_div(len)?;
        Some((axis, len, other, c))
    }

    /// The number of chains: one per (value of the other axis, branch); 0 without
    /// continuation.
    pub fn chain_count(&self) -> u64 {
        self.chain_shape()
            .map_or(0, |(_, _, other, c)| other * Self::branches(c).len() as u64)
    }

    /// The branch of point `index` of a continuation job (None for other jobs and out-of-range
    /// indices).
    pub fn branch(&self, index: u64) -> Option<Branch> {
        let (_, c) = self.continuation()?;
        if index >= self.point_count() as u64 {
            return None;
        }
        let b = index / self.grid_count() as u64;
        Some(Self::branches(c)[b as usize])
    }

    /// The chain of point `index` and its position in the chain's computation order (None for
    /// other jobs and out-of-range indices).
    pub fn chain_of(&self, index: u64) -> Option<(u64, u64)> {
        let (axis, len, other, c) = self.chain_shape()?;
        if index >= self.point_count() as u64 {
            return None;
        }
        let grid = len * other;
        let (b, g) = (index / grid, index % grid);
        // Row-major: the first axis outermost.
        let (k, o) = if axis == 0 {
            (g / other, g % other)
        } else {
            (g % len, g / len)
        };
        let position = match Self::branches(c)[b as usize] {
            Branch::Up => k,
            Branch::Down => len - 1 - k,
        };
        Some((b * other + o, position))
    }

    /// The indices of chain `chain` in computation order (empty for an unknown chain).
    pub fn chain(&self, chain: u64) -> Vec<u64> {
        let len = self.chain_shape().map_or(0, |(_, len, _, _)| len);
        (0..len)
            .map_while(|position| self.chain_index(chain, position))
            .collect()
    }

    /// The index of the point at `position` of chain `chain` (the inverse of
    /// [`Self::chain_of`]), without listing the chain; None for an unknown chain or position.
    pub fn chain_index(&self, chain: u64, position: u64) -> Option<u64> {
        let (axis, len, other, c) = self.chain_shape()?;
        let branches = Self::branches(c);
        if chain >= other * branches.len() as u64 || position >= len {
            return None;
        }
        let (b, o) = (chain / other, chain % other);
        let base = b * len * other;
        let k = match branches[b as usize] {
            Branch::Up => position,
            Branch::Down => len - 1 - position,
        };
        Some(
            base + if axis == 0 {
                k * other + o
            } else {
                o * len + k
            },
        )
    }

    // ---- refinement ------------------------------------------------------------------------

    /// The refinement of the job, if any.
    pub fn refine(&self) -> Option<Refine> {
        self.refine
    }

    /// M, the lattice's sub-steps per grid interval: ceil(step / tolerance), with a relative
    /// slack of 1e-12 so that a quotient that rounding puts a few ulps above an integer
    /// (0.01 / 1e-4 = 100.00000000000001) gives that integer. None without refinement (or
    /// before validation, for a spec without a grid step).
    pub fn refine_steps(&self) -> Option<u64> {
        let t = self.refine?.tolerance;
        let step = self.sweep.first()?.step?;
        let m = (step / t * (1.0 - 1e-12)).ceil();
        (m.is_finite() && m >= 1.0).then(|| m.min(u64::MAX as f64) as u64)
    }

    /// The lattice position of a refined index (>= the grid's count), None for a grid point
    /// or a job without refinement.
    pub(crate) fn refined_position(&self, index: u64) -> Option<u64> {
        let m = self.refine_steps()?;
        let n = self.point_count() as u64;
        if index < n || index >= self.max_index() {
            return None;
        }
        let k = index - n;
        let (i, r) = (k / (m - 1), k % (m - 1) + 1);
        Some(i * m + r)
    }

    /// The axis value of lattice position `q`: the grid's value for a multiple of M (the grid's
    /// own formula, so bitwise the grid point's value), else the grid value below plus r
    /// sub-steps.
    pub fn lattice_value(&self, q: u64) -> f64 {
        let axis = &self.sweep[0];
        let m = self.refine_steps().unwrap_or(1);
        let (i, r) = (q / m, q % m);
        let below = axis.value(i as usize);
        if r == 0 {
            below
        } else {
            let step = axis.step.expect("a refined axis is a grid");
            below + r as f64 * step / m as f64
        }
    }

    /// The index of lattice position `q` (the inverse of [`JobSpec::axis_position`]).
    fn lattice_index(&self, q: u64, m: u64) -> u64 {
        let n = self.point_count() as u64;
        let (i, r) = (q / m, q % m);
        if r == 0 {
            i
        } else {
            n + i * (m - 1) + r - 1
        }
    }

    /// The position of point `index` along the axis: its lattice position for a refinement
    /// job, so that sorting by it puts grid and refined points in axis order; for other jobs
    /// the index itself. Panics if `index >= max_index()`.
    pub fn axis_position(&self, index: u64) -> u64 {
        assert!(
            index < self.max_index(),
            "point index {index} out of range (the spec has {} points)",
            self.max_index()
        );
        match (self.refine_steps(), self.refined_position(index)) {
            (_, Some(q)) => q,
            (Some(m), None) => index * m,
            (None, None) => index,
        }
    }

    /// The index of the lattice point that bisects the bracket between points `a` and `b`
    /// (in either order): floor((qa + qb) / 2) of their lattice positions, or None when they
    /// are at most one lattice step apart (the bracket is at most the tolerance: done), when
    /// the job has no refinement, or when an index is out of range.
    pub fn refine_midpoint(&self, a: u64, b: u64) -> Option<u64> {
        let m = self.refine_steps()?;
        if a >= self.max_index() || b >= self.max_index() {
            return None;
        }
        let (qa, qb) = (self.axis_position(a), self.axis_position(b));
        let (lo, hi) = (qa.min(qb), qa.max(qb));
        (hi - lo >= 2).then(|| self.lattice_index(lo + (hi - lo) / 2, m))
    }

    // ---- basins ----------------------------------------------------------------------------

    /// The basin sampling of the job, if any.
    pub fn basins(&self) -> Option<&Basins> {
        self.basins.as_ref()
    }

    /// The value (along the axis) and sample of point `index` of a basin job: `index = i K +
    /// j`. None for other jobs and out-of-range indices.
    pub fn sample_of(&self, index: u64) -> Option<(usize, u32)> {
        let b = self.basins.as_ref()?;
        if index >= self.point_count() as u64 {
            return None;
        }
        let k = u64::from(b.samples);
        Some(((index / k) as usize, (index % k) as u32))
    }

    /// What sets point `index` apart in its point object and CSV row: its branch in a
    /// continuation job, its sample in a basin job (both None for a plain sweep, whose output
    /// is then unchanged).
    pub fn point_tag(&self, index: u64) -> PointTag {
        PointTag {
            branch: self.branch(index),
            sample: self.sample_of(index).map(|(_, j)| j),
        }
    }
}

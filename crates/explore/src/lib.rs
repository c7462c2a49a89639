//! What a sweep finds beyond its grid, computed from the points' results: which attractor a
//! point went to, where the regime changes along an axis, where the two branches of a
//! continuation differ (hysteresis), and how the basins of attraction share a parameter's
//! samples (basin fractions, with the values where attractors are born, vanish or merge).
//!
//! Pure functions of [`PointResult`](rotorsweep_kernel::PointResult)s (no I/O), so the server,
//! the command line and the reproduction report compute the same answers from the same
//! results; [`local`] computes a job with rayon.
//!
//! - [`identity`]: a point's [`Signature`] (its Poincare set, its regime as a label) and
//!   [`same_attractor`], with the threshold each set derives from itself.
//! - [`grouping`]: [`Attractors`], the grouping of points into attractors (the same in any
//!   order of the points).
//! - [`boundary`]: regime [`Boundary`]s along one axis, and [`is_jump`], when neighbours of one
//!   regime are on attractors apart (what `refine.jump` bisects).
//! - [`cost`]: what an analysis costs before it runs, and its plan under the limits.
//! - [`error`]: [`SummaryError`], why an analysis does not apply to a job or costs too much.
//! - [`branches`]: the intervals where a continuation's up and down branches differ.
//! - [`fractions`]: basin fractions along a parameter, attractors matched across its values.
//! - [`summary`]: the JSON answers of the analyses (the server's routes and `rotorsweep sweep
//!   --summary` write the same), built from a job's points in index order.
//! - [`local`]: a whole job computed on this machine (chains, basin samples, refinement
//!   rounds), and the refinement rule the store shares.
//!
//! ```
//! use rotorsweep_explore::{Attractors, Signature, Tolerance};
//! use rotorsweep_kernel::{compute_point, PointParams};
//!
//! let mut p = PointParams::paper(0.5, 0.5);
//! p.numerics.discard = 30;
//! p.numerics.keep = 20;
//! let a = compute_point(&p);
//! p.model.initial.x = 0.3; // another start, the same low-speed orbit
//! let b = compute_point(&p);
//! let g = Attractors::group(&[Signature::of(&a), Signature::of(&b)], &Tolerance::default());
//! assert_eq!(g.ids, [0, 0]);
//! assert_eq!(g.attractors.len(), 1);
//! ```
#![deny(missing_docs)]

pub mod boundary;
pub mod branches;
pub mod cost;
pub mod error;
pub mod fractions;
pub mod grouping;
pub mod identity;
pub mod local;
pub mod summary;

pub use boundary::{boundaries, is_jump, Boundary, Orbit};
pub use branches::{
    branch_differences, differences_of, restarted, BranchInterval, BranchPair, Compared,
};
pub use fractions::{
    basin_fractions, BasinFractions, BasinTracker, Event, EventKind, ValueAttractor, ValueFractions,
};
pub use grouping::{Attractor, Attractors, Grouping, TooManyAttractors};
pub use identity::{same_attractor, set_distance, SetDistance, Signature, Tolerance};
pub use summary::{
    summary_for, AttractorMap, BasinSummary, BoundarySummary, BranchSummary, DynSummary, Summary,
    SummaryError, MAX_SUMMARY_POINTS,
};

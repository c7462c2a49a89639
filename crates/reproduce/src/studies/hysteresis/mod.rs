//! A search for hysteresis in the paper's model (issue 12): every diagram the paper sweeps s
//! in (fig. 1 and fig. 26 at alpha = 0.5, fig. 3 at alpha = 1.0) recomputed as two
//! continuation chains, one up the s grid and one down it, each point starting from the whole
//! discrete state its neighbour ended in (`rotorsweep_kernel::compute_chain`), with the
//! diagram's own numerics and grid. Where the two branches end on different attractors
//! (`rotorsweep_explore::branch_differences`: another regime, or the same regime on another
//! Poincare set) the rotor has two coexisting motions at that speed, and which one it shows
//! depends on the way it came.
//!
//! A basin map then looks at one such s from the other side: a grid of starts (X0, Y0) at rest
//! velocities, each computed as a point from its initial conditions, grouped into attractors
//! (`rotorsweep_explore::Attractors`), each attractor matched against the two branches' orbits.
//! Without a hysteresis interval the map is drawn where the branches came closest to differing.
//!
//! `branches`: the two chains of a diagram and where they differ; `basins`: the basin map and
//! where it goes; `study`: the study, its figures and labels; `section`: its report section.

mod basins;
mod branches;
mod section;
mod study;

pub use basins::{
    basin_axis, basin_site, basin_study, BasinChoice, BasinStudy, BASIN_RANGE, BASIN_ROWS,
    BASIN_SIDE, QUICK_BASIN_SIDE,
};
pub use branches::{
    branch_sweeps, cycle_count, two_cycle_count, two_cycles, with_cycle, BranchDistance,
    BranchSweep, HYSTERESIS_DIAGRAMS,
};
pub use study::{branch_file, hysteresis_study, run, HysteresisStudy, BASIN_FILE};

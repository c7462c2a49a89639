//! The studies of the paper's missing or questionable inputs, each computed by the kernel, one
//! module each: `friction` (the coefficient f), `damping` (the scale of eq. 12), `operator`
//! (CFE-Euler against Gruenwald-Letnikov and other CFE orders), `time_step` (fig. 1 against
//! fig. 2), `readings` (the paper's other possible readings: zeta and beta of figs. 22-26
//! everywhere, and the intervals it implies without bounding), `hysteresis` (the diagrams over
//! s continued up and down, and a basin map), `refinement` (boundary refinement against a
//! uniform sweep) and `joint` (the paper read jointly: hard constraints, then readings crossed
//! with the sweep protocol, fitted on the diagrams' transition values and tested on the
//! single-point figures held out). Each owns its computation, its figure, its point count, the
//! conclusions it writes as sentences built from its own numbers, and its section of the
//! report. `shared` holds what they share (distances between diagrams, the rows of a scored
//! table); this module only declares them and re-exports their public names.

mod shared;

pub mod damping;
pub mod friction;
pub mod hysteresis;
pub mod joint;
pub mod operator;
pub mod readings;
pub mod refinement;
pub mod time_step;

pub use crate::evaluation::{evaluate, Evaluation};
pub use damping::DampingStudy;
pub use friction::{FRow, FStudy, F_STUDY_STEP, F_VALUES};
pub use hysteresis::{BasinStudy, BranchSweep, HysteresisStudy};
pub use joint::JointStudy;
pub use operator::{
    cfe_conclusions, cfe_numbers, operator_label, CfeNumbers, OperatorRow, OperatorStage,
    OperatorStudy, CFE_ORDERS, OPERATOR_HEADING, OPERATOR_STUDY_STEP, QUICK_GL_MEMORY,
};
pub use readings::{Reading, ReadingsStudy};
pub use refinement::{RefineRange, RefinementStudy};
pub use shared::{
    describe_counts, diagram_distance, fmt_f, mean_max_r, point_distance, w1, DiagramDistance,
};
pub use time_step::TimeStepStudy;

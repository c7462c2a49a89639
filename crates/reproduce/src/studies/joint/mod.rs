//! Which experiment did the paper run (issue 22)? The paper read jointly: hard constraints
//! first, then a grid of readings within them crossed with the sweep protocol, fitted on the
//! paper's stated transition values as errors in the swept parameter, and tested on the
//! single-point figures held out of the fit.
//!
//! The other studies vary one input at a time and score agreement. Here a reading is one
//! experiment for every figure: which zeta and beta the figures that leave them to section 4
//! were drawn with, the damping scale of eq. 12 and the friction coefficient f
//! (`candidates`). The paper draws bounded motion in every figure, which pins a range of f and
//! of the scale before anything is scored (`study::constraint`). A diagram drawn in one
//! simulation run, each value started from the last, is another experiment than one drawn from
//! rest, so every reading runs under four protocols (`protocol`). The fit reads the
//! transitions of the diagrams' interval statements (`transitions`); the single-point figures
//! are held out, the split fixed in `holdout` before anything is computed, so that the fit
//! cannot flatter itself. `lle_units` asks in which unit the paper's exponents are, from every
//! exponent it states; `section` writes the report's section.
//!
//! `candidates` and `transitions` depend on no other module here; `holdout` and `lle_units`
//! on the stored points only; `protocol` computes; `study` puts them together; `section`
//! writes. No module of this one imports a module that imports it.

pub mod candidates;
pub mod holdout;
pub mod lle_units;
pub mod protocol;
mod section;
pub mod study;
pub mod transitions;

pub use candidates::{JointReading, Scale, ZetaBeta, F_GRID};
pub use holdout::{HeldOutPoint, HeldOutScore, HELD_OUT};
pub use lle_units::{LleFit, UNITS};
pub use protocol::{Protocol, PROTOCOLS};
pub use study::{joint_study, run, score_runs, JointStudy, Scored};
pub use transitions::{stated_transitions, Fit, Transition, FIT_DIAGRAMS};

//! The numerics of the fractional-order-damped rub-impact Jeffcott rotor (the project's
//! docs/model.md; the paper's eqs. 5-12).
//!
//! A point is a [`PointParams`]: the non-dimensional [`Model`] of eq. 12 (alpha, s, beta, zeta,
//! kappa, G, f and the damping scale), the [`Numerics`] (operator, N steps a period, discard,
//! keep, divergence radius), and whether to compute the largest Lyapunov exponent.
//! [`compute_point`] runs it and returns a [`PointResult`]: the Poincare samples, the
//! [`Regime`], the LLE, and the rub indicators. [`compute_batch`] does the same for many points;
//! it is the entry point that fast paths sit behind.
//!
//! ```
//! use rotorsweep_kernel::{compute_point, PointParams, RegimeKind};
//!
//! let mut p = PointParams::paper(0.5, 0.5);
//! p.numerics.discard = 20;
//! p.numerics.keep = 10;
//! let r = compute_point(&p);
//! assert_eq!(r.regime.kind, RegimeKind::Periodic(1));
//! assert_eq!(r.poincare.len(), 10);
//! ```
//!
//! # Conventions
//!
//! Everything is non-dimensional as in docs/model.md section 2: X = x / delta, Y = y / delta,
//! T = omega t, so one forcing period is 2 pi in T and the contact circle is R = 1. Derivatives
//! (X', Y') and the Lyapunov exponent are per unit of T. Frequencies in spectra are multiples of
//! the rotation frequency.
//!
//! # Layout
//!
//! - [`cost`]: the modelled work and memory of a point and of its on-demand detail, stage by
//!   stage, in saturating arithmetic (what limits are checked against before anything runs).
//! - `params`: the physical set, the non-dimensional model, the numerics.
//! - `operator`: the CFE-Euler convergent (closed form) as an IIR filter, and Gruenwald-Letnikov.
//! - `rotor`: the discrete state and one step (filters, then RK4 with the fractional term held).
//! - `poincare`: the Poincare samples a run records and how it ended ([`Poincare`],
//!   [`Status`]), the vocabulary `point`, `regime` and `simd` share.
//! - `point`: one point's run, the Lyapunov exponent, the trajectory on demand (from rest, or
//!   from a continuation state: [`trajectory_from`]), a point and a chain started from a
//!   state ([`compute_point_from`], [`compute_chain`]).
//! - `benettin`: Benettin's accumulator (sum of logs, renormalisations, failure, exponent), one
//!   for the scalar and the SIMD paths.
//! - `converge`: the convergence mode ([`ConvergeOptions`], [`Convergence`]): blocks of
//!   periods after the discard until the Poincare set stops changing, or a cap, before the kept
//!   window; shared by the scalar and the SIMD paths.
//! - `continuation`: a point started from its neighbour's final state ([`ContinuationState`]):
//!   the semantics and the state's encoding.
//! - `regime`: period-p / quasi-periodic / chaotic / diverged, with the evidence.
//! - `spectrum`: the power spectrum of X(T) and its peaks.
//! - `batch`: many points at once, the interface the SIMD path sits behind ([`Engine`],
//!   [`compute_batch_with`], [`compute_points_parallel`]).
//! - `simd`: the SIMD lane engines (portable, AVX2, AVX-512), bitwise equal to the scalar path.
#![deny(missing_docs)]

mod batch;
mod benettin;
mod continuation;
mod converge;
pub mod cost;
pub mod operator;
mod params;
mod poincare;
mod point;
pub mod regime;
pub mod rotor;
mod simd;
pub mod spectrum;

pub use batch::{
    available_engines, compute_batch, compute_batch_with, compute_points_parallel,
    compute_points_parallel_with, Engine,
};
pub use continuation::{state_bytes, ContinuationState, StateError, StateErrorKind};
pub use converge::{ConvergeOptions, Convergence};
pub use params::{
    DampingScale, InitialState, LyapunovOptions, Model, Numerics, Operator, Physical, PointParams,
    DEFAULT_FRICTION,
};
pub use poincare::{Poincare, Status};
pub use point::{
    compute_chain, compute_point, compute_point_from, trajectory, trajectory_from, PointResult,
    Trajectory,
};
pub use regime::{Regime, RegimeKind};

/// The version of the kernel's results: part of the key of every cached point (the store's
/// shared result cache reuses a stored result only when its key, this version included, is
/// equal). Bump it in any change that can alter a result's bits for the same parameters (the
/// integrator, the operator, the regime classification, the Lyapunov method, the fields of
/// [`PointResult`]): results stored under the old version then stop being reused.
pub const RESULT_VERSION: u32 = 1;
pub use spectrum::{power_spectrum, Peak, Spectrum};

//! The sweep kinds beyond the fixed grid (issue 12): continuation, boundary refinement and
//! basin fractions. Each is a numbering of points over the same grid; this module says which
//! index is which point, which chain it belongs to, and where it sits on the refinement lattice.
//!
//! # Continuation
//!
//! `"continuation": "up" | "down" | "both"` on one axis. Each point starts from the final
//! state of its neighbour along that axis, so the points of one value of the other axis form a
//! chain computed in order. "up" and "down" number the grid's points as a plain sweep does;
//! "both" numbers them twice, branch-major: indices `0..G` are the "up" branch in grid order,
//! `G..2G` the "down" branch of the same grid points. Chains are numbered branch-major too:
//! chain `b * O + o` is branch `b` (0 = the first branch) at value `o` of the other axis (O
//! values; 1 for a one-axis sweep). An "up" chain runs along the continuation axis in
//! ascending value order, a "down" chain in descending order.
//!
//! # Refinement
//!
//! `"refine": {"tolerance": T}` on a one-axis grid of n points and step h: the lattice has
//! M = ceil(h / T) sub-steps per grid interval, positions q in `0 ..= (n-1) M`; position
//! `i M` is grid point i (index i, its value computed by the grid's own formula, so bitwise
//! the grid's), and a position `q = i M + r` with `0 < r < M` is index `n + i (M-1) + r - 1`.
//! So the indices `0 .. n + (n-1)(M-1)` ([`JobSpec::max_index`]) are a bijection onto the
//! lattice. A bracket is bisected while its ends differ in regime, or, with
//! `"jump": J`, while they are of one regime but on attractors more than J times their size
//! apart (a jump of max R between two cycles, or Poincare sets apart by more than their
//! identity threshold plus that).
//!
//! # Basins
//!
//! `"basins": {"samples": K, "seed": S, "x0": [lo, hi], ...}` on a one-axis sweep over a model
//! parameter: index `i K + j` is sample j at value i. Sample j's initial conditions are drawn
//! from [`splitmix64`] keyed by (S, j) only, so that every value starts from the same K states
//! (what lets attractors be matched from one value to the next).

use rotorsweep_kernel::InitialState;
use serde::{Deserialize, Serialize};

use crate::axis::AxisParam;

/// The branch of a continuation a point belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    /// The ascending chain.
    Up,
    /// The descending chain.
    Down,
}

impl Branch {
    /// "up" or "down", as the point object writes it.
    pub fn name(self) -> &'static str {
        match self {
            Branch::Up => "up",
            Branch::Down => "down",
        }
    }
}

/// docs/api.md `refine`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refine {
    /// The widest bracket a boundary is left in, in the axis's units; in (0, step].
    pub tolerance: f64,
    /// Also refine between neighbours of one regime whose attractors lie farther apart than
    /// this fraction of their size (a magnitude jump between two cycles; the size is the
    /// larger max R, at least the clearance); `rotorsweep_explore::boundary` says exactly when.
    /// Absent: regime changes only, as before the field existed (the spec's JSON unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jump: Option<f64>,
}

/// The most refinement sub-steps per grid interval (a tolerance finer than step / 2^20 would
/// number more lattice points than bisection can sensibly reach).
pub const MAX_REFINE_STEPS: u64 = 1 << 20;

/// The most points (lattice positions, [`JobSpec::max_index`](crate::JobSpec::max_index)) of a
/// job that refines on jumps (`refine.jump`): each of its rounds compares every done point's
/// Poincare set, held at once, as the analysis routes hold at most this many points.
pub const MAX_JUMP_POINTS: u64 = 250_000;

/// The most samples of a basin job per value.
pub const MAX_BASIN_SAMPLES: u32 = 4096;

/// docs/api.md `basins`: K sampled starts at every value of the axis. A range left out keeps that
/// component at the model's initial value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Basins {
    /// K, the samples per value, in 1..=4096.
    pub samples: u32,
    /// The seed of the samples (default 0).
    #[serde(default)]
    pub seed: u64,
    /// The range [lo, hi] of X0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<[f64; 2]>,
    /// The range [lo, hi] of X'0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xdot0: Option<[f64; 2]>,
    /// The range [lo, hi] of Y0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y0: Option<[f64; 2]>,
    /// The range [lo, hi] of Y'0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ydot0: Option<[f64; 2]>,
}

/// The increment of splitmix64's state (the golden ratio in 64 bits).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Output k (from 1) of the splitmix64 generator seeded with `seed` (Steele, Lea and Flood,
/// 2014): the generator adds a constant to its state and mixes it, so the k-th output is the
/// mix of `seed + k * gamma` and any output can be had without the ones before it. Small, fast
/// and statistically sound for sampling starts; not for cryptography.
pub fn splitmix64(seed: u64, k: u64) -> u64 {
    let mut z = seed.wrapping_add(k.wrapping_mul(GOLDEN_GAMMA));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform float in [0, 1) from the top 53 bits.
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl Basins {
    /// The four ranges in the state's order (X0, X'0, Y0, Y'0), with the axis each belongs to.
    pub fn ranges(&self) -> [(AxisParam, Option<[f64; 2]>); 4] {
        [
            (AxisParam::X0, self.x0),
            (AxisParam::Xdot0, self.xdot0),
            (AxisParam::Y0, self.y0),
            (AxisParam::Ydot0, self.ydot0),
        ]
    }

    /// Sample j's initial state: component d (in the state's order) is uniform in its range
    /// from output `4 j + d + 1` of splitmix64 seeded with `seed` (four outputs per sample
    /// whichever ranges are given, so adding a range does not move the others); a component
    /// without a range keeps its value in `base`.
    pub fn initial(&self, base: InitialState, j: u32) -> InitialState {
        let mut out = base.as_array();
        for (d, (_, range)) in self.ranges().iter().enumerate() {
            if let Some([lo, hi]) = *range {
                let u = unit(splitmix64(self.seed, 4 * u64::from(j) + d as u64 + 1));
                // lo + (hi - lo) u can round past hi by an ulp; the range is closed.
                out[d] = (lo + (hi - lo) * u).min(hi);
            }
        }
        InitialState {
            x: out[0],
            xdot: out[1],
            y: out[2],
            ydot: out[3],
        }
    }
}

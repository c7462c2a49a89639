//! What an analysis costs before it runs: an upper bound of its work and memory from the job's
//! spec (its index bound, its K samples or grid, the rows of a Poincare set) and the most
//! attractors it may form, modelled from what [`crate::summary`] loops over and keeps.
//!
//! The model lives here, beside the code it describes, so that a change of a summary changes
//! its model in the same commit; units as the kernel's (`rotorsweep_kernel::cost`): **work**
//! about one floating-point operation (a distance between two Poincare rows is
//! [`DISTANCE_WORK`]), **bytes** the peak heap bytes, the answer's JSON included. Saturating
//! `u64` throughout.
//!
//! A grouping's work grows with the attractors it has found: each point is compared with every
//! one of them. So the server plans each grouping analysis ([`plan`]) with the most
//! attractors whose modelled cost fits its limits ([`Limits::max_analysis_work`],
//! [`Limits::max_analysis_bytes`], at most [`Limits::max_attractors`]), refuses a job for which
//! not even one fits before any work (`analysis_too_expensive`), and the grouping stops with
//! `too_many_attractors` when a point would found one more. The work of an answer is then
//! within its model whatever the points are, a remote worker's crafted results included.
//!
//! - `/attractors` ([`crate::AttractorMap`]): per point its set's shape (its sampling scale,
//!   a distance per pair of its rows, and its drift, a distance per pair across its halves),
//!   its place in the canonical sort, and at most G pair tests (`crate::grouping`: the pass
//!   refuses a set that needs more) of one distance per pair of rows each, plus a test of each
//!   of at most G live groups; every point's set held until the end, per point an id, per
//!   attractor its set. A job whose whole sets do not fit has its sets cut to the most rows
//!   that do, down to [`MIN_SET_ROWS`] ([`attractor_set_rows`]): then per point the whole
//!   window's shape, its coverage by the kept rows (a distance per pair) and the kept rows'
//!   box ([`cut_work`]), and only the kept rows held. Under the default limits a 250,000-point
//!   map keeps 25 rows a set; it is refused only when not even 16 fit.
//! - `/basins` ([`crate::BasinSummary`]): the same per sample within its value (at most
//!   min(G, K) attractors a value), and per value its attractors' sets against the previous
//!   value's (G x G comparisons, twice: the sets, then the distances that order equal basin
//!   overlaps) and the basin overlaps (G x G passes over K samples); one value's samples held at a time,
//!   every value's attractors and their sets in the answer.
//! - `/boundaries` ([`crate::BoundarySummary`]): a tuple per point, a sort, a boundary per
//!   point at most.
//! - `/branches` ([`crate::BranchSummary`]): the up branch's sets held until the down branch
//!   pairs them, one full set comparison per pair; per point its lost and restarted flags
//!   and at most one `lost` entry.

//!
//! A job of the convergence mode (`numerics.converge`) costs no more here: its points keep
//! `keep` rows as any other, and an unconverged point is counted, not grouped. Its cap is
//! counted where the points are computed, in the job's cost at creation
//! (`rotorsweep_kernel::cost::point_cost` counts discard + cap + keep periods).

use rotorsweep_spec::{JobSpec, Limits};

use crate::error::SummaryError;
use crate::identity::{MIN_SET_ROWS, SET_ROWS};

/// Work of one distance between two (X, X', Y, Y') rows: 4 differences, 4 products, 3 sums,
/// a square root, and the minimum and maximum it feeds.
pub const DISTANCE_WORK: u64 = 16;
/// Bytes of a signature besides its rows (the regime, the vector, the allocation's header).
pub const SIGNATURE_FIXED_BYTES: u64 = 64;
/// Bytes of one Poincare row held in memory.
pub const ROW_BYTES: u64 = 32;
/// Bytes of one Poincare row in a JSON answer: four numbers as a JSON tree and as text.
pub const ROW_JSON_BYTES: u64 = 4 * (32 + 26) + 32;
/// Bytes of one per-point entry of a JSON answer (an id or a pair object), tree and text.
pub const ENTRY_JSON_BYTES: u64 = 48;
/// Bytes of one per-value or per-boundary object of a JSON answer (its fields), tree and text.
pub const OBJECT_JSON_BYTES: u64 = 640;
/// Bytes the grouping keeps of a set besides its rows: its box, scale and tolerance, its
/// places in the sort and the union-find, and its entry in a group's members.
pub const SHAPE_BYTES: u64 = 128;
/// Work of handling one point besides its comparisons: reading its stored row and its
/// Poincare BLOBs (a unit a number) is counted apart, this is the bookkeeping.
pub const POINT_WORK: u64 = 64;

/// One of the four analysis routes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Analysis {
    /// `/attractors`.
    Attractors,
    /// `/basins`.
    Basins,
    /// `/boundaries`.
    Boundaries,
    /// `/branches`.
    Branches,
}

impl Analysis {
    /// The route's last segment.
    pub fn route(self) -> &'static str {
        match self {
            Analysis::Attractors => "attractors",
            Analysis::Basins => "basins",
            Analysis::Boundaries => "boundaries",
            Analysis::Branches => "branches",
        }
    }

    /// Whether it groups points into attractors (and so has a cap on them).
    pub fn groups(self) -> bool {
        matches!(self, Analysis::Attractors | Analysis::Basins)
    }
}

/// The modelled cost of one analysis answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AnalysisCost {
    /// The job's index bound (refined points included).
    pub points: u64,
    /// Rows of one Poincare set held, at most: `min(keep, 64)`, or for `/attractors` of a job
    /// too large for that, what the limits allow ([`plan`], at least [`MIN_SET_ROWS`]).
    pub set_rows: u64,
    /// The most attractors the grouping may form (0 for the analyses that do not group).
    pub attractors: u64,
    /// Work, every stage.
    pub work: u64,
    /// Peak bytes, the answer included.
    pub bytes: u64,
}

/// Rows of a Poincare set of `spec`'s points, at most: the last 64,
/// never more than the `keep` recorded.
pub fn set_rows(spec: &JobSpec) -> u64 {
    (spec.numerics.resolve().keep as u64).min(SET_ROWS as u64)
}

/// Work of cutting a set of `window` rows to `rows` (`crate::Signature::kept`): its
/// window's drift and sampling scale, the window's coverage by the kept rows (a distance per
/// pair), and the kept rows' box. Nothing beyond the window's shape when nothing is cut.
pub fn cut_work(window: u64, rows: u64) -> u64 {
    if rows >= window {
        return shape_work(window);
    }
    shape_work(window)
        .saturating_add(DISTANCE_WORK.saturating_mul(window.saturating_mul(rows)))
        .saturating_add(12 * rows)
}

/// Work of one pair test of the grouping (`crate::grouping`): the bounding boxes, then both
/// directed distances, each at most one distance a pair of rows.
pub fn compare_work(rows: u64) -> u64 {
    DISTANCE_WORK
        .saturating_mul(2u64.saturating_mul(rows.saturating_mul(rows)))
        .saturating_add(8 * rows + 32)
}

/// Work of a point's own set: its box and scale, its sampling scale (a distance per pair of
/// its rows) and its drift (both directed distances between its halves).
pub fn shape_work(rows: u64) -> u64 {
    let half = rows / 2;
    let pairs = (rows.saturating_mul(rows.saturating_sub(1)) / 2)
        .saturating_add(2u64.saturating_mul(half.saturating_mul(rows - half)));
    DISTANCE_WORK
        .saturating_mul(pairs)
        .saturating_add(12 * rows)
}

/// Work of sorting `n` sets into the grouping's canonical order: n log2 n comparisons, each
/// of the eight box bounds and at most every number of the rows.
pub fn sort_work(n: u64, rows: u64) -> u64 {
    let log = 64 - n.max(1).leading_zeros() as u64;
    n.saturating_mul(log)
        .saturating_mul(16u64.saturating_add(4u64.saturating_mul(rows)))
}

/// Work of one set's pass through the grouping forming at most `g` groups: at most `g` pair
/// tests, a test of each of at most `g` live groups (its eight ranges), and merges of the
/// groups it links (at most `g`, each a copy of members already counted: one unit a member).
pub fn grouping_work(rows: u64, g: u64) -> u64 {
    g.saturating_mul(compare_work(rows))
        .saturating_add(g.saturating_mul(32))
}

/// Work of [`crate::same_attractor`] on two sets of `rows` rows (both sets' shapes from
/// scratch, then both directed distances).
pub fn same_attractor_work(rows: u64) -> u64 {
    2u64.saturating_mul(shape_work(rows))
        .saturating_add(compare_work(rows))
}

/// Bytes of one signature of `rows` rows.
pub fn signature_bytes(rows: u64) -> u64 {
    SIGNATURE_FIXED_BYTES.saturating_add(ROW_BYTES.saturating_mul(rows))
}

/// Work of reading one stored point: its row and its `keep` Poincare rows decoded.
fn read_work(spec: &JobSpec) -> u64 {
    (spec.numerics.resolve().keep as u64)
        .saturating_mul(4)
        .saturating_add(POINT_WORK)
}

/// The modelled cost of `analysis` of `spec` forming at most `attractors` attractors (ignored
/// by the analyses that do not group), with whole sets ([`set_rows`]).
pub fn analysis_cost(analysis: Analysis, spec: &JobSpec, attractors: u64) -> AnalysisCost {
    analysis_cost_with_rows(analysis, spec, attractors, set_rows(spec))
}

/// [`analysis_cost`] with `/attractors`' sets cut to `rows` rows (at most [`set_rows`]; the
/// other analyses hold whole sets whatever `rows` is).
pub fn analysis_cost_with_rows(
    analysis: Analysis,
    spec: &JobSpec,
    attractors: u64,
    rows: u64,
) -> AnalysisCost {
    let n = spec.max_index();
    let window = set_rows(spec);
    let r = match analysis {
        Analysis::Attractors => rows.clamp(1, window.max(1)).min(window),
        _ => window,
    };
    let read = read_work(spec);
    let sig = signature_bytes(r);
    let set_json = ROW_JSON_BYTES.saturating_mul(r);
    let (work, bytes, g) = match analysis {
        Analysis::Attractors => {
            let g = attractors.min(n);
            // Its set cut (or its shape, when whole), then its pass through the grouping.
            let per_point = read
                .saturating_add(cut_work(window, r))
                .saturating_add(grouping_work(r, g));
            // Every point's set (and its index, id, shape and place in the sort) until the
            // grouping ends, one whole set while it is cut, then per point an id and per
            // attractor its set in the answer.
            let bytes = n
                .saturating_mul(sig.saturating_add(SHAPE_BYTES) + 8 + ENTRY_JSON_BYTES)
                .saturating_add(signature_bytes(window))
                .saturating_add(g.saturating_mul(sig.saturating_add(set_json) + 64));
            (
                n.saturating_mul(per_point).saturating_add(sort_work(n, r)),
                bytes,
                g,
            )
        }
        Analysis::Basins => {
            let k = spec.basins().map_or(1, |b| u64::from(b.samples)).max(1);
            let values = n.div_ceil(k);
            let g = attractors.min(k);
            let per_sample = read
                .saturating_add(shape_work(r))
                .saturating_add(grouping_work(r, g))
                // The overlaps: two passes over the samples per (attractor, previous one).
                .saturating_add(2u64.saturating_mul(g.saturating_mul(g)));
            // Per value: every (attractor, previous one) pair's sets compared (`same_attractor`
            // from scratch, and the distance; once more the distance of a pair whose basins
            // overlap, for equal overlaps), then a cover test per vanished attractor.
            let per_value = g
                .saturating_mul(g)
                .saturating_mul(
                    2u64.saturating_mul(same_attractor_work(r))
                        .saturating_add(compare_work(r)),
                )
                .saturating_add(g.saturating_mul(compare_work(r)));
            let work = n
                .saturating_mul(per_sample)
                .saturating_add(values.saturating_mul(per_value.saturating_add(sort_work(k, r))));
            // One value's samples (twice: the summary's and the grouping's copy, with their
            // shapes, and the previous value's ids), then every value's attractors with their
            // sets, kept and answered.
            let bytes = k.saturating_mul(2 * sig + SHAPE_BYTES + 32).saturating_add(
                values.saturating_mul(
                    OBJECT_JSON_BYTES
                        .saturating_add(g.saturating_mul(2 * sig + set_json + OBJECT_JSON_BYTES)),
                ),
            );
            (work, bytes, g)
        }
        Analysis::Boundaries => {
            let log = 64 - n.max(1).leading_zeros() as u64;
            let work = n
                .saturating_mul(read)
                .saturating_add(n.saturating_mul(log).saturating_mul(8));
            let bytes = n.saturating_mul(48 + OBJECT_JSON_BYTES);
            (work, bytes, 0)
        }
        Analysis::Branches => {
            let grid = spec.grid_count() as u64;
            let work = n
                .saturating_mul(read)
                .saturating_add(grid.saturating_mul(same_attractor_work(r)));
            // The up branch's sets until the down branch pairs them; per pair its two regimes
            // and the comparison, the pair object and at most one interval entry; per point
            // of both branches its lost and restarted flags and at most one `lost` object.
            let bytes = grid
                .saturating_mul(sig)
                .saturating_add(grid.saturating_mul(64 + 2 * OBJECT_JSON_BYTES))
                .saturating_add(grid.saturating_mul(2 * (2 + OBJECT_JSON_BYTES)));
            (work, bytes, 0)
        }
    };
    AnalysisCost {
        points: n,
        set_rows: r,
        attractors: g,
        work,
        bytes,
    }
}

fn fits(c: &AnalysisCost, limits: &Limits) -> bool {
    c.work <= limits.max_analysis_work && c.bytes <= limits.max_analysis_bytes
}

/// The most rows a set of `/attractors` of `spec` may keep under `limits`: whole sets
/// ([`set_rows`]) when they fit with one attractor, else the most rows down to
/// [`MIN_SET_ROWS`] that fit (None when not even those do). The rows only shrink what every
/// point holds (a large basin map's memory), and the sets' tolerances are derived from their
/// whole windows (`crate::Signature::kept`).
pub fn attractor_set_rows(spec: &JobSpec, limits: &Limits) -> Option<u64> {
    let window = set_rows(spec);
    let floor = (MIN_SET_ROWS as u64).min(window);
    let fit = |r| {
        fits(
            &analysis_cost_with_rows(Analysis::Attractors, spec, 1, r),
            limits,
        )
    };
    if fit(window) {
        return Some(window);
    }
    if !fit(floor) {
        return None;
    }
    // The cost grows with the rows: the most that fit (binary search).
    let (mut lo, mut hi) = (floor, window);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if fit(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// The cost `analysis` of `spec` is planned at under `limits`: for `/attractors`, with its
/// sets cut to the most rows that fit ([`attractor_set_rows`]); for a grouping, with the most
/// attractors (at least one) whose modelled cost fits; an `analysis_too_expensive` error when
/// nothing fits (for `/attractors`: not even sets of [`MIN_SET_ROWS`] rows with one
/// attractor), before any work.
pub fn plan(
    analysis: Analysis,
    spec: &JobSpec,
    limits: &Limits,
) -> Result<AnalysisCost, SummaryError> {
    let rows = match analysis {
        Analysis::Attractors => {
            attractor_set_rows(spec, limits).unwrap_or((MIN_SET_ROWS as u64).min(set_rows(spec)))
        }
        _ => set_rows(spec),
    };
    let cost = |g| analysis_cost_with_rows(analysis, spec, g, rows);
    let least = cost(1);
    if !fits(&least, limits) {
        return Err(SummaryError {
            code: "analysis_too_expensive",
            message: format!(
                "/{} of this job would cost {} units of work and {} bytes{} ({} points, \
                 Poincare sets of {} rows{}); the limits are {} units and {} bytes",
                analysis.route(),
                least.work,
                least.bytes,
                if analysis.groups() {
                    " with a single attractor"
                } else {
                    ""
                },
                least.points,
                least.set_rows,
                if analysis == Analysis::Attractors && least.set_rows < set_rows(spec) {
                    ", the fewest a set may keep"
                } else {
                    ""
                },
                limits.max_analysis_work,
                limits.max_analysis_bytes
            ),
        });
    }
    if !analysis.groups() {
        return Ok(least);
    }
    // The largest cap that fits: the cost grows with it (binary search).
    let (mut lo, mut hi) = (1u64, limits.max_attractors.max(1));
    if fits(&cost(hi), limits) {
        return Ok(cost(hi));
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if fits(&cost(mid), limits) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(cost(lo))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn spec(v: serde_json::Value) -> JobSpec {
        JobSpec::parse_with_limit(&v.to_string(), 10_000_000).unwrap()
    }

    #[test]
    fn a_plan_takes_the_most_attractors_that_fit_and_refuses_when_none_does() {
        let map = spec(
            json!({"sweep": [{"param": "x0", "start": 0, "stop": 0.499, "step": 0.001},
                                        {"param": "y0", "start": 0, "stop": 0.499, "step": 0.001}]}),
        );
        assert_eq!(map.max_index(), 250_000);
        // Every point's set is held until the grouping ends: 250,000 sets of 64 rows are more
        // than the default 256 MiB, so they are cut to the most rows that fit (25: 250,000 x
        // (64 + 32 x 25 + 184) bytes is 262 MB, 26 rows would be 270 MB), and planned.
        let whole = analysis_cost(Analysis::Attractors, &map, 1);
        assert_eq!(whole.set_rows, 64);
        assert!(
            whole.bytes > Limits::default().max_analysis_bytes,
            "{whole:?}"
        );
        let p = plan(Analysis::Attractors, &map, &Limits::default()).unwrap();
        assert_eq!(p.set_rows, 25, "{p:?}");
        assert_eq!(attractor_set_rows(&map, &Limits::default()), Some(25));
        assert!(p.attractors >= 1, "{p:?}");
        assert!(fits(&p, &Limits::default()));
        let more = analysis_cost_with_rows(Analysis::Attractors, &map, 1, 26);
        assert!(!fits(&more, &Limits::default()), "{more:?}");
        // Refused only when not even 16 rows fit: 250,000 x 760 bytes is 190 MB.
        let small_bytes = Limits {
            max_analysis_bytes: 150 << 20,
            ..Limits::default()
        };
        assert_eq!(attractor_set_rows(&map, &small_bytes), None);
        let e = plan(Analysis::Attractors, &map, &small_bytes).unwrap_err();
        assert_eq!(e.code, "analysis_too_expensive");
        assert!(e.message.contains("sets of 16 rows, the fewest"), "{e}");
        let floor = Limits {
            max_analysis_bytes: 195_000_000,
            ..Limits::default()
        };
        assert_eq!(
            plan(Analysis::Attractors, &map, &floor).unwrap().set_rows,
            16
        );
        // The other analyses hold whole sets.
        let basins = spec(json!({"basins": {"samples": 64, "x0": [-1, 1]},
                                 "sweep": [{"param": "s", "start": 1, "stop": 2, "step": 0.1}]}));
        assert_eq!(
            plan(Analysis::Basins, &basins, &floor).unwrap().set_rows,
            64
        );
        // A server given 1 GiB keeps whole sets.
        let limits = Limits {
            max_analysis_bytes: 1 << 30,
            ..Limits::default()
        };
        let p = plan(Analysis::Attractors, &map, &limits).unwrap();
        assert_eq!(p.set_rows, 64);
        assert!(
            p.attractors >= 1 && p.attractors < limits.max_attractors,
            "{p:?}"
        );
        assert!(p.work <= limits.max_analysis_work);
        let more = analysis_cost(Analysis::Attractors, &map, p.attractors + 1);
        assert!(more.work > limits.max_analysis_work || more.bytes > limits.max_analysis_bytes);
        // A small job gets the full cap.
        let small = spec(json!({"sweep": [{"param": "s", "start": 1, "stop": 2, "step": 0.01}]}));
        let p = plan(Analysis::Attractors, &small, &limits).unwrap();
        assert_eq!(p.attractors, 101, "no more attractors than points");
        let tight = Limits {
            max_analysis_work: 1000,
            ..Limits::default()
        };
        let e = plan(Analysis::Attractors, &map, &tight).unwrap_err();
        assert_eq!(e.code, "analysis_too_expensive");
        let e = plan(Analysis::Boundaries, &map, &tight).unwrap_err();
        assert_eq!(e.code, "analysis_too_expensive", "{e}");
    }
}

//! The refinement check of issue 12: on fig. 1's grid, the regime boundaries that adaptive
//! refinement finds to a tolerance are those of a uniform sweep at that spacing, at a fraction
//! of its points.
//!
//! The refined job is an ordinary `refine` job spec run by `rotorsweep_explore::local::run`
//! (the grid, then rounds of `refine_midpoint` between neighbours whose regimes differ, until a
//! round adds nothing), exactly what `rotorsweep sweep` and the service compute. The uniform
//! sweep is every point of the same refinement lattice (every index below the spec's
//! `max_index`), so both sweeps compute the same parameters at every lattice position they
//! share, and the kernel's determinism makes those results bitwise equal: a refined bracket
//! (two lattice neighbours of different regimes) is then a uniform bracket by construction,
//! which the study checks rather than assumes. What refinement cannot see is a change inside a
//! grid interval (or a bisected part of one) whose ends have the same regime; those uniform
//! brackets are listed as missed.

use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rotorsweep_explore::{boundaries, local, Boundary};
use rotorsweep_kernel::RegimeKind;
use rotorsweep_spec::{Axis, AxisParam, JobSpec, Refine};

use crate::markdown::{conclusions, fmt_x, table};
use crate::run::preset_spec;

use super::shared::*;

/// The grid and tolerance of the check, along s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineRange {
    /// First grid value.
    pub start: f64,
    /// Last grid value.
    pub stop: f64,
    /// Grid step.
    pub step: f64,
    /// The refinement tolerance (and the uniform sweep's spacing).
    pub tolerance: f64,
}

/// Fig. 1's grid (s = 0.1 .. 4.5 step 0.003) refined to 1e-4: 30 lattice steps a grid
/// interval, 43,981 lattice points (1,467 grid points).
pub const FIG1_RANGE: RefineRange = RefineRange {
    start: 0.1,
    stop: 4.5,
    step: 0.003,
    tolerance: 1e-4,
};

/// The quick check: s = 1.1 .. 1.7 step 0.02 refined to 0.002 (10 lattice steps a grid
/// interval), with quick numerics.
pub const QUICK_RANGE: RefineRange = RefineRange {
    start: 1.1,
    stop: 1.7,
    step: 0.02,
    tolerance: 0.002,
};

/// The refine job of `range` over fig. 1's model under `settings` (its numerics, the Lyapunov
/// exponent on, as every figure of the report).
pub fn refine_spec(settings: Settings, range: RefineRange) -> Result<JobSpec, ReproduceError> {
    let mut spec = preset_spec("fig1")?;
    spec.preset = None;
    spec.sweep = vec![Axis::grid(
        AxisParam::S,
        range.start,
        range.stop,
        range.step,
    )];
    spec.refine = Some(Refine {
        tolerance: range.tolerance,
        jump: None,
    });
    spec.outputs.lyapunov = Some(true);
    let n = settings.numerics(spec.numerics.resolve());
    let as_u32 = |v: usize| u32::try_from(v).unwrap_or(u32::MAX);
    spec.numerics.steps_per_period = Some(as_u32(n.steps_per_period));
    spec.numerics.discard = Some(as_u32(n.discard));
    spec.numerics.keep = Some(as_u32(n.keep));
    Ok(spec.validate(rotorsweep_spec::DEFAULT_MAX_POINTS)?)
}

/// A uniform bracket the refinement missed, with the regimes at the ends of the refined
/// bracket it lies in (the same regime: the change returns within it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Missed {
    /// The uniform sweep's bracket.
    pub bracket: Boundary,
    /// The refined points around it: (s, regime) below and above.
    pub around: ((f64, RegimeKind), (f64, RegimeKind)),
}

/// What the check found.
#[derive(Clone, Debug)]
pub struct RefinementStudy {
    /// The grid and tolerance.
    pub range: RefineRange,
    /// Lattice steps a grid interval.
    pub steps: u64,
    /// Grid points.
    pub grid_points: usize,
    /// Points of the refined job (grid included).
    pub refined_points: usize,
    /// Refinement rounds that added points.
    pub rounds: usize,
    /// Points of the uniform sweep (every lattice position).
    pub uniform_points: usize,
    /// Refined points whose result differs from the uniform sweep's at the same position
    /// (0 by the kernel's determinism).
    pub result_mismatches: usize,
    /// The refined job's boundaries, in s order.
    pub refined: Vec<Boundary>,
    /// The uniform sweep's boundaries.
    pub uniform: Vec<Boundary>,
    /// Refined brackets that are not uniform brackets (0 expected).
    pub not_uniform: Vec<Boundary>,
    /// Refined brackets wider than the tolerance (0 expected).
    pub wide: usize,
    /// Uniform brackets the refinement missed.
    pub missed: Vec<Missed>,
    /// Wall time of the refined job, seconds.
    pub refined_seconds: f64,
    /// Wall time of the uniform sweep, seconds.
    pub uniform_seconds: f64,
}

impl RefinementStudy {
    /// Refined points over uniform points.
    pub fn fraction(&self) -> f64 {
        self.refined_points as f64 / self.uniform_points.max(1) as f64
    }

    /// Points computed by the study.
    pub fn points(&self) -> usize {
        self.refined_points + self.uniform_points
    }
}

/// Two brackets are the same when their ends and regimes are bitwise the same.
fn same_bracket(a: &Boundary, b: &Boundary) -> bool {
    a.from == b.from
        && a.to == b.to
        && a.lo.to_bits() == b.lo.to_bits()
        && a.hi.to_bits() == b.hi.to_bits()
}

/// (s, regime) of `points` (index, result) in axis order.
fn along(spec: &JobSpec, points: &[(u64, PointResult)]) -> Vec<(f64, RegimeKind)> {
    let mut v: Vec<(u64, f64, RegimeKind)> = points
        .iter()
        .map(|(i, r)| {
            (
                spec.axis_position(*i),
                spec.axis_values(*i as usize)[0].1,
                r.regime.kind,
            )
        })
        .collect();
    v.sort_by_key(|(q, _, _)| *q);
    v.into_iter().map(|(_, s, k)| (s, k)).collect()
}

/// Runs the check on `range`.
pub fn refinement_study(
    pool: &ThreadPool,
    settings: Settings,
    range: RefineRange,
) -> Result<RefinementStudy, ReproduceError> {
    let spec = refine_spec(settings, range)?;
    let t = Instant::now();
    let stages = AtomicUsize::new(0);
    let refined = pool.install(|| {
        local::run_with_progress(&spec, |_| {
            stages.fetch_add(1, Ordering::Relaxed);
        })
    })?;
    let refined_seconds = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let indices: Vec<u64> = (0..spec.max_index()).collect();
    let params: Vec<PointParams> = indices.iter().map(|&i| spec.point(i as usize)).collect();
    let uniform: Vec<(u64, PointResult)> =
        indices.into_iter().zip(compute(pool, &params)).collect();
    let uniform_seconds = t.elapsed().as_secs_f64();

    // `uniform` is in index order and holds every index, so a refined point's twin is at its
    // index.
    let result_mismatches = refined
        .iter()
        .filter(|(i, r)| uniform[*i as usize].1 != *r)
        .count();
    let refined_along = along(&spec, &refined);
    let refined_b = boundaries(&refined_along);
    let uniform_b = boundaries(&along(&spec, &uniform));
    let not_uniform: Vec<Boundary> = refined_b
        .iter()
        .filter(|b| !uniform_b.iter().any(|u| same_bracket(b, u)))
        .copied()
        .collect();
    let wide = refined_b
        .iter()
        .filter(|b| b.width() > range.tolerance * (1.0 + 1e-9))
        .count();
    let missed = uniform_b
        .iter()
        .filter(|u| !refined_b.iter().any(|b| same_bracket(b, u)))
        .map(|u| {
            // The refined neighbours around it: the last refined point at or below its low
            // end and the first at or above its high end.
            let below = refined_along
                .iter()
                .rev()
                .find(|(s, _)| *s <= u.lo)
                .copied()
                .unwrap_or((u.lo, u.from));
            let above = refined_along
                .iter()
                .find(|(s, _)| *s >= u.hi)
                .copied()
                .unwrap_or((u.hi, u.to));
            Missed {
                bracket: *u,
                around: (below, above),
            }
        })
        .collect();
    Ok(RefinementStudy {
        range,
        steps: spec.refine_steps().unwrap_or(1),
        grid_points: spec.point_count(),
        refined_points: refined.len(),
        rounds: stages.load(Ordering::Relaxed).saturating_sub(1),
        uniform_points: uniform.len(),
        result_mismatches,
        refined: refined_b,
        uniform: uniform_b,
        not_uniform,
        wide,
        missed,
        refined_seconds,
        uniform_seconds,
    })
}

/// The check on fig. 1's grid (or the quick range).
pub fn run(pool: &ThreadPool, settings: Settings) -> Result<RefinementStudy, ReproduceError> {
    let range = if settings.quick {
        QUICK_RANGE
    } else {
        FIG1_RANGE
    };
    refinement_study(pool, settings, range)
}

/// True for a bracket between quasi-periodic and chaotic points: the LLE crossing the chaos
/// threshold, which in a chaotic region flickers from one lattice point to the next.
fn is_flicker(b: &Boundary) -> bool {
    let np = |k: RegimeKind| matches!(k, RegimeKind::QuasiPeriodic | RegimeKind::Chaotic);
    np(b.from) && np(b.to)
}

/// True when a bracket has a periodic regime on one side.
fn with_cycle(b: &Boundary) -> bool {
    matches!(b.from, RegimeKind::Periodic(_)) || matches!(b.to, RegimeKind::Periodic(_))
}

/// "chaotic / quasi-periodic": a bracket's two regimes, in a fixed order whichever way it runs.
fn pair_label(b: &Boundary) -> String {
    let (a, z) = (b.from.label(), b.to.label());
    if a <= z {
        format!("{a} / {z}")
    } else {
        format!("{z} / {a}")
    }
}

/// Rows of missed brackets the report lists before it only counts the rest.
pub const MISSED_ROWS: usize = 40;

impl RefinementStudy {
    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let r = &self.range;
        let found = self.refined.len() - self.not_uniform.len();
        let mut out = vec![format!(
            "On s = {} .. {} step {} refined to {}, refinement found {} boundaries with {} points ({} grid points and {} refinement rounds), {:.1}% of the uniform sweep's {} points; {found} of them are brackets of the uniform sweep at {} spacing, which has {} boundaries in all.",
            fmt_x(r.start),
            fmt_x(r.stop),
            r.step,
            r.tolerance,
            self.refined.len(),
            self.refined_points,
            self.grid_points,
            self.rounds,
            100.0 * self.fraction(),
            self.uniform_points,
            r.tolerance,
            self.uniform.len()
        )];
        if self.not_uniform.is_empty() && self.wide == 0 && self.result_mismatches == 0 {
            out.push(format!(
                "Every refined bracket is one lattice step wide and a bracket of the uniform sweep, and the {} refined points have bitwise the uniform sweep's results at the same s.",
                self.refined_points
            ));
        } else {
            out.push(format!(
                "Refinement and the uniform sweep disagree: {} refined brackets are not uniform ones, {} are wider than the tolerance, and {} refined points differ from the uniform sweep's result at the same s.",
                self.not_uniform.len(),
                self.wide,
                self.result_mismatches
            ));
        }
        if self.missed.is_empty() {
            out.push("The refinement missed no boundary of the uniform sweep.".into());
        } else {
            let returning = self
                .missed
                .iter()
                .filter(|m| m.around.0 .1 == m.around.1 .1)
                .count();
            let flicker = self
                .missed
                .iter()
                .filter(|m| is_flicker(&m.bracket))
                .count();
            let cycles = self
                .missed
                .iter()
                .filter(|m| with_cycle(&m.bracket))
                .count();
            out.push(format!(
                "It missed {} of the uniform sweep's {} boundaries ({:.1}%), {returning} of them between refined neighbours of the same regime (a change that returns within one bracket, which no bisection of regime changes can see): {flicker} are changes between quasi-periodic and chaotic points (the LLE crossing the chaos threshold back and forth between neighbouring lattice points inside a chaotic region), {cycles} have a cycle on one side.",
                self.missed.len(),
                self.uniform.len(),
                100.0 * self.missed.len() as f64 / self.uniform.len().max(1) as f64
            ));
        }
        out
    }

    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let r = &self.range;
        let _ = writeln!(o, "### Boundary refinement against a uniform sweep\n");
        let _ = writeln!(
            o,
            "A `refine` job over fig. 1's model (alpha = 0.5) on s = {} .. {} step {} with \
             tolerance {} ({} lattice steps a grid interval), computed by \
             `rotorsweep_explore::local::run` as `rotorsweep sweep` computes it, beside the \
             uniform sweep of every point of the same lattice. A boundary is a bracket between \
             neighbouring points of different regimes.\n",
            fmt_x(r.start),
            fmt_x(r.stop),
            r.step,
            r.tolerance,
            self.steps
        );
        let rows = vec![
            vec![
                "refined".into(),
                self.refined_points.to_string(),
                format!("{:.1}%", 100.0 * self.fraction()),
                self.refined.len().to_string(),
                format!("{:.1}", self.refined_seconds),
            ],
            vec![
                "uniform".into(),
                self.uniform_points.to_string(),
                "100%".into(),
                self.uniform.len().to_string(),
                format!("{:.1}", self.uniform_seconds),
            ],
        ];
        o.push_str(&table(
            &[
                "sweep",
                "points",
                "of the uniform points",
                "boundaries",
                "wall time (s)",
            ],
            &rows,
        ));
        o.push('\n');
        if !self.missed.is_empty() {
            // By regime pair: how many missed brackets, in how many refined brackets.
            let mut pairs: Vec<(String, usize, Vec<u64>)> = Vec::new();
            for m in &self.missed {
                let key = pair_label(&m.bracket);
                let at = m.around.0 .0.to_bits();
                match pairs.iter_mut().find(|(k, _, _)| *k == key) {
                    Some((_, n, within)) => {
                        *n += 1;
                        if !within.contains(&at) {
                            within.push(at);
                        }
                    }
                    None => pairs.push((key, 1, vec![at])),
                }
            }
            pairs.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            let _ = writeln!(
                o,
                "The uniform brackets the refinement missed, by their regimes:\n"
            );
            let rows: Vec<Vec<String>> = pairs
                .iter()
                .map(|(k, n, within)| vec![k.clone(), n.to_string(), within.len().to_string()])
                .collect();
            o.push_str(&table(
                &["regimes", "missed brackets", "inside refined brackets"],
                &rows,
            ));
            o.push('\n');
            let firm: Vec<&Missed> = self
                .missed
                .iter()
                .filter(|m| with_cycle(&m.bracket))
                .collect();
            if !firm.is_empty() {
                let _ = writeln!(
                    o,
                    "The missed brackets with a cycle on one side{}, with the refined points around each:\n",
                    if firm.len() > MISSED_ROWS {
                        format!(" (the first {MISSED_ROWS} of {})", firm.len())
                    } else {
                        String::new()
                    }
                );
                let rows: Vec<Vec<String>> = firm
                    .iter()
                    .take(MISSED_ROWS)
                    .map(|m| {
                        let ((a, ka), (b, kb)) = m.around;
                        vec![
                            format!("{} .. {}", fmt_x(m.bracket.lo), fmt_x(m.bracket.hi)),
                            format!("{} -> {}", m.bracket.from.label(), m.bracket.to.label()),
                            format!(
                                "{} at s = {}, {} at s = {}",
                                ka.label(),
                                fmt_x(a),
                                kb.label(),
                                fmt_x(b)
                            ),
                        ]
                    })
                    .collect();
                o.push_str(&table(
                    &["uniform bracket (s)", "regimes", "refined neighbours"],
                    &rows,
                ));
                o.push('\n');
            }
        }
        conclusions(o, &self.conclusions());
    }
}

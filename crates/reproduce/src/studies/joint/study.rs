//! The joint study: the hard constraint over every reading, the reading x protocol grid within
//! it, the fit and the held-out test, the LLE units, and the winner's figures.

use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;
use rotorsweep_kernel::{PointParams, RegimeKind, StateError};

use crate::computed::{figure_label, single_title};
use crate::paper::{FigureKind, FIGURES};
use crate::run::{single_point, sweep_points, Grid, Settings};

use super::super::shared::{compute, figures, Path, ReproduceError, ThreadPool};
use super::candidates::JointReading;
use super::holdout::{held_out_score, sign_test, HeldOutPoint, HeldOutScore, HELD_OUT};
use super::lle_units::LleFit;
use super::protocol::{
    chain, diagram_points, held_out_single, run_protocols, Diagram, Protocol, ProtocolRuns,
    PROTOCOLS,
};
use super::transitions::{fit, stated_transitions, Fit, FitDiagram, Transition, FIT_DIAGRAMS};

/// The constraint checks every `CONSTRAINT_STRIDE`-th point of each diagram (and every
/// single-point figure): boundedness needs no fine grid, and sixteen readings stay cheap.
pub const CONSTRAINT_STRIDE: usize = 3;

/// The shortest run of a regime whose start or end counts as one of our transitions.
pub const TRANSITION_MIN_RUN: usize = 3;

/// A winner is offered as a named reading only when it passes at least this many more held-out
/// checks than the default reading from rest ...
pub const CLEAR_MARGIN: usize = 4;
/// ... and a paired sign test over those checks gives a p-value below this.
pub const CLEAR_P: f64 = 0.05;
/// It would replace the default only if it also agreed with at least this share of the
/// single-point figures' regimes.
pub const OVERWHELMING_SHARE: f64 = 0.75;

/// One reading against the hard constraint: bounded wherever the paper draws bounded motion.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintRow {
    /// The reading.
    pub reading: JointReading,
    /// Points checked.
    pub points: usize,
    /// Of those, diverged.
    pub diverged: usize,
    /// Per figure with a diverged point: (preset, diverged, checked).
    pub by_figure: Vec<(&'static str, usize, usize)>,
}

impl ConstraintRow {
    /// Whether the reading draws bounded motion everywhere the paper does.
    pub fn passed(&self) -> bool {
        self.diverged == 0
    }
}

/// One reading under one protocol, scored.
#[derive(Clone, Debug)]
pub struct Scored {
    /// Index into [`JointStudy::runs`].
    pub run: usize,
    /// The protocol.
    pub protocol: Protocol,
    /// The fit on the diagrams' transition values.
    pub fit: Fit,
    /// The held-out test.
    pub held: HeldOutScore,
    /// Diverged points over the fit diagrams.
    pub diverged: usize,
}

/// A figure with the default reading's picture and the winner's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SideBySide {
    /// The preset.
    pub preset: &'static str,
    /// The default picture, relative to the report (`figures/figNN.png`).
    pub default: String,
    /// The winner's, relative to the report.
    pub winner: String,
}

/// What the joint study found.
#[derive(Clone, Debug)]
pub struct JointStudy {
    /// The paper's transition values the fit reads.
    pub transitions: Vec<Transition>,
    /// Every reading of the grid against the constraint, in grid order.
    pub constraint: Vec<ConstraintRow>,
    /// True when no reading passed and the least-violating readings competed instead.
    pub relaxed: bool,
    /// The readings of the protocol grid: the competing ones, then the default if it does not
    /// compete (shown for reference).
    pub runs: Vec<ProtocolRuns>,
    /// `runs[..competing]` compete for the winner.
    pub competing: usize,
    /// Every run under every protocol, in (run, protocol) order.
    pub scored: Vec<Scored>,
    /// The winner: the competing entry with the smallest fit error (the first on a tie).
    pub winner: usize,
    /// The default reading from rest (the main report's experiment).
    pub default: usize,
    /// The LLE fit of the default reading from rest.
    pub lle_default: LleFit,
    /// The LLE fit of the winner.
    pub lle_winner: LleFit,
    /// The winner against the default on the held-out checks: (only the winner passes, only the
    /// default passes, two-sided p).
    pub sign: (usize, usize, f64),
    /// The winner's place on the held-out test among the competing entries (1 = best) and
    /// their number.
    pub held_rank: (usize, usize),
    /// Every paper figure, default beside winner (empty until [`run`] draws them).
    pub figures: Vec<SideBySide>,
    /// The shortest run that makes a transition.
    pub min_run: usize,
    /// The constraint checked every this many points of a diagram.
    pub constraint_stride: usize,
    /// Kernel runs made.
    pub points: usize,
    /// Wall time of the constraint, the grid and the winner's figures, seconds.
    pub seconds: [f64; 3],
}

impl JointStudy {
    /// The reading and protocol of a scored entry.
    pub fn entry(&self, i: usize) -> (&JointReading, Protocol) {
        let s = &self.scored[i];
        (&self.runs[s.run].reading, s.protocol)
    }

    /// The diagrams and held-out figures of a scored entry.
    pub fn computed(&self, i: usize) -> &(Vec<Diagram>, Vec<HeldOutPoint>) {
        let s = &self.scored[i];
        let p = PROTOCOLS.iter().position(|p| *p == s.protocol).unwrap_or(0);
        &self.runs[s.run].runs[p]
    }

    /// Whether the winner wins clearly on the held-out figures (the fixed rule of
    /// [`CLEAR_MARGIN`] and [`CLEAR_P`]), passing the constraint.
    pub fn clear(&self) -> bool {
        let (w, d) = (&self.scored[self.winner], &self.scored[self.default]);
        !self.relaxed && w.held.passed() >= d.held.passed() + CLEAR_MARGIN && self.sign.2 < CLEAR_P
    }

    /// Whether the evidence would be overwhelming: clear, and the winner agrees with at least
    /// [`OVERWHELMING_SHARE`] of the single-point figures' regimes.
    pub fn overwhelming(&self) -> bool {
        let w = &self.scored[self.winner].held;
        self.clear() && w.regimes.0 as f64 >= OVERWHELMING_SHARE * w.regimes.1 as f64
    }
}

/// Every reading against the constraint, from rest: every single-point figure and every
/// [`CONSTRAINT_STRIDE`]-th point of every diagram, without the Lyapunov exponent (only
/// boundedness is asked).
pub fn constraint(
    pool: &ThreadPool,
    settings: Settings,
    readings: &[JointReading],
) -> Result<Vec<ConstraintRow>, ReproduceError> {
    let stride = if settings.quick { 1 } else { CONSTRAINT_STRIDE };
    let mut points: Vec<PointParams> = Vec::new();
    let mut owner: Vec<(usize, usize)> = Vec::new();
    for (r, reading) in readings.iter().enumerate() {
        for (f, fig) in FIGURES.iter().enumerate() {
            let apply = reading.applier(fig.preset)?;
            let ps: Vec<PointParams> = match fig.kind {
                FigureKind::Sweep => sweep_points(fig.preset, settings, Grid::Preset)?
                    .1
                    .into_iter()
                    .step_by(stride)
                    .collect(),
                FigureKind::Single => vec![single_point(fig.preset, settings)?],
            };
            for mut p in ps {
                apply(&mut p);
                p.lyapunov = None;
                points.push(p);
                owner.push((r, f));
            }
        }
    }
    let results = compute(pool, &points);
    let mut rows: Vec<ConstraintRow> = readings
        .iter()
        .map(|r| ConstraintRow {
            reading: *r,
            points: 0,
            diverged: 0,
            by_figure: Vec::new(),
        })
        .collect();
    let mut per_figure = vec![vec![(0usize, 0usize); FIGURES.len()]; readings.len()];
    for (res, &(r, f)) in results.iter().zip(&owner) {
        let bad = res.regime.kind == RegimeKind::Diverged;
        rows[r].points += 1;
        rows[r].diverged += usize::from(bad);
        per_figure[r][f].1 += 1;
        per_figure[r][f].0 += usize::from(bad);
    }
    for (row, figs) in rows.iter_mut().zip(per_figure) {
        row.by_figure = FIGURES
            .iter()
            .zip(figs)
            .filter(|(_, (bad, _))| *bad > 0)
            .map(|(fig, (bad, of))| (fig.preset, bad, of))
            .collect();
    }
    Ok(rows)
}

/// The scored entry of one run under one protocol.
fn score_entry(
    run: usize,
    protocol: Protocol,
    computed: &(Vec<Diagram>, Vec<HeldOutPoint>),
    transitions: &[Transition],
    min_run: usize,
) -> Scored {
    let kinds: Vec<Vec<RegimeKind>> = computed.0.iter().map(Diagram::kinds).collect();
    let fds: Vec<FitDiagram<'_>> = computed
        .0
        .iter()
        .zip(&kinds)
        .map(|(d, k)| FitDiagram {
            preset: d.preset,
            xs: &d.xs,
            kinds: k,
        })
        .collect();
    Scored {
        run,
        protocol,
        fit: fit(&fds, transitions, min_run),
        held: held_out_score(&computed.1),
        diverged: computed.0.iter().map(Diagram::diverged).sum(),
    }
}

/// Scores every run under every protocol and picks the winner among the first `competing`
/// runs. Everything here is read off the stored points of `runs`: change one point's regime
/// and its entry's score changes (tests/joint.rs).
pub fn score_runs(
    runs: &[ProtocolRuns],
    competing: usize,
    transitions: &[Transition],
    min_run: usize,
) -> (Vec<Scored>, usize) {
    let mut scored = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        for (p, computed) in PROTOCOLS.iter().zip(&r.runs) {
            scored.push(score_entry(i, *p, computed, transitions, min_run));
        }
    }
    let winner = scored
        .iter()
        .enumerate()
        .filter(|(_, s)| s.run < competing.max(1))
        .fold(None, |best: Option<(usize, f64)>, (i, s)| match best {
            Some((_, e)) if e <= s.fit.error() => best,
            _ => Some((i, s.fit.error())),
        })
        .map_or(0, |(i, _)| i);
    (scored, winner)
}

/// Computes the study (no figures).
pub fn joint_study(pool: &ThreadPool, settings: Settings) -> Result<JointStudy, ReproduceError> {
    let transitions = stated_transitions()?;
    let min_run = if settings.quick {
        1
    } else {
        TRANSITION_MIN_RUN
    };

    let t = Instant::now();
    let grid = JointReading::grid();
    let constraint = constraint(pool, settings, &grid)?;
    let mut points: usize = constraint.iter().map(|r| r.points).sum();
    let constraint_seconds = t.elapsed().as_secs_f64();

    // Within the constraint; if nothing passes, the least-violating readings.
    let t = Instant::now();
    let passing: Vec<JointReading> = constraint
        .iter()
        .filter(|r| r.passed())
        .map(|r| r.reading)
        .collect();
    let relaxed = passing.is_empty();
    let mut competing = if relaxed {
        let least = constraint.iter().map(|r| r.diverged).min().unwrap_or(0);
        constraint
            .iter()
            .filter(|r| r.diverged == least)
            .map(|r| r.reading)
            .collect()
    } else {
        passing
    };
    let n_competing = competing.len();
    if !competing.contains(&JointReading::DEFAULT) {
        competing.push(JointReading::DEFAULT);
    }
    let (runs, grid_points) = run_protocols(pool, settings, &competing, FIT_DIAGRAMS, HELD_OUT)?;
    points += grid_points;
    let (scored, winner) = score_runs(&runs, n_competing, &transitions, min_run);
    let default_run = runs
        .iter()
        .position(|r| r.reading == JointReading::DEFAULT)
        .unwrap_or(0);
    let default = scored
        .iter()
        .position(|s| s.run == default_run && s.protocol == Protocol::FromRest)
        .unwrap_or(0);
    let grid_seconds = t.elapsed().as_secs_f64();

    let mut study = JointStudy {
        transitions,
        constraint,
        relaxed,
        runs,
        competing: n_competing,
        lle_default: LleFit::of(&[]),
        lle_winner: LleFit::of(&[]),
        sign: (0, 0, 1.0),
        held_rank: (0, 0),
        figures: Vec::new(),
        min_run,
        constraint_stride: if settings.quick { 1 } else { CONSTRAINT_STRIDE },
        points,
        seconds: [constraint_seconds, grid_seconds, 0.0],
        scored,
        winner,
        default,
    };
    let lle_default = LleFit::of(&study.computed(default).1);
    let lle_winner = LleFit::of(&study.computed(winner).1);
    let sign = sign_test(&study.computed(winner).1, &study.computed(default).1);
    study.lle_default = lle_default;
    study.lle_winner = lle_winner;
    study.sign = sign;
    let w_passed = study.scored[winner].held.passed();
    let rivals: Vec<&Scored> = study
        .scored
        .iter()
        .filter(|s| s.run < n_competing.max(1))
        .collect();
    study.held_rank = (
        1 + rivals.iter().filter(|s| s.held.passed() > w_passed).count(),
        rivals.len(),
    );
    Ok(study)
}

/// The directory (under the report's `figures/`) of the winner's pictures.
pub const WINNER_DIR: &str = "joint";

/// The study with the winner's version of every paper figure drawn into `fig_dir/joint/`,
/// beside the main report's (`fig_dir/figNN.png`).
pub fn run(
    pool: &ThreadPool,
    settings: Settings,
    fig_dir: &Path,
) -> Result<(JointStudy, Vec<PathBuf>), ReproduceError> {
    let mut study = joint_study(pool, settings)?;
    let t = Instant::now();
    let dir = fig_dir.join(WINNER_DIR);
    std::fs::create_dir_all(&dir).map_err(|source| ReproduceError::Io {
        path: dir.clone(),
        source,
    })?;
    let (reading, protocol) = {
        let (r, p) = study.entry(study.winner);
        (*r, p)
    };
    let tag = format!("{}, {}", reading.label(), protocol.label());
    let (fit_diagrams, held) = study.computed(study.winner).clone();

    // The diagrams the fit did not compute, under the winner's protocol.
    let others: Vec<&'static str> = FIGURES
        .iter()
        .filter(|f| f.kind == FigureKind::Sweep && !FIT_DIAGRAMS.contains(&f.preset))
        .map(|f| f.preset)
        .collect();
    let points: Vec<_> = others
        .iter()
        .map(|&p| diagram_points(p, settings, &reading))
        .collect::<Result<_, _>>()?;
    let mut diagrams: Vec<Diagram> = match protocol {
        Protocol::FromRest => points
            .into_iter()
            .map(|d| Diagram {
                results: compute(pool, &d.params),
                preset: d.preset,
                param: d.param,
                xs: d.xs,
                params: d.params,
            })
            .collect(),
        _ => pool.install(|| {
            points
                .par_iter()
                .map(|d| chain(d, &[], protocol == Protocol::Down).map(|(d, _)| d))
                .collect::<Result<Vec<_>, StateError>>()
        })?,
    };
    study.points += diagrams.iter().map(|d| d.results.len()).sum::<usize>();
    diagrams.extend(fit_diagrams);

    let singles = pool.install(|| {
        held.par_iter()
            .map(held_out_single)
            .collect::<Result<Vec<_>, StateError>>()
    })?;
    study.points += singles.len();

    let mut files = Vec::new();
    for fig in FIGURES {
        let file = crate::paper::file_name(fig.preset);
        let path = dir.join(&file);
        match fig.kind {
            FigureKind::Sweep => {
                let Some(d) = diagrams.iter().find(|d| d.preset == fig.preset) else {
                    continue;
                };
                let title = format!("{} (rotorsweep, {tag})", figure_label(fig.preset));
                figures::bifurcation(&path, &title, d.param.name(), &d.as_sweep())?;
            }
            FigureKind::Single => {
                let Some((s, _)) = singles
                    .iter()
                    .zip(&held)
                    .find(|(_, h)| h.preset == fig.preset)
                else {
                    continue;
                };
                figures::single(&path, &single_title(fig, s), s)?;
            }
        }
        files.push(path);
        study.figures.push(SideBySide {
            preset: fig.preset,
            default: format!("figures/{file}"),
            winner: format!("figures/{WINNER_DIR}/{file}"),
        });
    }
    study.seconds[2] = t.elapsed().as_secs_f64();
    Ok((study, files))
}

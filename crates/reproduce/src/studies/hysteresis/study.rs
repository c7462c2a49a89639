//! The hysteresis study: both chains of every diagram, the basin map, and their figures.

use rotorsweep_explore::{Attractor, BranchInterval};
use rotorsweep_kernel::RegimeKind;
use rotorsweep_plot::{render_file, BasinMap, BranchDiagram};

use crate::computed::figure_label;
use crate::markdown::{fmt_pct, fmt_x};

use super::super::shared::*;
use super::basins::*;
use super::branches::*;

/// What the study found.
#[derive(Clone, Debug)]
pub struct HysteresisStudy {
    /// One per diagram of [`HYSTERESIS_DIAGRAMS`].
    pub sweeps: Vec<BranchSweep>,
    /// The basin map.
    pub basins: Option<BasinStudy>,
    /// Points computed: both chains of every diagram and the basin map's starts.
    pub points: usize,
    /// Wall time of the chains, seconds.
    pub chain_seconds: f64,
    /// Wall time of the basin map, seconds.
    pub basin_seconds: f64,
}

/// Computes the study.
pub fn hysteresis_study(
    pool: &ThreadPool,
    settings: Settings,
) -> Result<HysteresisStudy, ReproduceError> {
    let t = std::time::Instant::now();
    let sweeps = branch_sweeps(pool, settings, HYSTERESIS_DIAGRAMS)?;
    let chain_seconds = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let side = if settings.quick {
        QUICK_BASIN_SIDE
    } else {
        BASIN_SIDE
    };
    let basins = basin_site(&sweeps)
        .map(|(d, index, choice)| basin_study(pool, &sweeps[d], index, choice, side));
    let points = sweeps.iter().map(|s| 2 * s.xs.len()).sum::<usize>()
        + basins.as_ref().map_or(0, |b| b.results.len());
    Ok(HysteresisStudy {
        sweeps,
        basins,
        points,
        chain_seconds,
        basin_seconds: t.elapsed().as_secs_f64(),
    })
}

/// The branch figure's file of a diagram.
pub fn branch_file(preset: &str) -> String {
    format!("study-hysteresis-{preset}.png")
}

/// The basin map's file.
pub const BASIN_FILE: &str = "study-basins.png";

fn plot_error(path: &Path) -> impl FnOnce(rotorsweep_plot::PlotError) -> ReproduceError + '_ {
    move |source| ReproduceError::Plot {
        path: path.to_path_buf(),
        source,
    }
}

/// The study with its figures drawn into `fig_dir`: one branch diagram per diagram and the
/// basin map.
pub fn run(
    pool: &ThreadPool,
    settings: Settings,
    fig_dir: &Path,
) -> Result<(HysteresisStudy, Vec<PathBuf>), ReproduceError> {
    let study = hysteresis_study(pool, settings)?;
    let mut files = Vec::new();
    for s in &study.sweeps {
        let path = fig_dir.join(branch_file(s.preset));
        let marked: Vec<(f64, f64)> = s.intervals.iter().map(|iv| (iv.first, iv.last)).collect();
        let mut figure = BranchDiagram {
            title: format!(
                "{} continued up (blue) and down (orange) in s, {}; grey: the branches differ",
                figure_label(s.preset),
                s.label()
            ),
            param: "s".into(),
            xs: &s.xs,
            branches: [("up", &s.up), ("down", &s.down)],
            marked: &marked,
            size: (1200, 900),
        };
        render_file(&mut figure, &path).map_err(plot_error(&path))?;
        files.push(path);
    }
    if let Some(b) = &study.basins {
        let path = fig_dir.join(BASIN_FILE);
        let labels: Vec<String> = b.attractors.iter().map(|a| attractor_label(b, a)).collect();
        let ids: Vec<Option<usize>> = b.ids.iter().map(|&i| Some(i)).collect();
        let mut figure = BasinMap {
            title: format!(
                "Basins at s = {} ({}), X'0 = Y'0 = 0",
                fmt_x(b.s()),
                figure_label(b.preset)
            ),
            x: ("X0".into(), &b.x0),
            y: ("Y0".into(), &b.y0),
            ids: &ids,
            labels: &labels,
            size: (900, 860),
        };
        render_file(&mut figure, &path).map_err(plot_error(&path))?;
        files.push(path);
    }
    Ok((study, files))
}

/// "attractor 0: period-1, 62% (the up branch's)".
pub(super) fn attractor_label(b: &BasinStudy, a: &Attractor) -> String {
    let mut whose = Vec::new();
    if b.up == Some(a.id) {
        whose.push("the up branch's");
    }
    if b.down == Some(a.id) {
        whose.push("the down branch's");
    }
    let whose = if whose.is_empty() {
        String::new()
    } else {
        format!(" ({})", whose.join(", "))
    };
    format!(
        "attractor {}: {}, {}{whose}",
        a.id,
        a.kind.label(),
        fmt_pct(b.share(a.id))
    )
}

/// "chaotic / quasi-periodic 3, period-1 / period-1 2".
pub(super) fn pair_counts(iv: &BranchInterval) -> String {
    let mut counts: Vec<((RegimeKind, RegimeKind), usize)> = Vec::new();
    for p in &iv.pairs {
        match counts.iter_mut().find(|(k, _)| *k == (p.up, p.down)) {
            Some((_, c)) => *c += 1,
            None => counts.push(((p.up, p.down), 1)),
        }
    }
    counts
        .iter()
        .map(|((u, d), c)| format!("{} / {} {c}", u.label(), d.label()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The range of X over an attractor's Poincare set: "X -0.412 .. 0.981".
pub(super) fn x_range(a: &Attractor) -> String {
    let rows = a.representative.rows();
    if rows.is_empty() {
        return "no set".into();
    }
    let lo = rows.iter().map(|r| r[0]).fold(f64::INFINITY, f64::min);
    let hi = rows.iter().map(|r| r[0]).fold(f64::NEG_INFINITY, f64::max);
    format!("X {lo:.3} .. {hi:.3}")
}

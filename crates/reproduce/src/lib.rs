//! `rotorsweep reproduce`: the seed paper's figures recomputed by rotorsweep, what the paper
//! states beside what we find, and studies of the inputs the paper leaves out or gets wrong.
//!
//! [`run()`] takes a [`ReproduceOptions`] (output directory, optional figure selection, quick
//! mode, threads) and writes `figures/figNN.png` for every figure of the paper and a
//! `REPRODUCTION.md` that shows, figure by figure, our picture, the regimes our classification
//! finds along each sweep with their boundaries, the regimes the paper states, and our largest
//! Lyapunov exponents beside the paper's. Unless a selection is given it adds eight studies: the
//! friction coefficient f (which the paper never states), the damping scale of eq. 12, the CFE
//! operator against Gruenwald-Letnikov and other CFE orders, the time step (fig. 1 against
//! fig. 2), the paper's other possible readings (zeta = 0.06 and beta = 0.3 of figs. 22-26
//! as every figure's, and the intervals it implies without bounding them), a search for
//! hysteresis (the diagrams over s continued up and down, with a basin map), and boundary
//! refinement checked against a uniform sweep, and the paper read jointly (hard constraints,
//! readings crossed with the sweep protocol, fitted on its transition values and tested on the
//! single-point figures held out). Every conclusion in the report is a sentence generated from the numbers beside it.
//!
//! ```no_run
//! use rotorsweep_reproduce::{run, ReproduceOptions};
//!
//! let summary = run(&ReproduceOptions {
//!     out: "target/repro".into(),
//!     figures: None,
//!     quick: true,
//!     threads: None,
//!     server: None,
//!     token: None,
//!     carry_operator: None,
//! })?;
//! println!("{} figures in {:.1} s", summary.figures.len(), summary.seconds);
//! # Ok::<(), rotorsweep_reproduce::ReproduceError>(())
//! ```
//!
//! # Layout
//!
//! - `paper`: the paper's figures, and the regimes and LLE values it states, as data.
//! - `run`: the presets' points (paper resolution or quick), computed in parallel.
//! - `regimes`: a sweep as runs of equal regime, and our points against a statement.
//! - `studies`: one module each for f, the damping scale, the operator, the time step, the
//!   paper's other readings, hysteresis and refinement, owning its computation, figure, point count, conclusions and report
//!   section.
//! - `figures`: the PNG figures, drawn by `rotorsweep-plot`.
//! - `report`: the REPRODUCTION.md writer; `markdown`: its tables and number formats.
//! - `server`: the presets computed as jobs on a rotorsweep server (`--server`).
//!
//! With `--server URL` (and a token) every figure's points are computed by the server as one job
//! each, and read back through the API; the results are bitwise the local ones (each spec is
//! checked to expand into exactly the points the local path computes, and a single-point
//! figure's server result is compared with the local recomputation that gives its trajectory).
//! The studies and the Lyapunov checks at the paper's stated points always run locally.
#![deny(missing_docs)]

mod carried;
pub mod computed;
mod error;
pub mod evaluation;
mod figures;
mod markdown;
pub mod paper;
pub mod regimes;
pub mod report;
pub mod run;
pub mod server;
pub mod studies;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use error::ReproduceError;

use computed::{SingleFigure, SweepFigure};
use paper::{FigureKind, FIGURES};
use report::{Report, Studies};
use run::{Grid, Settings};

/// What `rotorsweep reproduce` is asked to do.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReproduceOptions {
    /// Directory that receives `REPRODUCTION.md` and `figures/`.
    pub out: PathBuf,
    /// Only these figures (preset names such as "fig1", "fig12a"; "fig12" and "fig27" stand for
    /// all their panels). `None` is every figure and the studies; a selection skips the studies,
    /// which need fig. 1 and fig. 2.
    pub figures: Option<Vec<String>>,
    /// Coarse steps for a fast check (the test suite's mode).
    pub quick: bool,
    /// Worker threads (default: one per core).
    pub threads: Option<usize>,
    /// Compute the presets on this rotorsweep server instead of locally.
    pub server: Option<String>,
    /// The API token for `server`.
    pub token: Option<String>,
    /// Carry the operator study's section from this earlier report instead of recomputing it
    /// (the report's header says so).
    pub carry_operator: Option<PathBuf>,
}

/// The `rotorsweep reproduce` command line.
#[derive(Clone, Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Directory to write REPRODUCTION.md and figures/figNN.png into.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Only these figures, comma separated (fig1, fig12a, fig27, ...); skips the studies.
    #[arg(long, value_delimiter = ',', value_name = "FIG")]
    pub figures: Option<Vec<String>>,
    /// Coarse steps: every sweep at a few dozen points, short runs (seconds, not minutes).
    #[arg(long)]
    pub quick: bool,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Compute the presets on a rotorsweep server (e.g. http://lab:8080) instead of locally.
    #[arg(long, value_name = "URL")]
    pub server: Option<String>,
    /// The API token for --server.
    #[arg(long, env = "ROTORSWEEP_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Do not recompute the operator study (most of a full run's time): carry its section
    /// verbatim from this earlier report (e.g. docs/REPRODUCTION.md); the header says so.
    #[arg(long, value_name = "FILE")]
    pub carry_operator: Option<PathBuf>,
}

impl ReproduceArgs {
    /// The options these arguments ask for.
    pub fn options(&self) -> ReproduceOptions {
        ReproduceOptions {
            out: self.out.clone(),
            figures: self.figures.clone(),
            quick: self.quick,
            threads: self.threads,
            server: self.server.clone(),
            token: self.token.clone(),
            carry_operator: self.carry_operator.clone(),
        }
    }
}

/// What a run wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The report.
    pub report: PathBuf,
    /// Every figure file written (paper figures first, then the studies').
    pub figures: Vec<PathBuf>,
    /// Points computed (sweeps, single points and studies).
    pub points: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

pub use studies::{F_STUDY_STEP, OPERATOR_STUDY_STEP, QUICK_GL_MEMORY};

/// Expands a figure selection into preset names, in the paper's order.
fn select(figures: &Option<Vec<String>>) -> Result<Vec<&'static paper::Figure>, ReproduceError> {
    let Some(names) = figures else {
        return Ok(FIGURES.iter().collect());
    };
    let mut wanted: Vec<&'static str> = Vec::new();
    for raw in names {
        let name = raw.trim().to_ascii_lowercase();
        // Accept the file names too: "fig01" names "fig1".
        let digits: String = name
            .trim_start_matches("fig")
            .chars()
            .take_while(|c| c.is_ascii_digit())
            .collect();
        let suffix = name.trim_start_matches("fig")[digits.len()..].to_owned();
        let canonical = match digits.parse::<u32>() {
            Ok(n) => format!("fig{n}{suffix}"),
            Err(_) => name.clone(),
        };
        let matched: Vec<&'static str> = FIGURES
            .iter()
            .filter(|f| {
                f.preset == canonical
                    || (f.preset.len() == canonical.len() + 1
                        && f.preset.starts_with(&canonical)
                        && f.preset.ends_with(|c: char| c.is_ascii_lowercase()))
            })
            .map(|f| f.preset)
            .collect();
        if matched.is_empty() {
            return Err(ReproduceError::UnknownFigure(raw.clone()));
        }
        wanted.extend(matched);
    }
    Ok(FIGURES
        .iter()
        .filter(|f| wanted.contains(&f.preset))
        .collect())
}

/// Records a stage's wall time for the report (`name`) and says it on stderr (`label`).
fn end_stage(stages: &mut Vec<(String, f64)>, name: &str, label: &str, started: Instant) {
    let seconds = started.elapsed().as_secs_f64();
    eprintln!("reproduce: {label} in {seconds:.1} s");
    stages.push((name.to_owned(), seconds));
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ReproduceError + '_ {
    move |source| ReproduceError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Runs the reproduction and writes the report; see the crate documentation.
pub fn run(opts: &ReproduceOptions) -> Result<Summary, ReproduceError> {
    let start = Instant::now();
    let server = match (&opts.server, &opts.token) {
        (None, _) => None,
        (Some(_), None) => return Err(ReproduceError::NoToken),
        (Some(url), Some(token)) => Some(server::Server::new(url, token)?),
    };
    let selected = select(&opts.figures)?;
    let with_studies = opts.figures.is_none();
    rotorsweep_plot::init_fonts().map_err(ReproduceError::Font)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| ReproduceError::ThreadPool(e.to_string()))?;
    let threads = pool.current_num_threads();
    let fig_dir = opts.out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(io_error(&fig_dir))?;
    let settings = Settings { quick: opts.quick };
    let min_run = if opts.quick { 2 } else { 4 };
    let mut stages: Vec<(String, f64)> = Vec::new();
    let mut files: Vec<PathBuf> = Vec::new();
    let mut points = 0usize;

    // The bifurcation diagrams.
    let t = Instant::now();
    let mut sweeps: Vec<SweepFigure> = Vec::new();
    for fig in selected.iter().filter(|f| f.kind == FigureKind::Sweep) {
        let (param, params) = run::sweep_points(fig.preset, settings, Grid::Preset)?;
        let sweep = match &server {
            None => run::compute_sweep(&pool, param, params),
            Some(server) => {
                let t = Instant::now();
                let spec = server::spec_for(param, &params).ok_or_else(|| {
                    ReproduceError::Server(format!("{}: no job spec says these points", fig.preset))
                })?;
                let results = server.compute(&spec, fig.preset)?;
                run::Sweep {
                    param,
                    xs: params.iter().map(|p| param.value(&p.model)).collect(),
                    params,
                    results,
                    seconds: t.elapsed().as_secs_f64(),
                }
            }
        };
        points += sweep.params.len();
        let (s, alpha) = sweep
            .params
            .first()
            .map_or((0.0, 0.0), |p| (p.model.s, p.model.alpha));
        let statements = paper::statements_for(fig.preset, s, alpha);
        let eval = studies::evaluate(&pool, &sweep, &statements);
        points += eval.at_points.iter().flatten().count();
        let blocks = regimes::condense(&sweep.kinds(), min_run);
        let file = paper::file_name(fig.preset);
        let path = fig_dir.join(&file);
        figures::bifurcation(&path, &report::figure_title(fig), param.name(), &sweep)?;
        files.push(path);
        eprintln!(
            "reproduce: {} ({} points) in {:.2} s",
            fig.preset,
            sweep.params.len(),
            sweep.seconds
        );
        sweeps.push(SweepFigure {
            figure: fig,
            file,
            sweep,
            eval,
            blocks,
            min_run,
        });
    }
    stages.push(("bifurcation diagrams".into(), t.elapsed().as_secs_f64()));

    // The single-point figures.
    let t = Instant::now();
    let single_figs: Vec<&paper::Figure> = selected
        .iter()
        .copied()
        .filter(|f| f.kind == FigureKind::Single)
        .collect();
    let single_params = single_figs
        .iter()
        .map(|f| run::single_point(f.preset, settings))
        .collect::<Result<Vec<_>, _>>()?;
    let computed = run::compute_singles(&pool, &single_params);
    if let Some(server) = &server {
        for (fig, point) in single_figs.iter().zip(&computed) {
            let param = run::preset_spec(fig.preset)?
                .sweep
                .first()
                .map(|a| a.param)
                .ok_or_else(|| ReproduceError::NotASweep(fig.preset.to_owned()))?;
            let spec = server::spec_for(param, &[point.params]).ok_or_else(|| {
                ReproduceError::Server(format!("{}: no job spec says this point", fig.preset))
            })?;
            let remote = server.compute(&spec, fig.preset)?;
            if remote.first() != Some(&point.result) {
                return Err(ReproduceError::Server(format!(
                    "{}: the server's result differs from the local recomputation",
                    fig.preset
                )));
            }
        }
    }
    points += computed.len();
    let mut singles: Vec<SingleFigure> = Vec::new();
    for (fig, point) in single_figs.iter().zip(computed) {
        let file = paper::file_name(fig.preset);
        let path = fig_dir.join(&file);
        figures::single(&path, &report::single_title(fig, &point), &point)?;
        files.push(path);
        singles.push(SingleFigure::new(fig, file, point));
    }
    eprintln!(
        "reproduce: {} single-point figures in {:.1} s",
        singles.len(),
        t.elapsed().as_secs_f64()
    );
    stages.push(("single-point figures".into(), t.elapsed().as_secs_f64()));

    // The studies.
    let studies = if with_studies {
        Some(run_studies(
            &pool,
            settings,
            &sweeps,
            &singles,
            &fig_dir,
            &mut files,
            &mut points,
            &mut stages,
            opts.carry_operator.as_deref(),
        )?)
    } else {
        None
    };

    let report_path = opts.out.join("REPRODUCTION.md");
    let seconds = start.elapsed().as_secs_f64();
    let report = Report {
        quick: opts.quick,
        threads,
        seconds,
        points,
        stages: &stages,
        sweeps: &sweeps,
        singles: &singles,
        studies: studies.as_ref(),
        selection: opts.figures.as_deref(),
    };
    std::fs::write(&report_path, report.render()).map_err(io_error(&report_path))?;
    eprintln!(
        "reproduce: {} points, {} figures, report {} in {:.1} s",
        points,
        files.len(),
        report_path.display(),
        seconds
    );
    Ok(Summary {
        report: report_path,
        figures: files,
        points,
        seconds,
    })
}

/// The studies, on the computed figures (fig. 1 and fig. 2 must be among them).
#[allow(clippy::too_many_arguments)]
fn run_studies(
    pool: &rayon::ThreadPool,
    settings: Settings,
    sweeps: &[SweepFigure],
    singles: &[SingleFigure],
    fig_dir: &Path,
    files: &mut Vec<PathBuf>,
    points: &mut usize,
    stages: &mut Vec<(String, f64)>,
    carry_operator: Option<&Path>,
) -> Result<Studies, ReproduceError> {
    let find = |name: &str| {
        sweeps
            .iter()
            .find(|s| s.figure.preset == name)
            .ok_or_else(|| ReproduceError::UnknownFigure(name.to_owned()))
    };
    let fig1 = find("fig1")?;
    let fig2 = find("fig2")?;
    let statements = fig1.eval.statements.clone();

    let t = Instant::now();
    let (f, path) = studies::friction::run(pool, settings, &statements, fig_dir)?;
    *points += f.points;
    files.push(path);
    end_stage(stages, "study: friction coefficient", "f study", t);

    let t = Instant::now();
    let (damping, path) =
        studies::damping::run(pool, &fig1.sweep, &fig1.eval, &statements, fig_dir)?;
    *points += damping.points;
    files.push(path);
    end_stage(stages, "study: damping scale", "damping study", t);

    let t = Instant::now();
    let operator = match carry_operator {
        None => {
            let (operator, path) = studies::operator::run(pool, settings, &statements, fig_dir)?;
            *points += operator.points;
            files.push(path);
            end_stage(stages, "study: operator", "operator study", t);
            studies::OperatorStage::Computed(operator)
        }
        Some(from) => {
            let c = carried::carry(from, studies::OPERATOR_HEADING, "study: operator")?;
            stages.push(("study: operator (carried, not recomputed)".into(), 0.0));
            studies::OperatorStage::Carried(c)
        }
    };

    let t = Instant::now();
    let time_step = studies::time_step::time_step_study(
        pool,
        &fig1.sweep,
        &fig1.eval,
        &fig2.sweep,
        &statements,
    );
    *points += time_step.points;
    stages.push(("study: time step".into(), t.elapsed().as_secs_f64()));

    let t = Instant::now();
    let (readings, path) = studies::readings::run(pool, sweeps, singles, fig_dir)?;
    *points += readings.points;
    files.push(path);
    end_stage(stages, "study: other readings", "readings study", t);

    let t = Instant::now();
    let (hysteresis, paths) = studies::hysteresis::run(pool, settings, fig_dir)?;
    *points += hysteresis.points;
    files.extend(paths);
    end_stage(stages, "study: hysteresis", "hysteresis study", t);

    let t = Instant::now();
    let refinement = studies::refinement::run(pool, settings)?;
    *points += refinement.points();
    end_stage(stages, "study: refinement", "refinement study", t);

    let t = Instant::now();
    let (joint, paths) = studies::joint::run(pool, settings, fig_dir)?;
    *points += joint.points;
    files.extend(paths);
    end_stage(stages, "study: joint reading", "joint reading study", t);

    Ok(Studies {
        f,
        damping,
        operator,
        time_step,
        readings,
        hysteresis,
        refinement,
        joint,
        cfe: studies::cfe_numbers(),
    })
}

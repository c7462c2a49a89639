//! Server-side figures, drawn by `rotorsweep-plot` (the module `rotorsweep reproduce` draws
//! with): a job's bifurcation diagram (one axis) or regime map (two axes), and a point's four
//! panels, as PNG or SVG.
//!
//! Drawing runs on tokio's blocking threads under the detail permits (a figure is seconds of
//! CPU at most, and as many at once as there are cores). A diagram reads the job's finished
//! points from the store page by page, the same streaming read as points.csv, twice (once for
//! the axis ranges, once to draw), so that memory is the image and one page of points, whatever
//! the job's size. A job that is still running is drawn as it stands.
//!
//! Errors: 400 for a bad `width`, `height`, `var` or `color` (the field named); 404 for an
//! unknown job or point; 409 when the job has no finished point yet, or the point has not
//! finished (or failed); 400 with field `numerics` when a point is too costly to recompute.

use axum::extract::State;
use axum::http::{header, Method};
use axum::response::{IntoResponse, Response};
use rotorsweep_kernel::{power_spectrum, PointParams};
use rotorsweep_plot::{
    render, Coloring, Diagram, Format, Panel, PlotError, PointFigure, PointSource, RegimeMap,
    Sample, Vars, SPECTRUM_MAX_ORDER,
};
use rotorsweep_spec::{Continuation, JobSpec};
use rotorsweep_store::{Store, StoredOutcome};
use tokio::runtime::Handle;

use super::detail::{compute, detail_point};
use super::Route;
use crate::error::ApiError;
use crate::extract::{JobId, JobPoint, Params};
use crate::state::AppState;

/// The smallest `width` or `height`: below it the axes' labels leave no room to plot.
pub(crate) const MIN_SIZE: u64 = 200;
/// The largest `width` or `height`: a 4096 x 4096 RGB bitmap is 48 MiB.
pub(crate) const MAX_SIZE: u64 = 4096;
/// Points read from the store per page while drawing (as points.csv reads them).
const PAGE: u64 = 500;
/// The most trajectory rows a point figure recomputes (a larger kept window is sampled at a
/// stride that divides steps_per_period, so that the spectrum stays one of whole periods).
const MAX_FIGURE_ROWS: u64 = 1_000_000;

pub(super) fn routes() -> Vec<Route> {
    // One handler per kind of figure; the format is the route's (the path's extension).
    let diagram_as =
        |format: Format| move |s: State<AppState>, id: JobId, p: Params| diagram(s, id, p, format);
    let figure_as = |format: Format| {
        move |s: State<AppState>, pt: JobPoint, p: Params| point_figure(s, pt, p, format)
    };
    vec![
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/diagram.png",
            diagram_as(Format::Png),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/diagram.svg",
            diagram_as(Format::Svg),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/points/{index}/figure.png",
            figure_as(Format::Png),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/points/{index}/figure.svg",
            figure_as(Format::Svg),
        ),
    ]
}

/// `width` and `height` (each in MIN_SIZE..=MAX_SIZE), with defaults.
fn size(params: &Params, default: (u32, u32)) -> Result<(u32, u32), ApiError> {
    let w = params.int("width", default.0 as u64, MIN_SIZE, MAX_SIZE)?;
    let h = params.int("height", default.1 as u64, MIN_SIZE, MAX_SIZE)?;
    Ok((w as u32, h as u32))
}

fn vars(params: &Params) -> Result<Vars, ApiError> {
    match params.text("var") {
        None | Some("both") => Ok(Vars::Both),
        Some("x") => Ok(Vars::X),
        Some("y") => Ok(Vars::Y),
        Some(other) => Err(ApiError::invalid_parameter(
            "var",
            format!("var must be x, y or both, not {other:?}"),
        )),
    }
}

/// The `color` query word: regime, branch or black (None: absent).
fn color_word(params: &Params) -> Result<Option<&'static str>, ApiError> {
    match params.text("color") {
        None => Ok(None),
        Some("regime") => Ok(Some("regime")),
        Some("branch") => Ok(Some("branch")),
        Some("black") => Ok(Some("black")),
        Some(other) => Err(ApiError::invalid_parameter(
            "color",
            format!("color must be regime, branch or black, not {other:?}"),
        )),
    }
}

/// How a diagram colours its samples. A continuation "both" job draws its two branches in
/// their colours, as the page does (the default, and `branch`); `branch` on any other job,
/// which has no branches, is by regime.
fn coloring(word: Option<&str>, spec: &JobSpec) -> Coloring {
    let both = match spec.sweep.as_slice() {
        [a] if a.continuation == Some(Continuation::Both) => Some(a.len()),
        _ => None,
    };
    match (word, both) {
        (Some("black"), _) => Coloring::Black,
        (None | Some("branch"), Some(grid)) => Coloring::Branches { grid },
        _ => Coloring::Regime,
    }
}

/// The response of a rendered figure.
fn figure_response(bytes: Vec<u8>, format: Format) -> Response {
    let content_type = match format {
        Format::Png => "image/png",
        Format::Svg => "image/svg+xml",
    };
    ([(header::CONTENT_TYPE, content_type)], bytes).into_response()
}

fn plot_failed(e: PlotError) -> ApiError {
    ApiError::Internal(anyhow::anyhow!("drawing a figure failed: {e}"))
}

/// A job's finished points, read from the store one page at a time. It runs on a blocking
/// thread and waits for each page there (`Handle::block_on`), never on an async thread.
struct StorePoints {
    store: Store,
    handle: Handle,
    job: i64,
}

impl PointSource for StorePoints {
    fn each(&mut self, f: &mut dyn FnMut(&Sample<'_>)) -> Result<(), PlotError> {
        let mut offset = 0;
        loop {
            let (points, next) = self
                .handle
                .block_on(self.store.points(self.job, offset, PAGE))
                .map_err(|e| PlotError::Source(e.to_string()))?;
            for point in &points {
                // A failed point has no samples: it is left out of the picture.
                if let StoredOutcome::Result(r, _) = &point.outcome {
                    f(&Sample::of(point.index as usize, r));
                }
            }
            match next {
                Some(n) => offset = n,
                None => return Ok(()),
            }
        }
    }
}

/// The figure's title: the job's name, or its id.
fn job_title(spec: &JobSpec, id: i64) -> String {
    match &spec.name {
        Some(name) => format!("{name} (job {id})"),
        None => format!("job {id}"),
    }
}

/// GET /api/v1/jobs/{id}/diagram.{png,svg}?width&height&var&color: a one-axis job's
/// bifurcation diagram, or a two-axis job's regime map (`var` and `color` apply to diagrams).
async fn diagram(
    State(state): State<AppState>,
    JobId(id): JobId,
    params: Params,
    format: Format,
) -> Result<Response, ApiError> {
    let size = size(&params, (1200, 900))?;
    let vars = vars(&params)?;
    let color = color_word(&params)?;
    let job = state.store().job(id).await?;
    if job.progress.done == 0 {
        return Err(ApiError::Conflict(format!(
            "job {id} has no finished point yet: there is nothing to draw"
        )));
    }
    let spec = state.store().job_spec(id).await?;
    let coloring = coloring(color, &spec);
    let source = StorePoints {
        store: state.store().clone(),
        handle: Handle::current(),
        job: id,
    };
    let bytes = compute(&state, move || {
        let title = job_title(&spec, id);
        match spec.sweep.as_slice() {
            [a, b] => {
                let xs: Vec<f64> = (0..a.len()).map(|i| a.value(i)).collect();
                let ys: Vec<f64> = (0..b.len()).map(|i| b.value(i)).collect();
                let mut figure = RegimeMap {
                    title,
                    x: (a.param.symbol().to_owned(), &xs),
                    y: (b.param.symbol().to_owned(), &ys),
                    size,
                    source,
                };
                render(&mut figure, format)
            }
            axes => {
                // One axis (a validated spec has one or two): the point's parameter by index.
                let param = axes.first().map(|a| a.param);
                let x_of = |i: usize| param.map_or(i as f64, |p| p.value(&spec.point(i).model));
                let xs: Vec<f64> = (0..spec.point_count()).map(x_of).collect();
                let mut figure = Diagram {
                    title,
                    param: param.map_or("index", |p| p.symbol()).to_owned(),
                    xs: &xs,
                    // A refinement job's points between grid values number past the grid's.
                    x_beyond: Some(&x_of),
                    vars,
                    coloring,
                    size,
                    source,
                };
                render(&mut figure, format)
            }
        }
    })
    .await?
    .map_err(plot_failed)?;
    Ok(figure_response(bytes, format))
}

/// The stride at which a point's kept window is recomputed for its figure: 1, or the smallest
/// divisor of steps_per_period that keeps the rows under [`MAX_FIGURE_ROWS`].
fn figure_stride(p: &PointParams) -> Option<u64> {
    let n = p.numerics.steps_per_period as u64;
    let kept = p.numerics.keep as u64 * n;
    (1..=n).find(|d| n.is_multiple_of(*d) && kept.div_ceil(*d) <= MAX_FIGURE_ROWS)
}

/// GET /api/v1/jobs/{id}/points/{index}/figure.{png,svg}?width&height: the point's orbit X-Y,
/// phase plane X-X', Poincare map and spectrum of X, from its trajectory recomputed on demand.
async fn point_figure(
    State(state): State<AppState>,
    JobPoint(id, index): JobPoint,
    params: Params,
    format: Format,
) -> Result<Response, ApiError> {
    let size = size(&params, (1000, 900))?;
    let point = detail_point(&state, id, index).await?;
    let p = point.params;
    match state.store().point(id, index).await? {
        Some(point) => {
            if let StoredOutcome::Failed(message) = point.outcome {
                return Err(ApiError::Conflict(format!(
                    "point {index} of job {id} failed ({message}): it has no figure"
                )));
            }
        }
        None => {
            return Err(ApiError::Conflict(format!(
                "point {index} of job {id} has not finished yet"
            )))
        }
    }
    let stride = figure_stride(&p).ok_or_else(|| ApiError::BadRequest {
        code: "too_expensive",
        message: format!(
            "point {index} of job {id} keeps {} periods: too many to draw on demand",
            p.numerics.keep
        ),
        field: Some("numerics".into()),
    })?;
    let title = spec_title(&state, id, index).await?;
    let bytes = compute(&state, move || {
        let (tr, result) = point.trajectory(stride as usize)?;
        let per_period = p.numerics.steps_per_period / stride as usize;
        let spectrum = power_spectrum(&tr.x, per_period, SPECTRUM_MAX_ORDER);
        let mut figure = PointFigure {
            title: format!("{title}: {}", result.regime.kind.label()),
            trajectory: &tr,
            poincare: &result.poincare,
            spectrum: &spectrum,
            max_order: SPECTRUM_MAX_ORDER,
            panels: Panel::ALL.to_vec(),
            size,
        };
        render(&mut figure, format).map_err(plot_failed)
    })
    .await??;
    Ok(figure_response(bytes, format))
}

/// A point figure's title: the job, the point and its swept parameters in the paper's symbols.
async fn spec_title(state: &AppState, id: i64, index: u64) -> Result<String, ApiError> {
    let spec = state.store().job_spec(id).await?;
    let p = spec.point(index as usize);
    let values: Vec<String> = spec
        .sweep
        .iter()
        .map(|a| format!("{} = {}", a.param.symbol(), a.param.value(&p.model)))
        .collect();
    Ok(format!(
        "{}, point {index} ({})",
        job_title(&spec, id),
        values.join(", ")
    ))
}

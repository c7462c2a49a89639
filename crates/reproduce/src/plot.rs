//! The figures, drawn with plotters into PNG files: bifurcation diagrams (X and Y Poincare
//! samples against the swept parameter), single-point figures (orbit, Poincare map, spectrum),
//! and stacked diagrams for the studies.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;
use rotorsweep_kernel::{power_spectrum, PointResult, Status};

use crate::error::ReproduceError;
use crate::run::{Single, Sweep};

/// Where the figures' font is looked for, in order (after `ROTORSWEEP_FONT`).
pub const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// The spectrum is drawn up to this multiple of the rotation frequency.
pub const SPECTRUM_MAX_ORDER: f64 = 3.0;

/// Registers the font plotters draws text with (once per process). plotters' ab_glyph backend
/// has no font of its own, so without this every text would fail to draw.
pub fn init_fonts() -> Result<(), ReproduceError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let mut candidates: Vec<String> = Vec::new();
        if let Ok(p) = std::env::var("ROTORSWEEP_FONT") {
            candidates.push(p);
        }
        candidates.extend(FONT_PATHS.iter().map(|s| s.to_string()));
        for path in &candidates {
            if let Ok(bytes) = std::fs::read(path) {
                // plotters keeps the font for the whole process, so the bytes are leaked once.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(());
                }
            }
        }
        Err(candidates.join(", "))
    })
    .clone()
    .map_err(ReproduceError::Font)
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn plot_error(path: &Path, e: Box<dyn std::error::Error>) -> ReproduceError {
    ReproduceError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The range of a set of values with 5% padding (a unit range around a single value).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn range_of<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    padded(lo, hi)
}

/// The y range of one coordinate of a diagram: over the bounded points (diverged points' last
/// rows before divergence would otherwise flatten the picture), or over all if none is bounded.
fn diagram_range(results: &[PointResult], pick: fn(&PointResult) -> &[f64]) -> (f64, f64) {
    let bounded: Vec<&PointResult> = results.iter().filter(|r| r.status == Status::Ok).collect();
    if bounded.is_empty() {
        range_of(results.iter().flat_map(|r| pick(r).iter()))
    } else {
        range_of(bounded.iter().flat_map(|r| pick(r).iter()))
    }
}

fn pick_x(r: &PointResult) -> &[f64] {
    &r.poincare.x
}

fn pick_y(r: &PointResult) -> &[f64] {
    &r.poincare.y
}

/// Draws one diagram panel: `pick`'s samples of every point against xs, diverged points marked
/// by red crosses along the bottom.
fn diagram_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    xlabel: &str,
    ylabel: &str,
    xs: &[f64],
    results: &[PointResult],
    pick: fn(&PointResult) -> &[f64],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = range_of(xs.iter());
    let (y0, y1) = diagram_range(results, pick);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .light_line_style(WHITE)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let samples: usize = results.iter().map(|r| pick(r).len()).sum();
    // Few samples (quick mode, coarse grids) are drawn as dots that can be seen; the paper's
    // resolution as single pixels, as its own diagrams are.
    let big = samples < 20_000;
    let inside = |y: f64| y >= y0 && y <= y1;
    let pts = xs.iter().zip(results).flat_map(|(&x, r)| {
        pick(r)
            .iter()
            .filter(move |y| inside(**y))
            .map(move |&y| (x, y))
    });
    if big {
        chart.draw_series(pts.map(|p| Circle::new(p, 2, BLACK.filled())))?;
    } else {
        chart.draw_series(pts.map(|p| Pixel::new(p, BLACK)))?;
    }
    let mark_y = y0 + 0.02 * (y1 - y0);
    chart.draw_series(
        xs.iter()
            .zip(results)
            .filter(|(_, r)| r.status != Status::Ok)
            .map(|(&x, _)| Cross::new((x, mark_y), 3, RED)),
    )?;
    Ok(())
}

/// A bifurcation diagram: the X and Y Poincare samples of every point against the swept
/// parameter, in two panels.
pub fn bifurcation(
    path: &Path,
    title: &str,
    xlabel: &str,
    sweep: &Sweep,
) -> Result<(), ReproduceError> {
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 22))?;
        let (top, bottom) = root.split_vertically(430);
        let note = if sweep.diverged() > 0 {
            format!("X (red x: {} diverged points)", sweep.diverged())
        } else {
            "X".to_owned()
        };
        diagram_panel(&top, &note, xlabel, "X", &sweep.xs, &sweep.results, pick_x)?;
        diagram_panel(&bottom, "Y", xlabel, "Y", &sweep.xs, &sweep.results, pick_y)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| plot_error(path, e))
}

/// Several diagrams' X samples stacked, one panel each (the studies' pictures).
pub fn stack(
    path: &Path,
    title: &str,
    xlabel: &str,
    panels: &[(String, &Sweep)],
) -> Result<(), ReproduceError> {
    let draw = || -> DrawResult {
        let h = 60 + 260 * panels.len().max(1) as u32;
        let root = BitMapBackend::new(path, (1200, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 22))?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, (label, sweep)) in areas.iter().zip(panels) {
            let caption = if sweep.diverged() > 0 {
                format!("{label} (red x: {} diverged)", sweep.diverged())
            } else {
                label.clone()
            };
            diagram_panel(
                area,
                &caption,
                xlabel,
                "X",
                &sweep.xs,
                &sweep.results,
                pick_x,
            )?;
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| plot_error(path, e))
}

/// A single-point figure: the orbit X-Y over the kept window (with the contact circle R = 1),
/// the Poincare map (X, Y samples), and the power spectrum of X up to 3x with its peaks.
pub fn single(path: &Path, title: &str, point: &Single) -> Result<(), ReproduceError> {
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, (1500, 540)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 22))?;
        let areas = root.split_evenly((1, 3));
        let tr = &point.trajectory;

        // Orbit.
        let (x0, x1) = range_of(tr.x.iter().chain([-1.0, 1.0].iter()));
        let (y0, y1) = range_of(tr.y.iter().chain([-1.0, 1.0].iter()));
        let mut chart = ChartBuilder::on(&areas[0])
            .caption("orbit (grey: contact circle R = 1)", ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("X")
            .y_desc("Y")
            .light_line_style(WHITE)
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(LineSeries::new(
            (0..=200).map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / 200.0;
                (t.cos(), t.sin())
            }),
            RGBColor(170, 170, 170),
        ))?;
        let stride = (tr.x.len() / 25_000).max(1);
        chart.draw_series(LineSeries::new(
            tr.x.iter()
                .zip(&tr.y)
                .step_by(stride)
                .map(|(&x, &y)| (x, y)),
            BLUE,
        ))?;

        // Poincare map.
        let pc = &point.result.poincare;
        let (px0, px1) = range_of(pc.x.iter());
        let (py0, py1) = range_of(pc.y.iter());
        let mut chart = ChartBuilder::on(&areas[1])
            .caption(
                format!("Poincare map ({} samples)", pc.len()),
                ("sans-serif", 17),
            )
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(px0..px1, py0..py1)?;
        chart
            .configure_mesh()
            .x_desc("X")
            .y_desc("Y")
            .light_line_style(WHITE)
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(
            pc.x.iter()
                .zip(&pc.y)
                .map(|(&x, &y)| Circle::new((x, y), 3, RED.filled())),
        )?;

        // Spectrum.
        let n = point.params.numerics.steps_per_period;
        let sp = power_spectrum(&tr.x, n, SPECTRUM_MAX_ORDER);
        let floor = 1e-8f64;
        let mut chart = ChartBuilder::on(&areas[2])
            .caption("power spectrum of X (log10)", ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..SPECTRUM_MAX_ORDER, floor.log10()..0.5)?;
        chart
            .configure_mesh()
            .x_desc("frequency / rotation frequency")
            .y_desc("log10 power")
            .light_line_style(WHITE)
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(LineSeries::new(
            sp.order
                .iter()
                .zip(&sp.power)
                .map(|(&o, &p)| (o, p.max(floor).log10())),
            BLACK,
        ))?;
        for pk in sp.peaks.iter().take(4) {
            chart.draw_series(std::iter::once(Text::new(
                format!("{:.2}x", pk.order),
                (pk.order, pk.power.max(floor).log10() + 0.25),
                ("sans-serif", 14).into_font().color(&RED),
            )))?;
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| plot_error(path, e))
}

/// The path of figure file `name` under `dir`.
pub fn figure_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

//! rotorsweep's figures, drawn with plotters to PNG or SVG: the one plotting module of the
//! service's figure routes and of `rotorsweep reproduce`.
//!
//! - [`Diagram`]: the bifurcation diagram of a one-axis sweep, the X and Y Poincare samples of
//!   every point against the swept parameter (either panel alone, or both), coloured by regime
//!   or black as the paper prints it; [`Stack`] puts several sweeps' X panels under each other.
//! - [`RegimeMap`]: a two-axis sweep as one cell per point coloured by regime, and beside it the
//!   heat map of the largest Lyapunov exponent when the points have one.
//! - [`BranchDiagram`] and [`BasinMap`]: attractors rather than regimes, the two branches of a
//!   continuation overlaid in two colours and a basin map coloured by attractor.
//! - [`PointFigure`]: one point's panels: the orbit X-Y, the phase plane X-X', the Poincare map
//!   and the power spectrum of X.
//!
//! Every input is plain data: slices of kernel results, or a [`PointSource`] that hands the
//! points over one at a time (twice: once for the axis ranges, once to draw), so that a caller
//! can stream a 250,000-point job from its database and memory stays bounded by the image.
//! The text is set in DejaVu Sans, compiled into the binary (the `dejavu` crate); nothing is read
//! from the system's fonts.
//!
//! ```
//! use rotorsweep_kernel::{compute_point, PointParams};
//! use rotorsweep_plot::{render, Coloring, Diagram, Format, Results, Vars};
//!
//! let mut p = PointParams::paper(0.5, 0.5);
//! p.numerics.discard = 2;
//! p.numerics.keep = 5;
//! let results = vec![compute_point(&p)];
//! let mut figure = Diagram {
//!     title: "one point".into(),
//!     param: "s".into(),
//!     xs: &[0.5],
//!     x_beyond: None,
//!     vars: Vars::Both,
//!     coloring: Coloring::Regime,
//!     size: (600, 500),
//!     source: Results(&results),
//! };
//! let png = render(&mut figure, Format::Png)?;
//! assert_eq!(&png[1..4], b"PNG");
//! # Ok::<(), rotorsweep_plot::PlotError>(())
//! ```
//!
//! # Layout
//!
//! - `font`: the embedded font, registered once per process.
//! - [`palette`]: the regime classes, their colours and markers (the page's too), and the
//!   colour-vision simulation they are checked under.
//! - `style`: the palette for plotters, axis ranges.
//! - `diagram`: bifurcation diagrams and stacks of them.
//! - `map`: regime maps and LLE heat maps.
//! - `point`: a point's panels.
//! - `attractor`: continuation branches and basin maps.
#![deny(missing_docs)]

mod attractor;
mod diagram;
mod font;
mod map;
pub mod palette;
mod point;
mod style;

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use rotorsweep_kernel::{PointResult, RegimeKind, Status};

pub use attractor::{attractor_color, BasinMap, BranchDiagram, BRANCH_COLORS};
pub use diagram::{Coloring, Diagram, Stack, Vars};
pub use font::init_fonts;
pub use map::RegimeMap;
pub use palette::{regime_class, RegimeClass};
pub use point::{Panel, PointFigure, SPECTRUM_FLOOR_DB, SPECTRUM_MAX_ORDER};

/// What can go wrong drawing a figure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The embedded font could not be registered with plotters.
    #[error("the figures' font: {0}")]
    Font(String),
    /// plotters failed to draw (a backend or layout error).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The PNG encoder failed.
    #[error("encoding the PNG: {0}")]
    Encode(String),
    /// A [`PointSource`] failed to hand over its points (e.g. a database read).
    #[error("reading the points: {0}")]
    Source(String),
}

/// The file format of a rendered figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PNG, RGB, 8 bits a channel.
    Png,
    /// SVG 1.1, text as `<text>` elements.
    Svg,
}

/// One point as the figures see it.
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// The point's index in its job (or sweep): it picks the point's parameters.
    pub index: usize,
    /// The point's regime.
    pub kind: RegimeKind,
    /// Whether the run stayed bounded (diverged points are marked, not plotted into the range).
    pub bounded: bool,
    /// The largest Lyapunov exponent, when it was computed.
    pub lle: Option<f64>,
    /// The X Poincare samples.
    pub x: &'a [f64],
    /// The Y Poincare samples.
    pub y: &'a [f64],
}

impl<'a> Sample<'a> {
    /// The sample of result `r`, point `index`.
    pub fn of(index: usize, r: &'a PointResult) -> Sample<'a> {
        Sample {
            index,
            kind: r.regime.kind,
            bounded: r.status == Status::Ok,
            lle: r.lle,
            x: &r.poincare.x,
            y: &r.poincare.y,
        }
    }
}

/// Points handed to a figure one at a time. A figure calls [`PointSource::each`] twice, so an
/// implementation must give the same points each time (a finished job, or a snapshot).
pub trait PointSource {
    /// Calls `f` on every point (in any order).
    fn each(&mut self, f: &mut dyn FnMut(&Sample<'_>)) -> Result<(), PlotError>;
}

/// Results in memory, point `i` at position `i`.
#[derive(Clone, Copy, Debug)]
pub struct Results<'a>(pub &'a [PointResult]);

impl PointSource for Results<'_> {
    fn each(&mut self, f: &mut dyn FnMut(&Sample<'_>)) -> Result<(), PlotError> {
        for (i, r) in self.0.iter().enumerate() {
            f(&Sample::of(i, r));
        }
        Ok(())
    }
}

/// What drawing returns inside plotters' closures: any backend's error, boxed.
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// A figure: a size and a way to draw itself on any plotters backend.
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the figure on `root` (already white). `format` lets a figure choose how to mark
    /// many samples: single pixels on a bitmap, merged runs of pixels in an SVG.
    fn draw<DB: DrawingBackend>(
        &mut self,
        root: &DrawingArea<DB, Shift>,
        format: Format,
    ) -> Result<(), Box<dyn std::error::Error>>
    where
        DB::ErrorType: 'static;
}

fn draw_error(e: Box<dyn std::error::Error>) -> PlotError {
    // A source's error travels through plotters' boxed error; give it back its own kind.
    match e.downcast::<SourceError>() {
        Ok(s) => PlotError::Source(s.0),
        Err(e) => PlotError::Draw(e.to_string()),
    }
}

/// A [`PlotError::Source`] carried through a drawing closure.
#[derive(Debug)]
pub(crate) struct SourceError(pub String);

impl std::fmt::Display for SourceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SourceError {}

/// Runs a source's pass inside a drawing closure.
pub(crate) fn pass<S: PointSource + ?Sized>(
    source: &mut S,
    f: &mut dyn FnMut(&Sample<'_>),
) -> DrawResult {
    source.each(f).map_err(|e| {
        let message = match e {
            PlotError::Source(m) => m,
            other => other.to_string(),
        };
        Box::new(SourceError(message)) as Box<dyn std::error::Error>
    })
}

/// Renders `figure` to the bytes of a PNG or an SVG file.
pub fn render<F: Figure>(figure: &mut F, format: Format) -> Result<Vec<u8>, PlotError> {
    init_fonts()?;
    let (w, h) = figure.size();
    match format {
        Format::Png => {
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                root.fill(&WHITE)
                    .map_err(|e| PlotError::Draw(e.to_string()))?;
                figure.draw(&root, format).map_err(draw_error)?;
                root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
            }
            encode_png(&rgb, w, h)
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                root.fill(&WHITE)
                    .map_err(|e| PlotError::Draw(e.to_string()))?;
                figure.draw(&root, format).map_err(draw_error)?;
                root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
            }
            Ok(svg.into_bytes())
        }
    }
}

/// Renders `figure` into the PNG file `path` (plotters' own encoder: the reproduction report's
/// figures are written this way, byte for byte as before this crate existed).
pub fn render_file<F: Figure>(figure: &mut F, path: &Path) -> Result<(), PlotError> {
    init_fonts()?;
    let root = BitMapBackend::new(path, figure.size()).into_drawing_area();
    root.fill(&WHITE)
        .map_err(|e| PlotError::Draw(e.to_string()))?;
    figure.draw(&root, Format::Png).map_err(draw_error)?;
    root.present().map_err(|e| PlotError::Draw(e.to_string()))
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder
        .write_header()
        .map_err(|e| PlotError::Encode(e.to_string()))?;
    writer
        .write_image_data(rgb)
        .map_err(|e| PlotError::Encode(e.to_string()))?;
    writer
        .finish()
        .map_err(|e| PlotError::Encode(e.to_string()))?;
    Ok(out)
}

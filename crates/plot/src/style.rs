//! Colours and ranges shared by the figures.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::RGBColor;

use crate::palette::CLASS_COUNT;
pub use crate::palette::{regime_class, RegimeClass};

/// Presence flags of the regime classes, indexed by [`RegimeClass::code`].
pub(crate) type Present = [bool; CLASS_COUNT];

impl RegimeClass {
    /// The colour, for plotters.
    pub fn color(self) -> RGBColor {
        let [r, g, b] = self.rgb();
        RGBColor(r, g, b)
    }
}

/// The largest magnitude an axis reaches: values past it are drawn at the edge. Twice it is
/// still finite, so every width below is.
const AXIS_LIMIT: f64 = 1e300;

/// The smallest width of an axis relative to its magnitude. plotters' tick search
/// (`compute_f64_key_points`) divides its step by ten until enough ticks fit; on an axis whose
/// width is near the spacing of the doubles at its ends (a set of values 1e15 wide by one
/// unit, or two values 1e-16 apart at 1.0) the ticks it counts stop growing, the step reaches
/// zero and the search never ends: a rendering thread spinning for ever (found by the API fuzz
/// run). At 1e-9 of the magnitude the step it needs stays thousands of spacings wide.
const AXIS_RELATIVE_WIDTH: f64 = 1e-9;

/// An axis range plotters draws in bounded time, from any `lo` and `hi`: finite, ordered,
/// within [`AXIS_LIMIT`], and at least [`AXIS_RELATIVE_WIDTH`] of its magnitude wide (a
/// narrower one is widened about its middle). Every chart of this crate is built on one.
pub(crate) fn axis(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if lo.is_nan() || hi.is_nan() {
        return -1.0..1.0;
    }
    let (lo, hi) = (
        lo.min(hi).clamp(-AXIS_LIMIT, AXIS_LIMIT),
        lo.max(hi).clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    let least = AXIS_RELATIVE_WIDTH * lo.abs().max(hi.abs());
    if hi - lo >= least {
        return lo..hi;
    }
    let mid = lo + (hi - lo) / 2.0;
    (mid - least / 2.0)..(mid + least / 2.0)
}

/// The range of a set of values with 5% padding (a unit range around a single value, or one
/// a millionth of its magnitude for a value past half a million), made an [`axis`].
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let (lo, hi) = (
        lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    let (lo, hi) = if hi - lo < 1e-9 {
        let half = 0.5f64.max(1e-6 * lo.abs().max(hi.abs()));
        (lo - half, hi + half)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    };
    let r = axis(lo, hi);
    (r.start, r.end)
}

/// The padded range of the finite values.
pub(crate) fn range_of<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let mut acc = Extent::default();
    values.for_each(|&v| acc.add(v));
    acc.padded()
}

/// The smallest and largest finite value seen.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Extent {
    pub lo: f64,
    pub hi: f64,
}

impl Default for Extent {
    fn default() -> Extent {
        Extent {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

impl Extent {
    pub fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    pub fn padded(&self) -> (f64, f64) {
        padded(self.lo, self.hi)
    }
}

/// Draws the legend of the regime classes `present` (indexed by [`RegimeClass::code`]) in the
/// chart's upper right corner.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    present: &Present,
) -> crate::DrawResult
where
    DB::ErrorType: 'static,
{
    for class in RegimeClass::all().filter(|c| present[c.code()]) {
        let color = class.color();
        let series = chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(class.label());
        // The swatch shows the marker: a plus for the periods that share a colour.
        match class.marker() {
            crate::palette::Marker::Dot => series.legend(move |(x, y)| {
                EmptyElement::at((x, y)) + Rectangle::new([(-0, -5), (10, 5)], color.filled())
            }),
            crate::palette::Marker::Plus => series.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(4, -5), (6, 5)], color.filled())
                    + Rectangle::new([(0, -1), (10, 1)], color.filled())
            }),
        };
    }
    series_legend(chart)
}

/// The text sizes and label areas of a chart, pixels: the large panels' ([`LARGE`]) or the
/// small ones' of a point figure ([`PANEL`]).
pub(crate) struct ChartSizes {
    caption: u32,
    x_label_area: u32,
    y_label_area: u32,
    labels: u32,
    /// The axis descriptions' size; None: plotters' own.
    axis_desc: Option<u32>,
}

/// The large panels (diagrams and maps).
pub(crate) const LARGE: ChartSizes = ChartSizes {
    caption: 20,
    x_label_area: 40,
    y_label_area: 64,
    labels: 15,
    axis_desc: Some(17),
};

/// The panels of a point figure (orbit, phase plane, Poincare map, spectrum).
pub(crate) const PANEL: ChartSizes = ChartSizes {
    caption: 17,
    x_label_area: 36,
    y_label_area: 56,
    labels: 14,
    axis_desc: None,
};

/// A chart in the figures' common style: caption, axes and their labels, at `sizes`.
pub(crate) fn chart_in<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    (xdesc, ydesc): (&str, &str),
    sizes: &ChartSizes,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    Box<dyn std::error::Error>,
>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", sizes.caption))
        .margin(8)
        .x_label_area_size(sizes.x_label_area)
        .y_label_area_size(sizes.y_label_area)
        .build_cartesian_2d(axis(x.start, x.end), axis(y.start, y.end))?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(xdesc)
        .y_desc(ydesc)
        .light_line_style(WHITE)
        .label_style(("sans-serif", sizes.labels));
    if let Some(size) = sizes.axis_desc {
        mesh.axis_desc_style(("sans-serif", size));
    }
    mesh.draw()?;
    Ok(chart)
}

/// A chart of the large panels (diagrams and maps): [`chart_in`] at [`LARGE`].
pub(crate) fn large_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    desc: (&str, &str),
) -> Result<
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    Box<dyn std::error::Error>,
>
where
    DB::ErrorType: 'static,
{
    chart_in(area, caption, x, y, desc, &LARGE)
}

/// Draws the labels of the chart's series (each drawn with a `.label`) in its upper right
/// corner, on a light box: the legend of every figure.
pub(crate) fn series_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
) -> crate::DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

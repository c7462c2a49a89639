//! Two-axis sweeps: one cell per point, coloured by regime, and beside it the heat map of the
//! largest Lyapunov exponent (blue below zero, white at zero, red above, one symmetric scale)
//! when the points have one. The first axis runs along x, the second along y; point `i` is
//! cell (i / ny, i % ny), the spec's Cartesian order (first axis outermost).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::style::{axis, draw_legend, large_chart, regime_class, Extent, Present};
use crate::{pass, DrawResult, Figure, Format, PointSource};

/// A regime map (and LLE heat map) of a two-axis sweep.
pub struct RegimeMap<'a, S: PointSource> {
    /// The title above the panels.
    pub title: String,
    /// The first axis's symbol and values (x).
    pub x: (String, &'a [f64]),
    /// The second axis's symbol and values (y).
    pub y: (String, &'a [f64]),
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// The points.
    pub source: S,
}

/// Each value's cell along an axis: from the midpoint to its lower neighbour to the midpoint
/// to its upper one (in sorted order, so that listed values need not be sorted), half a
/// neighbour's distance past the ends, a unit wide for a single value.
pub(crate) fn cells(values: &[f64]) -> Vec<(f64, f64)> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut out = vec![(0.0, 0.0); values.len()];
    for (k, &i) in order.iter().enumerate() {
        let v = values[i];
        let below = (k > 0).then(|| values[order[k - 1]]);
        let above = order.get(k + 1).map(|&j| values[j]);
        let (lo, hi) = match (below, above) {
            (None, None) => (v - 0.5, v + 0.5),
            (Some(b), None) => (0.5 * (b + v), v + 0.5 * (v - b)),
            (None, Some(a)) => (v - 0.5 * (a - v), 0.5 * (v + a)),
            (Some(b), Some(a)) => (0.5 * (b + v), 0.5 * (v + a)),
        };
        out[i] = (lo, hi);
    }
    out
}

pub(crate) fn extent(cells: &[(f64, f64)]) -> (f64, f64) {
    let mut e = Extent::default();
    for &(lo, hi) in cells {
        e.add(lo);
        e.add(hi);
    }
    if e.is_empty() {
        (0.0, 1.0)
    } else {
        (e.lo, e.hi)
    }
}

/// The heat map's colour of `v` on the scale -m..m.
fn heat(v: f64, m: f64) -> RGBColor {
    let t = (v / m).clamp(-1.0, 1.0);
    let fade = |c: u8, t: f64| (255.0 - (255.0 - c as f64) * t).round() as u8;
    if t < 0.0 {
        RGBColor(fade(33, -t), fade(102, -t), fade(172, -t))
    } else {
        RGBColor(fade(178, t), fade(24, t), fade(43, t))
    }
}

impl<S: PointSource> RegimeMap<'_, S> {
    /// Draws one map panel; `color` gives a cell's colour (None: not drawn).
    #[allow(clippy::type_complexity)]
    fn panel<DB: DrawingBackend>(
        &mut self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        xcells: &[(f64, f64)],
        ycells: &[(f64, f64)],
        color: &dyn Fn(&crate::Sample<'_>) -> Option<RGBColor>,
        legend: Option<&Present>,
    ) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (x0, x1) = extent(xcells);
        let (y0, y1) = extent(ycells);
        let mut chart = large_chart(
            area,
            caption,
            x0..x1,
            y0..y1,
            (self.x.0.as_str(), self.y.0.as_str()),
        )?;
        let ny = ycells.len().max(1);
        let mut failure: Option<Box<dyn std::error::Error>> = None;
        pass(&mut self.source, &mut |s| {
            let (i, j) = (s.index / ny, s.index % ny);
            let (Some(&(xa, xb)), Some(&(ya, yb))) = (xcells.get(i), ycells.get(j)) else {
                return;
            };
            let Some(c) = color(s) else {
                return;
            };
            if failure.is_none() {
                if let Err(e) = chart.draw_series(std::iter::once(Rectangle::new(
                    [(xa, ya), (xb, yb)],
                    c.filled(),
                ))) {
                    failure = Some(Box::new(e));
                }
            }
        })?;
        if let Some(e) = failure {
            return Err(e);
        }
        if let Some(present) = legend {
            draw_legend(&mut chart, present)?;
        }
        Ok(())
    }
}

/// The heat map's colour bar: the scale -m..m drawn as a column, labelled.
fn color_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, m: f64) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption("LLE", ("sans-serif", 17))
        .margin(8)
        .margin_top(28)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..1.0, axis(-m, m))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .light_line_style(WHITE)
        .label_style(("sans-serif", 14))
        .draw()?;
    let steps = 100;
    chart.draw_series((0..steps).map(|k| {
        let a = -m + 2.0 * m * k as f64 / steps as f64;
        let b = -m + 2.0 * m * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], heat(0.5 * (a + b), m).filled())
    }))?;
    Ok(())
}

impl<S: PointSource> Figure for RegimeMap<'_, S> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&mut self, root: &DrawingArea<DB, Shift>, _: Format) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        // First pass: the regimes present and the LLE's extent.
        let mut present: Present = [false; crate::palette::CLASS_COUNT];
        let mut lle = Extent::default();
        pass(&mut self.source, &mut |s| {
            present[regime_class(s.kind).code()] = true;
            if let Some(v) = s.lle {
                lle.add(v);
            }
        })?;
        let xcells = cells(self.x.1);
        let ycells = cells(self.y.1);
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let regime_color = |s: &crate::Sample<'_>| Some(regime_class(s.kind).color());
        if lle.is_empty() {
            return self.panel(
                &root,
                "regime",
                &xcells,
                &ycells,
                &regime_color,
                Some(&present),
            );
        }
        let w = root.dim_in_pixel().0;
        let (left, right) = root.split_horizontally(w * 45 / 100);
        let (heat_area, bar) = right.split_horizontally(w * 45 / 100);
        self.panel(
            &left,
            "regime",
            &xcells,
            &ycells,
            &regime_color,
            Some(&present),
        )?;
        let m = lle.lo.abs().max(lle.hi.abs()).max(1e-12);
        let heat_color = |s: &crate::Sample<'_>| {
            Some(match s.lle {
                Some(v) if v.is_finite() => heat(v, m),
                _ => RGBColor(127, 127, 127),
            })
        };
        self.panel(
            &heat_area,
            "largest Lyapunov exponent (grey: none)",
            &xcells,
            &ycells,
            &heat_color,
            None,
        )?;
        color_bar(&bar, m)
    }
}

#[cfg(test)]
mod tests {
    use super::cells;

    #[test]
    fn cells_meet_halfway_whatever_the_order_of_the_values() {
        let c = cells(&[2.0, 0.0, 1.0]);
        assert_eq!(c, vec![(1.5, 2.5), (-0.5, 0.5), (0.5, 1.5)]);
        assert_eq!(cells(&[3.0]), vec![(2.5, 3.5)]);
    }
}

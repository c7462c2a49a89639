//! Figures of attractors rather than regimes: the two branches of a continuation overlaid in
//! two colours ([`BranchDiagram`]), and a basin map whose cells are coloured by the attractor
//! each start went to ([`BasinMap`]). A regime colour cannot tell two coexisting orbits of one
//! kind apart; these figures can.

use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};
use rotorsweep_kernel::{PointResult, Status};

use crate::diagram::DOT_SAMPLES;
use crate::map::{cells, extent};
use crate::palette::{attractor_stripe, attractor_style, ATTRACTOR_PATTERNS, BRANCH_COLOURS};
use crate::style::{large_chart, series_legend, Extent};
use crate::{DrawResult, Figure, Format};

/// The two branches' colours: blue for the first (up), orange for the second (down), the
/// palette's ([`crate::palette::BRANCH_COLOURS`], the dashboard's too).
pub const BRANCH_COLORS: [RGBColor; 2] = [rgb(BRANCH_COLOURS[0]), rgb(BRANCH_COLOURS[1])];

const fn rgb([r, g, b]: [u8; 3]) -> RGBColor {
    RGBColor(r, g, b)
}

/// The attractors a [`BasinMap`]'s legend lists one by one (past them, one entry says how many
/// more there are): as many as fit beside the map at its usual size.
const LEGEND_ENTRIES: usize = 16;

/// The colour of attractor `id` in a [`BasinMap`]: the palette's, the page's
/// ([`attractor_style`]; past the eighth, the colour repeats under the id's stripes).
pub fn attractor_color(id: usize) -> RGBColor {
    rgb(attractor_style(id).0)
}

/// The white runs of pattern `pattern` over the pixel rectangle [x0, x1) x [y0, y1): one
/// `(x, y, length)` per run of a row, by the page's rule ([`attractor_stripe`]), so that a
/// striped cell looks as it does on the page, in a PNG and an SVG alike.
fn stripe_runs(pattern: usize, (x0, y0): (i32, i32), (x1, y1): (i32, i32)) -> Vec<(i32, i32, i32)> {
    let mut runs = Vec::new();
    for y in y0..y1 {
        let mut x = x0;
        while x < x1 {
            if !attractor_stripe(pattern, x.into(), y.into()) {
                x += 1;
                continue;
            }
            let start = x;
            while x < x1 && attractor_stripe(pattern, x.into(), y.into()) {
                x += 1;
            }
            runs.push((start, y, x - start));
        }
    }
    runs
}

/// Two branches of a continuation over the same values, X above Y, each branch's Poincare
/// samples in its colour; the intervals where they differ are shaded.
pub struct BranchDiagram<'a> {
    /// The title above the panels.
    pub title: String,
    /// The swept parameter's symbol (the x axis).
    pub param: String,
    /// The swept parameter's values; both branches have one result per value, in this order.
    pub xs: &'a [f64],
    /// Each branch's legend label and results.
    pub branches: [(&'a str, &'a [PointResult]); 2],
    /// Value intervals (first, last) to shade: where the branches differ.
    pub marked: &'a [(f64, f64)],
    /// Width and height, pixels.
    pub size: (u32, u32),
}

impl BranchDiagram<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        var: &str,
        pick: fn(&PointResult) -> &[f64],
        legend: bool,
    ) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let mut xr = Extent::default();
        let mut yr = Extent::default();
        let mut samples = 0;
        for &x in self.xs {
            xr.add(x);
        }
        for (_, results) in &self.branches {
            for r in results.iter().filter(|r| r.status == Status::Ok) {
                samples += pick(r).len();
                pick(r).iter().for_each(|&v| yr.add(v));
            }
        }
        let (x0, x1) = xr.padded();
        let (y0, y1) = yr.padded();
        let mut chart = large_chart(area, var, x0..x1, y0..y1, (self.param.as_str(), var))?;
        // A run of one value still shows: half a grid step each side.
        let half = if self.xs.len() > 1 {
            0.5 * (x1 - x0) / self.xs.len() as f64
        } else {
            0.5
        };
        chart.draw_series(self.marked.iter().map(|&(a, b)| {
            Rectangle::new(
                [(a - half, y0), (b + half, y1)],
                RGBColor(235, 235, 235).filled(),
            )
        }))?;
        // The first branch is drawn larger, so that where the branches coincide both colours
        // show: the second's marks inside the first's.
        let dots = samples < DOT_SAMPLES;
        for (b, (label, results)) in self.branches.iter().enumerate() {
            let color = BRANCH_COLORS[b];
            let size = match (dots, b) {
                (true, 0) => 4,
                (true, _) => 2,
                (false, 0) => 1,
                (false, _) => 0,
            };
            let pts: Vec<(f64, f64)> = self
                .xs
                .iter()
                .zip(results.iter())
                .filter(|(_, r)| r.status == Status::Ok)
                .flat_map(|(&x, r)| pick(r).iter().map(move |&y| (x, y)))
                .filter(|&(_, y)| y >= y0 && y <= y1)
                .collect();
            let series = if size == 0 {
                chart.draw_series(pts.into_iter().map(|p| Pixel::new(p, color)))?
            } else {
                chart.draw_series(
                    pts.into_iter()
                        .map(|p| Circle::new(p, size, color.filled())),
                )?
            };
            series.label(*label).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled())
            });
            let diverged: Vec<f64> = self
                .xs
                .iter()
                .zip(results.iter())
                .filter(|(_, r)| r.status != Status::Ok)
                .map(|(&x, _)| x)
                .collect();
            let mark_y = y0 + (0.02 + 0.03 * b as f64) * (y1 - y0);
            chart.draw_series(diverged.iter().map(|&x| Cross::new((x, mark_y), 3, color)))?;
        }
        if legend {
            series_legend(&mut chart)?;
        }
        Ok(())
    }
}

impl Figure for BranchDiagram<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&mut self, root: &DrawingArea<DB, Shift>, _: Format) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let split = (self.size.1 as u64 * 430 / 900) as u32;
        let (top, bottom) = root.split_vertically(split);
        self.panel(&top, "X", |r| &r.poincare.x, true)?;
        self.panel(&bottom, "Y", |r| &r.poincare.y, false)
    }
}

/// A basin map: a two-axis grid of starts (point `i` is cell (i / ny, i % ny), the first axis
/// along x), each cell coloured by its attractor's id, with a legend of the attractors.
pub struct BasinMap<'a> {
    /// The title above the map.
    pub title: String,
    /// The first axis's symbol and values (x).
    pub x: (String, &'a [f64]),
    /// The second axis's symbol and values (y).
    pub y: (String, &'a [f64]),
    /// Each point's attractor id (None: not computed, left white).
    pub ids: &'a [Option<usize>],
    /// Each attractor's legend label, by id.
    pub labels: &'a [String],
    /// Width and height, pixels.
    pub size: (u32, u32),
}

impl Figure for BasinMap<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&mut self, root: &DrawingArea<DB, Shift>, _: Format) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let xcells = cells(self.x.1);
        let ycells = cells(self.y.1);
        let (x0, x1) = extent(&xcells);
        let (y0, y1) = extent(&ycells);
        let mut chart = large_chart(
            &root,
            "attractor",
            x0..x1,
            y0..y1,
            (self.x.0.as_str(), self.y.0.as_str()),
        )?;
        let ny = ycells.len().max(1);
        let cell = |i: usize| Some((*xcells.get(i / ny)?, *ycells.get(i % ny)?));
        chart.draw_series(self.ids.iter().enumerate().filter_map(|(i, id)| {
            let ((xa, xb), (ya, yb)) = cell(i)?;
            Some(Rectangle::new(
                [(xa, ya), (xb, yb)],
                attractor_color((*id)?).filled(),
            ))
        }))?;
        // The stripes of the attractors past the eighth, in pixels of the whole figure (the
        // page's tiles start at its canvas's corner; here at the image's), drawn over their
        // cells on the plot area.
        let plot = chart.plotting_area();
        let (bx, by) = plot.get_base_pixel();
        let on_plot = plot.strip_coord_spec();
        for (i, id) in self.ids.iter().enumerate() {
            let (Some(id), Some(((xa, xb), (ya, yb)))) = (*id, cell(i)) else {
                continue;
            };
            let pattern = attractor_style(id).1;
            if ATTRACTOR_PATTERNS[pattern] == "solid" {
                continue;
            }
            let (p, q) = (
                chart.backend_coord(&(xa, yb)),
                chart.backend_coord(&(xb, ya)),
            );
            let corner = (p.0.min(q.0), p.1.min(q.1));
            let end = (p.0.max(q.0), p.1.max(q.1));
            for (x, y, len) in stripe_runs(pattern, corner, end) {
                // A filled rectangle covers [left, right) x [top, bottom): one row of `len`.
                on_plot.draw(&Rectangle::new(
                    [(x - bx, y - by), (x - bx + len, y - by + 1)],
                    WHITE.filled(),
                ))?;
            }
        }
        // One legend entry per attractor up to LEGEND_ENTRIES, each swatch striped as its
        // cells are; past them, one entry says how many more.
        let more = self.labels.len().saturating_sub(LEGEND_ENTRIES);
        for (id, label) in self.labels.iter().take(LEGEND_ENTRIES).enumerate() {
            let (color, pattern) = (attractor_color(id), attractor_style(id).1);
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(label.as_str())
                .legend(move |at| Swatch { at, color, pattern });
        }
        if more > 0 {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(format!("{more} more attractors"))
                .legend(|(x, y)| EmptyElement::at((x, y)));
        }
        series_legend(&mut chart)
    }
}

/// A legend swatch of an attractor, 11 x 11 pixels left of and centred on its legend point:
/// the colour, and the pattern's stripes over it (as the page's legend shows them).
struct Swatch {
    at: BackendCoord,
    color: RGBColor,
    pattern: usize,
}

impl<'a> PointCollection<'a, BackendCoord> for &'a Swatch {
    type Point = &'a BackendCoord;
    type IntoIter = std::iter::Once<&'a BackendCoord>;

    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Swatch {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        // Filled: [left, right) x [top, bottom), as the bitmap and the SVG backend draw it.
        backend.draw_rect((x, y - 5), (x + 11, y + 6), &self.color, true)?;
        for (rx, ry, len) in stripe_runs(self.pattern, (x, y - 5), (x + 11, y + 6)) {
            backend.draw_rect((rx, ry), (rx + len, ry + 1), &WHITE, true)?;
        }
        Ok(())
    }
}

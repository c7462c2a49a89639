//! Figures of attractors rather than regimes: the two branches of a continuation overlaid in
//! two colours ([`BranchDiagram`]), and a basin map whose cells are coloured by the attractor
//! each start went to ([`BasinMap`]). A regime colour cannot tell two coexisting orbits of one
//! kind apart; these figures can.

use plotters::coord::Shift;
use plotters::prelude::*;
use rotorsweep_kernel::{PointResult, Status};

use crate::diagram::DOT_SAMPLES;
use crate::map::{cells, extent};
use crate::palette::{attractor_style, ATTRACTOR_COLOURS, BRANCH_COLOURS};
use crate::style::{large_chart, series_legend, Extent};
use crate::{DrawResult, Figure, Format};

/// The two branches' colours: blue for the first (up), orange for the second (down), the
/// palette's ([`crate::palette::BRANCH_COLOURS`], the dashboard's too).
pub const BRANCH_COLORS: [RGBColor; 2] = [rgb(BRANCH_COLOURS[0]), rgb(BRANCH_COLOURS[1])];

const fn rgb([r, g, b]: [u8; 3]) -> RGBColor {
    RGBColor(r, g, b)
}

/// The attractors with a colour of their own in a [`BasinMap`] (the page patterns the later
/// ones; a figure greys them).
const COLOURED: usize = ATTRACTOR_COLOURS.len();

/// The colour of attractor `id` in a [`BasinMap`]: the palette's for the first eight (the
/// page's colours), grey past them.
pub fn attractor_color(id: usize) -> RGBColor {
    if id < COLOURED {
        rgb(attractor_style(id).0)
    } else {
        RGBColor(160, 160, 160)
    }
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
        chart.draw_series(self.ids.iter().enumerate().filter_map(|(i, id)| {
            let id = (*id)?;
            let (&(xa, xb), &(ya, yb)) = (xcells.get(i / ny)?, ycells.get(i % ny)?);
            Some(Rectangle::new(
                [(xa, ya), (xb, yb)],
                attractor_color(id).filled(),
            ))
        }))?;
        // One legend entry per colour of the palette; the attractors past it share grey.
        let more = self.labels.len().saturating_sub(COLOURED);
        let extra = (more > 0).then(|| format!("{more} more attractors"));
        let entries = self
            .labels
            .iter()
            .take(COLOURED)
            .enumerate()
            .chain(extra.iter().map(|l| (COLOURED, l)));
        for (id, label) in entries {
            let color = attractor_color(id);
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled())
                });
        }
        series_legend(&mut chart)
    }
}

//! Bifurcation diagrams: the Poincare samples of every point against the swept parameter.
//!
//! A diagram reads its points twice: the first pass finds the axis ranges, the sample count and
//! the regimes present; the second draws. Few samples (coarse grids) are drawn as dots that can
//! be seen; the paper's resolution as single pixels, as its own diagrams are. Single pixels are
//! first collected into a grid of the plotting area, where the highest regime class of the
//! palette wins a pixel (the page's rule: a dense column's colour does not depend on the order
//! its points finished), and written as one rectangle per vertical run of equal colour, so
//! that 25 million samples make at most one SVG element per run of pixels, not one each.

use plotters::coord::Shift;
use plotters::prelude::*;
use rotorsweep_kernel::RegimeKind;

use crate::palette::{Marker, BRANCH_COLOURS, BRANCH_KEYS, CLASS_COUNT};
use crate::style::{
    draw_legend, large_chart, range_of, regime_class, series_legend, Extent, Present, RegimeClass,
};
use crate::{pass, DrawResult, Figure, Format, PointSource, Results, Sample};

/// Below this many samples in a panel, samples are dots of radius 2; from it on, pixels.
pub const DOT_SAMPLES: usize = 20_000;

/// Which Poincare coordinate a diagram shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vars {
    /// X only.
    X,
    /// Y only.
    Y,
    /// X above Y, as the paper's diagrams.
    Both,
}

/// How samples are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coloring {
    /// By the point's regime, with a legend; diverged points' crosses grey.
    Regime,
    /// Black, as the paper prints; diverged points' crosses red.
    Black,
    /// A continuation "both" job's two branches in a colour each ([`BRANCH_COLOURS`], as the
    /// dashboard draws them): points with an index below `grid` are the up branch, the others
    /// the down branch (the spec's numbering); each sample a 2 x 2 dot, the up branch's just
    /// left of its parameter's column and the down branch's just right of it, so that both
    /// show where they coincide. Diverged points' crosses in the diverged colour.
    Branches {
        /// The grid's point count G.
        grid: usize,
    },
}

/// The grid codes of the two branches' samples (past 2 + every class's code).
const UP: u8 = 2 + CLASS_COUNT as u8;
const DOWN: u8 = UP + 1;

/// A bifurcation diagram.
pub struct Diagram<'a, S: PointSource> {
    /// The title above the panels.
    pub title: String,
    /// The swept parameter's symbol (the x axis).
    pub param: String,
    /// The swept parameter's value of every point, by index (the x range is theirs, so a
    /// diagram of a running job keeps its axes as points arrive).
    pub xs: &'a [f64],
    /// The parameter value of a point whose index is past `xs` (a refinement job's points
    /// between grid values, whose indices run past the grid's); None: such points are not drawn.
    pub x_beyond: Option<&'a dyn Fn(usize) -> f64>,
    /// The panels.
    pub vars: Vars,
    /// The colours.
    pub coloring: Coloring,
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// The points.
    pub source: S,
}

/// Several sweeps' X panels stacked (the reproduction report's studies), each in black.
pub struct Stack<'a> {
    /// The title above the panels.
    pub title: String,
    /// The swept parameter's symbol.
    pub param: String,
    /// Each panel: its caption, the parameter values and the results.
    pub panels: Vec<(String, &'a [f64], &'a [rotorsweep_kernel::PointResult])>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    X,
    Y,
}

impl Var {
    fn label(self) -> &'static str {
        match self {
            Var::X => "X",
            Var::Y => "Y",
        }
    }

    fn pick<'s>(self, s: &Sample<'s>) -> &'s [f64] {
        match self {
            Var::X => s.x,
            Var::Y => s.y,
        }
    }
}

/// What the first pass learns about one coordinate.
#[derive(Clone, Copy, Debug, Default)]
struct Scan {
    /// Over the bounded points (diverged points' last rows before divergence would otherwise
    /// flatten the picture).
    bounded: Extent,
    /// Over all points, for a diagram with no bounded point.
    all: Extent,
    any_bounded: bool,
    samples: usize,
}

impl Scan {
    fn add(&mut self, s: &Sample<'_>, var: Var) {
        let values = var.pick(s);
        self.samples += values.len();
        for &v in values {
            self.all.add(v);
            if s.bounded {
                self.bounded.add(v);
            }
        }
        self.any_bounded |= s.bounded;
    }

    fn range(&self) -> (f64, f64) {
        if self.any_bounded {
            self.bounded.padded()
        } else {
            self.all.padded()
        }
    }
}

/// The first pass over a diagram's points.
#[derive(Clone, Debug, Default)]
struct Survey {
    x: Scan,
    y: Scan,
    diverged: usize,
    classes: Present,
}

fn survey<S: PointSource + ?Sized>(source: &mut S) -> Result<Survey, Box<dyn std::error::Error>> {
    let mut sv = Survey::default();
    pass(source, &mut |s| {
        sv.x.add(s, Var::X);
        sv.y.add(s, Var::Y);
        if s.kind == RegimeKind::Diverged {
            sv.diverged += 1;
        }
        sv.classes[regime_class(s.kind).code()] = true;
    })?;
    Ok(sv)
}

/// One panel's look.
struct PanelSpec<'s> {
    caption: &'s str,
    xlabel: &'s str,
    var: Var,
    coloring: Coloring,
    /// Draw a legend of these classes (the first panel of a coloured diagram).
    legend: Option<&'s Present>,
}

/// A grid of the plotting area's pixels, one colour code each (0: empty), for an SVG's runs.
struct PixelGrid {
    x0: i32,
    y0: i32,
    w: usize,
    h: usize,
    cells: Vec<u8>,
}

impl PixelGrid {
    fn new(x: std::ops::Range<i32>, y: std::ops::Range<i32>) -> PixelGrid {
        let w = (x.end - x.start).max(0) as usize;
        let h = (y.end - y.start).max(0) as usize;
        PixelGrid {
            x0: x.start,
            y0: y.start,
            w,
            h,
            cells: vec![0; w * h],
        }
    }

    /// A branch sample: a 2 x 2 dot beside its column (the up branch's ending at it, the
    /// down branch's starting just after it), as the page draws it.
    fn dodge(&mut self, (px, py): (i32, i32), code: u8) {
        let left = if code == UP { px - 1 } else { px + 1 };
        for dx in 0..2 {
            for dy in 0..2 {
                self.set((left + dx, py + dy), code);
            }
        }
    }

    /// Marks a pixel with `code` unless it holds a higher one: the highest class wins a
    /// pixel whatever the order the points are drawn in (the page's rule too).
    fn set(&mut self, (px, py): (i32, i32), code: u8) {
        let (cx, cy) = (px - self.x0, py - self.y0);
        if cx >= 0 && cy >= 0 && (cx as usize) < self.w && (cy as usize) < self.h {
            let cell = &mut self.cells[cy as usize * self.w + cx as usize];
            *cell = (*cell).max(code);
        }
    }

    /// [`PixelGrid::set`] at the pixels of `marker` centred on `p`.
    fn mark(&mut self, (px, py): (i32, i32), code: u8, marker: Marker) {
        self.set((px, py), code);
        if marker == Marker::Plus {
            for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                self.set((px + dx, py + dy), code);
            }
        }
    }

    /// Every vertical run of one colour: (column, first row, last row, code), in pixels of
    /// the backend.
    fn runs(&self) -> impl Iterator<Item = (i32, i32, i32, u8)> + '_ {
        (0..self.w).flat_map(move |cx| {
            let mut out = Vec::new();
            let mut cy = 0;
            while cy < self.h {
                let code = self.cells[cy * self.w + cx];
                if code == 0 {
                    cy += 1;
                    continue;
                }
                let start = cy;
                while cy < self.h && self.cells[cy * self.w + cx] == code {
                    cy += 1;
                }
                out.push((
                    self.x0 + cx as i32,
                    self.y0 + start as i32,
                    self.y0 + cy as i32 - 1,
                    code,
                ));
            }
            out
        })
    }
}

/// The marker of a grid code (1: black, as printed, always dots; 2 + a class's code).
fn marker_of(code: u8) -> Marker {
    match code {
        0 | 1 => Marker::Dot,
        c => RegimeClass::all()
            .nth(c as usize - 2)
            .map_or(Marker::Dot, |c| c.marker()),
    }
}

/// Draws one diagram panel: the samples of every point against `xs`, diverged points marked
/// by crosses along the bottom.
fn panel<DB: DrawingBackend, S: PointSource + ?Sized>(
    area: &DrawingArea<DB, Shift>,
    spec: &PanelSpec<'_>,
    xs: &[f64],
    beyond: Option<&dyn Fn(usize) -> f64>,
    sv: &Survey,
    source: &mut S,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let scan = match spec.var {
        Var::X => &sv.x,
        Var::Y => &sv.y,
    };
    let (x0, x1) = range_of(xs.iter());
    let (y0, y1) = scan.range();
    let mut chart = large_chart(
        area,
        spec.caption,
        x0..x1,
        y0..y1,
        (spec.xlabel, spec.var.label()),
    )?;
    let big = scan.samples < DOT_SAMPLES;
    let inside = |y: f64| y >= y0 && y <= y1;
    // Dense: every sample a pixel (a plus of five for the long periods) of a grid of the
    // plotting area, where the highest class wins a pixel, written as one rectangle per
    // vertical run. Sparse: the samples sorted by class and drawn as discs (pluses) in that
    // order, so that the highest class is on top. Either way the picture does not depend on
    // the order the points come in.
    let branches = matches!(spec.coloring, Coloring::Branches { .. });
    let mut grid = (!big || branches).then(|| {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        PixelGrid::new(xr, yr)
    });
    let mut sparse: Vec<(u8, f64, f64)> = Vec::new();
    let mut diverged: Vec<f64> = Vec::new();
    pass(source, &mut |s| {
        let x = match (xs.get(s.index), beyond) {
            (Some(&x), _) => x,
            (None, Some(f)) => f(s.index),
            (None, None) => return,
        };
        if !s.bounded {
            diverged.push(x);
        }
        let code = match spec.coloring {
            Coloring::Black => 1,
            Coloring::Regime => regime_class(s.kind).code() as u8 + 2,
            Coloring::Branches { grid } if s.index < grid => UP,
            Coloring::Branches { .. } => DOWN,
        };
        let pts = spec
            .var
            .pick(s)
            .iter()
            .filter(|y| inside(**y))
            .map(|&y| (x, y));
        if let Some(grid) = grid.as_mut() {
            let marker = marker_of(code);
            for p in pts {
                if code >= UP {
                    grid.dodge(chart.backend_coord(&p), code);
                } else {
                    grid.mark(chart.backend_coord(&p), code, marker);
                }
            }
        } else {
            sparse.extend(pts.map(|(x, y)| (code, x, y)));
        }
    })?;
    let color_of = |code: u8| {
        if code == 1 {
            BLACK
        } else if code >= UP {
            let [r, g, b] = BRANCH_COLOURS[usize::from(code - UP)];
            RGBColor(r, g, b)
        } else {
            RegimeClass::all()
                .nth(code as usize - 2)
                .map_or(BLACK, |c| c.color())
        }
    };
    if let Some(grid) = grid {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let pixels = chart.plotting_area().strip_coord_spec();
        for (px, top, bottom, code) in grid.runs() {
            let (cx, cy0, cy1) = (px - xr.start, top - yr.start, bottom - yr.start);
            pixels.draw(&Rectangle::new(
                [(cx, cy0), (cx + 1, cy1 + 1)],
                color_of(code).filled(),
            ))?;
        }
    }
    sparse.sort_by_key(|s| s.0);
    for (code, x, y) in sparse {
        let color = color_of(code).filled();
        match marker_of(code) {
            Marker::Dot => chart.draw_series(std::iter::once(Circle::new((x, y), 2, color)))?,
            Marker::Plus => chart.draw_series(std::iter::once(
                EmptyElement::at((x, y))
                    + Rectangle::new([(-3, -1), (4, 2)], color)
                    + Rectangle::new([(-1, -3), (2, 4)], color),
            ))?,
        };
    }
    let mark_y = y0 + 0.02 * (y1 - y0);
    let cross = match spec.coloring {
        Coloring::Black => RED,
        _ => regime_class(RegimeKind::Diverged).color(),
    };
    chart.draw_series(diverged.iter().map(|&x| Cross::new((x, mark_y), 3, cross)))?;
    if let Some(present) = spec.legend {
        if branches {
            for ((_, label), [r, g, b]) in BRANCH_KEYS.iter().zip(BRANCH_COLOURS) {
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                    .label(*label)
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 10, y + 5)], RGBColor(r, g, b).filled())
                    });
            }
            series_legend(&mut chart)?;
        } else {
            draw_legend(&mut chart, present)?;
        }
    }
    Ok(())
}

/// The caption of a panel, naming the diverged points if any.
fn caption(var: Var, diverged: usize, coloring: Coloring) -> String {
    match (diverged, coloring) {
        (0, _) => var.label().to_owned(),
        (n, Coloring::Black) => format!("{} (red x: {n} diverged points)", var.label()),
        (n, _) => format!("{} (grey x: {n} diverged points)", var.label()),
    }
}

impl<S: PointSource> Figure for Diagram<'_, S> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&mut self, root: &DrawingArea<DB, Shift>, _: Format) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let sv = survey(&mut self.source)?;
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let vars: &[Var] = match self.vars {
            Vars::X => &[Var::X],
            Vars::Y => &[Var::Y],
            Vars::Both => &[Var::X, Var::Y],
        };
        let areas = if vars.len() == 2 {
            // The X panel takes 430 of 900 pixels in the paper-sized figure (its title's
            // height comes off the whole).
            let split = (self.size.1 as u64 * 430 / 900) as u32;
            let (top, bottom) = root.split_vertically(split);
            vec![top, bottom]
        } else {
            vec![root]
        };
        for (i, (area, &var)) in areas.iter().zip(vars).enumerate() {
            // The diverged points are named once, in the first panel.
            let caption = if i == 0 {
                caption(var, sv.diverged, self.coloring)
            } else {
                var.label().to_owned()
            };
            let legend = (i == 0 && self.coloring != Coloring::Black).then_some(&sv.classes);
            let spec = PanelSpec {
                caption: &caption,
                xlabel: &self.param,
                var,
                coloring: self.coloring,
                legend,
            };
            panel(area, &spec, self.xs, self.x_beyond, &sv, &mut self.source)?;
        }
        Ok(())
    }
}

impl Stack<'_> {
    /// The figure's height for its panels: 260 pixels each and 60 for the title.
    fn height(&self) -> u32 {
        60 + 260 * self.panels.len().max(1) as u32
    }
}

impl Figure for Stack<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, self.height())
    }

    fn draw<DB: DrawingBackend>(&mut self, root: &DrawingArea<DB, Shift>, _: Format) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (area, (label, xs, results)) in areas.iter().zip(&self.panels) {
            let mut source = Results(results);
            let sv = survey(&mut source)?;
            let caption = if sv.diverged > 0 {
                format!("{label} (red x: {} diverged)", sv.diverged)
            } else {
                label.clone()
            };
            let spec = PanelSpec {
                caption: &caption,
                xlabel: &self.param,
                var: Var::X,
                coloring: Coloring::Black,
                legend: None,
            };
            panel(area, &spec, xs, None, &sv, &mut source)?;
        }
        Ok(())
    }
}

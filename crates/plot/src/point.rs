//! One point's panels: the rotor orbit X-Y over the kept window (with the contact circle
//! R = 1), the phase plane X-X', the Poincare map (X-X' samples) and the power spectrum of X
//! in dB below its strongest bin, with its strongest peaks labelled in multiples of the
//! rotation frequency: the panels of the dashboard's inspector, drawn the same way (the same
//! planes, scales and floor), so that a downloaded figure is the one the reader looked at.

use plotters::coord::Shift;
use plotters::prelude::*;
use rotorsweep_kernel::{Poincare, Spectrum, Trajectory};

use crate::style::{chart_in, range_of, PANEL};
use crate::{DrawResult, Figure, Format};

/// The spectrum is drawn up to this multiple of the rotation frequency (its harmonics up to 3x
/// show; the paper reads peaks up to 1x).
pub const SPECTRUM_MAX_ORDER: f64 = 3.0;

/// The spectrum's floor, dB below its strongest bin (the inspector's).
pub const SPECTRUM_FLOOR_DB: f64 = -80.0;

/// The Poincare samples' colour (the inspector's).
const POINCARE: RGBColor = RGBColor(0xd7, 0x19, 0x1c);

/// At most this many trajectory rows are drawn as a line (more only repeat pixels).
const LINE_ROWS: usize = 25_000;

/// One panel of a point's figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Panel {
    /// The orbit Y against X, with the contact circle.
    Orbit,
    /// X' against X.
    PhasePlane,
    /// The Poincare samples, X' against X (the inspector's plane).
    Poincare,
    /// The power spectrum of X in dB (10 log10 of the power over the strongest bin's, floored
    /// at [`SPECTRUM_FLOOR_DB`]) against the frequency in multiples of the rotation's.
    Spectrum,
    /// The report's Poincare map (`rotorsweep reproduce`, figs. 4-11): Y against X.
    PoincareXY,
    /// The report's spectrum: log10 of the power, floored at 1e-8.
    SpectrumLog10,
}

impl Panel {
    /// All four of the service's figure (the inspector's panels), in its order.
    pub const ALL: [Panel; 4] = [
        Panel::Orbit,
        Panel::PhasePlane,
        Panel::Poincare,
        Panel::Spectrum,
    ];
}

/// A point's figure: its panels in one row (up to three) or two by two (four).
pub struct PointFigure<'a> {
    /// The title above the panels.
    pub title: String,
    /// The trajectory over the kept window.
    pub trajectory: &'a Trajectory,
    /// The Poincare samples.
    pub poincare: &'a Poincare,
    /// The spectrum of X over the kept window, up to `max_order`.
    pub spectrum: &'a Spectrum,
    /// The spectrum panel's frequency range, multiples of the rotation frequency.
    pub max_order: f64,
    /// Which panels, in order.
    pub panels: Vec<Panel>,
    /// Width and height, pixels.
    pub size: (u32, u32),
}

impl Figure for PointFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&mut self, root: &DrawingArea<DB, Shift>, _: Format) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let n = self.panels.len().max(1);
        let areas = if n == 4 {
            root.split_evenly((2, 2))
        } else {
            root.split_evenly((1, n))
        };
        for (area, panel) in areas.iter().zip(&self.panels) {
            match panel {
                Panel::Orbit => self.orbit(area)?,
                Panel::PhasePlane => self.phase_plane(area)?,
                Panel::Poincare => self.poincare_map(area)?,
                Panel::Spectrum => self.spectrum_panel(area)?,
                Panel::PoincareXY => self.poincare_xy(area)?,
                Panel::SpectrumLog10 => self.spectrum_log10(area)?,
            }
        }
        Ok(())
    }
}

/// `v` as drawn on the axis `lo..hi` (a [`range_of`] of the same values): itself, or the
/// nearer end for a value the axis leaves out (an infinity, or past the axis limit, which
/// plotters would map to a pixel coordinate beyond `i32`); None for a NaN.
fn on(v: f64, lo: f64, hi: f64) -> Option<f64> {
    (!v.is_nan()).then(|| v.clamp(lo, hi))
}

impl PointFigure<'_> {
    fn orbit<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let tr = self.trajectory;
        let (x0, x1) = range_of(tr.x.iter().chain([-1.0, 1.0].iter()));
        let (y0, y1) = range_of(tr.y.iter().chain([-1.0, 1.0].iter()));
        let mut chart = chart_in(
            area,
            "orbit (grey: contact circle R = 1)",
            x0..x1,
            y0..y1,
            ("X", "Y"),
            &PANEL,
        )?;
        chart.draw_series(LineSeries::new(
            (0..=200).map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / 200.0;
                (t.cos(), t.sin())
            }),
            RGBColor(170, 170, 170),
        ))?;
        let stride = (tr.x.len() / LINE_ROWS).max(1);
        chart.draw_series(LineSeries::new(
            tr.x.iter()
                .zip(&tr.y)
                .step_by(stride)
                .filter_map(|(&x, &y)| Some((on(x, x0, x1)?, on(y, y0, y1)?))),
            BLUE,
        ))?;
        Ok(())
    }

    fn phase_plane<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let tr = self.trajectory;
        let (x0, x1) = range_of(tr.x.iter());
        let (y0, y1) = range_of(tr.xdot.iter());
        let mut chart = chart_in(area, "phase plane", x0..x1, y0..y1, ("X", "X'"), &PANEL)?;
        let stride = (tr.x.len() / LINE_ROWS).max(1);
        chart.draw_series(LineSeries::new(
            tr.x.iter()
                .zip(&tr.xdot)
                .step_by(stride)
                .filter_map(|(&x, &v)| Some((on(x, x0, x1)?, on(v, y0, y1)?))),
            BLUE,
        ))?;
        Ok(())
    }

    fn poincare_map<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let pc = self.poincare;
        let (px0, px1) = range_of(pc.x.iter());
        let (py0, py1) = range_of(pc.xdot.iter());
        let mut chart = chart_in(
            area,
            &format!("Poincare map X-X' ({} samples)", pc.len()),
            px0..px1,
            py0..py1,
            ("X", "X'"),
            &PANEL,
        )?;
        chart.draw_series(
            pc.x.iter()
                .zip(&pc.xdot)
                .filter_map(|(&x, &y)| Some((on(x, px0, px1)?, on(y, py0, py1)?)))
                .map(|p| Circle::new(p, 3, POINCARE.filled())),
        )?;
        Ok(())
    }

    fn spectrum_panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let sp = self.spectrum;
        let db = |p: f64| (10.0 * p.max(1e-12).log10()).max(SPECTRUM_FLOOR_DB);
        let mut chart = chart_in(
            area,
            "power spectrum of X",
            0.0..self.max_order,
            SPECTRUM_FLOOR_DB..6.0,
            ("frequency / rotation frequency", "power (dB)"),
            &PANEL,
        )?;
        chart.draw_series(LineSeries::new(
            sp.order.iter().zip(&sp.power).map(|(&o, &p)| (o, db(p))),
            BLACK,
        ))?;
        for pk in sp.peaks.iter().take(4) {
            chart.draw_series(std::iter::once(Text::new(
                format!("{:.2}x", pk.order),
                (pk.order, db(pk.power) + 2.5),
                ("sans-serif", 14).into_font().color(&POINCARE),
            )))?;
        }
        Ok(())
    }

    /// The report's Poincare map: Y against X.
    fn poincare_xy<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let pc = self.poincare;
        let (px0, px1) = range_of(pc.x.iter());
        let (py0, py1) = range_of(pc.y.iter());
        let mut chart = chart_in(
            area,
            &format!("Poincare map ({} samples)", pc.len()),
            px0..px1,
            py0..py1,
            ("X", "Y"),
            &PANEL,
        )?;
        chart.draw_series(
            pc.x.iter()
                .zip(&pc.y)
                .filter_map(|(&x, &y)| Some((on(x, px0, px1)?, on(y, py0, py1)?)))
                .map(|p| Circle::new(p, 3, RED.filled())),
        )?;
        Ok(())
    }

    /// The report's spectrum: log10 of the power.
    fn spectrum_log10<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let sp = self.spectrum;
        let floor = 1e-8f64;
        let mut chart = chart_in(
            area,
            "power spectrum of X (log10)",
            0.0..self.max_order,
            floor.log10()..0.5,
            ("frequency / rotation frequency", "log10 power"),
            &PANEL,
        )?;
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
        Ok(())
    }
}

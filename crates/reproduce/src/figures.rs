//! The report's figures as the paper draws them, through `rotorsweep-plot`: bifurcation
//! diagrams in black at 1200 x 900, the studies' stacked X panels, and single-point figures of
//! three panels (orbit, Poincare map, spectrum) at 1500 x 540.

use std::path::Path;

use rotorsweep_kernel::PointResult;
use rotorsweep_plot::{render_file, Coloring, Diagram, Panel, PointFigure, Results, Stack, Vars};

use crate::error::ReproduceError;
use crate::run::{Single, Sweep};

fn plot_error(path: &Path) -> impl FnOnce(rotorsweep_plot::PlotError) -> ReproduceError + '_ {
    move |source| ReproduceError::Plot {
        path: path.to_path_buf(),
        source,
    }
}

/// A bifurcation diagram: the X and Y Poincare samples of every point against the swept
/// parameter, in two panels, black.
pub fn bifurcation(
    path: &Path,
    title: &str,
    xlabel: &str,
    sweep: &Sweep,
) -> Result<(), ReproduceError> {
    let mut figure = Diagram {
        title: title.to_owned(),
        param: xlabel.to_owned(),
        xs: &sweep.xs,
        x_beyond: None,
        vars: Vars::Both,
        coloring: Coloring::Black,
        size: (1200, 900),
        source: Results(&sweep.results),
    };
    render_file(&mut figure, path).map_err(plot_error(path))
}

/// Several diagrams' X samples stacked, one panel each (the studies' pictures).
pub fn stack(
    path: &Path,
    title: &str,
    xlabel: &str,
    panels: &[(String, &Sweep)],
) -> Result<(), ReproduceError> {
    let panels: Vec<(String, &[f64], &[PointResult])> = panels
        .iter()
        .map(|(label, s)| (label.clone(), s.xs.as_slice(), s.results.as_slice()))
        .collect();
    let mut figure = Stack {
        title: title.to_owned(),
        param: xlabel.to_owned(),
        panels,
    };
    render_file(&mut figure, path).map_err(plot_error(path))
}

/// A single-point figure: the orbit X-Y over the kept window (with the contact circle R = 1),
/// the Poincare map (X, Y samples), and the power spectrum of X up to 3x with its peaks.
pub fn single(path: &Path, title: &str, point: &Single) -> Result<(), ReproduceError> {
    let mut figure = PointFigure {
        title: title.to_owned(),
        trajectory: &point.trajectory,
        poincare: &point.result.poincare,
        spectrum: &point.spectrum,
        max_order: rotorsweep_plot::SPECTRUM_MAX_ORDER,
        // The report's own forms of the map and the spectrum (X-Y, log10), as it always drew.
        panels: vec![Panel::Orbit, Panel::PoincareXY, Panel::SpectrumLog10],
        size: (1500, 540),
    };
    render_file(&mut figure, path).map_err(plot_error(path))
}

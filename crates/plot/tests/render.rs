//! Figures rendered from real kernel results: PNGs decode to the asked size with data drawn in
//! regime colours, SVGs parse and name their axes, and an SVG of many samples stays a bounded
//! number of elements (runs of pixels, not one element per sample).

mod common;

use common::decode;
use rotorsweep_kernel::{compute_point, power_spectrum, trajectory, PointParams, PointResult};
use rotorsweep_plot::{
    render, Coloring, Diagram, Format, Panel, PointFigure, RegimeMap, Results, Vars,
    SPECTRUM_MAX_ORDER,
};

/// Points along s with cheap numerics: `keep` Poincare samples each.
fn sweep(n: usize, keep: usize) -> (Vec<f64>, Vec<PointResult>) {
    let xs: Vec<f64> = (0..n).map(|i| 0.5 + 3.0 * i as f64 / n as f64).collect();
    let results = xs
        .iter()
        .map(|&s| {
            let mut p = PointParams::paper(0.5, s);
            p.numerics.steps_per_period = 16;
            p.numerics.discard = 10;
            p.numerics.keep = keep;
            compute_point(&p)
        })
        .collect();
    (xs, results)
}

fn coloured(px: &[[u8; 3]]) -> usize {
    px.iter().filter(|[r, g, b]| !(r == g && g == b)).count()
}

fn texts(svg: &[u8]) -> Vec<String> {
    let text = std::str::from_utf8(svg).unwrap();
    let doc = roxmltree::Document::parse(text).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_owned())
        .collect()
}

#[test]
fn diagram_png_has_the_asked_size_and_regime_colours_and_black_has_none() {
    let (xs, results) = sweep(40, 20);
    let mut figure = Diagram {
        title: "test".into(),
        param: "s".into(),
        xs: &xs,
        x_beyond: None,
        vars: Vars::Both,
        coloring: Coloring::Regime,
        size: (700, 500),
        source: Results(&results),
    };
    let (w, h, px) = decode(&render(&mut figure, Format::Png).unwrap());
    assert_eq!((w, h), (700, 500));
    assert!(coloured(&px) > 500, "{}", coloured(&px));
    figure.coloring = Coloring::Black;
    let (_, _, px) = decode(&render(&mut figure, Format::Png).unwrap());
    // In black only the diverged points' crosses are coloured, and they are red.
    assert!(px
        .iter()
        .filter(|[r, g, b]| !(r == g && g == b))
        .all(|p| *p == [255, 0, 0]));
    assert!(px.iter().filter(|p| **p == [0, 0, 0]).count() > 500);
}

#[test]
fn svg_of_many_samples_is_runs_of_pixels_not_one_element_per_sample() {
    // 300 points x 700 samples = 210,000 samples per panel: pixels, merged into vertical runs.
    let (xs, results) = sweep(300, 700);
    let mut figure = Diagram {
        title: "many".into(),
        param: "α".into(),
        xs: &xs,
        x_beyond: None,
        vars: Vars::X,
        coloring: Coloring::Regime,
        size: (600, 400),
        source: Results(&results),
    };
    let svg = render(&mut figure, Format::Svg).unwrap();
    let t = texts(&svg);
    assert!(
        t.iter().any(|s| s == "α") && t.iter().any(|s| s == "X"),
        "{t:?}"
    );
    let rects = std::str::from_utf8(&svg).unwrap().matches("<rect").count();
    // At most one run per colour change in each of the plotting area's < 600 columns.
    eprintln!("{rects} rects for 210,000 samples");
    assert!(rects > 300 && rects < 60_000, "{rects} rects");
}

#[test]
fn regime_map_and_point_figure_render_with_their_axes() {
    let mut points = Vec::new();
    let (s_values, a_values) = ([0.5, 1.5, 2.5], [0.4, 0.8]);
    for &s in &s_values {
        for &alpha in &a_values {
            let mut p = PointParams::paper(alpha, s);
            p.numerics.steps_per_period = 16;
            p.numerics.discard = 10;
            p.numerics.keep = 20;
            p.lyapunov = Some(Default::default());
            points.push(compute_point(&p));
        }
    }
    let mut map = RegimeMap {
        title: "map".into(),
        x: ("s".into(), &s_values),
        y: ("α".into(), &a_values),
        size: (900, 400),
        source: Results(&points),
    };
    let (w, h, px) = decode(&render(&mut map, Format::Png).unwrap());
    assert_eq!((w, h), (900, 400));
    assert!(coloured(&px) > 10_000);
    let t = texts(&render(&mut map, Format::Svg).unwrap());
    for name in ["s", "α", "LLE"] {
        assert!(t.iter().any(|s| s == name), "{name} not in {t:?}");
    }

    let mut p = PointParams::paper(0.5, 1.3);
    p.numerics.discard = 5;
    p.numerics.keep = 10;
    let (tr, result) = trajectory(&p, 1);
    let spectrum = power_spectrum(&tr.x, p.numerics.steps_per_period, SPECTRUM_MAX_ORDER);
    let mut figure = PointFigure {
        title: "point".into(),
        trajectory: &tr,
        poincare: &result.poincare,
        spectrum: &spectrum,
        max_order: SPECTRUM_MAX_ORDER,
        panels: Panel::ALL.to_vec(),
        size: (800, 800),
    };
    let (w, h, px) = decode(&render(&mut figure, Format::Png).unwrap());
    assert_eq!((w, h), (800, 800));
    assert!(coloured(&px) > 1000);
    let t = texts(&render(&mut figure, Format::Svg).unwrap());
    // The inspector's planes and scale: X' against X for the Poincare map, dB for the power.
    for name in [
        "X",
        "Y",
        "X'",
        "power (dB)",
        "Poincare map X-X' (10 samples)",
    ] {
        assert!(t.iter().any(|s| s == name), "{name} not in {t:?}");
    }
}

/// Renders a point figure of constant-ish values `v` (every panel), on a thread; true if it
/// finished within `limit` (a hang is what this guards against, not a speed).
fn renders_within(v: Vec<f64>, limit: std::time::Duration) -> bool {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let n = v.len();
        let tr = rotorsweep_kernel::Trajectory {
            t: (0..n).map(|i| i as f64).collect(),
            x: v.clone(),
            xdot: v.clone(),
            y: v.clone(),
            ydot: v.clone(),
        };
        let poincare = rotorsweep_kernel::Poincare {
            x: v.clone(),
            xdot: v.clone(),
            y: v.clone(),
            ydot: v,
        };
        let spectrum = power_spectrum(&tr.x, 4, SPECTRUM_MAX_ORDER);
        let mut figure = PointFigure {
            title: "extreme".into(),
            trajectory: &tr,
            poincare: &poincare,
            spectrum: &spectrum,
            max_order: SPECTRUM_MAX_ORDER,
            panels: Panel::ALL.to_vec(),
            size: (640, 640),
        };
        let _ = tx.send(render(&mut figure, Format::Png).is_ok());
    });
    matches!(rx.recv_timeout(limit), Ok(true))
}

#[test]
fn values_at_the_edge_of_double_precision_render_and_do_not_spin() {
    // Each of these made plotters' tick search loop for ever before the axes were made safe
    // (crate::style::axis): a spread of one unit at 5e15, two neighbouring doubles, a range
    // wider than the largest double, and values near the smallest normal ones.
    let ulp = f64::EPSILON;
    for v in [
        vec![5e15, 5e15 + 1.0, 5e15 + 2.0, 5e15],
        vec![1.0, 1.0 + ulp, 1.0, 1.0 + 2.0 * ulp],
        vec![-1.7e308, 1.7e308, 0.0, 1.0],
        vec![1e-300, 2e-300, 3e-300, 1e-300],
        vec![123.456, 123.456 + 1e-13, 123.456, 123.456 + 3e-13],
    ] {
        assert!(
            renders_within(v.clone(), std::time::Duration::from_secs(120)),
            "{v:?} did not render"
        );
    }
}

#[test]
fn points_past_the_grid_are_drawn_where_x_beyond_puts_them() {
    // A refinement job's shape: the grid's xs, and points whose indices run past them.
    let (xs, results) = sweep(12, 20);
    let grid = &xs[..6];
    let between = |i: usize| grid[0] + (grid[5] - grid[0]) * (i as f64 - 5.5) / 7.0;
    let mut figure = Diagram {
        title: "refined".into(),
        param: "s".into(),
        xs: grid,
        x_beyond: None,
        vars: Vars::X,
        coloring: Coloring::Black,
        size: (600, 400),
        source: Results(&results),
    };
    let black = |px: &[[u8; 3]]| px.iter().filter(|p| **p == [0, 0, 0]).count();
    let (_, _, grid_only) = decode(&render(&mut figure, Format::Png).unwrap());
    figure.x_beyond = Some(&between);
    let (_, _, with_refined) = decode(&render(&mut figure, Format::Png).unwrap());
    // The six points past the grid add their samples (the axes and text are the same).
    assert!(
        black(&with_refined) > black(&grid_only) + 50,
        "{} vs {}",
        black(&with_refined),
        black(&grid_only)
    );
}

//! The palette in the figures: every regime class is drawn in its palette colour, periods past
//! eight with their plus marker, and a pixel several classes fall into shows the highest class
//! whatever the order the points come in.

mod common;

use common::decode;
use rotorsweep_kernel::RegimeKind;
use rotorsweep_plot::palette::{Marker, CLASS_COUNT, MAX_PERIOD};
use rotorsweep_plot::{render, Coloring, Diagram, Format, PlotError, PointSource, Sample, Vars};

/// Synthetic points: (kind, x samples) each, point i at parameter xs[i].
struct Points(Vec<(RegimeKind, Vec<f64>)>);

impl PointSource for Points {
    fn each(&mut self, f: &mut dyn FnMut(&Sample<'_>)) -> Result<(), PlotError> {
        for (i, (kind, x)) in self.0.iter().enumerate() {
            f(&Sample {
                index: i,
                kind: *kind,
                bounded: true,
                lle: None,
                x,
                y: x,
            });
        }
        Ok(())
    }
}

fn kind_of(code: usize) -> RegimeKind {
    match code {
        c if c < MAX_PERIOD => RegimeKind::Periodic(c + 1),
        c if c == MAX_PERIOD => RegimeKind::QuasiPeriodic,
        c if c == MAX_PERIOD + 1 => RegimeKind::Chaotic,
        _ => RegimeKind::Diverged,
    }
}

fn png(xs: &[f64], points: Points) -> (u32, Vec<[u8; 3]>) {
    let mut figure = Diagram {
        title: "palette".into(),
        param: "s".into(),
        xs,
        x_beyond: None,
        vars: Vars::X,
        coloring: Coloring::Regime,
        size: (1200, 700),
        source: points,
    };
    let (w, _, px) = decode(&render(&mut figure, Format::Png).unwrap());
    (w, px)
}

#[test]
fn every_class_is_drawn_in_its_palette_colour_dense_and_sparse() {
    for samples in [2_000, 20] {
        // Class c at parameters c + k/40 (40 points), samples spread over [0, 1].
        let mut xs = Vec::new();
        let mut points = Vec::new();
        for code in 0..CLASS_COUNT {
            for k in 0..40 {
                xs.push(code as f64 + k as f64 / 40.0);
                let ys = (0..samples / 40 + 1)
                    .map(|j| (j as f64 * 0.618 + k as f64 * 0.1).fract())
                    .collect();
                points.push((kind_of(code), ys));
            }
        }
        let (_, px) = png(&xs, Points(points));
        for class in rotorsweep_plot::palette::RegimeClass::all() {
            let n = px.iter().filter(|p| **p == class.rgb()).count();
            assert!(
                n > 20,
                "{samples} samples a class: {} has {n} pixels of {}",
                class.label(),
                class.css()
            );
        }
    }
}

#[test]
fn a_shared_pixel_shows_the_highest_class_whatever_the_order() {
    // Every class's points on the same parameters and values: each pixel is hit by all of
    // them. Forwards and backwards draw the same picture, in the last class's colour.
    let ys: Vec<f64> = (0..60).map(|j| j as f64 / 60.0).collect();
    let pairs: Vec<(f64, RegimeKind)> = (0..400)
        .map(|i| ((i / CLASS_COUNT) as f64 / 20.0, kind_of(i % CLASS_COUNT)))
        .collect();
    let draw = |pairs: &[(f64, RegimeKind)]| {
        let xs: Vec<f64> = pairs.iter().map(|p| p.0).collect();
        png(
            &xs,
            Points(pairs.iter().map(|p| (p.1, ys.clone())).collect()),
        )
    };
    let (_, a) = draw(&pairs);
    let mut reversed = pairs.clone();
    reversed.reverse();
    let (_, b) = draw(&reversed);
    // The legend lists the same classes; the plotted pixels are the same.
    assert!(a == b, "the picture depends on the order of the points");
    let top = rotorsweep_plot::palette::RegimeClass::all().last().unwrap();
    let lower = rotorsweep_plot::palette::RegimeClass::all().next().unwrap();
    let n_top = a.iter().filter(|p| **p == top.rgb()).count();
    assert!(n_top > 500, "{n_top}");
    // A lower class shows only in its legend swatch.
    let n_low = a.iter().filter(|p| **p == lower.rgb()).count();
    assert!(n_low < 400, "{n_low}");
}

#[test]
fn long_periods_are_pluses_in_the_colour_of_the_period_eight_below() {
    // One sample of period 9 in a blank figure: a plus of five pixels, not one.
    let xs = [0.0, 1.0];
    let mut ys: Vec<f64> = (0..30_000)
        .map(|j| j as f64 / 30_000.0 * 1e-3 + 5.0)
        .collect();
    ys.truncate(30_000);
    let points = Points(vec![
        (RegimeKind::Periodic(9), vec![0.5]),
        // Enough samples elsewhere to make the figure draw pixels, not discs.
        (RegimeKind::Chaotic, ys),
    ]);
    let (w, px) = png(&xs, points);
    let c9 = rotorsweep_plot::regime_class(RegimeKind::Periodic(9));
    assert_eq!(c9.marker(), Marker::Plus);
    assert_eq!(
        c9.rgb(),
        rotorsweep_plot::regime_class(RegimeKind::Periodic(1)).rgb()
    );
    let w = w as usize;
    let plus = (w..px.len() - w).any(|i| {
        px[i] == c9.rgb()
            && px[i - 1] == c9.rgb()
            && px[i + 1] == c9.rgb()
            && px[i - w] == c9.rgb()
            && px[i + w] == c9.rgb()
    });
    assert!(plus, "no plus of period 9's colour");
}

//! The attractor figures rendered from real kernel results: two identical branches still show
//! both colours (the first drawn under the second, larger), and a basin map paints each cell in
//! its attractor's colour.

mod common;

use common::decode;
use rotorsweep_kernel::{compute_point, PointParams, PointResult};
use rotorsweep_plot::{attractor_color, render, BasinMap, BranchDiagram, Format, BRANCH_COLORS};

fn count(px: &[[u8; 3]], c: plotters::style::RGBColor) -> usize {
    px.iter().filter(|p| **p == [c.0, c.1, c.2]).count()
}

fn points(n: usize) -> (Vec<f64>, Vec<PointResult>) {
    let xs: Vec<f64> = (0..n).map(|i| 0.5 + 2.0 * i as f64 / n as f64).collect();
    let results = xs
        .iter()
        .map(|&s| {
            let mut p = PointParams::paper(0.5, s);
            p.numerics.steps_per_period = 16;
            p.numerics.discard = 10;
            p.numerics.keep = 8;
            compute_point(&p)
        })
        .collect();
    (xs, results)
}

#[test]
fn identical_branches_still_show_both_colours() {
    let (xs, results) = points(30);
    let marked = [(xs[3], xs[5])];
    let mut figure = BranchDiagram {
        title: "up and down".into(),
        param: "s".into(),
        xs: &xs,
        branches: [("up", &results), ("down", &results)],
        marked: &marked,
        size: (800, 600),
    };
    let (w, h, px) = decode(&render(&mut figure, Format::Png).unwrap());
    assert_eq!((w, h), (800, 600));
    for c in BRANCH_COLORS {
        assert!(count(&px, c) > 100, "{c:?}: {}", count(&px, c));
    }
    let svg = render(&mut figure, Format::Svg).unwrap();
    assert!(std::str::from_utf8(&svg).unwrap().contains("down"));
}

#[test]
fn basin_map_cells_take_their_attractors_colours() {
    let axis = [-1.0, 0.0, 1.0];
    // Attractor 0 on the left column, 1 in the middle, 2 on the right; one cell not computed.
    let ids: Vec<Option<usize>> = (0..9).map(|i| (i != 4).then_some(i / 3)).collect();
    // More labels than colours: the legend stops at the palette and says how many more.
    let labels: Vec<String> = (0..14).map(|i| format!("attractor {i}")).collect();
    let mut figure = BasinMap {
        title: "basins".into(),
        x: ("X0".into(), &axis),
        y: ("Y0".into(), &axis),
        ids: &ids,
        labels: &labels,
        size: (600, 600),
    };
    let (_, _, px) = decode(&render(&mut figure, Format::Png).unwrap());
    let cells: Vec<usize> = (0..3).map(|id| count(&px, attractor_color(id))).collect();
    assert!(cells.iter().all(|&c| c > 5000), "{cells:?}");
    // The middle column lost one of its three cells to the one not computed (the left column
    // is whole: the legend sits in the upper right).
    assert!(3 * cells[1] < 2 * cells[0] + cells[0] / 10, "{cells:?}");
    let svg = String::from_utf8(render(&mut figure, Format::Svg).unwrap()).unwrap();
    assert!(svg.contains("6 more attractors"));
    assert!(svg.contains("attractor 7") && !svg.contains("attractor 8"));
}

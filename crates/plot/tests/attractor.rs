//! The attractor figures rendered from real kernel results: two identical branches still show
//! both colours (the first drawn under the second, larger), and a basin map paints each cell in
//! its attractor's colour.

mod common;

use common::decode;
use rotorsweep_kernel::{compute_point, PointParams, PointResult};
use rotorsweep_plot::palette::attractor_stripe;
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
fn basin_map_cells_take_their_attractors_colours_and_stripes() {
    let axis = [-1.0, 0.0, 1.0];
    // Attractor 0 on the left column, 1 in the middle, 9 (1's colour under diagonal stripes,
    // as on the page) on the right; one cell not computed.
    let ids: Vec<Option<usize>> = (0..9)
        .map(|i| (i != 4).then_some([0, 1, 9][i / 3]))
        .collect();
    // More labels than the legend lists: it stops at 16 and says how many more.
    let labels: Vec<String> = (0..20).map(|i| format!("attractor {i}")).collect();
    let mut figure = BasinMap {
        title: "basins".into(),
        x: ("X0".into(), &axis),
        y: ("Y0".into(), &axis),
        ids: &ids,
        labels: &labels,
        size: (600, 600),
    };
    let (w, _, px) = decode(&render(&mut figure, Format::Png).unwrap());
    let cells: Vec<usize> = (0..2).map(|id| count(&px, attractor_color(id))).collect();
    assert!(cells.iter().all(|&c| c > 5000), "{cells:?}");
    assert_eq!(attractor_color(9), attractor_color(1));
    // Attractor 1's colour covers the middle and the right column: its bounding box.
    let c1 = attractor_color(1);
    let at = |k: usize| ((k % w as usize) as i64, (k / w as usize) as i64);
    let mine: Vec<(i64, i64)> = (0..px.len())
        .filter(|&k| px[k] == [c1.0, c1.1, c1.2])
        .map(at)
        .collect();
    let (x0, x1) = (
        mine.iter().map(|p| p.0).min().unwrap(),
        mine.iter().map(|p| p.0).max().unwrap(),
    );
    let (y0, y1) = (
        mine.iter().map(|p| p.1).min().unwrap(),
        mine.iter().map(|p| p.1).max().unwrap(),
    );
    let mid = (x0 + x1) / 2;
    // The bottom third of the box (the legend sits in the upper right), 3 px inside each
    // cell's edges: the middle column is all colour, the right one white exactly where the
    // page's diagonal tile is (in image pixels).
    let (mut middle_white, mut stripes, mut wrong) = (0, 0, 0);
    for y in y1 - (y1 - y0) / 3 + 3..y1 - 3 {
        for x in (x0 + 3..mid - 3).chain(mid + 3..x1 - 3) {
            let p = px[(y * i64::from(w) + x) as usize];
            let white = p == [255, 255, 255];
            if x < mid {
                middle_white += usize::from(white);
            } else if attractor_stripe(1, x, y) {
                stripes += 1;
                wrong += usize::from(!white);
            } else {
                wrong += usize::from(p != [c1.0, c1.1, c1.2]);
            }
        }
    }
    assert_eq!(middle_white, 0);
    assert!(stripes > 2000, "{stripes}");
    assert_eq!(
        wrong, 0,
        "pixels of the striped cells off the page's pattern"
    );
    let svg = String::from_utf8(render(&mut figure, Format::Svg).unwrap()).unwrap();
    assert!(svg.contains("4 more attractors"));
    assert!(svg.contains("attractor 15") && !svg.contains("attractor 16"));
}

//! The regime palette: one table for the figures drawn here and for the dashboard, which the
//! server hands the same table as a generated ES module ([`js_module`], served as
//! `/assets/palette.js`), so that a downloaded figure has the colours of the page it came from.
//!
//! Classes: one per period 1 to 16 ([`MAX_PERIOD`]), then the kinds of
//! [`rotorsweep_record::names::REGIME_NAMES`] past "periodic" (quasi-periodic, chaotic,
//! diverged), in that order: a class's position is its code and its draw rank (where several
//! classes fall into one pixel, the highest rank is drawn, on the page and in a figure alike,
//! so that a dense column's colour does not depend on the order its points finished).
//!
//! Colours: eleven, for periods 1 to 8 and the three other kinds. Periods 9 to 16 take the
//! colour of the period eight below and a plus-shaped marker instead of a dot: told apart by
//! shape, not by one more hue. The eleven were chosen by a search for the largest smallest
//! CIEDE2000 difference of every pair, and of each against the white background, under normal
//! vision and under the three dichromacies simulated with the matrices of Machado, Oliveira and
//! Fernandes (2009) at severity 1 ([`vision`]); the unit tests hold every pair at least
//! [`MIN_PAIR_DIFFERENCE`] apart in all four and every colour [`MIN_BACKGROUND_DIFFERENCE`]
//! from white.

use rotorsweep_kernel::RegimeKind;
use rotorsweep_record::names::REGIME_NAMES;

/// The longest period the kernel detects: the period classes are 1 to this.
pub const MAX_PERIOD: usize = rotorsweep_kernel::regime::MAX_PERIOD;

/// The number of regime classes: every period, then quasi-periodic, chaotic, diverged.
pub const CLASS_COUNT: usize = MAX_PERIOD + 3;

/// The periods with a colour of their own; longer ones reuse one and add a marker.
pub const COLOURED_PERIODS: usize = 8;

/// The smallest CIEDE2000 difference between any two of the [`COLOURS`] under normal vision
/// and each simulated dichromacy (checked by the tests).
pub const MIN_PAIR_DIFFERENCE: f64 = 12.0;

/// The smallest CIEDE2000 difference of any of the [`COLOURS`] from the white background,
/// under the same four visions.
pub const MIN_BACKGROUND_DIFFERENCE: f64 = 25.0;

/// The eleven colours (sRGB): periods 1 to 8, quasi-periodic, chaotic, diverged.
pub const COLOURS: [[u8; 3]; COLOURED_PERIODS + 3] = [
    [0x32, 0x63, 0x97],
    [0x2f, 0xca, 0x00],
    [0x8d, 0x40, 0xfb],
    [0xae, 0x75, 0xa1],
    [0x62, 0x8e, 0x7b],
    [0x34, 0x06, 0x91],
    [0x8c, 0x17, 0x1b],
    [0x65, 0x2b, 0x4d],
    [0x1b, 0xa3, 0xfd],
    [0xda, 0x47, 0x40],
    [0x6e, 0x5e, 0x5a],
];

/// A continuation "both" job's two branches (up, then down), drawn in a colour each instead
/// of by regime: on the page and in its diagram.png/svg alike.
pub const BRANCH_COLOURS: [[u8; 3]; 2] = [[0x1f, 0x5f, 0xbf], [0xe0, 0x82, 0x14]];

/// The page's keys and legend words of the two branches.
pub const BRANCH_KEYS: [(&str, &str); 2] = [
    ("up", "up branch (ascending, dots left)"),
    ("down", "down branch (descending, dots right)"),
];

/// The attractors' colours (a basin map, a basins job's shares): attractor `id` has colour
/// `id % 8` and fill pattern `id / 8 % ATTRACTOR_PATTERNS.len()` ([`attractor_style`]), so
/// that 40 ids look different before one repeats. Chosen by a search like the regime
/// palette's: every pair at least [`MIN_ATTRACTOR_DIFFERENCE`] apart (CIEDE2000) under normal
/// vision and the three simulated dichromacies, each at least [`MIN_BACKGROUND_DIFFERENCE`]
/// from white and [`MIN_ATTRACTOR_REGIME_DIFFERENCE`] from every regime colour (an attractor
/// is not mistaken for a regime on the map beside it); the unit tests hold them to it.
pub const ATTRACTOR_COLOURS: [[u8; 3]; 8] = [
    [0x3d, 0x82, 0x81],
    [0x00, 0x00, 0xfe],
    [0x91, 0x69, 0xff],
    [0xb0, 0x00, 0x00],
    [0x50, 0x3f, 0x79],
    [0x7e, 0x39, 0x44],
    [0x81, 0x93, 0x6c],
    [0x86, 0xd2, 0x67],
];

/// The smallest difference of two [`ATTRACTOR_COLOURS`] under any of the four visions.
pub const MIN_ATTRACTOR_DIFFERENCE: f64 = 16.0;

/// The smallest difference of an attractor colour from a regime colour, any vision.
pub const MIN_ATTRACTOR_REGIME_DIFFERENCE: f64 = 6.0;

/// The fill patterns of attractors past the eighth (white lines over the colour): none, then
/// diagonal, anti-diagonal, horizontal and vertical stripes.
pub const ATTRACTOR_PATTERNS: [&str; 5] = [
    "solid",
    "diagonal",
    "antidiagonal",
    "horizontal",
    "vertical",
];

/// The side of a pattern's square tile, pixels: a stripe is [`STRIPE_WIDTH`] of every
/// `STRIPE_TILE` pixels across it.
pub const STRIPE_TILE: i64 = 8;

/// A stripe's width, pixels.
pub const STRIPE_WIDTH: i64 = 2;

/// Whether pattern `pattern` (an index into [`ATTRACTOR_PATTERNS`]) paints pixel (x, y) white:
/// the page's rule (`STRIPE` in crates/server/assets/analysis.js), so that a figure's stripes
/// are the page's.
pub fn attractor_stripe(pattern: usize, x: i64, y: i64) -> bool {
    let across = match ATTRACTOR_PATTERNS.get(pattern).copied() {
        Some("diagonal") => x + y,
        Some("antidiagonal") => x - y,
        Some("horizontal") => y,
        Some("vertical") => x,
        _ => return false,
    };
    across.rem_euclid(STRIPE_TILE) < STRIPE_WIDTH
}

/// Attractor `id`'s colour and pattern (an index into [`ATTRACTOR_PATTERNS`]).
pub fn attractor_style(id: usize) -> ([u8; 3], usize) {
    let n = ATTRACTOR_COLOURS.len();
    (ATTRACTOR_COLOURS[id % n], id / n % ATTRACTOR_PATTERNS.len())
}

/// How a class's samples are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// One pixel (a small disc where samples are sparse).
    Dot,
    /// A plus of five pixels (a larger plus where sparse): periods 9 to 16.
    Plus,
}

impl Marker {
    /// The word the page's module uses.
    pub fn name(self) -> &'static str {
        match self {
            Marker::Dot => "dot",
            Marker::Plus => "plus",
        }
    }
}

/// A regime class: its position in the table (0..[`CLASS_COUNT`]), which is also its draw
/// rank.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RegimeClass(u8);

/// The class of a regime. A period past [`MAX_PERIOD`] (the kernel reports none) is put in
/// the last period class.
pub fn regime_class(kind: RegimeKind) -> RegimeClass {
    let code = match kind {
        RegimeKind::Periodic(p) => p.clamp(1, MAX_PERIOD) - 1,
        RegimeKind::QuasiPeriodic => MAX_PERIOD,
        RegimeKind::Chaotic => MAX_PERIOD + 1,
        RegimeKind::Diverged => MAX_PERIOD + 2,
    };
    RegimeClass(code as u8)
}

impl RegimeClass {
    /// Every class, in table (and legend) order.
    pub fn all() -> impl Iterator<Item = RegimeClass> {
        (0..CLASS_COUNT as u8).map(RegimeClass)
    }

    /// The class's position in the table: its code and draw rank.
    pub fn code(self) -> usize {
        usize::from(self.0)
    }

    /// The period of a period class.
    pub fn period(self) -> Option<usize> {
        (self.code() < MAX_PERIOD).then(|| self.code() + 1)
    }

    /// The page's key: "p1".."p16", "quasi", "chaotic", "diverged".
    pub fn key(self) -> String {
        match self.period() {
            Some(p) => format!("p{p}"),
            None => ["quasi", "chaotic", "diverged"][self.code() - MAX_PERIOD].to_owned(),
        }
    }

    /// The legend's words: "period-N", or the kind's word of the record crate.
    pub fn label(self) -> String {
        match self.period() {
            Some(p) => format!("period-{p}"),
            None => REGIME_NAMES[self.code() - MAX_PERIOD + 1].to_owned(),
        }
    }

    /// The class's colour.
    pub fn rgb(self) -> [u8; 3] {
        match self.period() {
            Some(p) => COLOURS[(p - 1) % COLOURED_PERIODS],
            None => COLOURS[COLOURED_PERIODS + self.code() - MAX_PERIOD],
        }
    }

    /// How its samples are drawn.
    pub fn marker(self) -> Marker {
        match self.period() {
            Some(p) if p > COLOURED_PERIODS => Marker::Plus,
            _ => Marker::Dot,
        }
    }

    /// The colour as CSS writes it, `#rrggbb`.
    pub fn css(self) -> String {
        let [r, g, b] = self.rgb();
        format!("#{r:02x}{g:02x}{b:02x}")
    }
}

/// The ES module the dashboard imports as `/assets/palette.js`: every class's key, label,
/// colour, marker and rank, from this table (the page holds no colour of its own).
pub fn js_module() -> String {
    let mut out = String::from(
        "// Generated by the server from rotorsweep_plot::palette (crates/plot/src/palette.rs):\n\
         // the figures' palette, so that the page and a downloaded figure agree.\n\
         export const CLASSES = [\n",
    );
    for c in RegimeClass::all() {
        out.push_str(&format!(
            "  {{ key: '{}', label: '{}', colour: '{}', marker: '{}', rank: {} }},\n",
            c.key(),
            c.label(),
            c.css(),
            c.marker().name(),
            c.code()
        ));
    }
    out.push_str("];\n");
    out.push_str("export const BRANCHES = [\n");
    for ((key, label), [r, g, b]) in BRANCH_KEYS.iter().zip(BRANCH_COLOURS) {
        out.push_str(&format!(
            "  {{ key: '{key}', label: '{label}', colour: '#{r:02x}{g:02x}{b:02x}' }},\n"
        ));
    }
    out.push_str("];\nexport const ATTRACTOR_COLOURS = [");
    for [r, g, b] in ATTRACTOR_COLOURS {
        out.push_str(&format!("'#{r:02x}{g:02x}{b:02x}', "));
    }
    out.push_str("];\nexport const ATTRACTOR_PATTERNS = [");
    for p in ATTRACTOR_PATTERNS {
        out.push_str(&format!("'{p}', "));
    }
    out.push_str("];\n");
    out
}

/// Colour-vision simulation and colour difference: what the palette's tests measure with.
pub mod vision {
    /// A vision the palette is checked under.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Vision {
        /// Normal trichromatic vision.
        Normal,
        /// No long-wavelength cones.
        Protanopia,
        /// No medium-wavelength cones.
        Deuteranopia,
        /// No short-wavelength cones.
        Tritanopia,
    }

    /// The four visions.
    pub const VISIONS: [Vision; 4] = [
        Vision::Normal,
        Vision::Protanopia,
        Vision::Deuteranopia,
        Vision::Tritanopia,
    ];

    impl Vision {
        /// Machado, Oliveira and Fernandes (2009), severity 1.0: a matrix on linear RGB.
        fn matrix(self) -> Option<[[f64; 3]; 3]> {
            match self {
                Vision::Normal => None,
                Vision::Protanopia => Some([
                    [0.152286, 1.052583, -0.204868],
                    [0.114503, 0.786281, 0.099216],
                    [-0.003882, -0.048116, 1.051998],
                ]),
                Vision::Deuteranopia => Some([
                    [0.367322, 0.860646, -0.227968],
                    [0.280085, 0.672501, 0.047413],
                    [-0.011820, 0.042940, 0.968881],
                ]),
                Vision::Tritanopia => Some([
                    [1.255528, -0.076749, -0.178779],
                    [-0.078411, 0.930809, 0.147602],
                    [0.004733, 0.691367, 0.303900],
                ]),
            }
        }
    }

    fn linear(c: u8) -> f64 {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }

    /// CIELAB (D65) of an sRGB colour as seen under `vision`.
    pub fn lab(rgb: [u8; 3], vision: Vision) -> [f64; 3] {
        let mut l = rgb.map(linear);
        if let Some(m) = vision.matrix() {
            let v = l;
            for (i, row) in m.iter().enumerate() {
                l[i] = (row[0] * v[0] + row[1] * v[1] + row[2] * v[2]).clamp(0.0, 1.0);
            }
        }
        let x = 0.4124564 * l[0] + 0.3575761 * l[1] + 0.1804375 * l[2];
        let y = 0.2126729 * l[0] + 0.7151522 * l[1] + 0.0721750 * l[2];
        let z = 0.0193339 * l[0] + 0.1191920 * l[1] + 0.9503041 * l[2];
        let f = |t: f64| {
            if t > 216.0 / 24389.0 {
                t.cbrt()
            } else {
                (24389.0 / 27.0 * t + 16.0) / 116.0
            }
        };
        let (fx, fy, fz) = (f(x / 0.95047), f(y), f(z / 1.08883));
        [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
    }

    /// The CIEDE2000 colour difference of two CIELAB colours (Sharma, Wu and Dalal 2005).
    pub fn ciede2000(a: [f64; 3], b: [f64; 3]) -> f64 {
        let ([l1, a1, b1], [l2, a2, b2]) = (a, b);
        let c7 = |c: f64| c.powi(7) / (c.powi(7) + 25f64.powi(7));
        let cbar = (a1.hypot(b1) + a2.hypot(b2)) / 2.0;
        let g = 0.5 * (1.0 - c7(cbar).sqrt());
        let (a1p, a2p) = ((1.0 + g) * a1, (1.0 + g) * a2);
        let (c1p, c2p) = (a1p.hypot(b1), a2p.hypot(b2));
        let hue = |b: f64, a: f64| {
            if b == 0.0 && a == 0.0 {
                0.0
            } else {
                b.atan2(a).to_degrees().rem_euclid(360.0)
            }
        };
        let (h1, h2) = (hue(b1, a1p), hue(b2, a2p));
        let dl = l2 - l1;
        let dc = c2p - c1p;
        let dh = if c1p * c2p == 0.0 {
            0.0
        } else if (h2 - h1).abs() <= 180.0 {
            h2 - h1
        } else if h2 - h1 > 180.0 {
            h2 - h1 - 360.0
        } else {
            h2 - h1 + 360.0
        };
        let dhh = 2.0 * (c1p * c2p).sqrt() * (dh.to_radians() / 2.0).sin();
        let lbar = (l1 + l2) / 2.0;
        let cbarp = (c1p + c2p) / 2.0;
        let hbar = if c1p * c2p == 0.0 {
            h1 + h2
        } else if (h1 - h2).abs() <= 180.0 {
            (h1 + h2) / 2.0
        } else if h1 + h2 < 360.0 {
            (h1 + h2 + 360.0) / 2.0
        } else {
            (h1 + h2 - 360.0) / 2.0
        };
        let cos = |deg: f64| deg.to_radians().cos();
        let t =
            1.0 - 0.17 * cos(hbar - 30.0) + 0.24 * cos(2.0 * hbar) + 0.32 * cos(3.0 * hbar + 6.0)
                - 0.20 * cos(4.0 * hbar - 63.0);
        let dtheta = 30.0 * (-((hbar - 275.0) / 25.0).powi(2)).exp();
        let rc = 2.0 * c7(cbarp).sqrt();
        let sl = 1.0 + 0.015 * (lbar - 50.0).powi(2) / (20.0 + (lbar - 50.0).powi(2)).sqrt();
        let sc = 1.0 + 0.045 * cbarp;
        let sh = 1.0 + 0.015 * cbarp * t;
        let rt = -(2.0 * dtheta).to_radians().sin() * rc;
        ((dl / sl).powi(2) + (dc / sc).powi(2) + (dhh / sh).powi(2) + rt * (dc / sc) * (dhh / sh))
            .sqrt()
    }

    /// The difference of two sRGB colours as seen under `vision`.
    pub fn difference(a: [u8; 3], b: [u8; 3], vision: Vision) -> f64 {
        ciede2000(lab(a, vision), lab(b, vision))
    }
}

#[cfg(test)]
mod tests {
    use super::vision::{ciede2000, difference, lab, Vision, VISIONS};
    use super::*;

    #[test]
    fn ciede2000_agrees_with_the_published_test_pairs() {
        // Sharma, Wu and Dalal (2005), table 1: pairs 1, 7, 17, 25 and 34.
        let pairs = [
            ([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485], 2.0425),
            ([50.0, 0.0, 0.0], [50.0, -1.0, 2.0], 2.3669),
            ([50.0, 2.5, 0.0], [73.0, 25.0, -18.0], 27.1492),
            (
                [60.2574, -34.0099, 36.2677],
                [60.4626, -34.1751, 39.4387],
                1.2644,
            ),
            (
                [2.0776, 0.0795, -1.1350],
                [0.9033, -0.0636, -0.5514],
                0.9082,
            ),
        ];
        for (a, b, want) in pairs {
            let got = ciede2000(a, b);
            assert!((got - want).abs() < 1e-4, "{a:?} {b:?}: {got} != {want}");
            assert!((ciede2000(b, a) - want).abs() < 1e-4);
        }
    }

    #[test]
    fn the_simulations_keep_white_and_black_and_map_the_confused_colours_together() {
        for v in VISIONS {
            let w = lab([255, 255, 255], v);
            assert!(
                (w[0] - 100.0).abs() < 0.1 && w[1].abs() < 1.0 && w[2].abs() < 1.0,
                "{v:?} {w:?}"
            );
            assert!(lab([0, 0, 0], v)[0].abs() < 1e-9);
        }
        // A red and a green of a deuteranope's confusion line look alike to one and not to
        // the others: the matrices are the right ones and applied the right way round.
        let (red, green) = ([0xd0, 0x60, 0x20], [0x8a, 0x80, 0x00]);
        assert!(difference(red, green, Vision::Normal) > 15.0);
        assert!(difference(red, green, Vision::Deuteranopia) < 8.0);
    }

    #[test]
    fn every_pair_of_colours_is_told_apart_under_every_simulated_vision() {
        let mut worst = (f64::INFINITY, String::new());
        for v in VISIONS {
            for (i, a) in COLOURS.iter().enumerate() {
                let bg = difference(*a, [255, 255, 255], v);
                assert!(
                    bg >= MIN_BACKGROUND_DIFFERENCE,
                    "{v:?}: colour {i} is {bg:.2} from white"
                );
                for (j, b) in COLOURS.iter().enumerate().take(i) {
                    let d = difference(*a, *b, v);
                    if d < worst.0 {
                        worst = (d, format!("{v:?}: colours {j} and {i}"));
                    }
                }
            }
        }
        println!("smallest pair difference: {:.2} ({})", worst.0, worst.1);
        assert!(
            worst.0 >= MIN_PAIR_DIFFERENCE,
            "{:.2} at {}",
            worst.0,
            worst.1
        );
    }

    #[test]
    fn attractor_colours_are_told_apart_from_each_other_white_and_the_regimes() {
        let mut worst = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for v in VISIONS {
            for (i, a) in ATTRACTOR_COLOURS.iter().enumerate() {
                worst.1 = worst.1.min(difference(*a, [255, 255, 255], v));
                for b in ATTRACTOR_COLOURS.iter().take(i) {
                    worst.0 = worst.0.min(difference(*a, *b, v));
                }
                for r in COLOURS.iter().chain(&BRANCH_COLOURS) {
                    worst.2 = worst.2.min(difference(*a, *r, v));
                }
            }
        }
        println!(
            "attractors: pairs {:.2}, white {:.2}, regimes {:.2}",
            worst.0, worst.1, worst.2
        );
        assert!(worst.0 >= MIN_ATTRACTOR_DIFFERENCE, "pairs {:.2}", worst.0);
        assert!(worst.1 >= MIN_BACKGROUND_DIFFERENCE, "white {:.2}", worst.1);
        assert!(
            worst.2 >= MIN_ATTRACTOR_REGIME_DIFFERENCE,
            "regimes {:.2}",
            worst.2
        );
        // 40 ids before a look repeats, and the page's module lists the same table.
        let looks: std::collections::HashSet<_> = (0..40).map(attractor_style).collect();
        assert_eq!(looks.len(), 40);
        assert_eq!(attractor_style(40), attractor_style(0));
        let js = js_module();
        for [r, g, b] in ATTRACTOR_COLOURS.iter().chain(&BRANCH_COLOURS) {
            assert!(js.contains(&format!("'#{r:02x}{g:02x}{b:02x}'")));
        }
    }

    #[test]
    fn every_stripe_pattern_paints_a_quarter_of_its_tile_and_each_a_different_quarter() {
        let tile = |p: usize| -> Vec<bool> {
            (0..STRIPE_TILE * STRIPE_TILE)
                .map(|k| attractor_stripe(p, k % STRIPE_TILE, k / STRIPE_TILE))
                .collect()
        };
        assert!(tile(0).iter().all(|&w| !w), "solid paints nothing white");
        let tiles: Vec<Vec<bool>> = (1..ATTRACTOR_PATTERNS.len()).map(tile).collect();
        for t in &tiles {
            assert_eq!(t.iter().filter(|&&w| w).count(), 16);
        }
        let distinct: std::collections::HashSet<_> = tiles.iter().collect();
        assert_eq!(distinct.len(), tiles.len());
        // The page's tiles (analysis.js): the diagonal's pixel (0, 0) and (1, 0) are white,
        // (2, 0) not; it repeats every tile, negative coordinates included.
        assert!(
            attractor_stripe(1, 0, 0) && attractor_stripe(1, 1, 0) && !attractor_stripe(1, 2, 0)
        );
        assert!(attractor_stripe(2, 1, 0) && !attractor_stripe(2, 0, 1));
        assert!(attractor_stripe(3, 5, 9) && !attractor_stripe(3, 9, 5));
        assert_eq!(attractor_stripe(4, -8, 3), attractor_stripe(4, 0, 3));
        assert!(!attractor_stripe(ATTRACTOR_PATTERNS.len(), 0, 0));
    }

    #[test]
    fn classes_follow_the_record_words_and_long_periods_differ_by_marker() {
        let all: Vec<RegimeClass> = RegimeClass::all().collect();
        assert_eq!(all.len(), CLASS_COUNT);
        assert_eq!(regime_class(RegimeKind::Periodic(1)).key(), "p1");
        assert_eq!(regime_class(RegimeKind::Periodic(16)).label(), "period-16");
        assert_eq!(
            regime_class(RegimeKind::QuasiPeriodic).label(),
            "quasi-periodic"
        );
        assert_eq!(regime_class(RegimeKind::Chaotic).key(), "chaotic");
        assert_eq!(regime_class(RegimeKind::Diverged).label(), "diverged");
        // Two classes of one colour never share a marker.
        for a in &all {
            for b in all.iter().filter(|b| *b < a) {
                assert!(
                    a.rgb() != b.rgb() || a.marker() != b.marker(),
                    "{a:?} {b:?}"
                );
            }
        }
        assert_eq!(regime_class(RegimeKind::Periodic(9)).marker(), Marker::Plus);
        assert_eq!(regime_class(RegimeKind::Periodic(8)).marker(), Marker::Dot);
        let js = js_module();
        for c in &all {
            assert!(js.contains(&format!(
                "key: '{}', label: '{}', colour: '{}'",
                c.key(),
                c.label(),
                c.css()
            )));
        }
    }
}

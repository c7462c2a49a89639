//! What the paper states, as data: its figures with their captions, the regimes it reads along
//! each bifurcation diagram, and the regimes and largest Lyapunov exponents it gives at its
//! single-point figures (sections 4.1-4.3).
//!
//! Every entry carries the paper's own words, so that a reader of the report can check how a
//! sentence of the paper was turned into an interval. Where the paper implies an interval
//! without giving its ends, the entry says so (`implied`), and the report marks it.

use rotorsweep_kernel::RegimeKind;

/// A regime as the paper names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stated {
    /// "periodic p motion" (period-p).
    Periodic(usize),
    /// "quasi-periodic motion".
    QuasiPeriodic,
    /// "chaotic motion", "chaos".
    Chaotic,
}

impl Stated {
    /// The label in the kernel's vocabulary ("period-2", "quasi-periodic", "chaotic").
    pub fn label(&self) -> String {
        self.as_kind().label()
    }

    /// The kernel regime this statement names.
    pub fn as_kind(&self) -> RegimeKind {
        match self {
            Stated::Periodic(p) => RegimeKind::Periodic(*p),
            Stated::QuasiPeriodic => RegimeKind::QuasiPeriodic,
            Stated::Chaotic => RegimeKind::Chaotic,
        }
    }

    /// Whether one of our points, classified `kind`, agrees with the statement.
    pub fn agrees(&self, kind: RegimeKind) -> bool {
        self.as_kind() == kind
    }
}

/// Whether a figure is a bifurcation diagram (a sweep) or a single point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureKind {
    /// A bifurcation diagram: Poincare samples against a swept parameter.
    Sweep,
    /// Phase trajectory, Poincare map and power spectrum at one point.
    Single,
}

/// One of the paper's figures.
#[derive(Clone, Copy, Debug)]
pub struct Figure {
    /// The preset name (docs/model.md section 6): "fig1", "fig12a", "fig27c", ...
    pub preset: &'static str,
    /// Sweep or single point.
    pub kind: FigureKind,
    /// The paper's caption (abridged where it repeats).
    pub caption: &'static str,
}

/// Every figure of the paper, in the paper's order. Fig. 12 and fig. 27 have one preset per
/// panel.
pub const FIGURES: &[Figure] = &[
    sweep(
        "fig1",
        "Bifurcation diagrams of X and Y versus s for TS = 2pi/500 and alpha = 0.5",
    ),
    sweep(
        "fig2",
        "Bifurcation diagrams of X and Y versus s for TS = 2pi/300 and alpha = 0.5",
    ),
    sweep(
        "fig3",
        "Bifurcation diagrams of X and Y versus s for TS = 2pi/500 and alpha = 1.0",
    ),
    single(
        "fig4",
        "Phase trajectory, Poincare map and power spectrum for s = 0.5",
    ),
    single(
        "fig5",
        "Phase trajectory, Poincare map and power spectrum for s = 1.3",
    ),
    single(
        "fig6",
        "Phase trajectory, Poincare map and power spectrum for s = 1.68",
    ),
    single(
        "fig7",
        "Phase trajectory, Poincare map and power spectrum for s = 2.1",
    ),
    single(
        "fig8",
        "Phase trajectory, Poincare map and power spectrum for s = 2.45",
    ),
    single(
        "fig9",
        "Phase trajectory, Poincare map and power spectrum for s = 2.53",
    ),
    single(
        "fig10",
        "Phase trajectory, Poincare map and power spectrum for s = 2.7",
    ),
    single(
        "fig11",
        "Phase trajectory, Poincare map and power spectrum for s = 3.05",
    ),
    sweep("fig12a", "Bifurcation diagram versus alpha: (a) s = 2.4"),
    sweep("fig12b", "Bifurcation diagram versus alpha: (b) s = 3.2"),
    sweep("fig12c", "Bifurcation diagram versus alpha: (c) s = 4.1"),
    single(
        "fig13",
        "Phase trajectory, Poincare map and power spectrum for alpha = 0.45 (s = 2.4)",
    ),
    single(
        "fig14",
        "Phase trajectory, Poincare map and power spectrum for alpha = 0.6 (s = 2.4)",
    ),
    single(
        "fig15",
        "Phase trajectory, Poincare map and power spectrum for alpha = 0.76 (s = 2.4)",
    ),
    single(
        "fig16",
        "Phase trajectory, Poincare map and power spectrum for alpha = 1.15 (s = 2.4)",
    ),
    single(
        "fig17",
        "Phase trajectory, Poincare map and power spectrum for alpha = 0.45 (s = 3.2)",
    ),
    single(
        "fig18",
        "Phase trajectory, Poincare map and power spectrum for alpha = 0.8 (s = 3.2)",
    ),
    single(
        "fig19",
        "Phase trajectory, Poincare map and power spectrum for alpha = 1.35 (s = 3.2)",
    ),
    single(
        "fig20",
        "Phase trajectory, Poincare map and power spectrum for alpha = 0.6 (s = 4.1)",
    ),
    single(
        "fig21",
        "Phase trajectory, Poincare map and power spectrum for alpha = 1.3 (s = 4.1)",
    ),
    sweep(
        "fig22",
        "Bifurcation diagrams of X and Y versus zeta for s = 2.3, alpha = 0.5, beta = 0.3",
    ),
    single(
        "fig23",
        "Phase trajectory, Poincare map and power spectrum for zeta = 0.04, s = 2.3",
    ),
    single(
        "fig24",
        "Phase trajectory, Poincare map and power spectrum for zeta = 0.09, s = 2.3",
    ),
    single(
        "fig25",
        "Phase trajectory, Poincare map and power spectrum for zeta = 0.04, s = 2.8",
    ),
    sweep(
        "fig26",
        "Bifurcation diagrams of X and Y versus s for zeta = 0.06, alpha = 0.5, beta = 0.3",
    ),
    sweep("fig27a", "Bifurcation diagrams versus beta (panel a)"),
    sweep("fig27b", "Bifurcation diagrams versus beta (panel b)"),
    sweep("fig27c", "Bifurcation diagrams versus beta (panel c)"),
    sweep("fig27d", "Bifurcation diagrams versus beta (panel d)"),
    single(
        "fig28",
        "Phase trajectory, Poincare map and power spectrum for s = 3.2, alpha = 0.5, beta = 0.8",
    ),
    single(
        "fig29",
        "Phase trajectory, Poincare map and power spectrum for s = 3.2, alpha = 0.8, beta = 0.4",
    ),
];

const fn sweep(preset: &'static str, caption: &'static str) -> Figure {
    Figure {
        preset,
        kind: FigureKind::Sweep,
        caption,
    }
}

const fn single(preset: &'static str, caption: &'static str) -> Figure {
    Figure {
        preset,
        kind: FigureKind::Single,
        caption,
    }
}

/// The figure of that preset name.
pub fn figure(preset: &str) -> Option<&'static Figure> {
    FIGURES.iter().find(|f| f.preset == preset)
}

/// The file name of a figure, after the paper's numbering: "fig1" -> "fig01.png",
/// "fig12a" -> "fig12a.png".
pub fn file_name(preset: &str) -> String {
    let rest = preset.trim_start_matches("fig");
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    let suffix = &rest[digits.len()..];
    match digits.parse::<u32>() {
        Ok(n) => format!("fig{n:02}{suffix}.png"),
        Err(_) => format!("{preset}.png"),
    }
}

/// A regime the paper reads along a bifurcation diagram, on an interval of the swept parameter
/// (`lo == hi` for a statement at one value).
#[derive(Clone, Copy, Debug)]
pub struct Statement {
    /// The figure (preset name, or "fig27" for every panel of fig. 27 that `when` selects).
    pub figure: &'static str,
    /// The paper's section.
    pub section: &'static str,
    /// Lower end of the interval of the swept parameter.
    pub lo: f64,
    /// Upper end (equal to `lo` for a statement at one value).
    pub hi: f64,
    /// The regime the paper names.
    pub regime: Stated,
    /// True when the paper implies the interval without giving its ends (the report says so).
    pub implied: bool,
    /// For fig. 27: the panel's (s, alpha) the statement is about.
    pub when: Option<(f64, f64)>,
    /// The paper's words.
    pub quote: &'static str,
}

impl Statement {
    /// True when the statement is about one value of the swept parameter, not an interval.
    pub fn is_point(&self) -> bool {
        self.lo == self.hi
    }
}

const fn interval(
    figure: &'static str,
    section: &'static str,
    lo: f64,
    hi: f64,
    regime: Stated,
    quote: &'static str,
) -> Statement {
    Statement {
        figure,
        section,
        lo,
        hi,
        regime,
        implied: false,
        when: None,
        quote,
    }
}

const fn at(
    figure: &'static str,
    section: &'static str,
    x: f64,
    regime: Stated,
    quote: &'static str,
) -> Statement {
    interval(figure, section, x, x, regime, quote)
}

const fn implied(s: Statement) -> Statement {
    Statement { implied: true, ..s }
}

const fn panel(s: Statement, speed: f64, alpha: f64) -> Statement {
    Statement {
        when: Some((speed, alpha)),
        ..s
    }
}

use Stated::{Chaotic, Periodic, QuasiPeriodic};

/// Every regime the paper states along its bifurcation diagrams.
pub const STATEMENTS: &[Statement] = &[
    // Section 4.1, fig. 1 (alpha = 0.5, s swept).
    implied(interval(
        "fig1",
        "4.1",
        0.1,
        0.5,
        Periodic(1),
        "the system vibration is periodic one motion at very low rotational velocity (fig. 4, s = 0.5)",
    )),
    interval(
        "fig1",
        "4.1",
        1.21,
        1.47,
        Periodic(2),
        "the periodic two motion region ranging from 1.21 to 1.47",
    ),
    interval(
        "fig1",
        "4.1",
        1.53,
        1.90,
        Chaotic,
        "the chaotic state remains from 1.53 to 1.90",
    ),
    interval(
        "fig1",
        "4.1",
        1.95,
        2.285,
        QuasiPeriodic,
        "the quasi-periodic motion zone remaining from 1.95 to 2.285",
    ),
    at(
        "fig1",
        "4.1",
        2.45,
        Periodic(2),
        "Fig. 8 shows two points in the Poincare map and two peaks, at 1x and 0.5x",
    ),
    at(
        "fig1",
        "4.1",
        2.53,
        Periodic(4),
        "The periodic four motion at s = 2.53 ... Only four points appear in the Poincare map",
    ),
    at(
        "fig1",
        "4.1",
        2.7,
        QuasiPeriodic,
        "the rotor response becomes quasi-periodic, with a closed circle in the Poincare map in Fig. 10",
    ),
    at(
        "fig1",
        "4.1",
        3.05,
        Chaotic,
        "Chaotic motion at s = 3.05 is shown in Fig. 11",
    ),
    interval(
        "fig1",
        "4.1",
        3.79,
        4.5,
        Periodic(2),
        "The periodic two motion exists in the region of 3.79 < s < 4.5",
    ),
    // Section 4.2, fig. 12a (s = 2.4, alpha swept).
    interval(
        "fig12a",
        "4.2",
        0.4,
        0.49,
        Periodic(1),
        "When alpha < 0.49, the motion is synchronous with periodic one",
    ),
    interval(
        "fig12a",
        "4.2",
        0.49,
        0.72,
        Periodic(2),
        "the rotor response becomes synchronous with periodic two for 0.49 < alpha < 0.72",
    ),
    interval(
        "fig12a",
        "4.2",
        0.73,
        0.78,
        Periodic(4),
        "From 0.73 to 0.78, the system response becomes periodic four motion",
    ),
    interval(
        "fig12a",
        "4.2",
        0.89,
        1.4,
        Chaotic,
        "The motion remains chaotic for alpha > 0.89",
    ),
    // Fig. 12b (s = 3.2).
    interval(
        "fig12b",
        "4.2",
        0.4,
        0.56,
        Chaotic,
        "When 0.4 < alpha < 0.56, the motion is chaotic",
    ),
    interval(
        "fig12b",
        "4.2",
        0.56,
        0.97,
        Periodic(2),
        "the rotor response suddenly becomes synchronous with periodic two for 0.56 < alpha < 0.97",
    ),
    interval(
        "fig12b",
        "4.2",
        1.1,
        1.4,
        Chaotic,
        "The motion remains chaotic for 1.1 < alpha < 1.4",
    ),
    // Fig. 12c (s = 4.1).
    interval(
        "fig12c",
        "4.2",
        0.4,
        1.06,
        Periodic(2),
        "When 0.4 < alpha < 1.06, the motion is periodic two",
    ),
    interval(
        "fig12c",
        "4.2",
        1.17,
        1.4,
        Chaotic,
        "The motion maintains chaos from 1.17 to 1.4",
    ),
    // Fig. 22 (s = 2.3, alpha = 0.5, beta = 0.3, zeta swept).
    at(
        "fig22",
        "4.2",
        0.04,
        Chaotic,
        "Fig. 23 shows ... zeta = 0.04 ... the corresponding largest Lyapunov exponent for this case is 0.486",
    ),
    interval(
        "fig22",
        "4.2",
        0.08,
        0.105,
        Periodic(2),
        "the rotor response gradually becomes synchronous with periodic two for 0.08 < zeta < 0.105",
    ),
    implied(at(
        "fig22",
        "4.2",
        0.12,
        Periodic(1),
        "as the damping factor increases from 0.03 to 0.12, the rotor system response ... gradually enters into the periodic one motion",
    )),
    // Section 4.3, fig. 27 (beta swept), per panel (s, alpha).
    panel(
        implied(at(
            "fig27",
            "4.3",
            1.2,
            Chaotic,
            "as the mass eccentricity increases, all the system responses at various conditions come into the chaotic state ... this chaos is retained for higher mass eccentricity",
        )),
        3.2,
        0.5,
    ),
    panel(
        implied(at(
            "fig27",
            "4.3",
            1.2,
            Chaotic,
            "as the mass eccentricity increases, all the system responses at various conditions come into the chaotic state ... this chaos is retained for higher mass eccentricity",
        )),
        3.2,
        0.8,
    ),
    panel(
        implied(at(
            "fig27",
            "4.3",
            1.2,
            Chaotic,
            "as the mass eccentricity increases, all the system responses at various conditions come into the chaotic state ... this chaos is retained for higher mass eccentricity",
        )),
        4.1,
        0.5,
    ),
    panel(
        implied(at(
            "fig27",
            "4.3",
            1.2,
            Chaotic,
            "as the mass eccentricity increases, all the system responses at various conditions come into the chaotic state ... this chaos is retained for higher mass eccentricity",
        )),
        4.1,
        0.8,
    ),
    panel(
        at(
            "fig27",
            "4.3",
            0.8,
            Chaotic,
            "Fig. 28 shows ... s = 3.2, alpha = 0.5, beta = 0.8 ... They can prove the motion is chaotic",
        ),
        3.2,
        0.5,
    ),
    panel(
        at(
            "fig27",
            "4.3",
            0.4,
            Periodic(2),
            "s = 3.2, alpha = 0.8, beta = 0.4. Only two points in the Poincare map ... periodic two motion",
        ),
        3.2,
        0.8,
    ),
];

/// The statements about the sweep of preset `figure` whose fixed speed and order are
/// (`s`, `alpha`) (only fig. 27's panels need these to be told apart).
pub fn statements_for(figure: &str, s: f64, alpha: f64) -> Vec<&'static Statement> {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    STATEMENTS
        .iter()
        .filter(|st| {
            if st.figure == "fig27" {
                figure.starts_with("fig27")
                    && st
                        .when
                        .is_some_and(|(ws, wa)| close(ws, s) && close(wa, alpha))
            } else {
                st.figure == figure
            }
        })
        .collect()
}

/// What the paper says about one of its single-point figures.
#[derive(Clone, Copy, Debug)]
pub struct PointStatement {
    /// The figure (preset name).
    pub figure: &'static str,
    /// The paper's section.
    pub section: &'static str,
    /// The regime it names.
    pub regime: Stated,
    /// The largest Lyapunov exponent it gives, if any (units unstated in the paper).
    pub lle: Option<f64>,
    /// The spectrum peaks it reads, in its words ("" when it names none).
    pub peaks: &'static str,
    /// The paper's words.
    pub quote: &'static str,
}

const fn pt(
    figure: &'static str,
    section: &'static str,
    regime: Stated,
    lle: Option<f64>,
    peaks: &'static str,
    quote: &'static str,
) -> PointStatement {
    PointStatement {
        figure,
        section,
        regime,
        lle,
        peaks,
        quote,
    }
}

/// What the paper says about each single-point figure.
pub const POINT_STATEMENTS: &[PointStatement] = &[
    pt("fig4", "4.1", Periodic(1), None, "", "There is one isolated point in the Poincare map"),
    pt("fig5", "4.1", Periodic(2), None, "", "the periodic two motion region ranging from 1.21 to 1.47 ... at s = 1.3 is shown in Fig. 5"),
    pt("fig6", "4.1", Chaotic, Some(0.068), "continuous", "a strange attractor ... a continuous frequency spectrum ... largest Lyapunov exponent when s = 1.68 is 0.068"),
    pt("fig7", "4.1", QuasiPeriodic, Some(0.0), "", "a closed circle in the projection of Poincare section ... largest Lyapunov exponent at s = 2.1 is 0"),
    pt("fig8", "4.1", Periodic(2), None, "1x, 0.5x", "two points in the Poincare map and two peaks, at 1x and 0.5x"),
    pt("fig9", "4.1", Periodic(4), None, "1x, 0.5x, 0.25x, 0.75x", "Only four points appear in the Poincare map"),
    pt("fig10", "4.1", QuasiPeriodic, None, "", "quasi-periodic, with a closed circle in the Poincare map"),
    pt("fig11", "4.1", Chaotic, Some(1.9673), "continuous", "Chaotic motion at s = 3.05 ... the corresponding largest Lyapunov exponent is 1.9673"),
    pt("fig13", "4.2", Periodic(1), None, "", "When alpha < 0.49, the motion is synchronous with periodic one, as demonstrated in Fig. 13"),
    pt("fig14", "4.2", Periodic(2), None, "0.5x, 1x", "two points in the Poincare map and two peaks, at 0.5x and 1x"),
    pt("fig15", "4.2", Periodic(4), None, "", "From 0.73 to 0.78, the system response becomes periodic four motion as Fig. 15"),
    pt("fig16", "4.2", Chaotic, None, "", "The motion remains chaotic for alpha > 0.89, as shown in Fig. 16"),
    pt("fig17", "4.2", Chaotic, Some(0.625), "0.48x above 1x", "the motion is chaotic ... largest Lyapunov exponent for this case is 0.625"),
    pt("fig18", "4.2", Periodic(2), None, "0.5x, 1x", "two points in the Poincare map and two peaks, at 0.5x and 1x"),
    pt("fig19", "4.2", Chaotic, Some(0.7249), "continuous", "continuous frequencies ... largest Lyapunov exponent for alpha = 1.35 is 0.7249"),
    pt("fig20", "4.2", Periodic(2), None, "1x, 0.5x", "periodic two with synchronous frequency 1x and sub-synchronous frequency 0.5x"),
    pt("fig21", "4.2", Chaotic, Some(1.381), "continuous", "largest Lyapunov exponent for this case is 1.381 ... the rotor motion is chaotic"),
    pt("fig23", "4.2", Chaotic, Some(0.486), "0.5x above 1x", "irregular rotor orbit ... largest Lyapunov exponent for this case is 0.486"),
    pt("fig24", "4.2", Periodic(2), None, "0.5x, 1x", "two points in the Poincare map and two peaks, at 0.5x and 1x"),
    pt("fig25", "4.2", Periodic(5), None, "five peaks", "There are five points in the Poincare map and five peaks in the power spectrum"),
    pt("fig28", "4.3", Chaotic, Some(1.015), "continuous", "continuous frequency spectrum ... largest Lyapunov exponent for this case is 1.015"),
    pt("fig29", "4.3", Periodic(2), None, "two peaks", "Only two points in the Poincare map and two peaks ... periodic two motion"),
];

/// What the paper says about single-point figure `figure`.
pub fn point_statement(figure: &str) -> Option<&'static PointStatement> {
    POINT_STATEMENTS.iter().find(|p| p.figure == figure)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_follow_the_papers_numbering() {
        assert_eq!(file_name("fig1"), "fig01.png");
        assert_eq!(file_name("fig12a"), "fig12a.png");
        assert_eq!(file_name("fig29"), "fig29.png");
    }

    #[test]
    fn every_single_point_figure_has_a_statement_and_every_statement_a_figure() {
        for f in FIGURES.iter().filter(|f| f.kind == FigureKind::Single) {
            assert!(point_statement(f.preset).is_some(), "{}", f.preset);
        }
        for p in POINT_STATEMENTS {
            assert_eq!(figure(p.figure).map(|f| f.kind), Some(FigureKind::Single));
        }
        for s in STATEMENTS {
            assert!(s.lo <= s.hi, "{s:?}");
            assert!(s.figure == "fig27" || figure(s.figure).is_some(), "{s:?}");
        }
    }

    #[test]
    fn fig27_statements_are_told_apart_by_panel() {
        assert_eq!(statements_for("fig27a", 3.2, 0.5).len(), 2);
        assert_eq!(statements_for("fig27x", 4.1, 0.8).len(), 1);
        assert_eq!(statements_for("fig1", 1.0, 0.5).len(), 9);
    }
}

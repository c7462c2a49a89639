//! The paper's other possible readings: zeta = 0.06 and beta = 0.3 (the values of figs. 22-26)
//! as the defaults of figs. 1-21 and 27-29, and the intervals the paper implies without bounding
//! them (the chaotic stretch ending at s = 3.79, the second chaotic region after s = 2.53, the
//! quasi-periodic zone around s = 2.7).
//!
//! Section 4 of the paper gives the physical set from which zeta = 0.134 and beta = 0.5 follow,
//! but figs. 22-26 are drawn at zeta = 0.06 (or swept zeta) and beta = 0.3, and a reader may
//! wonder whether those were the values behind the other figures too. This study recomputes the
//! figures under that reading and scores them exactly as the main report scores the default one
//! ([`crate::evaluation::evaluate`] against the same statements), so that the two scores stand side by side.
//!
//! The implied intervals are scored against fig. 1's sweep as the main report computed it: every
//! candidate start and end the text allows (the neighbouring stated values, the midpoints
//! between them, and where our own sweep enters or leaves the stated regime inside the allowed
//! bracket), each pair compared with our points like an interval statement.//!
//! `reading`: the two readings of zeta and beta; `implied`: the implied intervals and their
//! candidate ends; `study`: the recomputation and its totals; `section`: its report section.

mod implied;
mod reading;
mod section;
mod study;

pub use implied::{Candidate, End, ImpliedInterval, IntervalReadings, IMPLIED};
pub use reading::{own_axis, Reading, READING_DIAGRAMS, READING_SINGLES};
pub use study::{readings_study, run, DiagramReading, ReadingsStudy, SingleReading, Totals};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::statements_for;
    use rotorsweep_kernel::PointParams;
    use rotorsweep_spec::AxisParam;

    #[test]
    fn every_stated_end_of_an_implied_interval_is_one_of_fig1s_statements() {
        let fig1 = statements_for("fig1", 1.0, 0.5);
        let stated = |v: f64| {
            fig1.iter()
                .any(|s| (s.lo - v).abs() < 1e-12 || (s.hi - v).abs() < 1e-12)
        };
        for iv in IMPLIED {
            for e in iv.lo.iter().chain(iv.hi) {
                let midpoint = e.why.starts_with("midway");
                assert!(midpoint || stated(e.value), "{}: {}", iv.label, e.why);
            }
            assert!(iv.lo_bracket.0 <= iv.lo_bracket.1 && iv.hi_bracket.0 <= iv.hi_bracket.1);
        }
    }

    #[test]
    fn the_alternate_reading_is_fig26s_and_keeps_a_beta_axis() {
        let r = Reading::figs_22_to_26().unwrap();
        assert_eq!((r.zeta, r.beta), (0.06, 0.3));
        let mut p = PointParams::paper(0.5, 3.2);
        p.model.beta = 0.8;
        r.apply(&mut p, AxisParam::Beta);
        assert_eq!((p.model.zeta, p.model.beta), (0.06, 0.8));
        r.apply(&mut p, AxisParam::S);
        assert_eq!(p.model.beta, 0.3);
    }
}

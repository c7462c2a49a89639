//! The transition values the paper states along its diagrams, and how far from each our
//! diagram changes regime: the fit of the joint study, as errors in the swept parameter (s for
//! fig. 1), not as agree or disagree.
//!
//! A stated interval "period-2 from 1.21 to 1.47" makes two transitions: period-2 begins at
//! 1.21 and ends at 1.47. An end that is the diagram's own range end (fig. 1's 4.5, fig. 12's
//! 0.4 and 1.4) is where the paper stopped drawing, not a transition, and implied intervals
//! give no value, so neither is one. Our transition nearest a stated one is read off the
//! stored points alone: the boundary midway between two grid points where a run of the stated
//! regime, at least `min_run` points long, begins (or ends). Nothing else enters the error, so
//! changing one stored point's regime can change it (tests/joint.rs).

use rotorsweep_kernel::RegimeKind;

use crate::paper::{Stated, STATEMENTS};
use crate::regimes::{compare_interval, runs, score, Comparison, Score};
use crate::run::preset_spec;

use super::super::shared::ReproduceError;

/// The diagrams the joint study fits on: those whose transitions the paper states.
pub const FIT_DIAGRAMS: &[&str] = &["fig1", "fig12a", "fig12b", "fig12c", "fig22"];

/// Stated values the paper qualifies with "about", with its words. Every other value it
/// writes as exact ("ranging from 1.21 to 1.47").
pub const ABOUT: &[(&str, f64, &str)] = &[(
    "fig1",
    1.95,
    "At about 1.95, the magnitude skip appears in the system vibration",
)];

/// An "about" widens a value's tolerance tenfold: "about 1.95" is read as 1.90 .. 2.00.
pub const ABOUT_WIDENING: f64 = 10.0;

/// A transition error is capped at this fraction of the diagram's range, and a transition our
/// diagram does not make at all counts as this much: one far-off point then weighs no more
/// than a missing regime.
pub const CAP_FRACTION: f64 = 0.25;

/// Which side of a stated interval a transition is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The regime begins here (going up the axis).
    Begins,
    /// The regime ends here.
    Ends,
}

/// One transition value the paper states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// The diagram (preset).
    pub figure: &'static str,
    /// The swept parameter's name ("s", "alpha", "zeta").
    pub param: &'static str,
    /// The stated value.
    pub value: f64,
    /// The regime that begins or ends there.
    pub regime: Stated,
    /// Begins or ends.
    pub side: Side,
    /// Within this of the stated value our transition counts as the paper's: half a unit of
    /// the value's last written digit, at least the paper's grid step, widened tenfold by
    /// "about" ([`ABOUT`]).
    pub tolerance: f64,
    /// The diagram's range (its span sets the cap of an error).
    pub range: (f64, f64),
    /// Whether the paper writes "about".
    pub about: bool,
    /// The paper's words.
    pub quote: &'static str,
}

impl Transition {
    /// The error cap: [`CAP_FRACTION`] of the diagram's range.
    pub fn cap(&self) -> f64 {
        CAP_FRACTION * (self.range.1 - self.range.0)
    }

    /// "period-2 begins at s = 1.21".
    pub fn label(&self) -> String {
        format!(
            "{} {} at {} = {}{}",
            self.regime.label(),
            match self.side {
                Side::Begins => "begins",
                Side::Ends => "ends",
            },
            self.param,
            crate::markdown::fmt_x(self.value),
            if self.about { " (about)" } else { "" }
        )
    }
}

/// Half a unit of the last digit `v` is written with (at most 4 decimals): 1.21 -> 0.005,
/// 2.285 -> 0.0005.
pub fn half_unit(v: f64) -> f64 {
    for d in 0..=4 {
        let scaled = v * 10f64.powi(d);
        if (scaled - scaled.round()).abs() < 1e-6 {
            return 0.5 * 10f64.powi(-d);
        }
    }
    0.5e-4
}

/// Half a unit of the last digit `v` is written with in `quote` (the paper writes "1.90", which
/// is 1.9 to a float), else [`half_unit`] of the float.
pub fn written_half_unit(quote: &str, v: f64) -> f64 {
    quote
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .map(|w| w.trim_end_matches('.'))
        .filter(|w| w.parse::<f64>().is_ok_and(|x| (x - v).abs() < 1e-12))
        .map(|w| 0.5 * 10f64.powi(-(w.split('.').nth(1).map_or(0, str::len) as i32)))
        .fold(None, |a: Option<f64>, h| Some(a.map_or(h, |a| a.min(h))))
        .unwrap_or_else(|| half_unit(v))
}

/// Every transition value the paper states along the [`FIT_DIAGRAMS`], in the paper's order.
pub fn stated_transitions() -> Result<Vec<Transition>, ReproduceError> {
    let mut out = Vec::new();
    for &figure in FIT_DIAGRAMS {
        let spec = preset_spec(figure)?;
        let axis = spec
            .sweep
            .first()
            .ok_or_else(|| ReproduceError::NotASweep(figure.to_owned()))?;
        let (Some(start), Some(stop), Some(step)) = (axis.start, axis.stop, axis.step) else {
            return Err(ReproduceError::NotASweep(figure.to_owned()));
        };
        let inside = |v: f64| v > start + step && v < stop - step;
        for st in STATEMENTS
            .iter()
            .filter(|s| s.figure == figure && !s.implied && !s.is_point())
        {
            for (value, side) in [(st.lo, Side::Begins), (st.hi, Side::Ends)] {
                if !inside(value) {
                    continue;
                }
                let about = ABOUT
                    .iter()
                    .find(|(f, v, _)| *f == figure && (v - value).abs() < 1e-12);
                let widen = if about.is_some() { ABOUT_WIDENING } else { 1.0 };
                out.push(Transition {
                    figure,
                    param: axis.param.name(),
                    value,
                    regime: st.regime,
                    side,
                    tolerance: written_half_unit(st.quote, value).max(step) * widen,
                    range: (start, stop),
                    about: about.is_some(),
                    quote: about.map_or(st.quote, |a| a.2),
                });
            }
        }
    }
    Ok(out)
}

/// One stated transition against our diagram.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    /// The paper's transition.
    pub transition: Transition,
    /// Our nearest transition of the same kind (None: our diagram makes none).
    pub ours: Option<f64>,
    /// |ours - stated|, capped at [`Transition::cap`] (the cap when ours is None).
    pub error: f64,
}

impl Measured {
    /// Whether ours is within the stated value's tolerance.
    pub fn within(&self) -> bool {
        self.ours.is_some() && self.error <= self.transition.tolerance + 1e-12
    }

    /// The error as a fraction of the diagram's range.
    pub fn normalized(&self) -> f64 {
        let (a, b) = self.transition.range;
        self.error / (b - a)
    }
}

/// Where runs of `regime` at least `min_run` points long begin (`Side::Begins`) or end, as the
/// boundaries midway between the two grid points on either side. A run that starts at the
/// first point (or ends at the last) makes no transition: the diagram does not show where it
/// began.
pub fn our_transitions(
    xs: &[f64],
    kinds: &[RegimeKind],
    regime: Stated,
    side: Side,
    min_run: usize,
) -> Vec<f64> {
    let target = regime.as_kind();
    runs(kinds)
        .iter()
        .filter(|r| r.kind == target && r.len() >= min_run.max(1))
        .filter_map(|r| match side {
            Side::Begins if r.first > 0 => Some(0.5 * (xs[r.first - 1] + xs[r.first])),
            Side::Ends if r.last + 1 < xs.len() => Some(0.5 * (xs[r.last] + xs[r.last + 1])),
            _ => None,
        })
        .collect()
}

/// A stated transition against our diagram (`xs`, `kinds`): the nearest of our transitions of
/// the same regime and side.
pub fn measure(t: &Transition, xs: &[f64], kinds: &[RegimeKind], min_run: usize) -> Measured {
    let ours = our_transitions(xs, kinds, t.regime, t.side, min_run)
        .into_iter()
        .min_by(|a, b| (a - t.value).abs().total_cmp(&(b - t.value).abs()));
    let error = ours.map_or(t.cap(), |o| (o - t.value).abs().min(t.cap()));
    Measured {
        transition: *t,
        ours,
        error,
    }
}

/// One diagram as the fit reads it: its preset, swept values and our regimes.
#[derive(Clone, Copy, Debug)]
pub struct FitDiagram<'a> {
    /// The preset.
    pub preset: &'a str,
    /// The swept values.
    pub xs: &'a [f64],
    /// Our regime at each.
    pub kinds: &'a [RegimeKind],
}

/// The fit of one reading under one protocol: every stated transition measured, and the
/// interval statements' agreeing shares beside them.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// Every stated transition of a diagram that was given, in [`stated_transitions`] order.
    pub measured: Vec<Measured>,
    /// The interval statements of those diagrams (not implied), our points against each.
    pub intervals: Vec<Comparison>,
    /// Their score.
    pub interval_score: Score,
}

impl Fit {
    /// The fit error: the mean over transitions of the error as a fraction of its diagram's
    /// range (each transition weighs the same, whatever its axis). 1 when nothing was measured.
    pub fn error(&self) -> f64 {
        if self.measured.is_empty() {
            return 1.0;
        }
        self.measured.iter().map(Measured::normalized).sum::<f64>() / self.measured.len() as f64
    }

    /// The mean error over the transitions along parameter `param` (None if there are none).
    pub fn mean_error(&self, param: &str) -> Option<f64> {
        let e: Vec<f64> = self
            .measured
            .iter()
            .filter(|m| m.transition.param == param)
            .map(|m| m.error)
            .collect();
        (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64)
    }

    /// Transitions within their tolerance.
    pub fn within(&self) -> usize {
        self.measured.iter().filter(|m| m.within()).count()
    }

    /// Transitions our diagrams do not make at all.
    pub fn missing(&self) -> usize {
        self.measured.iter().filter(|m| m.ours.is_none()).count()
    }
}

/// The fit over `diagrams`: every transition of `transitions` whose diagram is among them, and
/// every non-implied interval statement of those diagrams.
pub fn fit(diagrams: &[FitDiagram<'_>], transitions: &[Transition], min_run: usize) -> Fit {
    let find = |p: &str| diagrams.iter().find(|d| d.preset == p);
    let measured = transitions
        .iter()
        .filter_map(|t| find(t.figure).map(|d| measure(t, d.xs, d.kinds, min_run)))
        .collect();
    let intervals: Vec<Comparison> = STATEMENTS
        .iter()
        .filter(|s| !s.implied && !s.is_point())
        .filter_map(|s| find(s.figure).map(|d| compare_interval(s, d.xs, d.kinds)))
        .collect();
    Fit {
        interval_score: score(&intervals),
        measured,
        intervals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_transition_values_are_all_found_with_their_tolerances() {
        let t = stated_transitions().unwrap();
        let fig1: Vec<f64> = t
            .iter()
            .filter(|t| t.figure == "fig1")
            .map(|t| t.value)
            .collect();
        assert_eq!(fig1, vec![1.21, 1.47, 1.53, 1.90, 1.95, 2.285, 3.79]);
        assert_eq!(t.len(), 7 + 6 + 4 + 2 + 2, "{t:?}");
        let about = t.iter().find(|t| t.value == 1.95).unwrap();
        assert!(about.about && (about.tolerance - 0.05).abs() < 1e-12);
        let exact = t.iter().find(|t| t.value == 2.285).unwrap();
        assert!(
            (exact.tolerance - 0.003).abs() < 1e-12,
            "the grid step wins"
        );
        assert!((half_unit(1.21) - 0.005).abs() < 1e-12);
        let written = t.iter().find(|t| t.value == 1.9).unwrap();
        assert!(
            (written.tolerance - 0.005).abs() < 1e-12,
            "the paper writes 1.90"
        );
    }

    #[test]
    fn our_transitions_are_read_off_runs_long_enough() {
        use RegimeKind::*;
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let k = [
            Periodic(1),
            Chaotic,
            Periodic(2),
            Periodic(2),
            Periodic(2),
            Chaotic,
            Periodic(2),
        ];
        let begins = our_transitions(&xs, &k, Stated::Periodic(2), Side::Begins, 2);
        assert_eq!(begins, vec![1.5], "the one-point run at 6 is too short");
        let ends = our_transitions(&xs, &k, Stated::Periodic(2), Side::Ends, 1);
        assert_eq!(
            ends,
            vec![4.5],
            "a run ending at the last point makes no transition"
        );
    }
}

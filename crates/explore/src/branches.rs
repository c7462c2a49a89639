//! Hysteresis: where the two branches of a continuation (the chain run up the axis and the one
//! run down it, over the same values) end on different attractors.
//!
//! A branch is lost where its chain's point diverges or fails: the chain's next point starts
//! again from its own initial conditions (`rotorsweep_kernel::compute_chain`, and the store's
//! chains likewise), so it and every later point of that chain are a new, restarted segment,
//! not the branch continued. Pairs with a restarted point are left out of the intervals
//! ([`restarted`]): a difference there says nothing of hysteresis.

use rotorsweep_kernel::RegimeKind;

use crate::identity::{same_attractor, Signature, Tolerance};

/// The two branches at one axis value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BranchPair {
    /// The axis value.
    pub value: f64,
    /// The up branch's regime there.
    pub up: RegimeKind,
    /// The down branch's regime there.
    pub down: RegimeKind,
}

/// A maximal run of neighbouring axis values where the branches end on different attractors
/// (Poincare sets apart, [`same_attractor`]; their regimes are labels, which may agree:
/// coexisting orbits of one kind).
#[derive(Clone, Debug, PartialEq)]
pub struct BranchInterval {
    /// The first differing value.
    pub first: f64,
    /// The last differing value.
    pub last: f64,
    /// Every value of the run, with both regimes.
    pub pairs: Vec<BranchPair>,
}

impl BranchInterval {
    /// Values of the run where the regimes are the same and only the Poincare sets differ.
    pub fn same_regime_count(&self) -> usize {
        self.pairs.iter().filter(|p| p.up == p.down).count()
    }
}

/// The intervals where the branches differ. `values` ascending; `up[i]` and `down[i]` are the
/// two branches' points at `values[i]` (None where a point failed: it ends a run and never
/// starts one). Pairs where either branch has restarted (module docs) are left out.
pub fn branch_differences(
    values: &[f64],
    up: &[Option<Signature>],
    down: &[Option<Signature>],
    tol: &Tolerance,
) -> Vec<BranchInterval> {
    // The up chain runs in ascending value order, the down chain in descending order; a
    // point is lost when it failed (None) or diverged.
    let lost = |s: &Option<Signature>| s.as_ref().is_none_or(|s| s.kind() == RegimeKind::Diverged);
    let up_restarted = restarted(up.iter().map(lost));
    let mut down_restarted = restarted(down.iter().rev().map(lost));
    down_restarted.reverse();
    let compared: Vec<Option<Compared>> = up
        .iter()
        .zip(down)
        .enumerate()
        .map(|(i, pair)| match pair {
            _ if up_restarted[i] || down_restarted[i] => None,
            (Some(u), Some(d)) => Some(Compared {
                up: u.kind(),
                down: d.kind(),
                same: same_attractor(u, d, tol),
            }),
            _ => None,
        })
        .collect();
    differences_of(values, &compared)
}

/// For the points of one chain in its computation order, whether each is on a restarted segment
/// (module docs): `lost[i]` says point i diverged or failed, and every point after the first
/// lost one restarted (from its own initial conditions, possibly more than once).
pub fn restarted(lost: impl IntoIterator<Item = bool>) -> Vec<bool> {
    let mut any = false;
    lost.into_iter()
        .map(|l| {
            let r = any;
            any |= l;
            r
        })
        .collect()
}

/// The two branches' points at one value, compared: their regimes and whether they went to
/// the same attractor ([`same_attractor`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compared {
    /// The up branch's regime.
    pub up: RegimeKind,
    /// The down branch's regime.
    pub down: RegimeKind,
    /// Whether both went to the same attractor.
    pub same: bool,
}

/// [`branch_differences`] of pairs compared already (None where either point is missing),
/// so that a caller that compares each pair as it arrives need not keep the Poincare sets.
pub fn differences_of(values: &[f64], compared: &[Option<Compared>]) -> Vec<BranchInterval> {
    let mut out: Vec<BranchInterval> = Vec::new();
    let mut open = false;
    for (v, c) in values.iter().zip(compared) {
        let differ = match c {
            Some(c) if !c.same => Some(BranchPair {
                value: *v,
                up: c.up,
                down: c.down,
            }),
            _ => None,
        };
        match (differ, open) {
            (Some(pair), true) => {
                let run = out.last_mut().expect("an open run exists");
                run.last = pair.value;
                run.pairs.push(pair);
            }
            (Some(pair), false) => {
                out.push(BranchInterval {
                    first: pair.value,
                    last: pair.value,
                    pairs: vec![pair],
                });
                open = true;
            }
            (None, _) => open = false,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(x: f64) -> Option<Signature> {
        Some(Signature::new(
            RegimeKind::Periodic(1),
            vec![[x, 0.0, 0.0, 0.0]],
        ))
    }

    #[test]
    fn runs_of_differing_values() {
        let values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let up = [
            cycle(0.1),
            cycle(0.9),
            cycle(0.9),
            cycle(0.5),
            cycle(0.7),
            None,
        ];
        let down = [
            cycle(0.1),
            cycle(0.2),
            cycle(0.2),
            cycle(0.5),
            cycle(0.1),
            cycle(0.3),
        ];
        let runs = branch_differences(&values, &up, &down, &Tolerance::default());
        assert_eq!(runs.len(), 2);
        assert_eq!(
            (runs[0].first, runs[0].last, runs[0].pairs.len()),
            (2.0, 3.0, 2)
        );
        assert_eq!(runs[0].same_regime_count(), 2);
        assert_eq!((runs[1].first, runs[1].last), (5.0, 5.0));
        let same = branch_differences(&values, &down, &down, &Tolerance::default());
        assert!(same.is_empty());
    }

    #[test]
    fn pairs_after_a_lost_branch_are_left_out() {
        assert_eq!(
            restarted([false, true, false, false, true, false]),
            [false, false, true, true, true, true]
        );
        let values = [1.0, 2.0, 3.0, 4.0, 5.0];
        let gone = Some(Signature::new(RegimeKind::Diverged, Vec::new()));
        // The up branch diverges at 2.0 (a difference there: kept), then restarts from rest
        // onto other cycles (left out).
        let up = [cycle(0.1), gone.clone(), cycle(0.9), cycle(0.9), cycle(0.9)];
        let down = [cycle(0.1), cycle(0.2), cycle(0.2), cycle(0.2), cycle(0.2)];
        let runs = branch_differences(&values, &up, &down, &Tolerance::default());
        assert_eq!(runs.len(), 1);
        assert_eq!((runs[0].first, runs[0].last), (2.0, 2.0));
        // The down branch runs from 5.0 down: a failed point at 4.0 makes 3.0 .. 1.0 restarted.
        let down = [cycle(0.3), cycle(0.3), cycle(0.3), None, cycle(0.2)];
        let up = [cycle(0.1), cycle(0.1), cycle(0.1), cycle(0.1), cycle(0.1)];
        let runs = branch_differences(&values, &up, &down, &Tolerance::default());
        assert_eq!(runs.len(), 1, "{runs:?}");
        assert_eq!((runs[0].first, runs[0].last), (5.0, 5.0));
    }
}

//! Basin fractions along a parameter: at each value of the swept parameter the same K initial
//! conditions are computed (the spec draws sample j's start from the seed and j only), grouped
//! into attractors, and each attractor's share of the samples reported. Attractors are matched
//! across neighbouring values by their sets, then by their basins: sample j's start is the
//! same at every value, so an attractor continues the previous value's attractor that most of
//! its samples went to: greedily over all the pairs the sets left, the largest overlap first,
//! equal overlaps to the nearer sets (their Hausdorff distance), then the lower ids; an
//! attractor that loses its best match to a larger overlap takes its next best. That is what lets an attractor keep its id while its orbit moves
//! with the parameter, where a match by Poincare set alone would see a new attractor at every
//! step. The sets come first: an attractor whose set is one attractor ([`same_attractor`])
//! with a previous one continues it (the nearest pairs first) whatever its basin did, so a
//! basin that moves while its set stays is no event; the basins then match the rest. What
//! cannot be matched is an event:
//! - born: an attractor that continues none (none of its samples went to a previous attractor
//!   left unmatched);
//! - merged: a previous attractor continued by none whose samples went mostly to an attractor
//!   whose Poincare set covers its own (an attractor merging crisis);
//! - vanished: continued by none otherwise (its basin was absorbed by `into`, if any sample
//!   computed).

use rotorsweep_kernel::RegimeKind;

use crate::grouping::Attractors;
use crate::identity::{same_attractor, set_distance, Signature, Tolerance};

/// One attractor at one value of the parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueAttractor {
    /// Its id, the same at every value it persists through (0-based, in order of birth).
    pub id: usize,
    /// Samples that went to it.
    pub count: usize,
    /// `count` over the samples computed at this value (failed samples are not counted).
    pub share: f64,
    /// Its regime here: its samples' most common one (a label, not its identity).
    pub kind: RegimeKind,
    /// The signature of its first sample here in the canonical order of the grouping (its
    /// Poincare set).
    pub representative: Signature,
}

/// The attractors at one value.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueFractions {
    /// The parameter's value.
    pub value: f64,
    /// Its attractors by id.
    pub attractors: Vec<ValueAttractor>,
    /// Samples that failed to compute here.
    pub failed: usize,
    /// Samples of the convergence mode that did not converge here
    /// ([`Signature::is_unconverged`]): in no attractor and no share.
    pub unconverged: usize,
}

/// What happened to an attractor between two values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// It appears at this value.
    Born,
    /// It is gone at this value; its samples went mostly to `into`.
    Vanished {
        /// The attractor that took most of its basin, if any of its samples computed.
        into: Option<usize>,
    },
    /// It is gone at this value, merged into `into`, whose Poincare set covers its own.
    Merged {
        /// The attractor it merged into.
        into: usize,
    },
}

/// An event at one value of the parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// The first value at which it shows.
    pub value: f64,
    /// The attractor it concerns.
    pub attractor: usize,
    /// What happened.
    pub kind: EventKind,
}

/// Basin fractions along a parameter, and the events between its values.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BasinFractions {
    /// One entry a value, in the order given.
    pub values: Vec<ValueFractions>,
    /// Births, merges and vanishings, in value order.
    pub events: Vec<Event>,
}

/// The previous value: each sample's global attractor id, and its attractors' representatives.
struct Previous {
    ids: Vec<Option<usize>>,
    reps: Vec<(usize, Signature)>,
}

/// The basin fractions of `values`: each item is a value and its samples' signatures, sample j
/// at position j (None: failed), the same K at every value.
pub fn basin_fractions(
    values: impl IntoIterator<Item = (f64, Vec<Option<Signature>>)>,
    tol: &Tolerance,
) -> BasinFractions {
    let mut tracker = BasinTracker::new(*tol, None);
    for (value, samples) in values {
        tracker
            .push(value, &samples)
            .expect("a tracker without a cap takes every value");
    }
    tracker.finish()
}

/// [`basin_fractions`] one value at a time, so that a caller holds one value's samples rather
/// than every value's; with a cap on the attractors one value may form.
pub struct BasinTracker {
    tol: Tolerance,
    cap: Option<usize>,
    out: BasinFractions,
    prev: Option<Previous>,
    next_id: usize,
}

impl BasinTracker {
    /// Before the first value; each value may form at most `cap` attractors (None: any).
    pub fn new(tol: Tolerance, cap: Option<usize>) -> BasinTracker {
        BasinTracker {
            tol,
            cap,
            out: BasinFractions::default(),
            prev: None,
            next_id: 0,
        }
    }

    /// The next value and its samples (sample j at position j; None: failed or not done).
    /// Err(cap) when its samples form more attractors than the cap, or need more pair tests
    /// a sample than the cap (`crate::identity`; the tracker is then of
    /// no further use).
    pub fn push(&mut self, value: f64, samples: &[Option<Signature>]) -> Result<(), usize> {
        let tol = &self.tol;
        // An unconverged sample is in no attractor (`crate::identity`, "Unconverged points"):
        // grouped and matched as if it had not computed, counted apart.
        let unconverged = samples
            .iter()
            .flatten()
            .filter(|s| s.is_unconverged())
            .count();
        let owned: Vec<Option<Signature>>;
        let samples = if unconverged > 0 {
            owned = samples
                .iter()
                .map(|s| s.clone().filter(|s| !s.is_unconverged()))
                .collect();
            &owned[..]
        } else {
            samples
        };
        let mut groups = match self.cap {
            Some(cap) => Attractors::with_cap(*tol, cap),
            None => Attractors::new(*tol),
        };
        for s in samples.iter().flatten() {
            groups.push(s.clone());
        }
        let grouping = groups.finish().map_err(|e| e.cap)?;
        let mut next = grouping.ids.iter();
        let local: Vec<Option<usize>> = samples
            .iter()
            .map(|s| {
                s.as_ref()
                    .map(|_| *next.next().expect("one id a computed sample"))
            })
            .collect();
        let list = &grouping.attractors;
        let out = &mut self.out;
        let next_id = &mut self.next_id;
        let prev = &mut self.prev;
        let n_local = list.len();
        let computed = local.iter().flatten().count();
        // Local attractor -> global id.
        let mut global: Vec<Option<usize>> = vec![None; n_local];
        if let Some(Previous {
            ids: prev_ids,
            reps: prev_reps,
        }) = &*prev
        {
            // First the sets: a pair one attractor by its sets (`same_attractor`) is one,
            // whatever its basins did; the nearest pairs first (ties to the lower ids).
            let mut taken: Vec<usize> = Vec::new();
            let mut by_set: Vec<(f64, usize, usize)> = Vec::new(); // (distance, local, prev id)
            for (a, att) in list.iter().enumerate() {
                for (b, r) in prev_reps {
                    if same_attractor(&att.representative, r, tol) {
                        let d =
                            set_distance(&att.representative, r, tol).map_or(0.0, |d| d.hausdorff);
                        by_set.push((d, a, *b));
                    }
                }
            }
            by_set.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
            for (_, a, b) in by_set {
                if global[a].is_none() && !taken.contains(&b) {
                    taken.push(b);
                    global[a] = Some(b);
                }
            }
            // Then the basins, for orbits that moved: overlap[a][b], samples now at local a
            // that were at previous global b, among the pairs the sets left. Greedy over all
            // such pairs, the largest overlap first (ties to the lower local, then the lower
            // id), so that an attractor that loses its best previous one to a larger overlap
            // still takes its next best (before, it was born anew and that one vanished).
            // Equal overlaps go to the nearer sets (their Hausdorff distance): with few samples
            // two pairs often overlap by as many, and the nearer pair is the orbit that moved.
            let mut claims: Vec<(usize, f64, usize, usize)> = Vec::new(); // (overlap, distance, local, prev id)
            for a in (0..n_local).filter(|&a| global[a].is_none()) {
                for (b, rep) in prev_reps.iter().filter(|(b, _)| !taken.contains(b)) {
                    let overlap = local
                        .iter()
                        .zip(prev_ids)
                        .filter(|(l, p)| **l == Some(a) && **p == Some(*b))
                        .count();
                    if overlap > 0 {
                        let d = set_distance(&list[a].representative, rep, tol)
                            .map_or(f64::INFINITY, |d| d.hausdorff);
                        claims.push((overlap, d, a, *b));
                    }
                }
            }
            claims.sort_by(|x, y| {
                y.0.cmp(&x.0)
                    .then(x.1.total_cmp(&y.1))
                    .then(x.2.cmp(&y.2))
                    .then(x.3.cmp(&y.3))
            });
            for (_, _, a, b) in claims {
                if global[a].is_none() && !taken.contains(&b) {
                    taken.push(b);
                    global[a] = Some(b);
                }
            }
            for g in global.iter_mut().filter(|g| g.is_none()) {
                *g = Some(*next_id);
                out.events.push(Event {
                    value,
                    attractor: *next_id,
                    kind: EventKind::Born,
                });
                *next_id += 1;
            }
            for (b, rep) in prev_reps.iter().filter(|(b, _)| !taken.contains(b)) {
                // Where did its samples go?
                let mut dest: Vec<(usize, usize)> = Vec::new(); // (count, local)
                for a in 0..n_local {
                    let c = local
                        .iter()
                        .zip(prev_ids)
                        .filter(|(l, p)| **l == Some(a) && **p == Some(*b))
                        .count();
                    if c > 0 {
                        dest.push((c, a));
                    }
                }
                dest.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)));
                let kind = match dest.first() {
                    None => EventKind::Vanished { into: None },
                    Some(&(_, a)) => {
                        let into = global[a].expect("every local attractor has an id");
                        let covering = list[a].representative.covers(rep, tol);
                        if covering {
                            EventKind::Merged { into }
                        } else {
                            EventKind::Vanished { into: Some(into) }
                        }
                    }
                };
                out.events.push(Event {
                    value,
                    attractor: *b,
                    kind,
                });
            }
        } else {
            for g in global.iter_mut() {
                *g = Some(*next_id);
                *next_id += 1;
            }
        }
        let global: Vec<usize> = global.into_iter().map(|g| g.expect("assigned")).collect();
        let mut attractors: Vec<ValueAttractor> = list
            .iter()
            .map(|a| ValueAttractor {
                id: global[a.id],
                count: a.count as usize,
                share: a.count as f64 / computed as f64,
                kind: a.kind,
                representative: a.representative.clone(),
            })
            .collect();
        attractors.sort_by_key(|a| a.id);
        let ids: Vec<Option<usize>> = local.iter().map(|l| l.map(|a| global[a])).collect();
        let reps = attractors
            .iter()
            .map(|a| (a.id, a.representative.clone()))
            .collect();
        out.values.push(ValueFractions {
            value,
            attractors,
            failed: samples.len() - computed - unconverged,
            unconverged,
        });
        *prev = Some(Previous { ids, reps });
        Ok(())
    }

    /// The fractions of every value pushed, and their events.
    pub fn finish(self) -> BasinFractions {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A period-1 signature at X = x.
    fn at(x: f64) -> Option<Signature> {
        Some(Signature::new(
            RegimeKind::Periodic(1),
            vec![[x, 0.0, 0.0, 0.0]],
        ))
    }

    fn ids(v: &ValueFractions) -> Vec<(usize, usize)> {
        v.attractors.iter().map(|a| (a.id, a.count)).collect()
    }

    #[test]
    fn attractors_keep_their_id_while_their_orbit_moves() {
        // Two coexisting cycles that drift with the parameter (X = 1 + v and X = -1 - v): a match
        // by Poincare set would see new attractors at every value; the basins keep the ids.
        let tol = Tolerance::default();
        let samples = |v: f64| {
            (0..10)
                .map(|j| if j < 7 { at(1.0 + v) } else { at(-1.0 - v) })
                .collect::<Vec<_>>()
        };
        let f = basin_fractions([0.0, 0.1, 0.2].map(|v| (v, samples(v))), &tol);
        assert!(f.events.is_empty(), "{:?}", f.events);
        for v in &f.values {
            // Ids in the canonical order of the first value's sets (X = -1 sorts first).
            assert_eq!(ids(v), vec![(0, 3), (1, 7)]);
            assert_eq!(v.attractors[1].share, 0.7);
            let total: f64 = v.attractors.iter().map(|a| a.share).sum();
            assert!((total - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn an_attractor_that_loses_its_best_basin_match_takes_its_next_best() {
        // Two moving cycles (their sets never one attractor across values). At value 0,
        // samples 0..5 are on the cycle at X = 1, sample 5 on the one at X = 5. At value 1,
        // the cycles are at 1.5 and 4.5; samples 2, 3, 4 on the first, 0, 1, 5 on the second:
        // both overlap most with the first cycle's basin (3 and 2 samples). The larger overlap
        // continues it; the second continues the cycle its one remaining sample came from,
        // rather than being born while that one vanishes.
        let tol = Tolerance::default();
        let v0: Vec<_> = (0..6)
            .map(|j| if j < 5 { at(1.0) } else { at(5.0) })
            .collect();
        let v1: Vec<_> = (0..6)
            .map(|j| {
                if (2..5).contains(&j) {
                    at(1.5)
                } else {
                    at(4.5)
                }
            })
            .collect();
        let f = basin_fractions([(0.0, v0), (1.0, v1)], &tol);
        assert!(f.events.is_empty(), "{:?}", f.events);
        assert_eq!(ids(&f.values[0]), vec![(0, 5), (1, 1)]);
        assert_eq!(ids(&f.values[1]), vec![(0, 3), (1, 3)]);
        let x = |v: &ValueFractions, id: usize| v.attractors[id].representative.rows()[0][0];
        assert_eq!((x(&f.values[1], 0), x(&f.values[1], 1)), (1.5, 4.5));
    }

    #[test]
    fn births_vanishings_and_merges() {
        let tol = Tolerance::default();
        // value 0: one attractor; value 1: samples 6.. go to a new one (born); value 2: the new
        // one is gone, its basin taken by the first (vanished into 0); value 3: a chaotic set
        // covering two cycles appears for all samples... built below.
        let v0: Vec<_> = (0..10).map(|_| at(1.0)).collect();
        let v1: Vec<_> = (0..10)
            .map(|j| if j < 6 { at(1.0) } else { at(5.0) })
            .collect();
        let v2: Vec<_> = (0..10).map(|_| at(1.0)).collect();
        let f = basin_fractions([(0.0, v0), (1.0, v1), (2.0, v2)], &tol);
        assert_eq!(ids(&f.values[1]), vec![(0, 6), (1, 4)]);
        assert_eq!(
            f.events,
            vec![
                Event {
                    value: 1.0,
                    attractor: 1,
                    kind: EventKind::Born
                },
                Event {
                    value: 2.0,
                    attractor: 1,
                    kind: EventKind::Vanished { into: Some(0) }
                },
            ]
        );

        // Two cycles merge into one quasi-periodic set whose section covers both.
        let ring = |r: f64| {
            let rows = (0..64)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / 64.0;
                    [r * t.cos(), r * t.sin(), 0.0, 0.0]
                })
                .collect();
            Some(Signature::new(RegimeKind::QuasiPeriodic, rows))
        };
        let left = Some(Signature::new(
            RegimeKind::QuasiPeriodic,
            vec![[1.0, 0.0, 0.0, 0.0]; 3],
        ));
        let right = Some(Signature::new(
            RegimeKind::QuasiPeriodic,
            vec![[-1.0, 0.0, 0.0, 0.0]; 3],
        ));
        let before: Vec<_> = (0..8)
            .map(|j| {
                if j % 2 == 0 {
                    left.clone()
                } else {
                    right.clone()
                }
            })
            .collect();
        let after: Vec<_> = (0..8).map(|_| ring(1.0)).collect();
        let f = basin_fractions([(0.0, before), (1.0, after)], &tol);
        assert_eq!(ids(&f.values[1]), vec![(0, 8)]);
        assert_eq!(
            f.events,
            vec![Event {
                value: 1.0,
                attractor: 1,
                kind: EventKind::Merged { into: 0 }
            }]
        );
    }

    #[test]
    fn a_set_that_stays_is_no_event_when_its_basin_moves() {
        let tol = Tolerance::default();
        // Value 0: samples 0..5 on X = 1, 5..10 on X = 3. Value 1: the basins move (samples
        // 0..4 now go to X = 3), the two sets stay: the overlaps alone would give each
        // attractor the other's id; the sets keep the ids and report nothing.
        let v0: Vec<_> = (0..10)
            .map(|j| if j < 5 { at(1.0) } else { at(3.0) })
            .collect();
        let v1: Vec<_> = (0..10)
            .map(|j| if j < 4 { at(3.0) } else { at(1.0) })
            .collect();
        let f = basin_fractions([(0.0, v0), (1.0, v1)], &tol);
        let x_of = |a: &ValueAttractor| a.representative.rows()[0][0];
        for v in &f.values {
            let ids: Vec<(usize, f64)> = v.attractors.iter().map(|a| (a.id, x_of(a))).collect();
            assert_eq!(ids, vec![(0, 1.0), (1, 3.0)], "{}", v.value);
        }
        assert!(f.events.is_empty(), "{:?}", f.events);
    }

    #[test]
    fn failed_samples_are_not_shares() {
        let v: Vec<_> = (0..4)
            .map(|j| if j == 0 { None } else { at(0.5) })
            .collect();
        let f = basin_fractions([(3.0, v)], &Tolerance::default());
        assert_eq!(f.values[0].failed, 1);
        assert_eq!(f.values[0].attractors[0].share, 1.0);
        assert_eq!(f.values[0].attractors[0].count, 3);
    }
}

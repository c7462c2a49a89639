//! The joint reading study under `--quick` settings, on real kernel runs: its scores are read
//! off the stored points (change one point's regime and the score changes), the held-out split
//! is fixed in code and the winner does not depend on the held-out figures, and the study's
//! section carries every table the report promises.

use rayon::ThreadPool;
use rotorsweep_kernel::RegimeKind;
use rotorsweep_reproduce::paper::{self, FigureKind, Stated, FIGURES, STATEMENTS};
use rotorsweep_reproduce::run::Settings;
use rotorsweep_reproduce::studies::joint::protocol::run_protocols;
use rotorsweep_reproduce::studies::joint::{
    joint_study, score_runs, stated_transitions, JointReading, Protocol, FIT_DIAGRAMS, HELD_OUT,
    PROTOCOLS,
};

const QUICK: Settings = Settings { quick: true };

fn pool() -> ThreadPool {
    rayon::ThreadPoolBuilder::new().build().unwrap()
}

#[test]
fn the_hold_out_split_is_fixed_in_code_and_the_fit_never_reads_it() {
    // Every single-point figure is held out, in the paper's order, and no fit diagram is one.
    let singles: Vec<&str> = FIGURES
        .iter()
        .filter(|f| f.kind == FigureKind::Single)
        .map(|f| f.preset)
        .collect();
    assert_eq!(HELD_OUT, singles.as_slice());
    assert_eq!(
        FIT_DIAGRAMS,
        &["fig1", "fig12a", "fig12b", "fig12c", "fig22"]
    );
    assert!(FIT_DIAGRAMS.iter().all(|d| !HELD_OUT.contains(d)));
    // Every transition the fit reads is an end of a stated interval (never a single-point
    // figure's value such as fig. 8's s = 2.45).
    for t in stated_transitions().unwrap() {
        assert!(
            STATEMENTS.iter().any(|s| s.figure == t.figure
                && !s.implied
                && !s.is_point()
                && (s.lo == t.value || s.hi == t.value)),
            "{t:?}"
        );
    }

    // The winner is the same whatever the held-out figures came out as.
    let pool = pool();
    let readings = [
        JointReading::DEFAULT,
        JointReading {
            f: 0.0,
            ..JointReading::DEFAULT
        },
    ];
    let (mut runs, _) = run_protocols(&pool, QUICK, &readings, FIT_DIAGRAMS, HELD_OUT).unwrap();
    let transitions = stated_transitions().unwrap();
    let (before, winner) = score_runs(&runs, 2, &transitions, 1);
    for r in &mut runs {
        for (_, held) in &mut r.runs {
            for h in held.iter_mut() {
                h.result.regime.kind = RegimeKind::Diverged;
                h.result.lle = None;
            }
        }
    }
    let (after, winner_after) = score_runs(&runs, 2, &transitions, 1);
    assert_eq!(winner, winner_after);
    assert!(before[winner].held.passed() >= after[winner].held.passed());
    assert_eq!(
        after[winner].held.regimes.0, 0,
        "every held-out regime was changed"
    );
    assert_eq!(before[winner].fit, after[winner].fit);
}

#[test]
fn a_score_is_computed_from_the_stored_points() {
    let pool = pool();
    let (mut runs, points) = run_protocols(
        &pool,
        QUICK,
        &[JointReading::DEFAULT],
        FIT_DIAGRAMS,
        HELD_OUT,
    )
    .unwrap();
    assert!(points > 0);
    assert_eq!(runs[0].runs.len(), PROTOCOLS.len());
    let transitions = stated_transitions().unwrap();
    let (scored, _) = score_runs(&runs, 1, &transitions, 1);
    assert_eq!(scored.len(), PROTOCOLS.len());
    assert_eq!(scored[0].protocol, Protocol::FromRest);
    let before = scored[0].clone();
    let up_before = scored[1].fit.clone();

    // Fig. 1's point nearest s = 1.21, where the paper says period-2 begins.
    let t = transitions
        .iter()
        .find(|t| t.figure == "fig1" && t.value == 1.21)
        .unwrap();
    let fig1 = runs[0].runs[0]
        .0
        .iter_mut()
        .find(|d| d.preset == "fig1")
        .unwrap();
    let j = (1..fig1.xs.len())
        .min_by(|&a, &b| {
            (fig1.xs[a] - 1.21)
                .abs()
                .total_cmp(&(fig1.xs[b] - 1.21).abs())
        })
        .unwrap();
    let p2 = RegimeKind::Periodic(2);
    let expected = 0.5 * (fig1.xs[j - 1] + fig1.xs[j]);
    let measured_before = before
        .fit
        .measured
        .iter()
        .find(|m| m.transition == *t)
        .unwrap();
    if measured_before.ours == Some(expected) {
        // Our period-2 already begins there: take that point out of it.
        fig1.results[j].regime.kind = RegimeKind::Chaotic;
    } else {
        // Make the point period-2 (and its left neighbour not), so that period-2 begins there.
        fig1.results[j].regime.kind = p2;
        if fig1.results[j - 1].regime.kind == p2 {
            fig1.results[j - 1].regime.kind = RegimeKind::Chaotic;
        }
    }
    let (scored, _) = score_runs(&runs, 1, &transitions, 1);
    let after = &scored[0];
    let measured_after = after
        .fit
        .measured
        .iter()
        .find(|m| m.transition == *t)
        .unwrap();
    assert_ne!(measured_before.ours, measured_after.ours);
    assert_ne!(before.fit.error(), after.fit.error());
    // The other protocols' stored points were not touched, nor their scores.
    assert_eq!(scored[1].fit, up_before);

    // One held-out figure's regime: fig. 6, which the paper calls chaotic.
    let held = &mut runs[0].runs[0].1;
    let fig6 = held.iter_mut().find(|h| h.preset == "fig6").unwrap();
    let was = Stated::Chaotic.agrees(fig6.result.regime.kind);
    fig6.result.regime.kind = if was {
        RegimeKind::Periodic(1)
    } else {
        RegimeKind::Chaotic
    };
    let (scored, _) = score_runs(&runs, 1, &transitions, 1);
    let delta = scored[0].held.regimes.0 as i64 - after.held.regimes.0 as i64;
    assert_eq!(delta, if was { -1 } else { 1 });
    assert_eq!(
        paper::point_statement("fig6").unwrap().regime,
        Stated::Chaotic
    );
}

#[test]
fn the_quick_study_fills_every_table_of_its_section() {
    let pool = pool();
    let study = joint_study(&pool, QUICK).unwrap();
    assert_eq!(study.constraint.len(), JointReading::grid().len());
    assert_eq!(study.scored.len(), study.runs.len() * PROTOCOLS.len());
    assert!(study.scored[study.winner].run < study.competing.max(1));
    assert_eq!(study.entry(study.default).0, &JointReading::DEFAULT);
    assert_eq!(study.entry(study.default).1, Protocol::FromRest);
    // Every entry's held-out figures are all of HELD_OUT, in order.
    for i in 0..study.scored.len() {
        let held: Vec<&str> = study.computed(i).1.iter().map(|h| h.preset).collect();
        assert_eq!(held, HELD_OUT, "entry {i}");
    }
    let mut o = String::new();
    study.section(&mut o);
    for needle in [
        "**The constraint.**",
        "**The joint-reading table**",
        "**Every stated transition**",
        "**The held-out figures**",
        "**The LLE unit.**",
        "bits per forcing period",
        "**Conclusions.**",
        "confidence:",
    ] {
        assert!(o.contains(needle), "{needle} missing from\n{o}");
    }
    // One row per reading x protocol in the joint table.
    let rows = o
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains("f = "))
        .filter(|l| PROTOCOLS.iter().any(|p| l.contains(p.label())))
        .count();
    assert!(rows >= study.scored.len(), "{rows} rows\n{o}");
}

//! The hysteresis and refinement studies under `--quick` settings: the section is written from
//! computed numbers, the branch comparison of chains run up and down is the direct comparison
//! of their results (recomputed here, compared with `same_attractor`), and the refined
//! boundaries are brackets of the uniform sweep (recomputed here point by point through the
//! kernel's scalar path).

use rayon::ThreadPool;
use rotorsweep_explore::{same_attractor, Attractors, Signature, Tolerance};
use rotorsweep_kernel::{compute_chain, compute_point, PointResult, RegimeKind, Status};
use rotorsweep_reproduce::run::Settings;
use rotorsweep_reproduce::studies::hysteresis::{hysteresis_study, HYSTERESIS_DIAGRAMS};
use rotorsweep_reproduce::studies::refinement::{refine_spec, refinement_study, QUICK_RANGE};
use rotorsweep_spec::AxisParam;

const QUICK: Settings = Settings { quick: true };

fn pool() -> ThreadPool {
    rayon::ThreadPoolBuilder::new().build().unwrap()
}

fn chain(params: &[rotorsweep_kernel::PointParams]) -> Vec<PointResult> {
    compute_chain(params, None)
        .unwrap()
        .into_iter()
        .map(|(r, _)| r)
        .collect()
}

#[test]
fn branch_comparison_of_chains_up_and_down_is_the_direct_comparison_of_their_results() {
    let pool = pool();
    let study = hysteresis_study(&pool, QUICK).unwrap();
    assert_eq!(study.sweeps.len(), HYSTERESIS_DIAGRAMS.len());
    let tol = Tolerance::default();
    for s in &study.sweeps {
        // The chains, recomputed here: up in ascending s, down in descending s.
        assert_eq!(s.up, chain(&s.params), "{}", s.preset);
        let mut reversed = s.params.clone();
        reversed.reverse();
        let mut down = chain(&reversed);
        down.reverse();
        assert_eq!(s.down, down, "{}", s.preset);
        // The first up point starts from rest: the plain point.
        assert_eq!(s.up[0], compute_point(&s.params[0]));

        // A value is compared unless a branch restarted there: the up chain after any
        // diverged point below it, the down chain after any diverged point above it.
        let gone = |r: &PointResult| matches!(r.status, Status::Diverged { .. });
        let n = s.xs.len();
        let restarted: Vec<bool> = (0..n)
            .map(|i| s.up[..i].iter().any(gone) || s.down[i + 1..].iter().any(gone))
            .collect();
        let differ: Vec<bool> = s
            .up
            .iter()
            .zip(&s.down)
            .zip(&restarted)
            .map(|((u, d), r)| !r && !same_attractor(&Signature::of(u), &Signature::of(d), &tol))
            .collect();
        let in_intervals: Vec<bool> =
            s.xs.iter()
                .map(|x| {
                    s.intervals
                        .iter()
                        .any(|iv| iv.pairs.iter().any(|p| p.value == *x))
                })
                .collect();
        assert_eq!(in_intervals, differ, "{}", s.preset);
        assert_eq!(s.restarted, restarted.iter().filter(|r| **r).count());
        assert_eq!(s.same + s.differing() + s.restarted, s.xs.len());
        // Each interval is a maximal run of neighbouring differing values.
        for iv in &s.intervals {
            let first = s.xs.iter().position(|x| *x == iv.first).unwrap();
            let last = s.xs.iter().position(|x| *x == iv.last).unwrap();
            assert_eq!(last + 1 - first, iv.pairs.len());
            assert!(first == 0 || !differ[first - 1]);
            assert!(last + 1 == differ.len() || !differ[last + 1]);
        }
    }
}

#[test]
fn the_hysteresis_section_is_written_from_computed_numbers() {
    let pool = pool();
    let study = hysteresis_study(&pool, QUICK).unwrap();
    let b = study.basins.as_ref().expect("a basin map");
    assert_eq!(b.results.len(), b.x0.len() * b.y0.len());
    assert_eq!(b.ids.len(), b.results.len());
    let counted: u64 = b.attractors.iter().map(|a| a.count).sum();
    assert_eq!(counted as usize, b.results.len());
    let shares: f64 = (0..b.attractors.len()).map(|i| b.share(i)).sum();
    assert!((shares - 1.0).abs() < 1e-12);
    // Each start's attractor is its set's group: the groups of the starts in reverse order
    // are the same, and two starts share an id only when a chain of starts one attractor
    // (`same_attractor`) links them.
    let tol = Tolerance::default();
    let sets: Vec<Signature> = b.results.iter().map(Signature::of).collect();
    let reversed: Vec<Signature> = sets.iter().rev().cloned().collect();
    let g = Attractors::group(&reversed, &tol);
    assert_eq!(g.attractors, b.attractors);
    let n = sets.len();
    for (i, &id) in b.ids.iter().enumerate() {
        assert_eq!(g.ids[n - 1 - i], id);
    }
    for i in 0..n {
        for j in 0..n {
            if same_attractor(&sets[i], &sets[j], &tol) {
                assert_eq!(b.ids[i], b.ids[j], "starts {i} and {j}");
            }
        }
    }
    // The map sits on one of the diagrams' values.
    let sweep = study.sweeps.iter().find(|s| s.preset == b.preset).unwrap();
    assert!(sweep.xs.contains(&b.s()));
    let points: usize = study.sweeps.iter().map(|s| 2 * s.xs.len()).sum();
    assert_eq!(study.points, points + b.results.len());

    let mut md = String::new();
    study.section(&mut md);
    assert!(md.contains("### Hysteresis: the diagrams continued up and down in s"));
    assert!(md.contains("**Conclusions.**"));
    assert!(md.contains("**Basin map at s = "));
    for s in &study.sweeps {
        let row = format!(
            "| [Fig. {}](#{}) | {} | {} | {} | {} | {} | {} |",
            s.preset.trim_start_matches("fig"),
            s.preset,
            s.label(),
            s.xs.len(),
            s.same,
            s.differing(),
            s.restarted,
            s.intervals.len()
        );
        assert!(md.contains(&row), "missing {row}\n{md}");
    }
    let starts = format!(
        "the {} starts of the basin map go to {} attractor",
        b.results.len(),
        b.attractors.len()
    );
    assert!(md.contains(&starts), "{starts}\n{md}");
    if std::env::var_os("SHOW_HYSTERESIS").is_some() {
        eprintln!("{md}");
    }
}

#[test]
fn refined_brackets_are_brackets_of_the_uniform_sweep_on_a_small_range() {
    let pool = pool();
    let study = refinement_study(&pool, QUICK, QUICK_RANGE).unwrap();
    // The uniform sweep recomputed here, one point at a time on the scalar path, at every
    // lattice position in s order.
    let spec = refine_spec(QUICK, QUICK_RANGE).unwrap();
    let m = spec.refine_steps().unwrap();
    let n = spec.point_count() as u64;
    assert_eq!(m, 10);
    let lattice: Vec<(f64, RegimeKind)> = (0..=(n - 1) * m)
        .map(|q| {
            let s = spec.lattice_value(q);
            let mut p = spec.point(0);
            AxisParam::S.apply(&mut p.model, s);
            (s, compute_point(&p).regime.kind)
        })
        .collect();
    let brackets: Vec<(f64, f64)> = lattice
        .windows(2)
        .filter(|w| w[0].1 != w[1].1)
        .map(|w| (w[0].0, w[1].0))
        .collect();
    let uniform: Vec<(f64, f64)> = study.uniform.iter().map(|b| (b.lo, b.hi)).collect();
    assert_eq!(uniform, brackets);
    assert!(!study.refined.is_empty(), "the quick range has boundaries");
    for b in &study.refined {
        assert!(
            brackets.contains(&(b.lo, b.hi)),
            "{b:?} is no uniform bracket"
        );
    }
    let missed: Vec<(f64, f64)> = brackets
        .iter()
        .filter(|u| !study.refined.iter().any(|b| (b.lo, b.hi) == **u))
        .copied()
        .collect();
    let listed: Vec<(f64, f64)> = study
        .missed
        .iter()
        .map(|m| (m.bracket.lo, m.bracket.hi))
        .collect();
    assert_eq!(listed, missed);
    assert!(study.not_uniform.is_empty() && study.wide == 0 && study.result_mismatches == 0);
    assert_eq!(study.uniform_points, lattice.len());
    assert!(study.refined_points < study.uniform_points);
    assert!(study.refined_points >= n as usize);

    let mut md = String::new();
    study.section(&mut md);
    assert!(md.contains("### Boundary refinement against a uniform sweep"));
    assert!(md.contains(&format!(
        "{:.1}% of the uniform sweep's {} points",
        100.0 * study.fraction(),
        study.uniform_points
    )));
}

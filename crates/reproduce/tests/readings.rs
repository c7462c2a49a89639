//! The readings study under `--quick` settings: section 4's reading put back reproduces the main
//! report's scores exactly (the study scores the way the report does), and the alternate
//! reading's section has both readings' scores and every implied interval, each reading's count
//! checked against fig. 1's points counted here.

use rayon::ThreadPool;
use rotorsweep_reproduce::paper::{self, Stated};
use rotorsweep_reproduce::regimes::condense;
use rotorsweep_reproduce::report::{SingleFigure, SweepFigure};
use rotorsweep_reproduce::run::{
    compute_singles, compute_sweep, single_point, sweep_points, Grid, Settings,
};
use rotorsweep_reproduce::studies::evaluate;
use rotorsweep_reproduce::studies::readings::{readings_study, Reading, IMPLIED};

const QUICK: Settings = Settings { quick: true };

fn pool() -> ThreadPool {
    rayon::ThreadPoolBuilder::new().build().unwrap()
}

/// A diagram as the main report computes it (lib.rs's run).
fn sweep_figure(pool: &ThreadPool, name: &str) -> SweepFigure {
    let (param, params) = sweep_points(name, QUICK, Grid::Preset).unwrap();
    let sweep = compute_sweep(pool, param, params);
    let first = sweep.params[0].model;
    let statements = paper::statements_for(name, first.s, first.alpha);
    let eval = evaluate(pool, &sweep, &statements);
    SweepFigure {
        figure: paper::figure(name).unwrap(),
        file: paper::file_name(name),
        blocks: condense(&sweep.kinds(), 2),
        min_run: 2,
        sweep,
        eval,
    }
}

/// Single-point figures as the main report computes them.
fn single_figures(pool: &ThreadPool, names: &[&str]) -> Vec<SingleFigure> {
    let params: Vec<_> = names
        .iter()
        .map(|n| single_point(n, QUICK).unwrap())
        .collect();
    names
        .iter()
        .zip(compute_singles(pool, &params))
        .map(|(n, s)| SingleFigure::new(paper::figure(n).unwrap(), paper::file_name(n), s))
        .collect()
}

#[test]
fn section_4s_reading_put_back_reproduces_the_main_reports_scores_exactly() {
    let pool = pool();
    let sweeps = [sweep_figure(&pool, "fig1"), sweep_figure(&pool, "fig27b")];
    let singles = single_figures(&pool, &["fig6", "fig29"]);
    let study = readings_study(&pool, &sweeps, &singles, Reading::section_4()).unwrap();
    assert_eq!(study.diagrams.len(), 2);
    for (d, fig) in study.diagrams.iter().zip(&sweeps) {
        assert_eq!(d.preset, fig.figure.preset);
        assert_eq!(d.alternate.params, fig.sweep.params, "{}", d.preset);
        assert_eq!(d.alternate.results, fig.sweep.results, "{}", d.preset);
        assert_eq!(d.alternate_eval.score, fig.eval.score, "{}", d.preset);
        assert_eq!(d.alternate_eval.comparisons, fig.eval.comparisons);
        assert_eq!(d.distance.same_regime, d.distance.points);
    }
    assert!(study.diagrams[0].default_eval.score.statements > 0);
    for (s, fig) in study.singles.iter().zip(&singles) {
        assert_eq!(s.alternate, fig.result, "{}", s.preset);
    }
    assert_eq!(study.totals(false), study.totals(true));
    // Under one reading both columns of every implied interval are the same count.
    assert_eq!(study.intervals.len(), IMPLIED.len());
    for r in &study.intervals {
        for c in r.candidates.iter().chain(&r.our_block) {
            assert_eq!(c.default, c.alternate);
        }
    }
}

#[test]
fn the_alternate_reading_has_both_scores_and_every_implied_interval() {
    let pool = pool();
    let sweeps = [sweep_figure(&pool, "fig1"), sweep_figure(&pool, "fig27b")];
    let singles = single_figures(&pool, &["fig6", "fig29"]);
    let reading = Reading::figs_22_to_26().unwrap();
    let study = readings_study(&pool, &sweeps, &singles, reading).unwrap();

    // zeta and beta of figs. 22-26 everywhere, except that fig. 27 and fig. 29 keep their beta.
    let fig1 = &study.diagrams[0];
    assert!(fig1
        .alternate
        .params
        .iter()
        .all(|p| p.model.zeta == 0.06 && p.model.beta == 0.3));
    let fig27 = &study.diagrams[1];
    for (a, d) in fig27.alternate.params.iter().zip(&fig27.default.params) {
        assert_eq!((a.model.zeta, a.model.beta), (0.06, d.model.beta));
    }
    assert_eq!(study.singles[1].params.model.beta, 0.4);
    assert_eq!(study.singles[0].params.model.beta, 0.3);
    assert_ne!(fig1.alternate.results, fig1.default.results);
    let points: usize = study
        .diagrams
        .iter()
        .map(|d| d.alternate.params.len() + d.alternate_eval.at_points.iter().flatten().count())
        .sum();
    assert_eq!(study.points, points + study.singles.len());

    // Each reading of an implied interval counts fig. 1's points inside it, as counted here.
    let count =
        |xs: &[f64], kinds: &[rotorsweep_kernel::RegimeKind], lo: f64, hi: f64, r: Stated| {
            let inside: Vec<_> = xs
                .iter()
                .zip(kinds)
                .filter(|(x, _)| **x >= lo - 1e-9 && **x <= hi + 1e-9)
                .collect();
            let agreeing = inside.iter().filter(|(_, k)| **k == r.as_kind()).count();
            (agreeing, inside.len())
        };
    assert_eq!(study.intervals.len(), 3);
    let default_kinds = fig1.default.kinds();
    let alternate_kinds = fig1.alternate.kinds();
    for (r, iv) in study.intervals.iter().zip(IMPLIED) {
        assert_eq!(r.interval.label, iv.label);
        // At least every pair of the text's own ends with lo < hi.
        let text_pairs = iv
            .lo
            .iter()
            .flat_map(|a| iv.hi.iter().filter(move |b| a.value < b.value))
            .count();
        assert!(r.candidates.len() >= text_pairs, "{}", iv.label);
        for c in r.candidates.iter().chain(&r.our_block) {
            let d = count(&fig1.default.xs, &default_kinds, c.lo, c.hi, iv.regime);
            let a = count(&fig1.alternate.xs, &alternate_kinds, c.lo, c.hi, iv.regime);
            assert_eq!((c.default.agreeing, c.default.points), d, "{iv:?}");
            assert_eq!((c.alternate.agreeing, c.alternate.points), a, "{iv:?}");
            assert_eq!(
                c.fig1_score.statements,
                fig1.default_eval.score.statements + usize::from(d.1 > 0)
            );
        }
    }

    let mut md = String::new();
    study.section(&mut md);
    for needle in [
        "### The paper's other possible readings",
        "section 4: score",
        "zeta = 0.06, beta = 0.3: score",
        "**The intervals the paper implies.**",
        "![fig. 1 with zeta = 0.06, beta = 0.3](figures/study-readings.png)",
    ] {
        assert!(md.contains(needle), "missing {needle}");
    }
    for iv in IMPLIED {
        assert!(md.contains(&format!("*{}*", iv.label)), "{}", iv.label);
        assert!(md.contains(&format!("For {} (", iv.label)), "{}", iv.label);
    }
    if std::env::var_os("SHOW_READINGS").is_some() {
        eprintln!("{md}");
    }
    let d = study.totals(false);
    let a = study.totals(true);
    let verdict = format!(
        "{} with {} (statements: {}, single-point figures: {};",
        reading.label(),
        a.agreeing(),
        a.majority,
        a.singles_same
    );
    assert!(md.contains(&verdict), "{verdict}\n{md}");
    assert!(d.statements == a.statements && d.statements > 0);
}

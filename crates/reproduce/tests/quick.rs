//! `rotorsweep reproduce --quick` end to end: every figure file is written as a real PNG, the
//! report exists, links every figure, and every table row has all its cells filled.

use std::path::Path;

use rotorsweep_reproduce::paper::{file_name, FIGURES};
use rotorsweep_reproduce::{run, ReproduceError, ReproduceOptions};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() > 1000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
    assert_eq!(bytes[..8], PNG_SIGNATURE, "{} is not a PNG", path.display());
    // The IHDR chunk follows the signature: width and height, both nonzero.
    assert_eq!(&bytes[12..16], b"IHDR", "{}", path.display());
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert!(w > 0 && h > 0, "{}: {w}x{h}", path.display());
    assert!(
        bytes.ends_with(&[0xae, 0x42, 0x60, 0x82]),
        "{}: no IEND",
        path.display()
    );
}

/// The cells of every markdown table row (separator rows excluded).
fn table_rows(md: &str) -> Vec<(usize, Vec<String>)> {
    md.lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with('|'))
        .filter(|(_, l)| !l.starts_with("|---"))
        .map(|(i, l)| {
            let inner = l.trim().trim_start_matches('|').trim_end_matches('|');
            // Split on pipes that are not escaped.
            let mut cells = Vec::new();
            let mut cur = String::new();
            let mut prev = ' ';
            for c in inner.chars() {
                if c == '|' && prev != '\\' {
                    cells.push(cur.trim().to_owned());
                    cur.clear();
                } else {
                    cur.push(c);
                }
                prev = c;
            }
            cells.push(cur.trim().to_owned());
            (i + 1, cells)
        })
        .collect()
}

#[test]
fn quick_reproduction_writes_every_figure_and_fills_every_table() {
    let dir = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let summary = run(&ReproduceOptions {
        out: dir.path().to_path_buf(),
        figures: None,
        quick: true,
        threads: None,
        server: None,
        token: None,
        carry_operator: None,
    })
    .expect("quick reproduction runs");
    eprintln!("quick reproduction: {:.1} s", t.elapsed().as_secs_f64());

    for fig in FIGURES {
        let path = dir.path().join("figures").join(file_name(fig.preset));
        assert_png(&path);
        assert!(
            summary.figures.contains(&path),
            "{} not in the summary",
            path.display()
        );
    }
    for study in [
        "study-friction.png",
        "study-damping.png",
        "study-operator.png",
        "study-readings.png",
        "study-hysteresis-fig1.png",
        "study-hysteresis-fig3.png",
        "study-hysteresis-fig26.png",
        "study-basins.png",
    ] {
        assert_png(&dir.path().join("figures").join(study));
    }

    let md = std::fs::read_to_string(dir.path().join("REPRODUCTION.md")).unwrap();
    assert_eq!(summary.report, dir.path().join("REPRODUCTION.md"));
    for fig in FIGURES {
        let link = format!("(figures/{})", file_name(fig.preset));
        assert!(md.contains(&link), "the report does not link {link}");
    }
    assert!(!md.contains("TODO"), "the report contains TODO");
    let rows = table_rows(&md);
    assert!(rows.len() > 100, "only {} table rows", rows.len());
    let mut widths: Option<usize> = None;
    for (line, cells) in &rows {
        for c in cells {
            assert!(!c.is_empty(), "line {line}: an empty cell in {cells:?}");
            let bad = c.contains("NaN")
                || c.split(|ch: char| ch.is_whitespace() || ch == ',')
                    .any(|w| w == "inf" || w == "-inf" || w == "+inf");
            assert!(!bad, "line {line}: {cells:?}");
        }
        // A header row sets the width its table's rows must have.
        if widths.is_none_or(|w| w != cells.len()) {
            let next_is_sep = md.lines().nth(*line).is_some_and(|l| l.starts_with("|---"));
            assert!(
                next_is_sep,
                "line {line}: {} cells, table has {widths:?}",
                cells.len()
            );
            widths = Some(cells.len());
        }
    }
    // Every section the issue asks for is there.
    for heading in [
        "## The paper's missing and questionable inputs",
        "### Which friction coefficient f matches the paper",
        "### The damping scale of eq. 12",
        "### CFE-Euler order 10 against Gruenwald-Letnikov and other orders",
        "### The time step: fig. 1 against fig. 2",
        "### The paper's other possible readings",
        "**The intervals the paper implies.**",
        "### Hysteresis: the diagrams continued up and down in s",
        "**Basin map at s = ",
        "### Boundary refinement against a uniform sweep",
    ] {
        assert!(md.contains(heading), "missing {heading}");
    }
}

#[test]
fn a_figure_selection_writes_only_those_and_skips_the_studies() {
    let dir = tempfile::tempdir().unwrap();
    let summary = run(&ReproduceOptions {
        out: dir.path().to_path_buf(),
        figures: Some(vec!["fig04".into(), "fig12".into()]),
        quick: true,
        threads: Some(1),
        server: None,
        token: None,
        carry_operator: None,
    })
    .unwrap();
    let names: Vec<String> = summary
        .figures
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["fig12a.png", "fig12b.png", "fig12c.png", "fig04.png"]
    );
    let md = std::fs::read_to_string(&summary.report).unwrap();
    assert!(md.contains("The studies were skipped"));
}

#[test]
fn unknown_figures_and_unusable_servers_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let opts = ReproduceOptions {
        out: dir.path().to_path_buf(),
        figures: Some(vec!["fig30".into()]),
        quick: true,
        threads: None,
        server: None,
        token: None,
        carry_operator: None,
    };
    assert!(matches!(run(&opts), Err(ReproduceError::UnknownFigure(f)) if f == "fig30"));
    let opts = ReproduceOptions {
        figures: None,
        server: Some("http://127.0.0.1:1".into()),
        ..opts
    };
    let e = run(&opts).unwrap_err();
    assert!(matches!(e, ReproduceError::NoToken), "{e}");
    // A server that does not answer is an error that names it, not a hang or a panic.
    let opts = ReproduceOptions {
        token: Some("rs_x".into()),
        figures: Some(vec!["fig4".into()]),
        ..opts
    };
    let e = run(&opts).unwrap_err();
    assert!(matches!(e, ReproduceError::Server(_)), "{e}");
    assert!(e.to_string().contains("127.0.0.1:1"), "{e}");
}

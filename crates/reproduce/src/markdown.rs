//! Markdown helpers of the report: tables, number formats, a conclusions paragraph.

use std::fmt::Write as _;

/// A swept value as the report writes it: at most 4 decimals, no trailing zeros.
pub fn fmt_x(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// An LLE to 4 decimals, or why there is none.
pub fn fmt_lle(l: Option<f64>) -> String {
    match l {
        Some(v) => format!("{v:.4}"),
        None => "none (diverged)".into(),
    }
}

/// A share as a whole percentage.
pub fn fmt_pct(x: f64) -> String {
    format!("{:.0}%", 100.0 * x)
}

/// A markdown table. Empty cells are written as "none" so that no cell is ever blank, and
/// pipes inside cells are escaped.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let cell = |c: &str| {
        let c = c.trim();
        if c.is_empty() {
            "none".to_owned()
        } else {
            c.replace('|', "\\|")
        }
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| {} |",
        header
            .iter()
            .map(|h| cell(h))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(
        out,
        "|{}|",
        header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} |",
            r.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
        );
    }
    out
}

/// A study's "Conclusions." paragraph: one bullet per sentence.
pub fn conclusions(o: &mut String, sentences: &[String]) {
    let _ = writeln!(o, "**Conclusions.**\n");
    for s in sentences {
        let _ = writeln!(o, "- {s}");
    }
    o.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_cells_are_never_written() {
        let t = table(&["a", "b"], &[vec!["".into(), "x|y".into()]]);
        assert!(t.contains("| none | x\\|y |"), "{t}");
    }

    #[test]
    fn swept_values_print_without_float_noise() {
        assert_eq!(fmt_x(0.1 + 370.0 * 0.003), "1.21");
        assert_eq!(fmt_x(2.0), "2");
        assert_eq!(fmt_x(0.0345), "0.0345");
    }
}

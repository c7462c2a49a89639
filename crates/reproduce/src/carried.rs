//! A study's section carried from an earlier report instead of recomputed
//! (`--carry-operator FILE`).
//!
//! The operator study (Gruenwald-Letnikov with full memory against CFE orders) is most of a
//! full regeneration's time, and its inputs are the kernel's operators and fig. 1's
//! statements, which a change elsewhere in the report does not touch. When a regeneration
//! cannot afford it, its section is copied verbatim from the earlier report, and the new
//! report's header says so, with the stage's time in that run: nothing is presented as
//! computed that was not.

use std::path::{Path, PathBuf};

use crate::error::ReproduceError;

/// A section carried from an earlier report.
#[derive(Clone, Debug, PartialEq)]
pub struct Carried {
    /// The earlier report.
    pub from: PathBuf,
    /// The section, from its heading to the next heading of its level, verbatim.
    pub section: String,
    /// Its first conclusion (the summary's finding).
    pub finding: String,
    /// The stage's wall time in the earlier run, if its stage table lists it.
    pub seconds: Option<f64>,
}

/// Carries the section under `heading` (a whole line, "### ...") and the stage `stage` of the
/// report `from`.
pub fn carry(from: &Path, heading: &str, stage: &str) -> Result<Carried, ReproduceError> {
    let text = std::fs::read_to_string(from).map_err(|source| ReproduceError::Io {
        path: from.to_path_buf(),
        source,
    })?;
    let missing = |what: &str| ReproduceError::Carry(format!("{}: {what}", from.display()));
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| *l == heading)
        .ok_or_else(|| missing(&format!("no section {heading:?}")))?;
    let end = lines[start + 1..]
        .iter()
        .position(|l| l.starts_with("### ") || l.starts_with("## "))
        .map_or(lines.len(), |i| start + 1 + i);
    let section = &lines[start..end];
    let conclusions = section
        .iter()
        .position(|l| *l == "**Conclusions.**")
        .ok_or_else(|| missing("the section has no conclusions"))?;
    let finding = section[conclusions..]
        .iter()
        .find_map(|l| l.strip_prefix("- "))
        .ok_or_else(|| missing("the section's conclusions are empty"))?;
    let row = format!("| {stage} | ");
    let seconds = lines
        .iter()
        .find_map(|l| l.strip_prefix(row.as_str()))
        .and_then(|rest| rest.trim_end_matches('|').trim().parse::<f64>().ok());
    Ok(Carried {
        from: from.to_path_buf(),
        section: section.join("\n").trim_end().to_owned() + "\n\n",
        finding: finding.to_owned(),
        seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_section_is_carried_verbatim_with_its_finding_and_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("earlier-report");
        std::fs::write(
            &path,
            "| stage | wall time (s) |\n|---|---|\n| study: operator | 502.6 |\n\n## Studies\n\n### Op\n\ntext\n\n**Conclusions.**\n\n- first.\n- second.\n\n### Next\n",
        )
        .unwrap();
        let c = carry(&path, "### Op", "study: operator").unwrap();
        assert_eq!(c.finding, "first.");
        assert_eq!(c.seconds, Some(502.6));
        assert!(c.section.starts_with("### Op\n") && c.section.contains("- second."));
        assert!(!c.section.contains("Next"));
        assert!(carry(&path, "### None", "x").is_err());
    }
}

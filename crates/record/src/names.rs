//! The words and codes of a result's status and regime: the JSON and CSV values, the stored
//! column values and the one-byte codes of the binary forms, all from these tables.

use rotorsweep_kernel::{RegimeKind, Status};

use crate::RecordError;

/// The status words: "ok", "diverged" (and "failed" for a point that has no result).
pub const STATUS_OK: &str = "ok";
/// A run that left the divergence radius.
pub const STATUS_DIVERGED: &str = "diverged";
/// A point that used up its retries: it has an error, not a result.
pub const STATUS_FAILED: &str = "failed";

/// The word of a status.
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Ok => STATUS_OK,
        Status::Diverged { .. } => STATUS_DIVERGED,
    }
}

/// The regime kinds' words in code order: a kind's code (binary forms) is its position here.
pub const REGIME_NAMES: [&str; 4] = ["periodic", "quasi-periodic", "chaotic", "diverged"];

/// The word of a regime kind ("periodic" for every period: the period is a field of its own).
pub fn regime_name(kind: RegimeKind) -> &'static str {
    REGIME_NAMES[usize::from(regime_code(kind))]
}

/// The one-byte code of a regime kind: its position in [`REGIME_NAMES`].
pub fn regime_code(kind: RegimeKind) -> u8 {
    match kind {
        RegimeKind::Periodic(_) => 0,
        RegimeKind::QuasiPeriodic => 1,
        RegimeKind::Chaotic => 2,
        RegimeKind::Diverged => 3,
    }
}

/// The period of a periodic kind, None for the others.
pub fn regime_period(kind: RegimeKind) -> Option<usize> {
    match kind {
        RegimeKind::Periodic(p) => Some(p),
        _ => None,
    }
}

/// The kind of a code and a period (the inverse of [`regime_code`] and [`regime_period`]): a
/// periodic kind needs its period, which is at least 1.
pub fn regime_from_code(code: u8, period: Option<usize>) -> Result<RegimeKind, RecordError> {
    match (code, period) {
        (0, Some(p)) if p >= 1 => Ok(RegimeKind::Periodic(p)),
        (0, p) => Err(RecordError::at(
            "regime.period",
            format!("a periodic regime has a period of at least 1, not {p:?}"),
        )),
        (1, _) => Ok(RegimeKind::QuasiPeriodic),
        (2, _) => Ok(RegimeKind::Chaotic),
        (3, _) => Ok(RegimeKind::Diverged),
        (c, _) => Err(RecordError::at(
            "regime.kind",
            format!("regime code {c} is none of 0..={}", REGIME_NAMES.len() - 1),
        )),
    }
}

/// The kind named `name` with `period` (the inverse of [`regime_name`] and [`regime_period`]).
pub fn regime_from_name(name: &str, period: Option<usize>) -> Result<RegimeKind, RecordError> {
    match REGIME_NAMES.iter().position(|n| *n == name) {
        Some(code) => regime_from_code(code as u8, period),
        None => Err(RecordError::at(
            "regime.kind",
            format!(
                "must be \"periodic\", \"quasi-periodic\", \"chaotic\" or \"diverged\", got \
                 {name:?}"
            ),
        )),
    }
}

/// The stored form of a word read back as the static one (None for a word of no table).
pub fn static_regime_name(name: &str) -> Option<&'static str> {
    REGIME_NAMES.iter().copied().find(|n| *n == name)
}

/// [`static_regime_name`] for the status words of a result.
pub fn static_status_name(name: &str) -> Option<&'static str> {
    [STATUS_OK, STATUS_DIVERGED]
        .into_iter()
        .find(|n| *n == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_round_trips_by_name_and_by_code() {
        for kind in [
            RegimeKind::Periodic(1),
            RegimeKind::Periodic(16),
            RegimeKind::QuasiPeriodic,
            RegimeKind::Chaotic,
            RegimeKind::Diverged,
        ] {
            let p = regime_period(kind);
            assert_eq!(regime_from_name(regime_name(kind), p).unwrap(), kind);
            assert_eq!(regime_from_code(regime_code(kind), p).unwrap(), kind);
            assert_eq!(
                static_regime_name(regime_name(kind)),
                Some(regime_name(kind))
            );
        }
    }

    #[test]
    fn a_periodic_kind_needs_a_period() {
        assert!(regime_from_name("periodic", None).is_err());
        assert!(regime_from_code(0, Some(0)).is_err());
        assert!(regime_from_code(4, None).is_err());
        assert!(regime_from_name("Periodic", Some(1)).is_err());
        assert_eq!(static_status_name("failed"), None);
    }
}

//! The spec's error type.

use std::fmt;

/// What is wrong with a spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SpecErrorKind {
    /// Not JSON, or JSON of the wrong shape (unknown field, wrong type).
    Syntax,
    /// A value outside its allowed range.
    OutOfRange,
    /// More points than the limit allows.
    TooManyPoints,
    /// A preset name that does not exist.
    UnknownPreset,
}

/// A spec error: its kind, the field at fault (dotted path such as `model.alpha`), and a
/// message that says what is allowed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecError {
    /// The kind of problem.
    pub kind: SpecErrorKind,
    /// The dotted path of the field at fault, if one is.
    pub field: Option<String>,
    /// A one-line human-readable message.
    pub message: String,
}

impl SpecError {
    /// A new error.
    pub fn new(kind: SpecErrorKind, field: Option<&str>, message: impl Into<String>) -> SpecError {
        SpecError {
            kind,
            field: field.map(str::to_owned),
            message: message.into(),
        }
    }

    /// The API error code for this kind: "invalid_json", "out_of_range", "too_many_points",
    /// "unknown_preset".
    pub fn code(&self) -> &'static str {
        match self.kind {
            SpecErrorKind::Syntax => "invalid_json",
            SpecErrorKind::OutOfRange => "out_of_range",
            SpecErrorKind::TooManyPoints => "too_many_points",
            SpecErrorKind::UnknownPreset => "unknown_preset",
        }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{field}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for SpecError {}

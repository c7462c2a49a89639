//! The one error of reading a record back: what is wrong and, where it is one field, which.

/// A record, or a part of one, that cannot be read back (a damaged row, a hostile body).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct RecordError {
    /// The field at fault, in the form's own words (`regime.kind`, `poincare.x[3]`), if one is.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl RecordError {
    /// An error of the whole record.
    pub fn new(message: impl Into<String>) -> RecordError {
        RecordError {
            field: None,
            message: message.into(),
        }
    }

    /// An error of one field.
    pub fn at(field: impl Into<String>, message: impl Into<String>) -> RecordError {
        RecordError {
            field: Some(field.into()),
            message: message.into(),
        }
    }
}

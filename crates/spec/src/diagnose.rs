//! JSON -> `JobSpec` with errors that name the field at fault.
//!
//! serde_json's derive errors say what is wrong ("unknown field `x`", "invalid type") but not
//! where; serde_path_to_error follows the deserialiser down the spec's own serde derives and
//! records where it was when one failed (`model.alpha`, `sweep[1].values[3]`). The spec's
//! shape is written once, in its types: nothing here repeats a field.

use serde_path_to_error::{Path, Segment};

use crate::error::{SpecError, SpecErrorKind};
use crate::spec::JobSpec;

/// Parses JSON text into an unvalidated spec, straight into the typed form (no `Value` tree,
/// so a large body costs its own size once). A syntax error keeps its line and column; any
/// other names the field at fault.
pub(crate) fn from_json(json: &str) -> Result<JobSpec, SpecError> {
    let mut de = serde_json::Deserializer::from_str(json);
    let spec: JobSpec =
        serde_path_to_error::deserialize(&mut de).map_err(|e| fault(Some(e.path()), e.inner()))?;
    // Trailing characters after the spec.
    de.end().map_err(|e| fault(None, &e))?;
    Ok(spec)
}

/// The error of a failed parse: a syntax error as "invalid JSON" with its position and no
/// field; a shape error (unknown field, wrong type, missing field) at the path where it
/// happened, a missing field named in the path itself (`sweep[0].param`).
fn fault(path: Option<&Path>, e: &serde_json::Error) -> SpecError {
    let message = one_line(&e.to_string());
    if e.is_syntax() || e.is_eof() {
        return SpecError::new(
            SpecErrorKind::Syntax,
            None,
            format!("invalid JSON: {message}"),
        );
    }
    // serde's derives read a struct from an array too (its fields in order): a spec that is an
    // array is refused as such, not at its first element.
    if path.is_some_and(|p| matches!(p.iter().next(), Some(Segment::Seq { .. }))) {
        return SpecError::new(
            SpecErrorKind::Syntax,
            None,
            "invalid spec: expected a JSON object, got an array",
        );
    }
    // The root's path is written ".": no field.
    let mut field = path
        .map(|p| p.to_string())
        .filter(|p| p != "." && !p.is_empty());
    if let Some(missing) = missing_field(&message) {
        field = Some(match field {
            Some(p) => format!("{p}.{missing}"),
            None => missing.to_owned(),
        });
    }
    SpecError::new(SpecErrorKind::Syntax, field.as_deref(), message)
}

/// The name in serde's "missing field `name`" message.
fn missing_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("missing field `")?;
    rest.split('`').next()
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

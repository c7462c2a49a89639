//! The result fields of the API's point object (docs/api.md "point object"), written and read
//! back bitwise:
//!
//! ```text
//! "status": "ok" | "diverged", "diverged_at_period": n | null,
//! "poincare": {"x": [...], "xdot": [...], "y": [...], "ydot": [...]},
//! "regime": {"kind", "label", "period", "best_period", "period_residual", "stretching", "lle"},
//! "lle": v | null, "max_r": v, "rub_fraction": v,
//! "convergence": {"periods": n, "residual": v | null, "converged": b}   (convergence mode only)
//! ```
//!
//! Floats are written by serde_json (shortest round-trip form) and read back with its
//! `float_roundtrip` parser, so [`result_from_json`] of [`result_fields`] is the kernel's result
//! bitwise. JSON has no NaN or infinity: a kernel result is finite, and a non-finite number is
//! written as null (and refused on reading). The readers of single fields ([`get`], [`as_f64`],
//! ...) name the field at fault by its path; the spec crate reads a point's `params` with them.

use rotorsweep_kernel::{Convergence, Poincare, PointResult, Regime, Status};
use serde_json::{json, Map, Value};

use crate::names::{regime_from_name, regime_name, regime_period, status_name};
use crate::RecordError;

/// A float as JSON: null unless finite.
pub fn num(v: f64) -> Value {
    if v.is_finite() {
        Value::from(v)
    } else {
        Value::Null
    }
}

/// An optional float as JSON: null when absent or not finite.
pub fn opt_num(v: Option<f64>) -> Value {
    v.map_or(Value::Null, num)
}

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

/// The `regime` object of a result.
pub fn regime_json(r: &Regime) -> Value {
    json!({
        "kind": regime_name(r.kind),
        "label": r.kind.label(),
        "period": regime_period(r.kind),
        "best_period": r.best_period.map(|(p, _)| p),
        "period_residual": r.best_period.map_or(Value::Null, |(_, res)| num(res)),
        "stretching": opt_num(r.stretching),
        "lle": opt_num(r.lle),
    })
}

/// The `poincare` object of a result.
pub fn poincare_json(p: &Poincare) -> Value {
    json!({
        "x": floats(&p.x),
        "xdot": floats(&p.xdot),
        "y": floats(&p.y),
        "ydot": floats(&p.ydot),
    })
}

/// Sets the result fields of a point object in `v` (an object), all but `poincare`.
pub fn result_fields(v: &mut Map<String, Value>, r: &PointResult) {
    let diverged_at = match r.status {
        Status::Ok => Value::Null,
        Status::Diverged { period } => json!(period),
    };
    v.insert("status".into(), json!(status_name(r.status)));
    v.insert("diverged_at_period".into(), diverged_at);
    v.insert("regime".into(), regime_json(&r.regime));
    v.insert("lle".into(), opt_num(r.lle));
    v.insert("max_r".into(), num(r.max_r));
    v.insert("rub_fraction".into(), num(r.rub_fraction));
    // Only a point of the convergence mode has the field: a plain point's object is as before.
    if let Some(c) = &r.convergence {
        v.insert("convergence".into(), convergence_json(c));
    }
}

/// The `convergence` object of a result of the convergence mode.
pub fn convergence_json(c: &Convergence) -> Value {
    json!({
        "periods": c.periods,
        "residual": opt_num(c.residual),
        "converged": c.converged,
    })
}

fn convergence_from_json(v: &Value) -> Result<Convergence, RecordError> {
    let o = as_object(v, "convergence")?;
    let p = "convergence";
    let converged = get(o, p, "converged")?
        .as_bool()
        .ok_or_else(|| bad("convergence.converged", "expected true or false"))?;
    Ok(Convergence {
        periods: as_usize(get(o, p, "periods")?, "convergence.periods")?,
        residual: opt_f64(get(o, p, "residual")?, "convergence.residual")?,
        converged,
    })
}

/// The result fields of a failed point: no rows, and nulls for the regime and the numbers.
pub fn failed_fields(v: &mut Map<String, Value>, message: &str) {
    v.insert("status".into(), json!(crate::names::STATUS_FAILED));
    v.insert("error".into(), json!(message));
    v.insert("diverged_at_period".into(), Value::Null);
    v.insert("poincare".into(), poincare_json(&Poincare::default()));
    for k in ["regime", "lle", "max_r", "rub_fraction"] {
        v.insert(k.into(), Value::Null);
    }
}

// ---- reading fields back -----------------------------------------------------------------

fn bad(field: &str, message: impl Into<String>) -> RecordError {
    RecordError::at(field, message)
}

/// `path.key`, or `key` at the top.
pub fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// Field `key` of the object at `path`.
pub fn get<'a>(
    obj: &'a Map<String, Value>,
    path: &str,
    key: &str,
) -> Result<&'a Value, RecordError> {
    obj.get(key)
        .ok_or_else(|| bad(&join(path, key), "missing field"))
}

/// The object at `path`.
pub fn as_object<'a>(v: &'a Value, path: &str) -> Result<&'a Map<String, Value>, RecordError> {
    v.as_object().ok_or_else(|| bad(path, "expected an object"))
}

const NOT_A_NUMBER: &str = "expected a finite number";

/// The finite number at `path`.
pub fn as_f64(v: &Value, path: &str) -> Result<f64, RecordError> {
    // serde_json keeps integers written without a fraction as integers; as_f64 converts them
    // exactly for every value a finite f64 written by ryu can take (ryu always writes ".0" or an
    // exponent, so this path is for hand-written input).
    v.as_f64().ok_or_else(|| bad(path, NOT_A_NUMBER))
}

/// The number at `path`, or None for null.
pub fn opt_f64(v: &Value, path: &str) -> Result<Option<f64>, RecordError> {
    if v.is_null() {
        Ok(None)
    } else {
        as_f64(v, path).map(Some)
    }
}

/// The non-negative integer at `path`.
pub fn as_usize(v: &Value, path: &str) -> Result<usize, RecordError> {
    v.as_u64()
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| bad(path, "expected a non-negative integer"))
}

/// The non-negative integer at `path`, or None for null.
pub fn opt_usize(v: &Value, path: &str) -> Result<Option<usize>, RecordError> {
    if v.is_null() {
        Ok(None)
    } else {
        as_usize(v, path).map(Some)
    }
}

/// The string at `path`.
pub fn as_str<'a>(v: &'a Value, path: &str) -> Result<&'a str, RecordError> {
    v.as_str().ok_or_else(|| bad(path, "expected a string"))
}

fn float_array(v: &Value, path: &str) -> Result<Vec<f64>, RecordError> {
    let items = v.as_array().ok_or_else(|| bad(path, "expected an array"))?;
    // The element's path is written only for the error: a report holds thousands of floats,
    // and formatting a path for each showed in the server's profile of reading reports.
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| bad(&format!("{path}[{i}]"), NOT_A_NUMBER))
        })
        .collect()
}

/// Reads the result part of a point object (the exact inverse of [`result_fields`] and
/// [`poincare_json`]: every float bitwise). With `given`, the rows came apart from the object
/// (a JSON report's `poincare_bytes`) and the object must not hold a `poincare` of its own. A
/// failed point, or an object of another shape, is an error naming the field at fault.
pub fn result_from_json(v: &Value, given: Option<Poincare>) -> Result<PointResult, RecordError> {
    let o = as_object(v, "")?;
    let status = match as_str(get(o, "", "status")?, "status")? {
        "ok" => Status::Ok,
        "diverged" => Status::Diverged {
            period: as_usize(get(o, "", "diverged_at_period")?, "diverged_at_period")?,
        },
        "failed" => return Err(bad("status", "a failed point has no result")),
        other => {
            return Err(bad(
                "status",
                format!("must be \"ok\" or \"diverged\", got {other:?}"),
            ))
        }
    };
    let poincare = match given {
        Some(poincare) => {
            if o.contains_key("poincare") {
                return Err(bad(
                    "poincare",
                    "the Poincare rows are given apart: the object has no poincare",
                ));
            }
            poincare
        }
        None => {
            let pc = as_object(get(o, "", "poincare")?, "poincare")?;
            Poincare {
                x: float_array(get(pc, "poincare", "x")?, "poincare.x")?,
                xdot: float_array(get(pc, "poincare", "xdot")?, "poincare.xdot")?,
                y: float_array(get(pc, "poincare", "y")?, "poincare.y")?,
                ydot: float_array(get(pc, "poincare", "ydot")?, "poincare.ydot")?,
            }
        }
    };
    let n = poincare.x.len();
    if poincare.xdot.len() != n || poincare.y.len() != n || poincare.ydot.len() != n {
        return Err(bad(
            "poincare",
            "x, xdot, y and ydot must have the same length",
        ));
    }
    let regime = regime_from_json(get(o, "", "regime")?)?;
    Ok(PointResult {
        status,
        poincare,
        regime,
        lle: opt_f64(get(o, "", "lle")?, "lle")?,
        max_r: as_f64(get(o, "", "max_r")?, "max_r")?,
        rub_fraction: as_f64(get(o, "", "rub_fraction")?, "rub_fraction")?,
        convergence: match o.get("convergence") {
            None | Some(Value::Null) => None,
            Some(c) => Some(convergence_from_json(c)?),
        },
    })
}

fn regime_from_json(v: &Value) -> Result<Regime, RecordError> {
    let o = as_object(v, "regime")?;
    let p = "regime";
    let name = as_str(get(o, p, "kind")?, "regime.kind")?;
    let period = match name {
        "periodic" => Some(as_usize(get(o, p, "period")?, "regime.period")?),
        _ => None,
    };
    let kind = regime_from_name(name, period)?;
    let best = opt_usize(get(o, p, "best_period")?, "regime.best_period")?;
    let residual = opt_f64(get(o, p, "period_residual")?, "regime.period_residual")?;
    let best_period = match (best, residual) {
        (Some(b), Some(r)) => Some((b, r)),
        (None, None) => None,
        _ => {
            return Err(bad(
                "regime.best_period",
                "best_period and period_residual must both be null or both be given",
            ))
        }
    };
    Ok(Regime {
        kind,
        best_period,
        stretching: opt_f64(get(o, p, "stretching")?, "regime.stretching")?,
        lle: opt_f64(get(o, p, "lle")?, "regime.lle")?,
    })
}

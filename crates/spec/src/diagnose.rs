//! JSON -> `JobSpec` with errors that name the field at fault.
//!
//! serde_json's derive errors say what is wrong ("unknown field `x`", "invalid type") but not
//! where. Rather than take a dependency for that, the text is first parsed into a `Value` (syntax
//! errors keep their line and column), then deserialised; only if that fails is the `Value`
//! walked along the spec's shape, deserialising field by field, to find the first field that
//! fails and its path (`model.alpha`, `sweep[1].values[3]`).

use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::error::{SpecError, SpecErrorKind};
use crate::spec::{AxisParam, JobSpec};

/// Bodies longer than this are not walked for the path of a fault: that needs a `Value` tree,
/// several times the text's size, and a spec that long is a `values` list whose serde error
/// (with its line and column) says enough.
pub(crate) const DIAGNOSE_MAX_BYTES: usize = 64 * 1024;

/// Parses JSON text into an unvalidated spec: straight into the typed form (no `Value` tree,
/// so a large body costs its own size once); only a failing body of at most
/// [`DIAGNOSE_MAX_BYTES`] is parsed again as a tree to find the field at fault.
pub(crate) fn from_json(json: &str) -> Result<JobSpec, SpecError> {
    let direct = serde_json::from_str::<JobSpec>(json);
    let error = match direct {
        Ok(spec) => return Ok(spec),
        Err(e) => e,
    };
    if json.len() > DIAGNOSE_MAX_BYTES {
        let what = if error.is_syntax() || error.is_eof() {
            "invalid JSON"
        } else {
            "invalid spec"
        };
        return Err(SpecError::new(
            SpecErrorKind::Syntax,
            None,
            format!("{what}: {}", one_line(&error.to_string())),
        ));
    }
    let value: Value = serde_json::from_str(json).map_err(|e| {
        SpecError::new(
            SpecErrorKind::Syntax,
            None,
            format!("invalid JSON: {}", one_line(&e.to_string())),
        )
    })?;
    from_value(&value)
}

/// Deserialises a parsed JSON value into an unvalidated spec.
pub(crate) fn from_value(value: &Value) -> Result<JobSpec, SpecError> {
    JobSpec::deserialize_from(value).map_err(|e| {
        let (path, message) =
            locate_spec(value, "").unwrap_or_else(|| (String::new(), one_line(&e.to_string())));
        SpecError::new(
            SpecErrorKind::Syntax,
            (!path.is_empty()).then_some(path.as_str()),
            message,
        )
    })
}

impl JobSpec {
    fn deserialize_from(value: &Value) -> Result<JobSpec, serde_json::Error> {
        serde::Deserialize::deserialize(value)
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A fault: the path of the field and what is wrong with it.
type Fault = (String, String);
/// Looks for the first fault in a value at a path.
type Locate = fn(&Value, &str) -> Option<Fault>;

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// A leaf: the value must deserialise as T.
fn leaf<T: DeserializeOwned>(v: &Value, path: &str) -> Option<Fault> {
    T::deserialize(v)
        .err()
        .map(|e| (path.to_owned(), one_line(&e.to_string())))
}

/// An object with these fields (each with its own check), none other; `whole` deserialises the
/// object as a whole to catch what field-by-field checks cannot (a missing required field).
fn object(v: &Value, path: &str, fields: &[(&str, Locate)], whole: Locate) -> Option<Fault> {
    let Some(map) = v.as_object() else {
        return Some((
            path.to_owned(),
            format!("expected an object, got {}", kind(v)),
        ));
    };
    for (key, val) in map {
        let here = join(path, key);
        match fields.iter().find(|(name, _)| name == key) {
            Some((_, check)) => {
                if let Some(f) = check(val, &here) {
                    return Some(f);
                }
            }
            None => {
                let names: Vec<String> = fields.iter().map(|(n, _)| format!("`{n}`")).collect();
                return Some((
                    here,
                    format!(
                        "unknown field `{key}`, expected one of {}",
                        names.join(", ")
                    ),
                ));
            }
        }
    }
    whole(v, path)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Optional: null is "not given"; anything else goes to `inner`.
fn nullable(v: &Value, path: &str, inner: Locate) -> Option<Fault> {
    if v.is_null() {
        None
    } else {
        inner(v, path)
    }
}

fn locate_spec(v: &Value, path: &str) -> Option<Fault> {
    object(
        v,
        path,
        &[
            ("name", leaf::<Option<String>>),
            ("preset", leaf::<Option<String>>),
            ("model", locate_model),
            ("numerics", locate_numerics),
            ("outputs", locate_outputs),
            ("sweep", locate_sweep),
            ("priority", leaf::<i32>),
            ("refine", |v, p| nullable(v, p, locate_refine)),
            ("basins", |v, p| nullable(v, p, locate_basins)),
        ],
        leaf::<JobSpec>,
    )
}

fn locate_model(v: &Value, path: &str) -> Option<Fault> {
    let f = leaf::<Option<f64>>;
    object(
        v,
        path,
        &[
            ("physical", |v, p| nullable(v, p, locate_physical)),
            ("alpha", f),
            ("s", f),
            ("beta", f),
            ("zeta", f),
            ("kappa", f),
            ("G", f),
            ("f", f),
            ("damping_scale", leaf::<Option<String>>),
            ("initial", |v, p| nullable(v, p, locate_initial)),
        ],
        leaf::<crate::spec::ModelSpec>,
    )
}

fn locate_initial(v: &Value, path: &str) -> Option<Fault> {
    let f = leaf::<Option<f64>>;
    object(
        v,
        path,
        &[("x", f), ("xdot", f), ("y", f), ("ydot", f)],
        leaf::<crate::spec::InitialSpec>,
    )
}

fn locate_refine(v: &Value, path: &str) -> Option<Fault> {
    object(
        v,
        path,
        &[("tolerance", leaf::<f64>)],
        leaf::<crate::sweeps::Refine>,
    )
}

fn locate_basins(v: &Value, path: &str) -> Option<Fault> {
    let range = |v: &Value, p: &str| leaf::<Option<[f64; 2]>>(v, p);
    object(
        v,
        path,
        &[
            ("samples", leaf::<u32>),
            ("seed", leaf::<u64>),
            ("x0", range),
            ("xdot0", range),
            ("y0", range),
            ("ydot0", range),
        ],
        leaf::<crate::sweeps::Basins>,
    )
}

fn locate_physical(v: &Value, path: &str) -> Option<Fault> {
    let f = leaf::<Option<f64>>;
    object(
        v,
        path,
        &[
            ("M", f),
            ("k", f),
            ("kc", f),
            ("c", f),
            ("delta", f),
            ("e_M", f),
            ("g", f),
        ],
        leaf::<crate::spec::PhysicalSpec>,
    )
}

fn locate_numerics(v: &Value, path: &str) -> Option<Fault> {
    let n = leaf::<Option<u32>>;
    object(
        v,
        path,
        &[
            ("operator", leaf::<Option<String>>),
            ("order", n),
            ("memory", leaf::<Option<u64>>),
            ("steps_per_period", n),
            ("discard", n),
            ("keep", n),
            ("divergence_radius", leaf::<Option<f64>>),
        ],
        leaf::<crate::spec::NumericsSpec>,
    )
}

fn locate_outputs(v: &Value, path: &str) -> Option<Fault> {
    object(
        v,
        path,
        &[("lyapunov", leaf::<Option<bool>>)],
        leaf::<crate::spec::OutputsSpec>,
    )
}

fn locate_sweep(v: &Value, path: &str) -> Option<Fault> {
    let Some(items) = v.as_array() else {
        return leaf::<Vec<crate::spec::Axis>>(v, path);
    };
    items
        .iter()
        .enumerate()
        .find_map(|(i, item)| locate_axis(item, &format!("{path}[{i}]")))
}

fn locate_axis(v: &Value, path: &str) -> Option<Fault> {
    let f = leaf::<Option<f64>>;
    object(
        v,
        path,
        &[
            ("param", locate_param),
            ("start", f),
            ("stop", f),
            ("step", f),
            ("values", |v, p| nullable(v, p, locate_values)),
            ("continuation", leaf::<Option<crate::sweeps::Continuation>>),
        ],
        |v, p| {
            if v.get("param").is_none() {
                return Some((
                    join(p, "param"),
                    "missing field `param` (one of \"s\", \"alpha\", \"beta\", \"zeta\", \"f\", \
                     \"x0\", \"xdot0\", \"y0\", \"ydot0\")"
                        .into(),
                ));
            }
            leaf::<crate::spec::Axis>(v, p)
        },
    )
}

fn locate_param(v: &Value, path: &str) -> Option<Fault> {
    leaf::<AxisParam>(v, path)
}

fn locate_values(v: &Value, path: &str) -> Option<Fault> {
    let Some(items) = v.as_array() else {
        return leaf::<Vec<f64>>(v, path);
    };
    items
        .iter()
        .enumerate()
        .find_map(|(i, item)| leaf::<f64>(item, &format!("{path}[{i}]")))
}

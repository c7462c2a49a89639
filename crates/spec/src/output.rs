//! The JSON and CSV form of a point (docs/api.md "point object").
//!
//! A point object is
//!
//! ```text
//! {"index", "params": {...}, "status": "ok" | "diverged" | "failed",
//!  "diverged_at_period": n | null,
//!  "poincare": {"x": [...], "xdot": [...], "y": [...], "ydot": [...]},
//!  "regime": {"kind", "label", "period", "best_period", "period_residual", "stretching", "lle"}
//!            | null,
//!  "lle": v | null, "max_r": v | null, "rub_fraction": v | null,
//!  "convergence": {"periods", "residual", "converged"}}   (convergence mode only)
//! ```
//!
//! A failed point (status "failed", with "error") has empty Poincare arrays and nulls for the
//! regime and the numbers. Floats are written by serde_json (shortest round-trip form) and read
//! back with its `float_roundtrip` parser, so [`point_result_from_json`] of [`point_json`]
//! reproduces the kernel's result bitwise. JSON has no NaN or infinity: the kernel's results are
//! finite, and any non-finite number would be written as null (and then refused on reading).

use rotorsweep_kernel::{
    ConvergeOptions, DampingScale, InitialState, LyapunovOptions, Model, Numerics, Operator,
    Poincare, PointParams, PointResult, RegimeKind,
};
use rotorsweep_record::json::{
    self, as_f64, as_object, as_str, as_usize, get, join, num, opt_usize,
};
use rotorsweep_record::{names, RecordError};
use serde_json::{json, Map, Value};

use crate::error::{SpecError, SpecErrorKind};
use crate::sweeps::Branch;

/// The `params` object of a point: s, alpha, beta, zeta, f, kappa, G, damping_scale, and the
/// numerics that differ between points of no job (operator, order, steps_per_period...).
///
/// Beside the fields docs/api.md names it holds `omega_n` (for the "dimensional" damping scale, else
/// null), `divergence_radius` and `lyapunov` (null, or `{"d0", "renormalise_every"}`), so that
/// [`point_params_from_json`] can rebuild the exact `PointParams`. A point that does not start
/// at rest also has `"initial": {"x", "xdot", "y", "ydot"}` (left out at rest, so that the
/// objects of every sweep from rest stay what they were).
pub fn params_json(p: &PointParams) -> Value {
    let m = &p.model;
    let n = &p.numerics;
    let (damping_scale, omega_n) = match m.damping {
        DampingScale::Paper => ("paper", Value::Null),
        DampingScale::Dimensional { omega_n } => ("dimensional", num(omega_n)),
    };
    let (operator, order, memory) = match n.operator {
        Operator::CfeEuler { order } => ("cfe-euler", json!(order), Value::Null),
        Operator::Gl { memory } => ("gl", Value::Null, json!(memory)),
    };
    let mut v = json!({
        "s": num(m.s),
        "alpha": num(m.alpha),
        "beta": num(m.beta),
        "zeta": num(m.zeta),
        "f": num(m.f),
        "kappa": num(m.kappa),
        "G": num(m.big_g),
        "damping_scale": damping_scale,
        "omega_n": omega_n,
        "operator": operator,
        "order": order,
        "memory": memory,
        "steps_per_period": n.steps_per_period,
        "discard": n.discard,
        "keep": n.keep,
        "divergence_radius": num(n.divergence_radius),
        "lyapunov": p.lyapunov.map_or(Value::Null, |l| json!({
            "d0": num(l.d0),
            "renormalise_every": l.renormalise_every,
        })),
    });
    // Only a point of the convergence mode has the field (a plain point's params as before).
    if let Some(c) = &n.converge {
        v["converge"] = json!({
            "block": c.block,
            "tolerance": num(c.tolerance),
            "cap": c.cap,
        });
    }
    if !m.initial.is_rest() {
        let i = &m.initial;
        v["initial"] = json!({
            "x": num(i.x),
            "xdot": num(i.xdot),
            "y": num(i.y),
            "ydot": num(i.ydot),
        });
    }
    v
}

/// What sets a point of a continuation or basin job apart from the grid point it shares its
/// parameters with ([`crate::JobSpec::point_tag`]). Both None for a plain sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PointTag {
    /// The continuation branch, written `"branch": "up" | "down"`.
    pub branch: Option<Branch>,
    /// The basin sample j, written `"sample": j`.
    pub sample: Option<u32>,
}

impl PointTag {
    fn apply(self, v: &mut Value) {
        if let Some(b) = self.branch {
            v["branch"] = json!(b.name());
        }
        if let Some(j) = self.sample {
            v["sample"] = json!(j);
        }
    }
}

/// [`point_json`] with the point's tag: `"branch"` and `"sample"` only where the tag has them,
/// so an untagged point is exactly [`point_json`]'s object.
pub fn point_json_tagged(index: usize, p: &PointParams, r: &PointResult, tag: PointTag) -> Value {
    let mut v = point_json(index, p, r);
    tag.apply(&mut v);
    v
}

/// [`failed_point_json`] with the point's tag (see [`point_json_tagged`]).
pub fn failed_point_json_tagged(
    index: usize,
    p: &PointParams,
    message: &str,
    tag: PointTag,
) -> Value {
    let mut v = failed_point_json(index, p, message);
    tag.apply(&mut v);
    v
}

/// The API point object of a computed point. Its `source` is `{"kind": "computed"}`: the server
/// replaces it for a result copied from its shared cache, so that a point of a local sweep and
/// the same point from the API are the same object.
pub fn point_json(index: usize, p: &PointParams, r: &PointResult) -> Value {
    let mut v = point_json_without_poincare(index, p, r);
    v["poincare"] = json::poincare_json(&r.poincare);
    v
}

/// [`point_json`] without its `poincare`: the form a remote worker reports, its rows going
/// apart as bytes ([`point_result_with_poincare`] reads it back).
pub fn point_json_without_poincare(index: usize, p: &PointParams, r: &PointResult) -> Value {
    point_object(index, p, |v| json::result_fields(v, r))
}

/// A point object: `index`, `params`, the fields `outcome` sets, `source` computed.
fn point_object(
    index: usize,
    p: &PointParams,
    outcome: impl FnOnce(&mut Map<String, Value>),
) -> Value {
    let mut v = Map::new();
    v.insert("index".into(), json!(index));
    v.insert("params".into(), params_json(p));
    outcome(&mut v);
    v.insert("source".into(), json!({"kind": "computed"}));
    Value::Object(v)
}

/// The API point object of a point that used up its retries (status "failed").
pub fn failed_point_json(index: usize, p: &PointParams, message: &str) -> Value {
    point_object(index, p, |v| json::failed_fields(v, message))
}

// ---- reading point objects back ----------------------------------------------------------

/// A record's reading error as the spec's (kind Syntax, the same field).
fn syntax(e: RecordError) -> SpecError {
    SpecError::new(SpecErrorKind::Syntax, e.field.as_deref(), e.message)
}

/// Reads the result part of a point object written by [`point_json`] (the exact inverse:
/// every float bitwise). Remote workers post their results in this form. A failed point, or an
/// object of another shape, is an error (kind Syntax) naming the field at fault.
pub fn point_result_from_json(v: &Value) -> Result<PointResult, SpecError> {
    json::result_from_json(v, None).map_err(syntax)
}

/// [`point_result_from_json`] for an object whose Poincare rows came apart from it (a remote
/// worker's report carries them as bytes, `rotorsweep_lease::wire`): `v` has no `poincare`.
pub fn point_result_with_poincare(v: &Value, poincare: Poincare) -> Result<PointResult, SpecError> {
    json::result_from_json(v, Some(poincare)).map_err(syntax)
}

/// Reads a `params` object written by [`params_json`] back into the exact `PointParams`
/// (bitwise). Errors (kind Syntax) name the field at fault, as `params.alpha`.
pub fn point_params_from_json(v: &Value) -> Result<PointParams, SpecError> {
    params_from_json(v).map_err(syntax)
}

fn params_from_json(v: &Value) -> Result<PointParams, RecordError> {
    let bad = RecordError::at;
    let path = "params";
    let o = as_object(v, path)?;
    let f = |key: &str| as_f64(get(o, path, key)?, &join(path, key));
    let u = |key: &str| as_usize(get(o, path, key)?, &join(path, key));
    let damping = match as_str(get(o, path, "damping_scale")?, "params.damping_scale")? {
        "paper" => DampingScale::Paper,
        "dimensional" => DampingScale::Dimensional {
            omega_n: f("omega_n")?,
        },
        other => {
            return Err(bad(
                "params.damping_scale",
                format!("must be \"paper\" or \"dimensional\", got {other:?}"),
            ))
        }
    };
    let operator = match as_str(get(o, path, "operator")?, "params.operator")? {
        "cfe-euler" => Operator::CfeEuler { order: u("order")? },
        "gl" => Operator::Gl {
            memory: opt_usize(get(o, path, "memory")?, "params.memory")?,
        },
        other => {
            return Err(bad(
                "params.operator",
                format!("must be \"cfe-euler\" or \"gl\", got {other:?}"),
            ))
        }
    };
    let lyapunov = match o.get("lyapunov") {
        None | Some(Value::Null) => None,
        Some(l) => {
            let lp = "params.lyapunov";
            let lo = as_object(l, lp)?;
            Some(LyapunovOptions {
                d0: as_f64(get(lo, lp, "d0")?, "params.lyapunov.d0")?,
                renormalise_every: as_usize(
                    get(lo, lp, "renormalise_every")?,
                    "params.lyapunov.renormalise_every",
                )?,
            })
        }
    };
    Ok(PointParams {
        model: Model {
            alpha: f("alpha")?,
            s: f("s")?,
            beta: f("beta")?,
            zeta: f("zeta")?,
            kappa: f("kappa")?,
            big_g: f("G")?,
            f: f("f")?,
            damping,
            initial: match o.get("initial") {
                None | Some(Value::Null) => InitialState::REST,
                Some(i) => {
                    let ip = "params.initial";
                    let io = as_object(i, ip)?;
                    let c = |key: &str| as_f64(get(io, ip, key)?, &join(ip, key));
                    InitialState {
                        x: c("x")?,
                        xdot: c("xdot")?,
                        y: c("y")?,
                        ydot: c("ydot")?,
                    }
                }
            },
        },
        numerics: Numerics {
            operator,
            steps_per_period: u("steps_per_period")?,
            discard: u("discard")?,
            keep: u("keep")?,
            divergence_radius: f("divergence_radius")?,
            converge: match o.get("converge") {
                None | Some(Value::Null) => None,
                Some(c) => {
                    let cp = "params.converge";
                    let co = as_object(c, cp)?;
                    Some(ConvergeOptions {
                        block: as_usize(get(co, cp, "block")?, "params.converge.block")?,
                        tolerance: as_f64(get(co, cp, "tolerance")?, "params.converge.tolerance")?,
                        cap: as_usize(get(co, cp, "cap")?, "params.converge.cap")?,
                    })
                }
            },
        },
        lyapunov,
    })
}

// ---- CSV ---------------------------------------------------------------------------------

/// The CSV header line (no newline).
///
/// `x` and `y` are the Poincare X and Y samples, each joined with ';'.
pub fn csv_header() -> &'static str {
    "index,status,s,alpha,beta,zeta,f,regime,period,lle,max_r,rub_fraction,x,y"
}

/// The CSV header line (no newline) of a job: [`csv_header`], then a `branch` column for a
/// continuation job and a `sample` column for a basin job (in that order; a plain sweep's
/// header is [`csv_header`] itself).
pub fn csv_header_for(spec: &crate::JobSpec) -> String {
    let mut h = csv_header().to_owned();
    if spec.continuation().is_some() {
        h.push_str(",branch");
    }
    if spec.basins().is_some() {
        h.push_str(",sample");
    }
    if spec.numerics.converge_options().is_some() {
        h.push_str(CONVERGENCE_COLUMNS);
    }
    h
}

/// The columns a job of the convergence mode appends to its CSV (after the tag's): the
/// periods the phase ran, its last residual, whether it converged ("true" / "false").
pub const CONVERGENCE_COLUMNS: &str = ",converge_periods,converge_residual,converged";

/// [`csv_row`] with the cells of the point's tag appended, matching [`csv_header_for`] (the tag
/// of a job's point has a branch exactly when the job is a continuation, a sample exactly when
/// it is a basin job), then the convergence columns for a point of the convergence mode.
pub fn csv_row_tagged(
    index: usize,
    p: &PointParams,
    r: Option<&PointResult>,
    tag: PointTag,
) -> String {
    let mut row = csv_row(index, p, r);
    if let Some(b) = tag.branch {
        row.push(',');
        row.push_str(b.name());
    }
    if let Some(j) = tag.sample {
        row.push(',');
        row.push_str(&j.to_string());
    }
    row.push_str(&convergence_cells(p, r));
    row
}

/// The cells of [`CONVERGENCE_COLUMNS`] for a point of the convergence mode, each after a comma
/// (empty for a failed point); "" for a point without the mode.
pub fn convergence_cells(p: &PointParams, r: Option<&PointResult>) -> String {
    if p.numerics.converge.is_none() {
        return String::new();
    }
    let c = r.and_then(|r| r.convergence);
    format!(
        ",{},{},{}",
        c.map_or(String::new(), |c| c.periods.to_string()),
        cell(c.and_then(|c| c.residual)),
        c.map_or("", |c| if c.converged { "true" } else { "false" })
    )
}

/// A float as a CSV cell: Rust's `{}` (the shortest string that reads back to the same f64);
/// empty when missing or not finite.
fn cell(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => String::new(),
    }
}

fn joined(v: &[f64]) -> String {
    v.iter()
        .map(|&x| cell(Some(x)))
        .collect::<Vec<_>>()
        .join(";")
}

/// One CSV line (no newline) for a point; floats written so that they round-trip.
/// `None` is a failed point: status "failed", empty result cells.
pub fn csv_row(index: usize, p: &PointParams, r: Option<&PointResult>) -> String {
    let m = &p.model;
    let mut cells = vec![
        index.to_string(),
        r.map_or(names::STATUS_FAILED, |r| names::status_name(r.status))
            .to_owned(),
        cell(Some(m.s)),
        cell(Some(m.alpha)),
        cell(Some(m.beta)),
        cell(Some(m.zeta)),
        cell(Some(m.f)),
    ];
    match r {
        None => cells.extend(std::iter::repeat_n(String::new(), 7)),
        Some(r) => {
            cells.push(r.regime.kind.label());
            cells.push(match r.regime.kind {
                RegimeKind::Periodic(p) => p.to_string(),
                _ => String::new(),
            });
            cells.push(cell(r.lle));
            cells.push(cell(Some(r.max_r)));
            cells.push(cell(Some(r.rub_fraction)));
            cells.push(joined(&r.poincare.x));
            cells.push(joined(&r.poincare.y));
        }
    }
    cells.join(",")
}

/// The header line (no newline) of the long ("tidy") table: one row per Poincare sample, the
/// layout that plotting a bifurcation diagram with pandas or R wants. `sample` counts the
/// point's kept periods from 0.
pub fn tidy_header() -> &'static str {
    "index,s,alpha,beta,zeta,f,regime,sample,x,xdot,y,ydot"
}

/// Appends the long-table lines of one point (each ending in a newline), one per Poincare
/// sample; floats written so that they round-trip.
pub fn tidy_rows(out: &mut String, index: usize, p: &PointParams, r: &PointResult) {
    use std::fmt::Write;
    let m = &p.model;
    let head = format!(
        "{index},{},{},{},{},{},{}",
        cell(Some(m.s)),
        cell(Some(m.alpha)),
        cell(Some(m.beta)),
        cell(Some(m.zeta)),
        cell(Some(m.f)),
        r.regime.kind.label()
    );
    let q = &r.poincare;
    for k in 0..q.len() {
        // Writing to a String cannot fail.
        let _ = writeln!(
            out,
            "{head},{k},{},{},{},{}",
            cell(Some(q.x[k])),
            cell(Some(q.xdot[k])),
            cell(Some(q.y[k])),
            cell(Some(q.ydot[k]))
        );
    }
}

//! Validation of a spec whose preset is resolved: every rule of API.md "Job spec", each error
//! naming the field at fault and the allowed range.

use rotorsweep_kernel::PointParams;

use crate::error::{SpecError, SpecErrorKind};
use crate::limits::Limits;
use crate::spec::{Axis, AxisParam, JobSpec, MAX_ORDER};

/// A range rule: the predicate and the words that say what it allows ("in (0, 2)").
struct Rule {
    ok: fn(f64) -> bool,
    allowed: &'static str,
}

const ALPHA: Rule = Rule {
    ok: |v| v > 0.0 && v < 2.0,
    allowed: "in (0, 2)",
};
const POSITIVE: Rule = Rule {
    ok: |v| v > 0.0,
    allowed: "> 0",
};
const NON_NEGATIVE: Rule = Rule {
    ok: |v| v >= 0.0,
    allowed: ">= 0",
};
const ANY: Rule = Rule {
    ok: |_| true,
    allowed: "finite",
};
const RADIUS: Rule = Rule {
    ok: |v| v > 1.0,
    allowed: "> 1",
};

fn out_of_range(field: &str, message: String) -> SpecError {
    SpecError::new(SpecErrorKind::OutOfRange, Some(field), message)
}

fn check_value(field: &str, v: f64, rule: &Rule) -> Result<(), SpecError> {
    if !v.is_finite() {
        return Err(out_of_range(
            field,
            format!("must be a finite number, got {v}"),
        ));
    }
    if !(rule.ok)(v) {
        return Err(out_of_range(
            field,
            format!("must be {}, got {v}", rule.allowed),
        ));
    }
    Ok(())
}

fn check_opt(field: &str, v: Option<f64>, rule: &Rule) -> Result<(), SpecError> {
    v.map_or(Ok(()), |v| check_value(field, v, rule))
}

fn axis_rule(p: AxisParam) -> &'static Rule {
    match p {
        AxisParam::Alpha => &ALPHA,
        AxisParam::S => &POSITIVE,
        AxisParam::Beta | AxisParam::Zeta | AxisParam::F => &NON_NEGATIVE,
    }
}

/// Checks every rule; the first broken one is the error.
pub(crate) fn check(spec: &JobSpec, limits: &Limits) -> Result<(), SpecError> {
    if !crate::spec::PRIORITY_RANGE.contains(&spec.priority) {
        return Err(out_of_range(
            "priority",
            format!(
                "priority must be an integer in {}..={}",
                crate::spec::PRIORITY_RANGE.start(),
                crate::spec::PRIORITY_RANGE.end()
            ),
        ));
    }
    check_model(spec)?;
    check_numerics(spec)?;
    check_sweep(spec, limits.max_points)?;
    check_cost(spec, limits)
}

fn check_model(spec: &JobSpec) -> Result<(), SpecError> {
    let m = &spec.model;
    if let Some(p) = &m.physical {
        // Divisors must be positive; c, e_M and g may be 0 (no damping, no unbalance, no
        // gravity), matching zeta >= 0 and beta >= 0 when those are given directly.
        check_opt("model.physical.M", p.M, &POSITIVE)?;
        check_opt("model.physical.k", p.k, &POSITIVE)?;
        check_opt("model.physical.kc", p.kc, &POSITIVE)?;
        check_opt("model.physical.c", p.c, &NON_NEGATIVE)?;
        check_opt("model.physical.delta", p.delta, &POSITIVE)?;
        check_opt("model.physical.e_M", p.e_M, &NON_NEGATIVE)?;
        check_opt("model.physical.g", p.g, &NON_NEGATIVE)?;
        // Valid inputs can still overflow in the derived ratios (kc = 1e308, k = 1e-308).
        let phys = p.resolve();
        for (name, v) in [
            ("zeta", phys.zeta()),
            ("beta", phys.beta()),
            ("kappa", phys.kappa()),
            ("G", phys.big_g()),
            ("omega_n", phys.omega_n()),
        ] {
            if !v.is_finite() {
                return Err(out_of_range(
                    "model.physical",
                    format!("the derived {name} is not a finite number ({v})"),
                ));
            }
        }
    }
    check_opt("model.alpha", m.alpha, &ALPHA)?;
    check_opt("model.s", m.s, &POSITIVE)?;
    check_opt("model.beta", m.beta, &NON_NEGATIVE)?;
    check_opt("model.zeta", m.zeta, &NON_NEGATIVE)?;
    check_opt("model.kappa", m.kappa, &NON_NEGATIVE)?;
    check_opt("model.G", m.G, &ANY)?;
    check_opt("model.f", m.f, &NON_NEGATIVE)?;
    if let Some(d) = &m.damping_scale {
        if d != "paper" && d != "dimensional" {
            return Err(out_of_range(
                "model.damping_scale",
                format!("must be \"paper\" or \"dimensional\", got {d:?}"),
            ));
        }
    }
    Ok(())
}

fn check_numerics(spec: &JobSpec) -> Result<(), SpecError> {
    let n = &spec.numerics;
    let gl = match n.operator.as_deref() {
        None | Some("cfe-euler") => false,
        Some("gl") => true,
        Some(other) => {
            return Err(out_of_range(
                "numerics.operator",
                format!("must be \"cfe-euler\" or \"gl\", got {other:?}"),
            ))
        }
    };
    if let Some(order) = n.order {
        if gl {
            return Err(out_of_range(
                "numerics.order",
                "applies only to operator \"cfe-euler\" (operator is \"gl\")".into(),
            ));
        }
        if !(1..=MAX_ORDER).contains(&order) {
            return Err(out_of_range(
                "numerics.order",
                format!("must be in 1..={MAX_ORDER}, got {order}"),
            ));
        }
    }
    if let Some(memory) = n.memory {
        if !gl {
            return Err(out_of_range(
                "numerics.memory",
                "applies only to operator \"gl\" (null or absent for full memory)".into(),
            ));
        }
        if memory < 1 || usize::try_from(memory).is_err() {
            return Err(out_of_range(
                "numerics.memory",
                format!("must be >= 1 (or null for full memory), got {memory}"),
            ));
        }
    }
    if let Some(steps) = n.steps_per_period {
        if steps < 8 {
            return Err(out_of_range(
                "numerics.steps_per_period",
                format!("must be >= 8, got {steps}"),
            ));
        }
    }
    if let Some(keep) = n.keep {
        if keep < 1 {
            return Err(out_of_range(
                "numerics.keep",
                format!("must be >= 1, got {keep}"),
            ));
        }
    }
    check_opt("numerics.divergence_radius", n.divergence_radius, &RADIUS)?;
    // The kernel runs (discard + keep) * N steps in a usize.
    let r = n.resolve();
    let total = r
        .discard
        .checked_add(r.keep)
        .and_then(|p| p.checked_mul(r.steps_per_period));
    if total.is_none() {
        return Err(out_of_range(
            "numerics",
            "(discard + keep) * steps_per_period overflows the step counter".into(),
        ));
    }
    Ok(())
}

/// Every stage of a point against the limits (the cost model); every point of a job shares its
/// numerics and outputs, and the model's parameters do not change the cost, so the first point
/// stands for all.
fn check_cost(spec: &JobSpec, limits: &Limits) -> Result<(), SpecError> {
    let point = PointParams {
        model: rotorsweep_kernel::Model::paper(0.5, 1.0),
        numerics: spec.numerics.resolve(),
        lyapunov: spec.outputs.resolve(),
    };
    let cost = limits.check_point(&point)?;
    limits.check_job(spec.point_count() as u64, &cost)
}

fn check_sweep(spec: &JobSpec, max_points: usize) -> Result<(), SpecError> {
    if spec.sweep.is_empty() {
        return Err(SpecError::new(
            SpecErrorKind::Syntax,
            Some("sweep"),
            "missing: give 1 or 2 axes (or a preset that has a sweep)",
        ));
    }
    if spec.sweep.len() > 2 {
        return Err(out_of_range(
            "sweep",
            format!("must hold 1 or 2 axes, got {}", spec.sweep.len()),
        ));
    }
    if spec.sweep.len() == 2 && spec.sweep[0].param == spec.sweep[1].param {
        return Err(out_of_range(
            "sweep[1].param",
            format!(
                "the two axes must sweep different parameters, both sweep {:?}",
                spec.sweep[0].param.name()
            ),
        ));
    }
    for (i, axis) in spec.sweep.iter().enumerate() {
        check_axis(&format!("sweep[{i}]"), axis)?;
    }
    let count = spec.point_count_u128();
    if count > max_points as u128 {
        let shown = if count == u128::MAX {
            "more than 2^128".to_string()
        } else {
            count.to_string()
        };
        return Err(SpecError::new(
            SpecErrorKind::TooManyPoints,
            Some("sweep"),
            format!("the sweep has {shown} points, more than the limit of {max_points} per job"),
        ));
    }
    Ok(())
}

fn check_axis(path: &str, axis: &Axis) -> Result<(), SpecError> {
    let rule = axis_rule(axis.param);
    let grid = [
        ("start", axis.start),
        ("stop", axis.stop),
        ("step", axis.step),
    ];
    let any_grid = grid.iter().any(|(_, v)| v.is_some());
    if let Some(values) = &axis.values {
        if any_grid {
            return Err(out_of_range(
                path,
                "give either start/stop/step or values, not both".into(),
            ));
        }
        if values.is_empty() {
            return Err(out_of_range(
                &format!("{path}.values"),
                "must hold at least one value".into(),
            ));
        }
        for (j, &v) in values.iter().enumerate() {
            check_value(&format!("{path}.values[{j}]"), v, rule)?;
        }
        return Ok(());
    }
    if !any_grid {
        return Err(out_of_range(
            path,
            "give start, stop and step, or a non-empty values list".into(),
        ));
    }
    for (name, v) in grid {
        if v.is_none() {
            return Err(out_of_range(
                &format!("{path}.{name}"),
                "missing: a grid axis needs start, stop and step".into(),
            ));
        }
    }
    let (start, stop, step) = (axis.start.unwrap(), axis.stop.unwrap(), axis.step.unwrap());
    check_value(&format!("{path}.start"), start, rule)?;
    check_value(&format!("{path}.stop"), stop, &ANY)?;
    check_value(&format!("{path}.step"), step, &POSITIVE)?;
    if stop < start {
        return Err(out_of_range(
            &format!("{path}.stop"),
            format!("must be >= start ({start}), got {stop}"),
        ));
    }
    // The grid is increasing, so its last value is the only other one that can leave the range.
    let n = axis.len_for_check();
    if n.is_finite() {
        let last = start + (n - 1.0) * step;
        if !last.is_finite() || !(rule.ok)(last) {
            return Err(out_of_range(
                &format!("{path}.stop"),
                format!(
                    "{} must be {}, but the grid's last value is {last}",
                    axis.param.name(),
                    rule.allowed,
                ),
            ));
        }
    }
    Ok(())
}

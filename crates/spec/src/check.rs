//! Validation of a spec whose preset is resolved: every rule of docs/api.md "Job spec", each error
//! naming the field at fault and the allowed range.

use rotorsweep_kernel::PointParams;

use crate::axis::{Axis, AxisParam};
use crate::error::{SpecError, SpecErrorKind};
use crate::limits::Limits;
use crate::sections::MAX_ORDER;
use crate::spec::{JobSpec, PRIORITY_RANGE};
use crate::sweeps::{MAX_BASIN_SAMPLES, MAX_JUMP_POINTS, MAX_REFINE_STEPS};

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
        AxisParam::X0 | AxisParam::Xdot0 | AxisParam::Y0 | AxisParam::Ydot0 => &ANY,
    }
}

/// Checks every rule; the first broken one is the error.
pub(crate) fn check(spec: &JobSpec, limits: &Limits) -> Result<(), SpecError> {
    if !PRIORITY_RANGE.contains(&spec.priority) {
        return Err(out_of_range(
            "priority",
            format!(
                "priority must be an integer in {}..={}",
                PRIORITY_RANGE.start(),
                PRIORITY_RANGE.end()
            ),
        ));
    }
    limits.check_name(spec.name.as_deref())?;
    check_model(spec)?;
    check_numerics(spec)?;
    check_sweep(spec, limits)?;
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
    if let Some(i) = &m.initial {
        check_opt("model.initial.x", i.x, &ANY)?;
        check_opt("model.initial.xdot", i.xdot, &ANY)?;
        check_opt("model.initial.y", i.y, &ANY)?;
        check_opt("model.initial.ydot", i.ydot, &ANY)?;
    }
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
    if let Some(c) = n.converge_options() {
        check_converge(c)?;
    }
    // The kernel runs (discard + cap + keep) * N steps in a usize.
    let r = n.resolve();
    let phase = r.converge.map_or(0, |c| c.max_periods());
    let total = r
        .discard
        .checked_add(phase)
        .and_then(|p| p.checked_add(r.keep))
        .and_then(|p| p.checked_mul(r.steps_per_period));
    if total.is_none() {
        return Err(out_of_range(
            "numerics",
            "(discard + converge.cap + keep) * steps_per_period overflows the step counter".into(),
        ));
    }
    Ok(())
}

/// The largest block of `numerics.converge`: the phase compares two blocks pairwise
/// (B^2 distances a block), and holds them.
pub const MAX_CONVERGE_BLOCK: u32 = 1024;
/// The largest cap of `numerics.converge`, periods.
pub const MAX_CONVERGE_CAP: u32 = 100_000;

fn check_converge(c: &crate::sections::ConvergeSpec) -> Result<(), SpecError> {
    if let Some(block) = c.block {
        if !(2..=MAX_CONVERGE_BLOCK).contains(&block) {
            return Err(out_of_range(
                "numerics.converge.block",
                format!("must be in 2..={MAX_CONVERGE_BLOCK} periods, got {block}"),
            ));
        }
    }
    if let Some(t) = c.tolerance {
        if !(1e-12..=0.5).contains(&t) {
            return Err(out_of_range(
                "numerics.converge.tolerance",
                format!("must be in [1e-12, 0.5] (relative to the orbit's scale), got {t}"),
            ));
        }
    }
    let r = c.resolve();
    if let Some(cap) = c.cap {
        if cap > MAX_CONVERGE_CAP {
            return Err(out_of_range(
                "numerics.converge.cap",
                format!("must be at most {MAX_CONVERGE_CAP} periods, got {cap}"),
            ));
        }
    }
    if r.cap < r.block.saturating_mul(2) {
        return Err(out_of_range(
            "numerics.converge.cap",
            format!(
                "must be at least two blocks ({} periods with block {}), got {}",
                r.block.saturating_mul(2),
                r.block,
                r.cap
            ),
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

fn check_sweep(spec: &JobSpec, limits: &Limits) -> Result<(), SpecError> {
    let max_points = limits.max_points;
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
    check_continuation(spec, limits)?;
    check_refine(spec)?;
    check_basins(spec)?;
    let count = spec.point_count_u128();
    if count > max_points as u128 {
        let shown = if count == u128::MAX {
            "more than 2^128".to_string()
        } else {
            count.to_string()
        };
        // A basin job's count is the grid's times K; name K when the grid alone fits.
        let field = if spec.basins.is_some() && spec.grid_count_u128() <= max_points as u128 {
            "basins.samples"
        } else {
            "sweep"
        };
        return Err(SpecError::new(
            SpecErrorKind::TooManyPoints,
            Some(field),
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

/// Continuation: one axis, a model parameter's, in increasing order, chains within the limit,
/// and numerics whose state a chain can carry.
fn check_continuation(spec: &JobSpec, limits: &Limits) -> Result<(), SpecError> {
    let mut axes = spec
        .sweep
        .iter()
        .enumerate()
        .filter(|(_, a)| a.continuation.is_some());
    let Some((i, axis)) = axes.next() else {
        return Ok(());
    };
    if let Some((j, _)) = axes.next() {
        return Err(out_of_range(
            &format!("sweep[{j}].continuation"),
            format!("at most one axis may have a continuation (sweep[{i}] has one)"),
        ));
    }
    let field = format!("sweep[{i}].continuation");
    if axis.param.is_initial() {
        return Err(out_of_range(
            &field,
            format!(
                "a continuation carries the state from point to point, so it cannot sweep the \
                 initial condition {:?}",
                axis.param.name()
            ),
        ));
    }
    if let Some(values) = &axis.values {
        // Chains run in value order; an unsorted list would make a chain jump back and forth.
        if let Some(k) = values.windows(2).position(|w| w[1] <= w[0]) {
            return Err(out_of_range(
                &format!("sweep[{i}].values[{}]", k + 1),
                format!(
                    "a continuation axis's values must increase, got {} after {}",
                    values[k + 1],
                    values[k]
                ),
            ));
        }
    }
    if spec.numerics.operator.as_deref() == Some("gl") && spec.numerics.memory.is_none() {
        return Err(out_of_range(
            "numerics.memory",
            "continuation with full-memory GL carries every earlier point's history; give \
             numerics.memory"
                .into(),
        ));
    }
    let len = axis.len() as u64;
    if len > limits.max_chain_points {
        return Err(out_of_range(
            &field,
            format!(
                "a chain of {len} points is more than the limit of {} (a chain is one unit of \
                 work)",
                limits.max_chain_points
            ),
        ));
    }
    if spec.refine.is_some() {
        return Err(out_of_range(
            "refine",
            format!("not with a continuation ({field})"),
        ));
    }
    if spec.basins.is_some() {
        return Err(out_of_range(
            "basins",
            format!("not with a continuation ({field})"),
        ));
    }
    Ok(())
}

/// Refinement: a one-axis grid, a tolerance in (0, step] and a lattice of bounded fineness; a
/// jump, if given, finite and > 0.
fn check_refine(spec: &JobSpec) -> Result<(), SpecError> {
    let Some(refine) = spec.refine else {
        return Ok(());
    };
    if spec.sweep.len() != 1 {
        return Err(out_of_range(
            "refine",
            format!("needs a one-axis sweep, got {} axes", spec.sweep.len()),
        ));
    }
    if spec.basins.is_some() {
        return Err(out_of_range("refine", "not with basins".into()));
    }
    let Some(step) = spec.sweep[0].step else {
        return Err(out_of_range(
            "refine",
            "needs a grid axis (start, stop, step), not explicit values".into(),
        ));
    };
    let t = refine.tolerance;
    check_value("refine.tolerance", t, &POSITIVE)?;
    if t > step {
        return Err(out_of_range(
            "refine.tolerance",
            format!("must be at most the grid step ({step}), got {t}"),
        ));
    }
    if let Some(jump) = refine.jump {
        check_value("refine.jump", jump, &POSITIVE)?;
    }
    let m = spec.refine_steps().unwrap_or(u64::MAX);
    if m > MAX_REFINE_STEPS {
        return Err(out_of_range(
            "refine.tolerance",
            format!(
                "gives {m} sub-steps per grid step, more than {MAX_REFINE_STEPS}; give a larger \
                 tolerance"
            ),
        ));
    }
    if refine.jump.is_some() && spec.max_index() > MAX_JUMP_POINTS {
        return Err(out_of_range(
            "refine.jump",
            format!(
                "needs a lattice of at most {MAX_JUMP_POINTS} points, this one has {}; give a \
                 larger tolerance or a coarser grid",
                spec.max_index()
            ),
        ));
    }
    Ok(())
}

/// Basins: K in range, a one-axis sweep over a model parameter, at least one finite range.
fn check_basins(spec: &JobSpec) -> Result<(), SpecError> {
    let Some(b) = &spec.basins else {
        return Ok(());
    };
    if !(1..=MAX_BASIN_SAMPLES).contains(&b.samples) {
        return Err(out_of_range(
            "basins.samples",
            format!("must be in 1..={MAX_BASIN_SAMPLES}, got {}", b.samples),
        ));
    }
    if spec.sweep.len() != 1 {
        return Err(out_of_range(
            "basins",
            format!("needs a one-axis sweep, got {} axes", spec.sweep.len()),
        ));
    }
    let param = spec.sweep[0].param;
    if param.is_initial() {
        return Err(out_of_range(
            "sweep[0].param",
            format!(
                "basins sample the initial conditions, so the axis must sweep a model parameter, \
                 not {:?}",
                param.name()
            ),
        ));
    }
    let ranges = b.ranges();
    if ranges.iter().all(|(_, r)| r.is_none()) {
        return Err(out_of_range(
            "basins",
            "give at least one range of x0, xdot0, y0, ydot0".into(),
        ));
    }
    for (p, range) in ranges {
        let Some([lo, hi]) = range else { continue };
        let field = format!("basins.{}", p.name());
        if !lo.is_finite() || !hi.is_finite() || !(hi - lo).is_finite() {
            return Err(out_of_range(
                &field,
                format!("must be a finite range [lo, hi], got [{lo}, {hi}]"),
            ));
        }
        if lo > hi {
            return Err(out_of_range(
                &field,
                format!("must be [lo, hi] with lo <= hi, got [{lo}, {hi}]"),
            ));
        }
    }
    Ok(())
}

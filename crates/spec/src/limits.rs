//! The limits a point, a job and an on-demand computation are held to, checked against the
//! kernel's cost model (`rotorsweep_kernel::cost`) before anything runs.
//!
//! One type, [`Limits`], holds every limit with documented defaults; `rotorsweep serve` sets
//! them from its flags. A job spec is checked at submission ([`Limits::check_point`] on its
//! numerics: every point of a job shares them, only the model varies, and the model does not
//! change the cost), the worker checks each point again before computing it (a lease can come
//! from a server with other limits), and the on-demand routes check [`Limits::check_trajectory`]
//! and [`Limits::check_spectrum`]. Each refusal is a [`SpecError`] naming the field at fault
//! and the limit, in the same shape as the range checks.

use rotorsweep_kernel::cost::{point_cost, spectrum_cost, trajectory_cost, DetailCost, PointCost};
use rotorsweep_kernel::{Operator, PointParams};

use crate::error::{SpecError, SpecErrorKind};

/// The default limit on points per job (docs/api.md: 1,000,000).
pub const DEFAULT_MAX_POINTS: usize = 1_000_000;

/// The limits of the service (module documentation). Work is the cost model's unit (about one
/// floating-point operation); bytes are peak heap bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// The most points one job may have. Default 1,000,000.
    pub max_points: usize,
    /// The most RK4 steps of one point's trajectory, `(discard + keep) * steps_per_period`.
    /// Default 100,000,000.
    pub max_steps_per_point: u64,
    /// The most work of one point, every stage (integration, Lyapunov, classification).
    /// Default 1e11 (4 to 9 minutes of one core on the scalar path, measured by the kernel's
    /// `cost` example; the paper's point is about 1.9e7, a full-memory GL point of the paper's
    /// numerics about 1.7e10).
    pub max_point_work: u64,
    /// The most bytes one point may allocate while it computes. Default 64 MiB (a GL memory of
    /// about a million steps with the Lyapunov exponent).
    pub max_point_bytes: u64,
    /// The most bytes of one point's stored result (its Poincare rows). Default 1 MiB (keep up
    /// to about 32,000).
    pub max_result_bytes: u64,
    /// The most bytes of a whole job's stored results. Default 16 GiB.
    pub max_job_result_bytes: u64,
    /// The most work of one on-demand trajectory or spectrum (the point recomputed and its
    /// rows). Default 1e10 (under a minute of one core).
    pub max_detail_work: u64,
    /// The most bytes of one on-demand trajectory or spectrum. Default 128 MiB.
    pub max_detail_bytes: u64,
    /// The most rows of one trajectory answer (a larger one needs a larger stride). Default
    /// 200,000 (about 10 MB of JSON).
    pub max_trajectory_rows: u64,
    /// The most points of one continuation chain (the length of the continuation axis). A
    /// chain is leased and computed in order as one unit of work, so this bounds the work of
    /// one lease. Default 20,000 (a few hours of one core at the paper's numerics).
    pub max_chain_points: u64,
    /// The most characters of a job's name (`name`); a name must also hold no control
    /// characters. Default 200 (a job listing of 1,000 jobs stays near a megabyte: names of
    /// 900 KB made one listing 68 MB).
    pub max_name_chars: usize,
    /// The most work of one analysis answer (`/attractors`, `/basins`, `/boundaries`,
    /// `/branches`), in the cost model's units (`rotorsweep_explore::cost`: about one flop).
    /// It bounds the grouping: the most attractors an analysis may form is the largest number
    /// whose modelled work fits, and at most [`Limits::max_attractors`]. Default 1e11.
    pub max_analysis_work: u64,
    /// The most bytes one analysis holds while it runs (its per-point state and its answer).
    /// Default 256 MiB.
    pub max_analysis_bytes: u64,
    /// The most attractors one analysis may form (a basin map's, or one value's of a basins
    /// job); one more is a 409 `too_many_attractors`. Default 256.
    pub max_attractors: u64,
}

/// The default of [`Limits::max_name_chars`].
pub const MAX_NAME_CHARS: usize = 200;

/// The default of [`Limits::max_attractors`].
pub const MAX_ATTRACTORS: u64 = 256;

/// The default of [`Limits::max_chain_points`].
pub const MAX_CHAIN_POINTS: u64 = 20_000;

/// The default of [`Limits::max_steps_per_point`]: the paper's point takes 75,000 steps.
pub const MAX_STEPS_PER_POINT: u64 = 100_000_000;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_points: DEFAULT_MAX_POINTS,
            max_steps_per_point: MAX_STEPS_PER_POINT,
            max_point_work: 100_000_000_000,
            max_point_bytes: 64 << 20,
            max_result_bytes: 1 << 20,
            max_job_result_bytes: 16 << 30,
            max_detail_work: 10_000_000_000,
            max_detail_bytes: 128 << 20,
            max_trajectory_rows: 200_000,
            max_chain_points: MAX_CHAIN_POINTS,
            max_name_chars: MAX_NAME_CHARS,
            max_analysis_work: 100_000_000_000,
            max_analysis_bytes: 256 << 20,
            max_attractors: MAX_ATTRACTORS,
        }
    }
}

fn too_costly(field: &str, message: String) -> SpecError {
    // The kind of a range error: a limit is a range the numerics must stay in.
    SpecError::new(SpecErrorKind::OutOfRange, Some(field), message)
}

/// The field that decides an operator's memory: GL's `memory`, CFE's `order`.
fn operator_field(p: &PointParams) -> &'static str {
    match p.numerics.operator {
        Operator::Gl { .. } => "numerics.memory",
        Operator::CfeEuler { .. } => "numerics.order",
    }
}

impl Limits {
    /// The limits with another point limit, the others the defaults.
    pub fn with_max_points(max_points: usize) -> Limits {
        Limits {
            max_points,
            ..Limits::default()
        }
    }

    /// No limit at all: for a spec validated once against the limits in force when it was
    /// stored, which a later, stricter configuration must not make unreadable.
    pub fn unlimited() -> Limits {
        Limits {
            max_points: usize::MAX,
            max_steps_per_point: u64::MAX,
            max_point_work: u64::MAX,
            max_point_bytes: u64::MAX,
            max_result_bytes: u64::MAX,
            max_job_result_bytes: u64::MAX,
            max_detail_work: u64::MAX,
            max_detail_bytes: u64::MAX,
            max_trajectory_rows: u64::MAX,
            max_chain_points: u64::MAX,
            max_name_chars: usize::MAX,
            max_analysis_work: u64::MAX,
            max_analysis_bytes: u64::MAX,
            max_attractors: u64::MAX,
        }
    }

    /// Checks one point's modelled cost; returns it, or the first limit it exceeds with the
    /// field at fault.
    pub fn check_point(&self, p: &PointParams) -> Result<PointCost, SpecError> {
        let c = point_cost(p);
        if c.steps > self.max_steps_per_point {
            return Err(too_costly(
                "numerics",
                format!(
                    "(discard + keep) * steps_per_period must be at most {}, got {}",
                    self.max_steps_per_point,
                    shown(c.steps)
                ),
            ));
        }
        if c.result_bytes > self.max_result_bytes {
            return Err(too_costly(
                "numerics.keep",
                format!(
                    "a point's stored result would be {} bytes, more than the limit of {} \
                     (32 bytes a kept period)",
                    shown(c.result_bytes),
                    self.max_result_bytes
                ),
            ));
        }
        if c.bytes() > self.max_point_bytes {
            // Name the stage that holds most of it: the Poincare rows, or the operators.
            let (field, what) = if c.rows_bytes > c.operator_bytes {
                (
                    "numerics.keep",
                    format!("{} Poincare rows", shown(c.poincare_rows)),
                )
            } else {
                (
                    operator_field(p),
                    format!(
                        "the operators' history of {} steps, both axes{}",
                        shown(c.operator_len),
                        if p.lyapunov.is_some() {
                            ", both trajectories"
                        } else {
                            ""
                        }
                    ),
                )
            };
            return Err(too_costly(
                field,
                format!(
                    "a point would allocate {} bytes, more than the limit of {} ({what})",
                    shown(c.bytes()),
                    self.max_point_bytes,
                ),
            ));
        }
        if c.work() > self.max_point_work {
            // Name what to change: the Lyapunov pass if the point fits without it, else the
            // GL memory (full-memory GL is quadratic in the steps), else the step count.
            let mut without = *p;
            without.lyapunov = None;
            let field =
                if p.lyapunov.is_some() && point_cost(&without).work() <= self.max_point_work {
                    "outputs.lyapunov"
                } else if matches!(p.numerics.operator, Operator::Gl { .. }) {
                    "numerics.memory"
                } else {
                    "numerics"
                };
            return Err(too_costly(
                field,
                format!(
                    "a point would cost {} units of work, more than the limit of {} \
                     ({} steps of the {} operator{}){}",
                    shown(c.work()),
                    self.max_point_work,
                    shown(c.steps),
                    match p.numerics.operator {
                        Operator::CfeEuler { .. } => "cfe-euler",
                        Operator::Gl { .. } => "gl",
                    },
                    if p.lyapunov.is_some() {
                        ", with the Lyapunov pass"
                    } else {
                        ""
                    },
                    if field == "numerics.memory" {
                        "; give a shorter memory length"
                    } else {
                        ""
                    }
                ),
            ));
        }
        Ok(c)
    }

    /// Checks a job of `points` points whose every point costs `cost` (the stored results).
    pub fn check_job(&self, points: u64, cost: &PointCost) -> Result<(), SpecError> {
        let total = cost.result_bytes.saturating_mul(points);
        if total > self.max_job_result_bytes {
            return Err(too_costly(
                "numerics.keep",
                format!(
                    "the job's stored results would be {} bytes ({points} points), more than \
                     the limit of {}",
                    shown(total),
                    self.max_job_result_bytes
                ),
            ));
        }
        Ok(())
    }

    fn check_detail(&self, c: DetailCost, what: &str) -> Result<DetailCost, SpecError> {
        if c.bytes() > self.max_detail_bytes {
            return Err(too_costly(
                "stride",
                format!(
                    "this {what} would allocate {} bytes ({} rows), more than the limit of {}; \
                     use a larger stride",
                    shown(c.bytes()),
                    shown(c.rows),
                    self.max_detail_bytes
                ),
            ));
        }
        if c.work() > self.max_detail_work {
            return Err(too_costly(
                "numerics",
                format!(
                    "this point costs too much to recompute on demand: {} units of work, more \
                     than the limit of {} ({} steps)",
                    shown(c.work()),
                    self.max_detail_work,
                    shown(c.point.steps)
                ),
            ));
        }
        Ok(c)
    }

    /// Checks an on-demand trajectory of `p` at `stride` (rows, memory, work).
    pub fn check_trajectory(&self, p: &PointParams, stride: u64) -> Result<DetailCost, SpecError> {
        let c = trajectory_cost(p, stride);
        if c.rows > self.max_trajectory_rows {
            let kept = (p.numerics.keep as u64).saturating_mul(p.numerics.steps_per_period as u64);
            return Err(too_costly(
                "stride",
                format!(
                    "stride {stride} gives {} rows, more than {}; use a stride of at least {}",
                    shown(c.rows),
                    self.max_trajectory_rows,
                    kept.div_ceil(self.max_trajectory_rows.max(1))
                ),
            ));
        }
        self.check_detail(c, "trajectory")
    }

    /// Checks a job's name: at most [`Limits::max_name_chars`] characters and no control
    /// characters (a name is shown in listings, the dashboard and logs). [`Limits::unlimited`]
    /// checks neither, so that a stored name from before the rule still reads.
    pub fn check_name(&self, name: Option<&str>) -> Result<(), SpecError> {
        let Some(name) = name else { return Ok(()) };
        if self.max_name_chars == usize::MAX {
            return Ok(());
        }
        let chars = name.chars().count();
        if chars > self.max_name_chars {
            return Err(too_costly(
                "name",
                format!(
                    "a job name has at most {} characters, got {chars}",
                    self.max_name_chars
                ),
            ));
        }
        if let Some(c) = name.chars().find(|c| c.is_control()) {
            return Err(too_costly(
                "name",
                format!("a job name holds no control characters, got {c:?}"),
            ));
        }
        Ok(())
    }

    /// Checks an on-demand spectrum of `p` at `stride` (FFT length, memory, work).
    pub fn check_spectrum(&self, p: &PointParams, stride: u64) -> Result<DetailCost, SpecError> {
        self.check_detail(spectrum_cost(p, stride), "spectrum")
    }
}

/// A modelled number as text: "more than 2^64" where the model saturated.
fn shown(v: u64) -> String {
    if v == u64::MAX {
        "more than 2^64".to_owned()
    } else {
        v.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_point_passes_with_room() {
        let p = PointParams::paper(0.5, 1.0);
        let c = Limits::default().check_point(&p).unwrap();
        assert!(c.work() * 1000 < Limits::default().max_point_work);
    }

    #[test]
    fn gl_with_a_petabyte_memory_costs_what_its_run_holds() {
        let mut p = PointParams::paper(0.5, 1.0);
        p.numerics.operator = Operator::Gl {
            memory: Some(1_000_000_000_000_000),
        };
        assert!(Limits::default().check_point(&p).is_ok());
        p.numerics.discard = 0;
        p.numerics.keep = 100;
        p.numerics.steps_per_period = 100_000;
        let e = Limits::default().check_point(&p).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("numerics.memory"), "{e}");
    }

    #[test]
    fn a_job_name_is_bounded_and_has_no_control_characters_unless_unlimited() {
        let spec = |name: &str| {
            serde_json::json!({"name": name,
            "sweep": [{"param": "s", "values": [1.0]}]})
            .to_string()
        };
        let ok = "é".repeat(MAX_NAME_CHARS);
        assert!(crate::JobSpec::parse(&spec(&ok)).is_ok());
        for bad in [
            "é".repeat(MAX_NAME_CHARS + 1),
            "a\tb".into(),
            "\u{85}".into(),
        ] {
            let e = crate::JobSpec::parse(&spec(&bad)).unwrap_err();
            assert_eq!(e.field.as_deref(), Some("name"), "{bad:?}: {e}");
            assert_eq!(e.code(), "out_of_range");
            // A stored spec is read again without limits: its old name still reads.
            assert!(crate::JobSpec::parse_with_limits(&spec(&bad), &Limits::unlimited()).is_ok());
        }
    }
}

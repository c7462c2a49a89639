//! Reading a spec: JSON -> [`JobSpec`] (crate::diagnose names the field at fault), the preset
//! resolved into its fields (crate::presets), then every rule of crate::check.

use crate::error::{SpecError, SpecErrorKind};
use crate::limits::{Limits, DEFAULT_MAX_POINTS};
use crate::sections::OutputsSpec;
use crate::spec::JobSpec;

impl JobSpec {
    /// Parses and validates a spec from JSON with the default point limit.
    pub fn parse(json: &str) -> Result<JobSpec, SpecError> {
        JobSpec::parse_with_limit(json, DEFAULT_MAX_POINTS)
    }

    /// Parses and validates a spec from JSON; more than `max_points` points is an error.
    pub fn parse_with_limit(json: &str, max_points: usize) -> Result<JobSpec, SpecError> {
        JobSpec::parse_with_limits(json, &Limits::with_max_points(max_points))
    }

    /// Parses and validates a spec from JSON against every limit of `limits` (the point count
    /// and each stage of the cost model).
    pub fn parse_with_limits(json: &str, limits: &Limits) -> Result<JobSpec, SpecError> {
        crate::diagnose::from_json(json)?.validate_with(limits)
    }

    /// Parses and validates the spec of a job being created (POST /api/v1/jobs, `rotorsweep
    /// sweep`) with the default point limit: [`JobSpec::parse_new_with_limits`].
    pub fn parse_new(json: &str) -> Result<JobSpec, SpecError> {
        JobSpec::parse_new_with_limits(json, &Limits::with_max_points(DEFAULT_MAX_POINTS))
    }

    /// Parses and validates the spec of a job being created, with the defaults of a new job
    /// written into it before the checks ([`JobSpec::with_new_job_defaults`]): an analysis job
    /// that does not say `numerics.converge` gets `{}`. Only creation does this; a stored spec
    /// is read with [`JobSpec::parse_with_limits`], so a job stored before the default (or
    /// running) resolves as it did, and the spec a new job stores is read back as it was
    /// created. A limit that the default alone breaks says so and how to turn it off.
    pub fn parse_new_with_limits(json: &str, limits: &Limits) -> Result<JobSpec, SpecError> {
        let spec = crate::diagnose::from_json(json)?.resolve_preset()?;
        let defaulted = spec.clone().with_new_job_defaults();
        if defaulted == spec {
            crate::check::check(&spec, limits)?;
            return Ok(spec);
        }
        match crate::check::check(&defaulted, limits) {
            Ok(()) => Ok(defaulted),
            Err(mut e) => {
                if crate::check::check(&spec, limits).is_ok() {
                    e.message.push_str(
                        " (numerics.converge is on by default for an analysis job, its cap of \
                         periods counted: give numerics.converge a smaller cap, or false for \
                         the paper's fixed discard)",
                    );
                }
                Err(e)
            }
        }
    }

    /// Validates an already-deserialised spec (resolving its preset).
    ///
    /// The preset's fields are the defaults and the spec's own fields override them, field by
    /// field (inside `model`, `model.physical`, `numerics` and `outputs`); a non-empty `sweep`
    /// replaces the preset's sweep as a whole. The result keeps the preset's name in `preset`
    /// and is a fixed point: validating it again gives the same spec.
    pub fn validate(self, max_points: usize) -> Result<JobSpec, SpecError> {
        self.validate_with(&Limits::with_max_points(max_points))
    }

    /// [`JobSpec::validate`] against every limit of `limits`.
    pub fn validate_with(self, limits: &Limits) -> Result<JobSpec, SpecError> {
        let spec = self.resolve_preset()?;
        crate::check::check(&spec, limits)?;
        Ok(spec)
    }

    fn resolve_preset(self) -> Result<JobSpec, SpecError> {
        let Some(name) = self.preset.clone() else {
            return Ok(self);
        };
        let Some(base) = crate::presets::preset(&name) else {
            return Err(SpecError::new(
                SpecErrorKind::UnknownPreset,
                Some("preset"),
                format!(
                    "unknown preset `{name}`; known presets: {}",
                    crate::presets::PRESET_NAMES.join(", ")
                ),
            ));
        };
        Ok(JobSpec {
            name: self.name.or(base.name),
            preset: Some(name),
            model: self.model.merged_over(base.model),
            numerics: self.numerics.merged_over(base.numerics),
            outputs: OutputsSpec {
                lyapunov: self.outputs.lyapunov.or(base.outputs.lyapunov),
            },
            sweep: if self.sweep.is_empty() {
                base.sweep
            } else {
                self.sweep
            },
            priority: self.priority,
            refine: self.refine,
            basins: self.basins,
        })
    }
}

//! The paper's figures as presets (MODEL.md section 6).

use crate::spec::JobSpec;

/// Every preset name.
pub const PRESET_NAMES: &[&str] = &[];

/// The preset of that name, unvalidated, or None.
pub fn preset(_name: &str) -> Option<JobSpec> {
    todo!("spec helper")
}

//! Why an analysis does not apply to a job, or costs too much: the error the summaries
//! (`crate::summary`) and the cost model's plan (`crate::cost`) both return.

/// Why a summary does not apply to a job.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SummaryError {
    /// The machine-readable code: `not_a_basins_job`, `not_a_continuation_both_job`,
    /// `not_one_axis`, `too_many_points`; `analysis_too_expensive` (the cost model's plan,
    /// `crate::cost::plan`) and `too_many_attractors` (a grouping's cap).
    pub code: &'static str,
    /// What is wrong, in a sentence.
    pub message: String,
}

impl std::fmt::Display for SummaryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SummaryError {}

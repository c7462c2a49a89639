//! What the two tables share: the point handed to them, and the conversions of its numbers.

use rotorsweep_kernel::{PointParams, PointResult};
use rotorsweep_spec::output::PointTag;

use crate::columns::ColumnData;
use crate::Error;

/// One finished point, as a writer takes it.
#[derive(Clone, Copy, Debug)]
pub struct Point<'a> {
    /// The point's index in its job.
    pub index: u64,
    /// Its parameters (`JobSpec::point`).
    pub params: &'a PointParams,
    /// Its result; None for a failed point (status "failed", nulls, no samples).
    pub result: Option<&'a PointResult>,
    /// Its continuation branch or basin sample (`JobSpec::point_tag`).
    pub tag: PointTag,
    /// Who computed it (the server's points); None when unknown or not asked for.
    pub computed_by: Option<ComputedBy<'a>>,
}

/// Who computed a point: the columns `computed_by_worker` and `computed_by_user` of the
/// server's points table, as its points.csv has them.
#[derive(Clone, Copy, Debug)]
pub struct ComputedBy<'a> {
    /// The worker's name.
    pub worker: &'a str,
    /// The user it acted for; None for the server's own workers.
    pub user: Option<&'a str>,
}

/// A table's row group being filled.
pub(crate) trait Columns: Send {
    /// The columns in the file's order, with their names.
    fn columns(&mut self) -> Vec<(&'static str, &mut dyn ColumnData)>;
    /// Appends a point's rows.
    fn push(&mut self, point: &Point<'_>) -> Result<(), Error>;
    /// The rows buffered.
    fn rows(&self) -> usize;
    /// Whether the buffered rows make a row group.
    fn full(&self) -> bool;
    /// Called once every column has been written out.
    fn emptied(&mut self);
}

/// A float of a nullable column: null unless finite, as the point object writes it.
pub(crate) fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

pub(crate) fn int64(column: &'static str, v: u64) -> Result<i64, Error> {
    i64::try_from(v).map_err(|_| Error::OutOfRange { column, value: v })
}

pub(crate) fn int32(column: &'static str, v: usize) -> Result<i32, Error> {
    i32::try_from(v).map_err(|_| Error::OutOfRange {
        column,
        value: v as u64,
    })
}

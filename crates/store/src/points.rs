//! Points as stored: their states, the result columns, and the decoding of a row into a
//! [`StoredPoint`].
//!
//! The result columns are listed once, in [`RESULT_COLUMNS`]: the statement that stores a
//! result, the one that copies a cached result, the one that removes a rejected result and the
//! one that reads a point all build their column lists from it, so a column added for a new
//! kind of result is added here and nowhere else. Their values go through
//! [`ResultColumns`] ([`crate::codec`]: bitwise floats, the Poincare BLOB).

use sqlx::query::Query;
use sqlx::sqlite::{SqliteArguments, SqliteRow};
use sqlx::{Row, Sqlite};

use rotorsweep_kernel::PointResult;

use crate::codec::{ResultColumns, StoredF64};
use crate::records::Slots;
use crate::StoreError;

/// How far a stored result is trusted (the `trust` column, 0010).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Trust {
    /// Computed by the server's own workers.
    Local,
    /// Reported by a remote worker, recomputed by the server and found bitwise equal.
    Verified,
    /// Reported by a worker of the job's owner, not checked.
    Owner,
    /// Reported by a pool worker for another user's job, not checked.
    Pool,
    /// Reported by a remote worker before provenance was recorded.
    Unknown,
}

impl Trust {
    /// The column's (and the API's) spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Trust::Local => "local",
            Trust::Verified => "verified",
            Trust::Owner => "owner",
            Trust::Pool => "pool",
            Trust::Unknown => "unknown",
        }
    }

    /// Parses [`Trust::as_str`]'s spelling.
    pub fn parse(s: &str) -> Option<Trust> {
        Some(match s {
            "local" => Trust::Local,
            "verified" => Trust::Verified,
            "owner" => Trust::Owner,
            "pool" => Trust::Pool,
            "unknown" => Trust::Unknown,
            _ => return None,
        })
    }
}

/// A point's place in the queue (the `points.state` column).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PointState {
    /// Waiting for a lease.
    Queued,
    /// Under a lease.
    Running,
    /// A result is stored (ok or diverged).
    Done,
    /// Its retries are used up; the last error message is stored.
    Failed,
}

impl PointState {
    /// Every state, in the order of migration 0001's `CHECK` list.
    pub const ALL: [PointState; 4] = [
        PointState::Queued,
        PointState::Running,
        PointState::Done,
        PointState::Failed,
    ];

    /// The stored form: "queued", "running", "done", "failed".
    pub fn as_str(&self) -> &'static str {
        match self {
            PointState::Queued => "queued",
            PointState::Running => "running",
            PointState::Done => "done",
            PointState::Failed => "failed",
        }
    }

    /// Parses [`PointState::as_str`]'s form.
    pub fn parse(s: &str) -> Option<PointState> {
        PointState::ALL.into_iter().find(|p| p.as_str() == s)
    }

    /// The `state` column of `row`, as a state (an unknown one is [`StoreError::Corrupt`]).
    pub(crate) fn from_row(row: &SqliteRow) -> Result<PointState, StoreError> {
        let state: String = row.try_get("state")?;
        PointState::parse(&state)
            .ok_or_else(|| StoreError::Corrupt(format!("point state {state:?}")))
    }
}

/// A stored point: its index and, if it has one, its outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredPoint {
    /// Point index within the job.
    pub index: u64,
    /// The outcome.
    pub outcome: StoredOutcome,
    /// Where the result came from.
    pub source: PointSource,
    /// Who computed it (or reported its failure), and how far it is trusted; None for a point
    /// stored before provenance was recorded with no worker named.
    pub computed_by: Option<ComputedBy>,
}

/// Who computed a stored point: the worker, the user it acted for, and the trust the result
/// has ([`Trust`]). A cached copy names its origin's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ComputedBy {
    /// The worker's name (`local-0` for the server's own, `remote:{user}:{worker}` for a remote
    /// one), as it leased the point.
    pub worker: String,
    /// The user the worker acted for; None for the server's own workers.
    pub user: Option<String>,
    /// How far the result is trusted.
    pub trust: Trust,
}

/// Where a stored point's result came from (docs/api.md point `source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointSource {
    /// Computed for this job (or not finished with a result).
    Computed,
    /// Copied, when the job was created, from point `index` of job `job`, whose key was equal.
    Cached {
        /// The job it was copied from (which may since have been deleted).
        job: i64,
        /// The point index in that job.
        index: u64,
    },
}

/// What is stored for a finished point.
// Not boxed: the size is a few words next to the Poincare vectors that the result owns, and
// callers match on the two variants directly.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum StoredOutcome {
    /// A result (ok or diverged), bitwise as computed, with the compute time.
    Result(PointResult, std::time::Duration),
    /// Used up its retries; the last error message.
    Failed(String),
}

/// The columns of a point that hold its result: those of [`ResultColumns`], in its fields'
/// order (every result stored before migration 0012 has them), and its record and slot (every
/// result stored since, which has the first four of the others: [`STORED_COLUMNS`]).
pub(crate) const RESULT_COLUMNS: [&str; 16] = [
    "status",
    "diverged_period",
    "regime_kind",
    "regime_period",
    "best_period",
    "best_residual",
    "stretching",
    "regime_lle",
    "lle",
    "max_r",
    "rub_fraction",
    "compute_ns",
    "poincare_rows",
    "poincare",
    "record_id",
    "record_slot",
];

/// The result columns a result stored now writes ([`store_results_sql`]): what SQL reads of
/// it (the refinement rounds read the regime), and where its record is.
pub(crate) const STORED_COLUMNS: [&str; 6] = [
    "status",
    "diverged_period",
    "regime_kind",
    "regime_period",
    "record_id",
    "record_slot",
];

/// `column = <value of column>` for every result column, comma-separated.
fn assignments(value: impl Fn(&str) -> String) -> String {
    RESULT_COLUMNS
        .iter()
        .map(|c| format!("{c} = {}", value(c)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `status = o.status, ...`: the result columns copied from the row aliased `from`.
pub(crate) fn set_result_from(from: &str) -> String {
    assignments(|c| format!("{from}.{c}"))
}

/// The most results one [`store_results_sql`] statement stores: 10 parameters a row, far
/// inside SQLite's 32,766, and a few hundred rows already make the statement's own cost (sqlx's
/// hand-off to its connection thread, the parse of a cached statement) small next to the rows.
pub(crate) const STORE_CHUNK: usize = 256;

/// One statement that stores `rows` results of one lease: the `done` transition of
/// [`crate::queue`]'s report, fenced by the lease's `seq`, for many points at once (a statement
/// a point cost about twice the row writes themselves; issue 11's server share).
///
/// Parameters, in order (the order of their `?` in the text): for each row its `idx`,
/// `result_seq`, `end_state`, `trust` and the [`STORED_COLUMNS`] ([`bind_stored_row`]); then
/// `completed_by`, `reporter_id`, `reporter`, `job_id` and the lease's `seq`. The other result
/// columns stay NULL: a running point has none (every way back to the queue clears them).
pub(crate) fn store_results_sql(rows: usize) -> String {
    let row = format!("({})", vec!["?"; 4 + STORED_COLUMNS.len()].join(", "));
    format!(
        "WITH v(idx, result_seq, end_state, trust, {}) AS (VALUES {}) \
         UPDATE points SET state = 'done', lease_token = NULL, lease_expires_at = NULL, \
           error = NULL, {}, result_seq = v.result_seq, trust = v.trust, completed_by = ?, \
           reporter_id = ?, reporter = ?, end_state = v.end_state \
         FROM v WHERE points.job_id = ? AND points.idx = v.idx AND points.state = 'running' \
           AND points.lease_token = ?",
        STORED_COLUMNS.join(", "),
        vec![row; rows].join(", "),
        STORED_COLUMNS
            .iter()
            .map(|c| format!("{c} = v.{c}"))
            .collect::<Vec<_>>()
            .join(", "),
    )
}

/// The [`STORED_COLUMNS`] of a result, as bound: status, diverged period, regime kind and
/// period, record id and slot.
pub(crate) struct StoredColumns {
    pub status: &'static str,
    pub diverged_period: Option<i64>,
    pub regime_kind: &'static str,
    pub regime_period: Option<i64>,
    pub record_id: i64,
    pub record_slot: i64,
}

impl StoredColumns {
    /// The columns of `r`, stored in slot `record_slot` of record `record_id`.
    pub(crate) fn of(r: &PointResult, (record_id, record_slot): (i64, i64)) -> StoredColumns {
        use rotorsweep_kernel::Status;
        use rotorsweep_record::names;
        let as_i64 = |v: usize| i64::try_from(v).unwrap_or(i64::MAX);
        StoredColumns {
            status: names::status_name(r.status),
            diverged_period: match r.status {
                Status::Ok => None,
                Status::Diverged { period } => Some(as_i64(period)),
            },
            regime_kind: names::regime_name(r.regime.kind),
            regime_period: names::regime_period(r.regime.kind).map(as_i64),
            record_id,
            record_slot,
        }
    }
}

/// Binds one row of [`store_results_sql`].
pub(crate) fn bind_stored_row<'q>(
    q: Query<'q, Sqlite, SqliteArguments<'q>>,
    idx: i64,
    result_seq: i64,
    end_state: Option<&'q [u8]>,
    trust: Trust,
    c: StoredColumns,
) -> Query<'q, Sqlite, SqliteArguments<'q>> {
    q.bind(idx)
        .bind(result_seq)
        .bind(end_state)
        .bind(trust.as_str())
        .bind(c.status)
        .bind(c.diverged_period)
        .bind(c.regime_kind)
        .bind(c.regime_period)
        .bind(c.record_id)
        .bind(c.record_slot)
}

/// How many times `word` stands as a whole identifier in `sql` (the statement tests count
/// the places a column is named).
#[cfg(test)]
pub(crate) fn word_count(sql: &str, word: &str) -> usize {
    sql.split(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
        .filter(|w| *w == word)
        .count()
}

/// `status = NULL, ...`: the result columns cleared.
pub(crate) fn clear_result() -> String {
    assignments(|_| "NULL".to_owned())
}

/// The columns [`point_from_row`] reads, for a `SELECT`.
pub(crate) fn point_columns() -> String {
    format!(
        "idx, state, error, {}, source_job, source_idx, worker, reporter, trust",
        RESULT_COLUMNS.join(", ")
    )
}

fn opt_f64(row: &SqliteRow, col: &str) -> Result<Option<f64>, StoreError> {
    Ok(row.try_get::<Option<StoredF64>, _>(col)?.map(|v| v.0))
}

fn req_f64(row: &SqliteRow, col: &str, index: u64) -> Result<f64, StoreError> {
    opt_f64(row, col)?.ok_or_else(|| StoreError::Corrupt(format!("point {index}: no {col}")))
}

/// The result of the done point `index` in `row`, and its compute time: from its record (the
/// slot must hold `origin`, the point itself or the one a cached copy copies), or for a result
/// stored before migration 0012 from its columns.
fn result_from_row(
    row: &SqliteRow,
    index: u64,
    origin: u64,
    slots: &mut Slots,
) -> Result<(PointResult, std::time::Duration), StoreError> {
    let record: Option<i64> = row.try_get("record_id")?;
    let slot: Option<i64> = row.try_get("record_slot")?;
    if let (Some(id), Some(slot)) = (record, slot) {
        return slots.result(id, slot, origin);
    }
    let status: Option<String> = row.try_get("status")?;
    let kind: Option<String> = row.try_get("regime_kind")?;
    let cols = ResultColumns {
        status: ResultColumns::static_status(status.as_deref().unwrap_or("")),
        diverged_period: row.try_get("diverged_period")?,
        regime_kind: ResultColumns::static_kind(kind.as_deref().unwrap_or("")),
        regime_period: row.try_get("regime_period")?,
        best_period: row.try_get("best_period")?,
        best_residual: opt_f64(row, "best_residual")?,
        stretching: opt_f64(row, "stretching")?,
        regime_lle: opt_f64(row, "regime_lle")?,
        lle: opt_f64(row, "lle")?,
        max_r: req_f64(row, "max_r", index)?,
        rub_fraction: req_f64(row, "rub_fraction", index)?,
        compute_ns: row.try_get::<Option<i64>, _>("compute_ns")?.unwrap_or(0),
        poincare_rows: row.try_get::<Option<i64>, _>("poincare_rows")?.unwrap_or(0),
        poincare: row
            .try_get::<Option<Vec<u8>>, _>("poincare")?
            .unwrap_or_default(),
    };
    cols.into_result()
        .map_err(|e| StoreError::Corrupt(format!("point {index}: {}", e.0)))
}

/// A finished point read with [`point_columns`].
/// `slots` holds the records' points the rows of the read name ([`Slots::of_rows`]).
pub(crate) fn point_from_row(
    row: &SqliteRow,
    slots: &mut Slots,
) -> Result<StoredPoint, StoreError> {
    let idx: i64 = row.try_get("idx")?;
    let index =
        u64::try_from(idx).map_err(|_| StoreError::Corrupt(format!("point index {idx}")))?;
    let source_job: Option<i64> = row.try_get("source_job")?;
    let source_idx: Option<i64> = row.try_get("source_idx")?;
    let source = match (source_job, source_idx) {
        (Some(job), Some(idx)) => PointSource::Cached {
            job,
            index: u64::try_from(idx)
                .map_err(|_| StoreError::Corrupt(format!("point {index}: source index {idx}")))?,
        },
        _ => PointSource::Computed,
    };
    let origin = match source {
        PointSource::Cached { index, .. } => index,
        PointSource::Computed => index,
    };
    let outcome = match PointState::from_row(row)? {
        PointState::Failed => StoredOutcome::Failed(
            row.try_get::<Option<String>, _>("error")?
                .unwrap_or_default(),
        ),
        PointState::Done => {
            let (r, t) = result_from_row(row, index, origin, slots)?;
            StoredOutcome::Result(r, t)
        }
        other => {
            return Err(StoreError::Corrupt(format!(
                "point {index} read as finished in state {:?}",
                other.as_str()
            )))
        }
    };
    let trust: Option<String> = row.try_get("trust")?;
    let computed_by = match row.try_get::<Option<String>, _>("worker")? {
        Some(worker) => Some(ComputedBy {
            worker,
            user: row.try_get("reporter")?,
            trust: match trust.as_deref() {
                Some(t) => Trust::parse(t)
                    .ok_or_else(|| StoreError::Corrupt(format!("point {index}: trust {t:?}")))?,
                None => Trust::Unknown,
            },
        }),
        None => None,
    };
    Ok(StoredPoint {
        index,
        outcome,
        source,
        computed_by,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const INIT: &str = include_str!("../../../migrations/0001_init.sql");

    /// The quoted names in the `CHECK (column IN (...))` of `column` in migration 0001.
    fn check_list(column: &str) -> Vec<String> {
        let open = format!("CHECK ({column} IN (");
        let start = INIT.find(&open).expect("the CHECK of the column") + open.len();
        let end = start + INIT[start..].find(')').expect("the end of the list");
        INIT[start..end]
            .split(',')
            .map(|s| s.trim().trim_matches('\'').to_owned())
            .collect()
    }

    #[test]
    fn point_states_are_the_migrations_check_list() {
        let names: Vec<String> = PointState::ALL
            .iter()
            .map(|s| s.as_str().to_owned())
            .collect();
        assert_eq!(names, check_list("state"));
        for s in PointState::ALL {
            assert_eq!(PointState::parse(s.as_str()), Some(s));
        }
        assert_eq!(PointState::parse("Done"), None);
    }

    const RECORDS: &str = include_str!("../../../migrations/0012_records.sql");

    #[test]
    fn result_columns_are_columns_of_the_points_table() {
        let table = &INIT[INIT.find("CREATE TABLE points").expect("the points table")..];
        let table = &table[..table.find(");").expect("its end")];
        let mut declared: Vec<&str> = table
            .lines()
            .skip(1)
            .filter_map(|l| l.split_whitespace().next())
            .map(|w| w.trim_end_matches(','))
            .collect();
        // And those that 0012 adds.
        declared.extend(RECORDS.lines().filter_map(|l| {
            l.strip_prefix("ALTER TABLE points ADD COLUMN ")
                .and_then(|c| c.split_whitespace().next())
        }));
        for c in RESULT_COLUMNS {
            assert!(declared.contains(&c), "{c} is not declared: {declared:?}");
        }
    }

    #[test]
    fn the_statements_name_each_result_column_once() {
        for sql in [set_result_from("o"), clear_result(), point_columns()] {
            for c in RESULT_COLUMNS {
                let n = sql
                    .split(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
                    .filter(|w| *w == c)
                    .count();
                let want = if sql.contains("o.") { 2 } else { 1 };
                assert_eq!(n, want, "{c} in {sql}");
            }
        }
    }

    #[test]
    fn the_batched_store_names_each_column_in_its_three_places_and_binds_every_row() {
        for rows in [1, 7, STORE_CHUNK] {
            let sql = store_results_sql(rows);
            for c in STORED_COLUMNS {
                // In the CTE's column list, as the target of SET and as v's column.
                assert_eq!(word_count(&sql, c), 3, "{c} in {sql}");
            }
            let params = sql.matches('?').count();
            // Per row idx, result_seq, end_state, trust and the columns; then completed_by,
            // reporter_id, reporter, job_id and the lease's seq.
            assert_eq!(params, rows * (4 + STORED_COLUMNS.len()) + 5, "{sql}");
            assert!(STORED_COLUMNS.iter().all(|c| RESULT_COLUMNS.contains(c)));
        }
    }
}

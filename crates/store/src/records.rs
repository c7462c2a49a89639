//! Chunk records (migration 0012): a report's results appended to `records` as chunk records of
//! `rotorsweep_record::chunk`, read back for the rows that name them, and deleted with their
//! job once no other job's cached copy names them.
//!
//! A point's row names its record and its slot there (`record_id`, `record_slot`); a cached copy
//! names the record of the result it copies, whose slot holds the index of that original
//! point, so every read checks that the slot is the point it should be.

use std::collections::{BTreeMap, HashMap};
use std::time::Duration;

use rotorsweep_kernel::PointResult;
use rotorsweep_record::chunk::{ChunkView, Outcome};
use rotorsweep_record::{ChunkPoint, ChunkWriter};
use sqlx::sqlite::SqliteRow;
use sqlx::{Row, SqliteConnection};

use crate::StoreError;

/// A record takes results until their Poincare rows reach this many bytes: the most a read of
/// one point loads beside the point itself.
pub(crate) const RECORD_BYTES: usize = 256 * 1024;
/// ... or until it holds this many points.
pub(crate) const RECORD_POINTS: usize = 256;
/// Records read by one statement: a few megabytes at [`RECORD_BYTES`].
const READ_GROUP: usize = 16;

/// One result to append: its point index, the result and its compute time.
pub(crate) type Appended<'a> = (i64, &'a PointResult, Duration);

/// Appends `results` to job `job_id`'s records, in order; returns each one's record id and
/// slot. Records are cut at [`RECORD_BYTES`] or [`RECORD_POINTS`].
pub(crate) async fn append(
    conn: &mut SqliteConnection,
    job_id: i64,
    results: &[Appended<'_>],
) -> Result<Vec<(i64, i64)>, StoreError> {
    let mut placed = Vec::with_capacity(results.len());
    let mut rest = results;
    while !rest.is_empty() {
        let mut bytes = 0usize;
        let take = rest
            .iter()
            .take(RECORD_POINTS)
            .take_while(|(_, r, _)| {
                let first = bytes == 0;
                bytes += 32 * r.poincare.len() + 1;
                first || bytes <= RECORD_BYTES
            })
            .count();
        let (these, after) = rest.split_at(take);
        let mut w = ChunkWriter::new();
        for (idx, r, t) in these {
            // Indices are non-negative (the store writes them from u64 point indices).
            w.push_computed(*idx as u64, r, t.as_nanos() as u64, None);
        }
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO records (job_id, points, bytes) VALUES (?, ?, ?) RETURNING id",
        )
        .bind(job_id)
        .bind(these.len() as i64)
        .bind(w.finish())
        .fetch_one(&mut *conn)
        .await?;
        placed.extend((0..these.len() as i64).map(|slot| (id, slot)));
        rest = after;
    }
    Ok(placed)
}

/// The points of records that rows name, by (record id, slot).
#[derive(Debug, Default)]
pub(crate) struct Slots(HashMap<(i64, i64), ChunkPoint>);

impl Slots {
    /// Reads the slots that `rows` name (their `record_id` and `record_slot` columns), each
    /// record once, a few at a time.
    pub(crate) async fn of_rows(
        conn: &mut SqliteConnection,
        rows: &[SqliteRow],
    ) -> Result<Slots, StoreError> {
        let mut wanted: BTreeMap<i64, Vec<i64>> = BTreeMap::new();
        for row in rows {
            let id: Option<i64> = row.try_get("record_id")?;
            let slot: Option<i64> = row.try_get("record_slot")?;
            if let (Some(id), Some(slot)) = (id, slot) {
                wanted.entry(id).or_default().push(slot);
            }
        }
        let mut out = HashMap::new();
        let ids: Vec<i64> = wanted.keys().copied().collect();
        for group in ids.chunks(READ_GROUP) {
            let sql = format!(
                "SELECT id, bytes FROM records WHERE id IN ({})",
                vec!["?"; group.len()].join(", ")
            );
            let mut q = sqlx::query(&sql);
            for id in group {
                q = q.bind(id);
            }
            let found = q.fetch_all(&mut *conn).await?;
            if found.len() != group.len() {
                return Err(StoreError::Corrupt(format!(
                    "{} of the records {group:?} are missing",
                    group.len() - found.len()
                )));
            }
            for row in &found {
                let id: i64 = row.try_get("id")?;
                let bytes: &[u8] = row.try_get("bytes")?;
                let view = ChunkView::parse(bytes, RECORD_POINTS)
                    .map_err(|e| StoreError::Corrupt(format!("record {id}: {e}")))?;
                for &slot in &wanted[&id] {
                    let k = usize::try_from(slot)
                        .ok()
                        .filter(|k| *k < view.len())
                        .ok_or_else(|| {
                            StoreError::Corrupt(format!("record {id} has no slot {slot}"))
                        })?;
                    let point = view
                        .point(k)
                        .map_err(|e| StoreError::Corrupt(format!("record {id}: {e}")))?;
                    out.insert((id, slot), point);
                }
            }
        }
        Ok(Slots(out))
    }

    /// The result in slot `slot` of record `id`, which must be point `index` (the original's
    /// index, for a cached copy).
    pub(crate) fn result(
        &self,
        id: i64,
        slot: i64,
        index: u64,
    ) -> Result<(PointResult, Duration), StoreError> {
        let point = self
            .0
            .get(&(id, slot))
            .ok_or_else(|| StoreError::Corrupt(format!("record {id} slot {slot} was not read")))?;
        if point.index != index {
            return Err(StoreError::Corrupt(format!(
                "record {id} slot {slot} holds point {}, not {index}",
                point.index
            )));
        }
        match &point.outcome {
            Outcome::Computed {
                result, compute_ns, ..
            } => Ok((result.clone(), Duration::from_nanos(*compute_ns))),
            Outcome::Error(_) => Err(StoreError::Corrupt(format!(
                "record {id} slot {slot} holds an error"
            ))),
        }
    }
}

/// Deletes the records that the points of job `job_id` name, and the job's own, that no point
/// outside the job names: run before the job's points are deleted, in the same transaction.
/// Another job's cached copy keeps the record it names.
pub(crate) async fn delete_for_job(
    conn: &mut SqliteConnection,
    job_id: i64,
) -> Result<u64, StoreError> {
    let deleted = sqlx::query(
        "DELETE FROM records WHERE id IN ( \
             SELECT record_id FROM points WHERE job_id = ?1 AND record_id IS NOT NULL \
             UNION SELECT id FROM records WHERE job_id = ?1) \
           AND NOT EXISTS (SELECT 1 FROM points p \
             WHERE p.record_id = records.id AND p.job_id <> ?1)",
    )
    .bind(job_id)
    .execute(&mut *conn)
    .await?
    .rows_affected();
    Ok(deleted)
}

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
use rotorsweep_record::poincare::ROW_BYTES;
use rotorsweep_record::{ChunkPoint, ChunkWriter};
use sqlx::sqlite::SqliteRow;
use sqlx::{Row, SqliteConnection};

use crate::StoreError;

/// A record takes results until their Poincare rows reach this many bytes: the most a read of
/// one point loads beside the point itself (bench/reads.sh: at 256 KiB a point's read took
/// x1.45 the time of the row it was before, at 64 KiB x1.33; a report of 256 paper-sized
/// points is 52 records).
pub(crate) const RECORD_BYTES: usize = 16 * 1024;
/// ... or until it holds this many points.
pub(crate) const RECORD_POINTS: usize = 256;
/// Records read by one statement: about a megabyte at [`RECORD_BYTES`].
const READ_GROUP: usize = 64;
/// Records inserted by one statement (the statement texts are few: one a group size).
const INSERT_GROUP: usize = 64;

/// One result to append: its point index, the result and its compute time.
pub(crate) type Appended<'a> = (i64, &'a PointResult, Duration);

/// Appends `results` to job `job_id`'s records, in order; returns each one's record id and
/// slot. Records are cut at [`RECORD_BYTES`] or [`RECORD_POINTS`].
pub(crate) async fn append(
    conn: &mut SqliteConnection,
    job_id: i64,
    results: &[Appended<'_>],
) -> Result<Vec<(i64, i64)>, StoreError> {
    // The records of one report, encoded, then inserted a few a statement.
    let mut encoded: Vec<(usize, Vec<u8>)> = Vec::new();
    let mut rest = results;
    while !rest.is_empty() {
        let mut bytes = 0usize;
        let take = rest
            .iter()
            .take(RECORD_POINTS)
            .take_while(|(_, r, _)| {
                let first = bytes == 0;
                bytes += ROW_BYTES * r.poincare.len() + 1;
                first || bytes <= RECORD_BYTES
            })
            .count();
        let (these, after) = rest.split_at(take);
        let mut w = ChunkWriter::new();
        for (idx, r, t) in these {
            // Indices are non-negative (the store writes them from u64 point indices).
            w.push_computed(*idx as u64, r, t.as_nanos() as u64, None);
        }
        encoded.push((these.len(), w.finish()));
        rest = after;
    }
    let mut placed = Vec::with_capacity(results.len());
    for group in encoded.chunks(INSERT_GROUP) {
        let sql = format!(
            "INSERT INTO records (job_id, points, bytes) VALUES {} RETURNING id",
            vec!["(?, ?, ?)"; group.len()].join(", ")
        );
        let mut q = sqlx::query_scalar::<_, i64>(&sql);
        for (points, bytes) in group {
            q = q.bind(job_id).bind(*points as i64).bind(bytes.as_slice());
        }
        // A new row's id is one more than the largest, so the rows' ids ascend in the order of
        // the VALUES; RETURNING gives them in no promised order.
        let mut ids = q.fetch_all(&mut *conn).await?;
        ids.sort_unstable();
        if ids.len() != group.len() {
            return Err(StoreError::Corrupt(format!(
                "{} of {} records inserted",
                ids.len(),
                group.len()
            )));
        }
        for (id, (points, _)) in ids.into_iter().zip(group) {
            placed.extend((0..*points as i64).map(|slot| (id, slot)));
        }
    }
    Ok(placed)
}

/// The points of records that rows name, by (record id, slot), each with how many rows name it
/// (so that the last of them takes it rather than a copy).
#[derive(Debug, Default)]
pub(crate) struct Slots(HashMap<(i64, i64), (ChunkPoint, usize)>);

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
                read_slots(&mut out, id, bytes, &wanted[&id])?;
            }
        }
        Ok(Slots(out))
    }

    /// The slot that `row` names, from the record bytes it was read with (column
    /// `record_bytes`: a read of one point joins its record, one statement).
    pub(crate) fn of_joined_row(row: &SqliteRow) -> Result<Slots, StoreError> {
        let mut out = HashMap::new();
        let id: Option<i64> = row.try_get("record_id")?;
        let slot: Option<i64> = row.try_get("record_slot")?;
        let bytes: Option<&[u8]> = row.try_get("record_bytes")?;
        match (id, slot, bytes) {
            (Some(id), Some(slot), Some(bytes)) => read_slots(&mut out, id, bytes, &[slot])?,
            (Some(id), Some(_), None) => {
                return Err(StoreError::Corrupt(format!("record {id} is missing")))
            }
            _ => {}
        }
        Ok(Slots(out))
    }

    /// The result in slot `slot` of record `id`, which must be point `index` (the original's
    /// index, for a cached copy).
    pub(crate) fn result(
        &mut self,
        id: i64,
        slot: i64,
        index: u64,
    ) -> Result<(PointResult, Duration), StoreError> {
        let entry = self
            .0
            .get_mut(&(id, slot))
            .ok_or_else(|| StoreError::Corrupt(format!("record {id} slot {slot} was not read")))?;
        entry.1 -= 1;
        let point = if entry.1 == 0 {
            self.0.remove(&(id, slot)).expect("the entry just read").0
        } else {
            entry.0.clone()
        };
        if point.index != index {
            return Err(StoreError::Corrupt(format!(
                "record {id} slot {slot} holds point {}, not {index}",
                point.index
            )));
        }
        match point.outcome {
            Outcome::Computed {
                result, compute_ns, ..
            } => Ok((result, Duration::from_nanos(compute_ns))),
            Outcome::Error(_) => Err(StoreError::Corrupt(format!(
                "record {id} slot {slot} holds an error"
            ))),
        }
    }
}

/// Decodes the `slots` of record `id` into `out`, counting each slot once a time it is named.
fn read_slots(
    out: &mut HashMap<(i64, i64), (ChunkPoint, usize)>,
    id: i64,
    bytes: &[u8],
    slots: &[i64],
) -> Result<(), StoreError> {
    let view = ChunkView::parse(bytes, RECORD_POINTS)
        .map_err(|e| StoreError::Corrupt(format!("record {id}: {e}")))?;
    for &slot in slots {
        if let Some(entry) = out.get_mut(&(id, slot)) {
            entry.1 += 1;
            continue;
        }
        let k = usize::try_from(slot)
            .ok()
            .filter(|k| *k < view.len())
            .ok_or_else(|| StoreError::Corrupt(format!("record {id} has no slot {slot}")))?;
        let point = view
            .point(k)
            .map_err(|e| StoreError::Corrupt(format!("record {id}: {e}")))?;
        out.insert((id, slot), (point, 1));
    }
    Ok(())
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

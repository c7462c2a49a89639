//! Reading a job's results: pages of finished points in index order ([`Store::points`]), all
//! of them as a stream with flat memory ([`Store::stream_points`]), those stored since a
//! completion number ([`Store::results_since`], what a live diagram fetches), one point, and a
//! point's attempts and end state.

use futures_util::Stream;
use sqlx::Row;

use crate::db::to_i64;
use crate::jobs::job_exists;
use crate::ledger::count;
use crate::points::{point_columns, point_from_row, PointState};
use crate::records::Slots;
use crate::{Store, StoreError, StoredPoint, STREAM_PAGE};

impl Store {
    /// Finished points (result or failed) with index >= offset, in index order, at most
    /// `limit`; and the offset to ask for next (None when no finished point is beyond).
    pub async fn points(
        &self,
        job_id: i64,
        offset: u64,
        limit: u64,
    ) -> Result<(Vec<StoredPoint>, Option<u64>), StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        // One more than asked: whether a finished point lies beyond the page.
        let rows = sqlx::query(&format!(
            "SELECT {columns} FROM points \
             WHERE job_id = ? AND idx >= ? AND state IN ('done', 'failed') ORDER BY idx LIMIT ?",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(to_i64(offset))
        .bind(to_i64(limit.saturating_add(1)))
        .fetch_all(&mut *conn)
        .await?;
        let more = rows.len() as u64 > limit;
        let rows = &rows[..rows.len().min(limit as usize)];
        let mut slots = Slots::of_rows(&mut conn, rows).await?;
        let mut points = rows
            .iter()
            .map(|row| point_from_row(row, &mut slots))
            .collect::<Result<Vec<_>, _>>()?;
        points.shrink_to_fit();
        let next = match (more, points.last()) {
            (false, _) => None,
            (true, Some(last)) => Some(last.index + 1),
            (true, None) => Some(offset),
        };
        Ok((points, next))
    }

    /// Points with a result stored after completion number `after` (0: from the first), in
    /// completion order, at most `limit`, each with its completion number; and whether more
    /// follow. Failed points have no completion number and are not listed.
    pub async fn results_since(
        &self,
        job_id: i64,
        after: u64,
        limit: u64,
    ) -> Result<(Vec<(u64, StoredPoint)>, bool), StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let rows = sqlx::query(&format!(
            "SELECT result_seq, {columns} FROM points \
             WHERE job_id = ? AND result_seq > ? ORDER BY result_seq LIMIT ?",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(to_i64(after))
        .bind(to_i64(limit.saturating_add(1)))
        .fetch_all(&mut *conn)
        .await?;
        let more = rows.len() as u64 > limit;
        let rows = &rows[..rows.len().min(limit as usize)];
        let mut slots = Slots::of_rows(&mut conn, rows).await?;
        let points = rows
            .iter()
            .map(|row| Ok((count(row, "result_seq")?, point_from_row(row, &mut slots)?)))
            .collect::<Result<Vec<_>, StoreError>>()?;
        Ok((points, more))
    }

    /// One point, if it has finished (NotFound if the job does not exist). Its record comes
    /// in the same statement (a join), not a second one.
    pub async fn point(&self, job_id: i64, index: u64) -> Result<Option<StoredPoint>, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let Ok(idx) = i64::try_from(index) else {
            return Ok(None);
        };
        let row = sqlx::query(&format!(
            "SELECT {columns}, r.bytes AS record_bytes FROM points \
               LEFT JOIN records r ON r.id = points.record_id \
             WHERE points.job_id = ? AND idx = ? AND state IN ('done', 'failed')",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(idx)
        .fetch_optional(&mut *conn)
        .await?;
        let Some(row) = row else {
            return Ok(None);
        };
        let mut slots = Slots::of_joined_row(&row)?;
        point_from_row(&row, &mut slots).map(Some)
    }

    /// Every finished point of the job in index order, read in pages of [`STREAM_PAGE`] (one
    /// short read transaction each), so memory stays flat whatever the job's size. A job that
    /// does not exist yields one `Err(NotFound)`; an error ends the stream.
    pub fn stream_points(
        &self,
        job_id: i64,
    ) -> impl Stream<Item = Result<StoredPoint, StoreError>> + Send + 'static {
        use futures_util::stream::{self, StreamExt};
        let store = self.clone();
        stream::unfold(Some(0u64), move |next| {
            let store = store.clone();
            async move {
                let offset = next?;
                let (items, next): (Vec<Result<StoredPoint, StoreError>>, Option<u64>) =
                    match store.points(job_id, offset, STREAM_PAGE).await {
                        Ok((points, next)) => (points.into_iter().map(Ok).collect(), next),
                        Err(e) => (vec![Err(e)], None),
                    };
                Some((stream::iter(items), next))
            }
        })
        .flatten()
    }

    /// Attempts so far of one point (None if the job has no such point).
    pub async fn point_attempts(&self, job_id: i64, index: u64) -> Result<Option<u32>, StoreError> {
        let v: Option<i64> =
            sqlx::query_scalar("SELECT attempts FROM points WHERE job_id = ? AND idx = ?")
                .bind(job_id)
                .bind(to_i64(index))
                .fetch_optional(self.read_pool())
                .await?;
        Ok(v.map(|v| u32::try_from(v).unwrap_or(u32::MAX)))
    }

    /// A point's queue state and the continuation state it ended in (`end_state`: the bytes a
    /// done, not diverged chain point stored; None for every other point), or None if the job
    /// has no such point. What the on-demand detail of the next point of its chain starts from.
    pub async fn point_end_state(
        &self,
        job_id: i64,
        index: u64,
    ) -> Result<Option<(PointState, Option<Vec<u8>>)>, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let row = sqlx::query("SELECT state, end_state FROM points WHERE job_id = ? AND idx = ?")
            .bind(job_id)
            .bind(to_i64(index))
            .fetch_optional(&mut *conn)
            .await?;
        row.map(|row| Ok((PointState::from_row(&row)?, row.try_get("end_state")?)))
            .transpose()
    }
}

//! The ledger: each job row keeps how many of its points are queued, running, done and failed,
//! so that reading a job never counts its points. Every statement that moves points between
//! states records the move here, in the same transaction, as a [`Transition`] and a count;
//! the one rule (the old state's counter goes down, the new one's up) is written once, in
//! [`Delta::shift`]. Points are also added to a job after its creation (a refinement round,
//! [`Ledger::record_added`]): they enter queued and the job's total grows with them.
//! [`crate::Store::recount`] counts the points themselves, to check it.

use std::collections::BTreeMap;

use sqlx::sqlite::SqliteRow;
use sqlx::{Row, SqliteConnection};

use crate::db::NOW_SQL;
use crate::points::PointState;
use crate::StoreError;

/// A move of points from one state to another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Transition {
    /// Queued -> running: leased.
    Lease,
    /// Running -> done: a result stored under the lease that holds the point.
    Complete,
    /// Running -> failed: an error or an end of lease with the attempts used up.
    Fail,
    /// Running -> queued: released, given back, or ended (expired, worker lost, an error
    /// reported) with attempts left.
    Requeue,
    /// Failed -> queued: the owner asked for the failed points again.
    Retry,
    /// Done -> queued: a result removed because its holder was caught reporting a wrong one.
    Reject,
}

impl Transition {
    /// The states it moves a point from and to.
    fn states(self) -> (PointState, PointState) {
        use PointState::*;
        match self {
            Transition::Lease => (Queued, Running),
            Transition::Complete => (Running, Done),
            Transition::Fail => (Running, Failed),
            Transition::Requeue => (Running, Queued),
            Transition::Retry => (Failed, Queued),
            Transition::Reject => (Done, Queued),
        }
    }

    /// The end of a running point's lease, by the state the point went to.
    pub(crate) fn ending_in(to: PointState) -> Result<Transition, StoreError> {
        match to {
            PointState::Queued => Ok(Transition::Requeue),
            PointState::Failed => Ok(Transition::Fail),
            PointState::Done => Ok(Transition::Complete),
            PointState::Running => Err(StoreError::Corrupt(
                "a lease ended with its point still running".into(),
            )),
        }
    }
}

/// Changes of one job's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Delta {
    /// Points added to the job (a refinement round); they start queued.
    total: i64,
    queued: i64,
    running: i64,
    done: i64,
    failed: i64,
}

impl Delta {
    fn counter(&mut self, state: PointState) -> &mut i64 {
        match state {
            PointState::Queued => &mut self.queued,
            PointState::Running => &mut self.running,
            PointState::Done => &mut self.done,
            PointState::Failed => &mut self.failed,
        }
    }

    /// Moves `n` points from `from` to `to`.
    fn shift(&mut self, from: PointState, to: PointState, n: i64) {
        *self.counter(from) -= n;
        *self.counter(to) += n;
    }

    fn is_zero(&self) -> bool {
        *self == Delta::default()
    }
}

/// The transitions of one write transaction, by job, written with [`Ledger::write`].
#[derive(Debug, Default)]
pub(crate) struct Ledger {
    by_job: BTreeMap<i64, Delta>,
}

impl Ledger {
    /// Records that `n` points of `job_id` made `transition`.
    pub(crate) fn record(&mut self, job_id: i64, transition: Transition, n: i64) {
        let (from, to) = transition.states();
        self.by_job.entry(job_id).or_default().shift(from, to, n);
    }

    /// Records that `n` new points of `job_id` were inserted, queued (a refinement round).
    pub(crate) fn record_added(&mut self, job_id: i64, n: i64) {
        let d = self.by_job.entry(job_id).or_default();
        d.total += n;
        d.queued += n;
    }

    /// Records the points that an `UPDATE ... RETURNING job_id, state` moved out of running,
    /// each by the state it went to; returns how many.
    pub(crate) fn record_ended(&mut self, rows: &[SqliteRow]) -> Result<u64, StoreError> {
        for row in rows {
            let job_id: i64 = row.try_get("job_id")?;
            let to = PointState::from_row(row)?;
            self.record(job_id, Transition::ending_in(to)?, 1);
        }
        Ok(rows.len() as u64)
    }

    /// Applies the recorded changes to the job rows, with their `updated_at` (inside the
    /// transaction that changed the points). A job whose counters did not change is not
    /// touched.
    pub(crate) async fn write(self, conn: &mut SqliteConnection) -> Result<(), StoreError> {
        for (job_id, d) in self.by_job {
            if d.is_zero() {
                continue;
            }
            sqlx::query(&format!(
                "UPDATE jobs SET total = total + ?, queued = queued + ?, running = running + ?, \
                 done = done + ?, failed = failed + ?, updated_at = {NOW_SQL} WHERE id = ?"
            ))
            .bind(d.total)
            .bind(d.queued)
            .bind(d.running)
            .bind(d.done)
            .bind(d.failed)
            .bind(job_id)
            .execute(&mut *conn)
            .await?;
        }
        Ok(())
    }
}

/// Records and writes one transition of `n` points of `job_id`.
pub(crate) async fn record(
    conn: &mut SqliteConnection,
    job_id: i64,
    transition: Transition,
    n: i64,
) -> Result<(), StoreError> {
    let mut ledger = Ledger::default();
    ledger.record(job_id, transition, n);
    ledger.write(conn).await
}

/// Writes the ended points of an `UPDATE ... RETURNING job_id, state` ([`Ledger::record_ended`]);
/// returns how many.
pub(crate) async fn record_ended(
    conn: &mut SqliteConnection,
    rows: &[SqliteRow],
) -> Result<u64, StoreError> {
    let mut ledger = Ledger::default();
    let n = ledger.record_ended(rows)?;
    ledger.write(conn).await?;
    Ok(n)
}

/// The counters of a job after `hits` of its queued points took a cached result as their rows
/// were written (crate::expand): they count as done and as cached, and its completion counter
/// goes above the cached points' numbers. At its creation (`later` false) its `updated_at`
/// stays its creation time; a slice written later moves it (results became readable).
pub(crate) async fn record_cached(
    conn: &mut SqliteConnection,
    job_id: i64,
    hits: i64,
    later: bool,
) -> Result<(), StoreError> {
    if hits == 0 {
        return Ok(());
    }
    sqlx::query(&format!(
        "UPDATE jobs SET done = done + ?1, queued = queued - ?1, cached = cached + ?1, \
         result_seq = MAX(result_seq, \
           (SELECT COALESCE(MAX(result_seq), 0) FROM points WHERE job_id = ?2)), \
         updated_at = CASE WHEN ?3 THEN {NOW_SQL} ELSE updated_at END \
         WHERE id = ?2"
    ))
    .bind(hits)
    .bind(job_id)
    .bind(later)
    .execute(conn)
    .await?;
    Ok(())
}

/// The derived job state, in SQL over a `jobs` row aliased `j`: the paused / cancelled flag
/// wins; else done when nothing is queued or running; running when any point has started.
pub(crate) const STATE_SQL: &str = "(CASE WHEN j.flag IS NOT NULL THEN j.flag \
     WHEN j.queued + j.running = 0 THEN 'done' \
     WHEN j.done + j.failed + j.running > 0 THEN 'running' ELSE 'queued' END)";

/// The points an owner has queued or running (leased) over its jobs that can still run (not
/// cancelled), in SQL over `jobs` rows aliased `j`: what the queued-points quota limits. Leased
/// points count: a lease that is released or expires puts them back in the queue, so leaving
/// them out would let lease, submit, release pass the limit (issue 18).
pub(crate) const OWNER_QUEUED_SQL: &str =
    "COALESCE(SUM(CASE WHEN j.flag IS NULL OR j.flag = 'paused' \
     THEN j.queued + j.running ELSE 0 END), 0)";

/// A counter column of `row` (a job counter or a count), never negative.
pub(crate) fn count(row: &SqliteRow, col: &str) -> Result<u64, StoreError> {
    let v: i64 = row.try_get(col)?;
    u64::try_from(v).map_err(|_| StoreError::Corrupt(format!("negative {col} counter: {v}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_transition_keeps_the_total() {
        for t in [
            Transition::Lease,
            Transition::Complete,
            Transition::Fail,
            Transition::Requeue,
            Transition::Retry,
            Transition::Reject,
        ] {
            let mut ledger = Ledger::default();
            ledger.record(7, t, 3);
            let d = ledger.by_job[&7];
            assert_eq!(d.queued + d.running + d.done + d.failed, 0, "{t:?}");
            assert_eq!(d.total, 0, "{t:?}");
            let (from, to) = t.states();
            assert_ne!(from, to, "{t:?}");
            let mut want = Delta::default();
            *want.counter(from) = -3;
            *want.counter(to) = 3;
            assert_eq!(d, want, "{t:?}");
        }
    }

    #[test]
    fn opposite_transitions_cancel() {
        let mut ledger = Ledger::default();
        ledger.record(1, Transition::Lease, 2);
        ledger.record(1, Transition::Requeue, 2);
        ledger.record(2, Transition::Fail, 1);
        ledger.record(2, Transition::Retry, 1);
        ledger.record(2, Transition::Lease, 1);
        assert!(ledger.by_job[&1].is_zero());
        assert!(ledger.by_job[&2].is_zero());
    }

    #[test]
    fn added_points_raise_the_total_and_the_queue_alike() {
        let mut ledger = Ledger::default();
        ledger.record_added(3, 5);
        ledger.record(3, Transition::Lease, 2);
        let d = ledger.by_job[&3];
        assert_eq!(d.total, 5);
        // What the counters gained is what the total gained, wherever the points went.
        assert_eq!(d.queued + d.running + d.done + d.failed, d.total);
        assert_eq!((d.queued, d.running), (3, 2));
    }

    #[test]
    fn a_lease_ends_in_the_state_its_point_went_to() {
        use PointState::*;
        for to in [Queued, Failed, Done] {
            let t = Transition::ending_in(to).unwrap();
            assert_eq!(t.states(), (Running, to));
        }
        assert!(Transition::ending_in(Running).is_err());
    }
}

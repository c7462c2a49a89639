-- 0008: a lease's points in index order from the index alone.
--
-- `Store::lease_of` (every report and renew of a remote worker) lists a lease's points with
-- `WHERE job_id = ? AND lease_token = ? AND state = 'running' ORDER BY idx`. With 0001's
-- points_lease (job_id, lease_token) SQLite's planner preferred the primary key (job_id, idx),
-- which gives the order without a sort but walks every point of the job: ~0.3 s a call on a
-- 250,000-point job, the coordinator's whole capacity. With idx in the index, the equality
-- terms and the order come from the same index.
DROP INDEX points_lease;
CREATE INDEX points_lease ON points (job_id, lease_token, idx) WHERE state = 'running';

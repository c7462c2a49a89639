-- The completion order of results, so that a client drawing a job as it runs (the dashboard's
-- bifurcation diagram, a script) can ask for "the results stored since the last one I saw"
-- instead of reading every finished point again: each point gets, when its result is stored,
-- the next value of its job's counter. A result never changes once stored (retry only
-- re-queues failed points, which have none), so a seq names one result for the job's life.

ALTER TABLE jobs ADD COLUMN result_seq INTEGER NOT NULL DEFAULT 0;
ALTER TABLE points ADD COLUMN result_seq INTEGER;

-- Results stored before this migration: their index order stands in for the unknown
-- completion order (unique within the job, which is all the cursor needs).
UPDATE points SET result_seq = idx + 1 WHERE state = 'done';
UPDATE jobs SET result_seq =
    COALESCE((SELECT MAX(p.result_seq) FROM points p WHERE p.job_id = jobs.id), 0);

CREATE INDEX points_result_seq ON points (job_id, result_seq) WHERE result_seq IS NOT NULL;

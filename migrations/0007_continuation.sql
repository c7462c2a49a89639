-- 0007: continuation chains. Applies on top of 0001 alone (only ADD COLUMN and an index).
--
-- `chain`, `chain_pos`: the point's chain and its position in the chain's computation order
-- (JobSpec::chain_of), NULL for the points of a job without continuation. A chain is leased as
-- segments in this order, never two of its points to two holders at once.
ALTER TABLE points ADD COLUMN chain INTEGER;
ALTER TABLE points ADD COLUMN chain_pos INTEGER;
-- The kernel's ContinuationState bytes a done chain point ended in: where the next point of its
-- chain starts. NULL for a diverged point (the next starts from the initial conditions), for a
-- point not done, and for points of other jobs.
ALTER TABLE points ADD COLUMN end_state BLOB;

-- The chain order of one job's chain points (leasing picks each chain's first queued position).
CREATE INDEX points_chain ON points (job_id, chain, chain_pos) WHERE chain IS NOT NULL;

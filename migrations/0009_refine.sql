-- 0009: boundary refinement rounds through the service. Applies on top of 0001 alone (only ADD
-- COLUMN).
--
-- `refine_quota`: the owner's limit of queued points (serve --max-queued-points) in force when
-- the job was submitted, NULL for none. A refine job's later rounds add points and count
-- against it; the server's limit at completion time is not known to the store.
ALTER TABLE jobs ADD COLUMN refine_quota INTEGER;
-- 1 when a refinement round was not inserted because it would have passed `refine_quota`: the
-- job is done with its boundaries bracketed more coarsely than its tolerance.
ALTER TABLE jobs ADD COLUMN refine_cut INTEGER NOT NULL DEFAULT 0;

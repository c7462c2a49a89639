-- 0006: the shared result cache. Applies on top of 0001 alone (only ADD COLUMN and an index).
--
-- `cache_key`: the SHA-256 (32 bytes) of everything that determines the point's result (its
-- resolved parameters bit by bit, the numerics, the outputs and the kernel's RESULT_VERSION;
-- rotorsweep_store::cache_key). NULL for points stored before this migration: they are never
-- reused, since the kernel version that computed them is unknown.
ALTER TABLE points ADD COLUMN cache_key BLOB;
-- Where a cached point's result came from: the job and index it was copied from (the result
-- itself is copied, so deleting that job leaves this one whole; no foreign key on purpose).
-- NULL for a computed point.
ALTER TABLE points ADD COLUMN source_job INTEGER;
ALTER TABLE points ADD COLUMN source_idx INTEGER;
-- Points of the job stored from the cache at creation (docs/api.md progress.cached).
ALTER TABLE jobs ADD COLUMN cached INTEGER NOT NULL DEFAULT 0;

-- Looking up a key among the done points (only those can be reused).
CREATE INDEX points_cache_key ON points (cache_key) WHERE state = 'done';

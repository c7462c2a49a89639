-- Cache keys of a second format (rotorsweep_store::cache): the first 24 bytes of the SHA-256 of
-- a point's parameters other than s, then s's bits in an order-preserving form. A key of the
-- first format hashed s with the rest, so the keys of one job were scattered over the whole of
-- points_cache_key and every stored result dirtied an index leaf of its own; in the second
-- format a job's keys lie together, in the order of s.
--
-- The jobs whose rows hold first-format keys are listed here; rotorsweep_store::Store::rekey_next
-- rewrites their keys a slice at a time (next_idx: where the next slice begins), and removes a
-- job from the list when its last slice is done. Until then the cache does not find those rows
-- (a miss computes the point again), which is never wrong.
CREATE TABLE rekey (
    job_id INTEGER PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    next_idx INTEGER NOT NULL DEFAULT 0
);

INSERT INTO rekey (job_id)
SELECT j.id FROM jobs j
 WHERE EXISTS (SELECT 1 FROM points p WHERE p.job_id = j.id AND p.cache_key IS NOT NULL);

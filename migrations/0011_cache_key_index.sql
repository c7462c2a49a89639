-- 0011: the result cache's index holds every keyed point from its job's creation on, not only
-- the done ones. Under 0006's partial index (WHERE state = 'done') each stored result inserted
-- its random SHA-256 key into the index as it finished, dirtying a leaf of its own once the
-- database held results; now a job's keys enter the index once, in the transaction that creates
-- the job, and storing a result does not touch this index at all (its condition never changes
-- with the point's state). A lookup still reads only done points: the cache's query says
-- `c.state = 'done'`. Continuation points have no key and stay out of it.
DROP INDEX points_cache_key;
CREATE INDEX points_cache_key ON points (cache_key) WHERE cache_key IS NOT NULL;

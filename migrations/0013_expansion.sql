-- 0013: a job's point rows written a slice at a time. Creating a job used to insert a row (and
-- a random cache key into points_cache_key) for every one of its points in the creating
-- transaction: a million points held the one writer for tens of seconds, during which no
-- report of anyone's could be stored. Now a plain job's creation writes the rows of its first
-- slice, and `expanded` says where the rest begins: points at or past it are queued and have no
-- row yet. The server writes the next slices in short transactions of their own (and a lease
-- that finds too few rows writes the next slice itself), each with its cache lookups. NULL:
-- every point has its row (every job before this migration, and every job once expanded).
ALTER TABLE jobs ADD COLUMN expanded INTEGER;
CREATE INDEX jobs_expanding ON jobs (id) WHERE expanded IS NOT NULL;
-- The jobs a lease may take points from: an idle worker's poll and every lease read them, and
-- without this they read every job the server ever ran.
CREATE INDEX jobs_with_work ON jobs (owner_id, priority DESC, id) WHERE flag IS NULL AND queued > 0;

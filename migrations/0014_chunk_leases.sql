-- 0014: a lease holds a range of points without a row each. A plain job's points that no one
-- has leased yet have no row (0013); a lease now claims the next of them as one range, stored
-- on its own row (`chunk_start` .. `chunk_stop`, end exclusive), instead of writing a queued
-- row for each point and then moving each to running. A point of the range gets its row when
-- it is reported (done, with its result's columns) or when the lease ends any other way
-- (expired, released, given back, its holder rejected): then the range's points left without
-- a row are written as the running rows of that lease, and the lease ends through the
-- statements every lease's points go through. Until then the range's points without a row are
-- the points the lease still holds.
ALTER TABLE leases ADD COLUMN chunk_start INTEGER;
ALTER TABLE leases ADD COLUMN chunk_stop INTEGER;
-- The earliest expiry of a lease that holds a range: an idle worker's poll reads it beside the
-- earliest running point's.
CREATE INDEX leases_chunk_expiry ON leases (expires_at) WHERE chunk_start IS NOT NULL;

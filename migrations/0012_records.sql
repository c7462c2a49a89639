-- 0012: results by record. A report's results are appended as chunk records (the columnar
-- binary record of crates/record: every field of every point, the Poincare rows as
-- little-endian f64) instead of each point's arrays being written into its own row. Storing a
-- result no longer grows its points row from about 120 B to 3.4 KB, which split its page and
-- rewrote its neighbours on every report once the table held results; a report is one append.
-- The points row keeps the result columns that SQL reads (status, regime kind and period) and
-- names its record and its slot in it. Rows stored before this migration keep their columns and
-- are read as they were: nothing is rewritten.
CREATE TABLE records (
    id     INTEGER PRIMARY KEY,
    -- The job whose report it holds. A cached copy in another job may name it too, so a job's
    -- records are deleted with it only when no other job's point names them.
    job_id INTEGER NOT NULL,
    -- How many points it holds, and the record itself.
    points INTEGER NOT NULL,
    bytes  BLOB    NOT NULL
);
CREATE INDEX records_job ON records (job_id);
ALTER TABLE points ADD COLUMN record_id INTEGER;
ALTER TABLE points ADD COLUMN record_slot INTEGER;
-- Whether a record is still named by some point (a deleted job's records against other jobs'
-- copies). Record ids grow, so a stored result appends to this index's last leaf.
CREATE INDEX points_record ON points (record_id) WHERE record_id IS NOT NULL;

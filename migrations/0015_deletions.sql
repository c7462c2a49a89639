-- 0015: a job deleted a slice at a time. Deleting a job used to delete all of its points in
-- the request's transaction (ON DELETE CASCADE): a job of a million results held the one writer
-- for about 25 s, during which no report or lease of anyone's could be stored. Now the request
-- records the deletion here, ends the job's leases and drops it from the queue in one short
-- transaction; from then on the job is gone for every reader (reads of jobs skip the ids listed
-- here), and the server deletes its points and records a slice a transaction, between any other
-- writes, and its row last (which deletes this row too). A deletion cut short by a crash is
-- taken up again when the server next runs.
CREATE TABLE deletions (
    job_id       INTEGER PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    requested_at TEXT    NOT NULL
);

-- 0010: who may compute whose points, and how far a result is trusted. Applies with ADD
-- COLUMN and new tables only.

-- A pool token (admin-granted, with role 'worker'): leases the points of every user's jobs.
-- Every other token leases only its own user's jobs.
ALTER TABLE tokens ADD COLUMN pool INTEGER NOT NULL DEFAULT 0;

-- RFC 3339 UTC: set when a result reported by one of the user's tokens failed a spot check.
-- No token of the user leases from then on (an admin's `user enable` clears it), so a new
-- token does not undo a catch.
ALTER TABLE users ADD COLUMN caught_at TEXT;

-- Who reported a finished point (a result or an error): the user its worker acted for (NULL:
-- the server's own workers) and that user's name then. A cached copy keeps its origin's.
ALTER TABLE points ADD COLUMN reporter_id INTEGER;
ALTER TABLE points ADD COLUMN reporter TEXT;
-- How far the stored result is trusted (a copy keeps its origin's):
--   'local'    computed by the server's own workers;
--   'verified' reported by a remote worker, recomputed by the server and found bitwise equal;
--   'owner'    reported by a worker of the job's owner, unchecked;
--   'pool'     reported by a pool worker for another user's job, unchecked;
--   'unknown'  reported by a remote worker before this migration.
-- The result cache copies a result into another user's job only when it is 'local' or
-- 'verified'; an 'owner' result only into its reporter's own jobs; others never.
ALTER TABLE points ADD COLUMN trust TEXT
    CHECK (trust IN ('local', 'verified', 'owner', 'pool', 'unknown'));
UPDATE points SET trust = CASE WHEN completed_by = 'local' THEN 'local' ELSE 'unknown' END
    WHERE state IN ('done', 'failed');

-- Server secrets, made at first open (Store::open): 'verify' keys the choice of spot-checked
-- points, so that no client can tell which of its points will be checked.
CREATE TABLE secrets (
    name  TEXT PRIMARY KEY,
    value BLOB NOT NULL
);

-- Error reports a lease turned into attempts (at most rotorsweep_store::MAX_ERRORS_PER_LEASE).
ALTER TABLE leases ADD COLUMN errors INTEGER NOT NULL DEFAULT 0;

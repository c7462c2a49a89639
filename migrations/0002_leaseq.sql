-- 0002: leases that only their holder can touch, and job priority within a user.
-- Applies on top of 0001 alone.

-- A lease: the random token a worker names it by, who took it, and how long it was granted for.
-- points.lease_token keeps holding the lease's sequence number (`seq`), the fencing value: a
-- new one at each lease, checked by every renew, complete and release. The token itself is
-- never a sequence number (32 bytes from the OS RNG, hex); it is short-lived, so it is stored
-- as it is, under a unique index so that looking it up is one index probe.
CREATE TABLE leases (
    seq        INTEGER PRIMARY KEY,
    token      TEXT    NOT NULL UNIQUE,
    job_id     INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    -- Who took it: 'token:' || the SHA-256 of the API token of a remote caller, or 'local'
    -- for the server's own workers (which no HTTP caller can be).
    holder     TEXT    NOT NULL,
    worker     TEXT    NOT NULL,
    -- The length granted, seconds: each renewal extends by it.
    seconds    INTEGER NOT NULL,
    -- Unix milliseconds; a lease row past it is deleted when the queue next requeues.
    expires_at INTEGER NOT NULL
);
CREATE INDEX leases_expiry ON leases (expires_at);

-- The spec's `priority` (higher first), among the jobs of one user.
ALTER TABLE jobs ADD COLUMN priority INTEGER NOT NULL DEFAULT 0;

-- rotorsweep schema, version 1. Never edit this file once it has landed: add 0002_*.sql.
--
-- Times shown to people are RFC 3339 UTC text; lease expiry is unix milliseconds (compared, not
-- shown). Job counters are kept in the job row, in the same transactions as point changes, so
-- reading a job never counts its points.

CREATE TABLE users (
    id             INTEGER PRIMARY KEY,
    name           TEXT    NOT NULL UNIQUE,
    admin          INTEGER NOT NULL DEFAULT 0 CHECK (admin IN (0, 1)),
    created_at     TEXT    NOT NULL,
    -- Round robin marker: the lease sequence number of this user's last lease (0: never).
    last_lease_seq INTEGER NOT NULL DEFAULT 0
);

-- API tokens: only the SHA-256 (hex) of the token is stored.
CREATE TABLE tokens (
    hash       TEXT    PRIMARY KEY,
    user_id    INTEGER NOT NULL REFERENCES users (id) ON DELETE CASCADE,
    created_at TEXT    NOT NULL
);
CREATE INDEX tokens_user ON tokens (user_id);

-- One row: the lease sequence. Every lease takes the next value as its fencing token, and it
-- orders users for the round robin.
CREATE TABLE lease_seq (
    id    INTEGER PRIMARY KEY CHECK (id = 1),
    value INTEGER NOT NULL
);
INSERT INTO lease_seq (id, value) VALUES (1, 0);

-- AUTOINCREMENT: a deleted job's id is never given to a new job.
CREATE TABLE jobs (
    id             INTEGER PRIMARY KEY AUTOINCREMENT,
    owner_id       INTEGER NOT NULL REFERENCES users (id),
    name           TEXT,
    spec_json      TEXT    NOT NULL,
    -- NULL, 'paused' or 'cancelled'; the rest of the state is derived from the counters.
    flag           TEXT    CHECK (flag IN ('paused', 'cancelled')),
    total          INTEGER NOT NULL,
    done           INTEGER NOT NULL DEFAULT 0,
    failed         INTEGER NOT NULL DEFAULT 0,
    running        INTEGER NOT NULL DEFAULT 0,
    queued         INTEGER NOT NULL,
    created_at     TEXT    NOT NULL,
    updated_at     TEXT    NOT NULL,
    -- Lease sequence number of the job's last lease (NULL: never leased).
    last_leased_at INTEGER
);
CREATE INDEX jobs_owner ON jobs (owner_id, id);

-- The queue and the results. A point is queued, running (under a lease), done (a result, ok or
-- diverged) or failed (retries used up; `error` holds the last message).
CREATE TABLE points (
    job_id           INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    idx              INTEGER NOT NULL,
    state            TEXT    NOT NULL DEFAULT 'queued'
                             CHECK (state IN ('queued', 'running', 'done', 'failed')),
    -- Fencing: the token of the lease that holds the point; completing checks it.
    lease_token      INTEGER,
    lease_expires_at INTEGER,
    -- The worker of the last lease (kept after it ends, for diagnosis).
    worker           TEXT,
    attempts         INTEGER NOT NULL DEFAULT 0,
    error            TEXT,
    -- Result (state 'done'): kernel PointResult, bitwise. The float columns have no declared
    -- type on purpose: REAL affinity stores an integral double as an integer (-0.0 comes back
    -- 0.0). They hold REALs, except a NaN, which is the 8-byte little-endian BLOB of its bits.
    status           TEXT    CHECK (status IN ('ok', 'diverged')),
    diverged_period  INTEGER,
    regime_kind      TEXT    CHECK (regime_kind IN ('periodic', 'quasi-periodic', 'chaotic', 'diverged')),
    regime_period    INTEGER,
    best_period      INTEGER,
    best_residual,
    stretching,
    regime_lle,
    lle,
    max_r,
    rub_fraction,
    compute_ns       INTEGER,
    -- Poincare rows, and the four arrays x, xdot, y, ydot one after the other as
    -- little-endian f64 (32 * poincare_rows bytes).
    poincare_rows    INTEGER,
    poincare         BLOB,
    PRIMARY KEY (job_id, idx)
);
-- Claiming the lowest queued indices of a job.
CREATE INDEX points_queued ON points (job_id, idx) WHERE state = 'queued';
-- Reading finished points in index order.
CREATE INDEX points_finished ON points (job_id, idx) WHERE state IN ('done', 'failed');
-- Expired leases, and the leases of a worker.
CREATE INDEX points_running ON points (lease_expires_at) WHERE state = 'running';
CREATE INDEX points_lease ON points (job_id, lease_token) WHERE state = 'running';

-- rotorsweep schema, version 3: named tokens with a role, expiry, last use and revocation;
-- disabled users; the audit log. Written to apply on top of 0001 alone, and only with ADD
-- COLUMN / new tables, so that it also applies after any 0002 that adds columns to `tokens`
-- (a rebuilt table would drop them).

-- A user who is disabled keeps their jobs and tokens, but no token of theirs authenticates.
ALTER TABLE users ADD COLUMN disabled_at TEXT;

-- `id`: the token's public handle (list, revoke); the hash stays the key that authenticates.
-- An explicit column, not the rowid: VACUUM (and so VACUUM INTO, the backup) may renumber the
-- rowids of a table without an INTEGER PRIMARY KEY.
ALTER TABLE tokens ADD COLUMN id INTEGER;
-- A label chosen by the user, unique per user ("laptop", "slurm-array").
ALTER TABLE tokens ADD COLUMN name TEXT;
-- 'user': acts with the user's rights (admin or member); 'worker': only the lease routes.
ALTER TABLE tokens ADD COLUMN role TEXT NOT NULL DEFAULT 'user' CHECK (role IN ('user', 'worker'));
-- Unix milliseconds (compared on every request); NULL: never expires.
ALTER TABLE tokens ADD COLUMN expires_at INTEGER;
-- Unix milliseconds of the last authenticated request, written at most once a minute.
ALTER TABLE tokens ADD COLUMN last_used_at INTEGER;
-- RFC 3339 UTC; set by `token revoke` (the row stays, for the listing and the audit).
ALTER TABLE tokens ADD COLUMN revoked_at TEXT;

UPDATE tokens SET id = rowid, name = 'token-' || rowid;
CREATE UNIQUE INDEX tokens_id ON tokens (id);
CREATE UNIQUE INDEX tokens_user_name ON tokens (user_id, name);

-- Who did what. `actor` is the name at the time (kept when the user row goes); NULL actor_id
-- with actor 'server' is the server itself (a failed verification).
CREATE TABLE audit (
    id       INTEGER PRIMARY KEY AUTOINCREMENT,
    at       TEXT    NOT NULL,
    actor_id INTEGER,
    actor    TEXT    NOT NULL,
    action   TEXT    NOT NULL,
    -- What it was done to: 'job 12', 'token 3', 'user bob'.
    target   TEXT    NOT NULL,
    -- Free text: the job's point count, a token's role, a verification's mismatch.
    detail   TEXT    NOT NULL DEFAULT ''
);
CREATE INDEX audit_actor ON audit (actor, id);
CREATE INDEX audit_action ON audit (action, id);

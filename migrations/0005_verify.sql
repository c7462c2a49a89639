-- 0005: spot checks of remote results (`serve --verify-fraction`). Applies on top of 0001
-- alone, with ADD COLUMN only (so it also applies after 0003's columns of `tokens`).

-- RFC 3339 UTC; set by the server when a result this token reported failed verification.
-- Apart from `revoked_at` (a user's own decision), so that the listing and the audit say who
-- stopped the token; either one refuses it.
ALTER TABLE tokens ADD COLUMN disabled_at TEXT;

-- The lease holder that reported the point's result ('token:' || the SHA-256 of the API
-- token of a remote caller, 'local' for the server's own workers; NULL before 0005): a token
-- caught reporting a wrong result has every result it reported in that job queued again.
ALTER TABLE points ADD COLUMN completed_by TEXT;

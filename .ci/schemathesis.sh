#!/usr/bin/env bash
# API fuzzing: schemathesis 4 generates requests from openapi.yaml (valid and invalid ones) and
# runs every check against the real `rotorsweep serve`: no 5xx, every status documented, every
# body conforming to its schema, invalid data rejected, valid data accepted (see
# .ci/schemathesis.toml for the one documented relaxation), auth not ignored, 405 with Allow.
#
# Usage: bash .ci/schemathesis.sh           (from anywhere; builds the debug binary if needed)
# Env:   ST_EXAMPLES  test cases per operation (default 50)
#        ST_VENV      where schemathesis is installed (default target/schemathesis-venv)
#        PORT         port to bind (default 0: any free port, read from the server's stdout)
set -euo pipefail
cd "$(dirname "$0")/.."

EXAMPLES="${ST_EXAMPLES:-50}"
VENV="${ST_VENV:-target/schemathesis-venv}"
BIN=target/debug/rotorsweep

cargo build -q -p rotorsweep

if [ ! -x "$VENV/bin/schemathesis" ]; then
  rm -rf "$VENV"
  if ! python3 -m venv "$VENV"; then
    # Debian's python3 ships venv separately.
    apt-get install -y -qq python3-venv >/dev/null 2>&1 \
      || { apt-get update -qq && apt-get install -y -qq python3-venv; }
    rm -rf "$VENV"
    python3 -m venv "$VENV"
  fi
  "$VENV/bin/pip" install -q --disable-pip-version-check 'schemathesis>=4,<5'
fi
"$VENV/bin/schemathesis" --version

TMP="$(mktemp -d)"
PID=""
cleanup() {
  if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then
    kill -TERM "$PID" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$PID" 2>/dev/null || true
  fi
  rm -rf "$TMP"
}
trap cleanup EXIT

TOKEN="$("$BIN" user add fuzz --db "$TMP/fuzz.db" | tail -n 1)"
# --rate-limit 0 --user-rate-limit 0: schemathesis sends thousands of requests with one token;
# a 429 for most of them would leave the routes unexercised (the rate limits have their own
# tests, tests/authz.rs and tests/quota.rs).
# --max-lease-wait 1: a generated lease request's wait_seconds would otherwise hold it up to
# 30 s whenever nothing is queued (the long poll has its own tests, tests/leases.rs).
"$BIN" serve --db "$TMP/fuzz.db" --bind "127.0.0.1:${PORT:-0}" --workers 1 --rate-limit 0 \
  --user-rate-limit 0 --max-lease-wait 1 >"$TMP/stdout" 2>"$TMP/server.log" &
PID=$!

URL=""
for _ in $(seq 1 100); do
  URL="$(sed -n 's/^listening on \(http:[^ ]*\)$/\1/p' "$TMP/stdout" | head -n 1)"
  [ -n "$URL" ] && break
  kill -0 "$PID" 2>/dev/null || { cat "$TMP/server.log"; echo "the server died at start" >&2; exit 1; }
  sleep 0.1
done
[ -n "$URL" ] || { cat "$TMP/server.log"; echo "no 'listening on' line" >&2; exit 1; }
echo "server: $URL (pid $PID)"

status=0
# Two passes: revokeToken last and alone, because a generated id may name the fuzzing token
# itself, and every call after its revocation would be a 401 that exercises nothing.
fuzz() {
  "$VENV/bin/schemathesis" --config-file .ci/schemathesis.toml run openapi.yaml \
    --url "$URL" \
    -H "Authorization: Bearer $TOKEN" \
    --checks all \
    --max-examples "$EXAMPLES" \
    --workers 1 \
    --request-timeout 30 \
    --generation-database none \
    --no-color "$@" || status=$?
}
fuzz --exclude-operation-id revokeToken
# No links lead to or from it alone, so no stateful phase.
fuzz --include-operation-id revokeToken --phases examples,coverage,fuzzing

# The server must have survived the run, and still stop cleanly.
if ! kill -0 "$PID" 2>/dev/null; then
  echo "the server died during the run; its log:" >&2
  tail -n 50 "$TMP/server.log" >&2
  exit 1
fi
kill -TERM "$PID"
for _ in $(seq 1 300); do kill -0 "$PID" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$PID" 2>/dev/null; then
  echo "the server did not exit within 30 s of SIGTERM (a worker still computing?)" >&2
  kill -KILL "$PID"; status=1
else
  wait "$PID" || { echo "the server exited non-zero after SIGTERM" >&2; status=1; }
fi
PID=""
if grep -q "internal error" "$TMP/server.log"; then
  echo "the server logged internal errors:" >&2
  grep "internal error" "$TMP/server.log" | head -n 20 >&2
  status=1
fi
exit "$status"

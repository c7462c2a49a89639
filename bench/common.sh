# Helpers of the bench scripts (sourced, not run): the binary (BIN, built in release unless
# given), a temporary folder, a `rotorsweep serve` on a free port, job submission and polling.
# submit and wait_done need TOKEN.

# The release binary unless BIN names one, and curl.
if [ -z "${BIN:-}" ]; then
  cargo build --release -q -p rotorsweep
  BIN=target/release/rotorsweep
fi
command -v curl >/dev/null 2>&1 || apt-get install -y -qq curl

TMP="$(mktemp -d)"
PID=""
stop_server() {
  if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then
    kill -TERM "$PID"
    for _ in $(seq 1 300); do kill -0 "$PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$PID" 2>/dev/null || true
  fi
  PID=""
}
trap 'stop_server; rm -rf "$TMP"' EXIT

# start_server DB WORKERS: starts `rotorsweep serve` on a free port, without the rate limits
# and quotas (a bench is one user driving the server as hard as it can); sets PID and URL.
start_server() {
  RUST_LOG=warn "$BIN" serve --db "$1" --bind 127.0.0.1:0 --workers "$2" --rate-limit 0 --user-rate-limit 0 \
    --max-queued-points 0 --max-running-jobs 0 \
    >"$TMP/stdout" 2>>"$TMP/server.log" &
  PID=$!
  URL=""
  for _ in $(seq 1 200); do
    URL="$(sed -n 's/^listening on \(http:[^ ]*\)$/\1/p' "$TMP/stdout" | head -n 1)"
    [ -n "$URL" ] && return 0
    sleep 0.05
  done
  echo "the server did not start:" >&2; cat "$TMP/server.log" >&2; exit 1
}

now() { date +%s.%N; }

# submit BODY: prints the new job's id.
submit() {
  curl -sf -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
    "$URL/api/v1/jobs" -d "$1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])'
}

# wait_done ID: polls every POLL_SECONDS (default 0.25) until the job is done. The poller
# shares the cores with what is measured (a curl process a poll), so it polls as a person
# watching would, and without a Python process per poll; the timed spans come from the job's
# own timestamps, not from the poll.
wait_done() {
  until curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$1" \
      | grep -q '"state":"done"'; do
    sleep "${POLL_SECONDS:-0.25}"
  done
}

# cpu_ticks PID: the process's user + system CPU time so far, in clock ticks (/proc/PID/stat
# fields 14 and 15; the command name in field 2 may hold spaces, so count after its ')').
cpu_ticks() {
  sed 's/^.*) //' "/proc/$1/stat" | awk '{print $12 + $13}'
}
CLK_TCK="$(getconf CLK_TCK)"

# machine_load: what else ran on the machine, printed with every figure (the lead reruns the
# final numbers on a quiet machine).
machine_load() { echo "machine: $(nproc) cores; uptime:$(uptime | sed 's/.*up[^,]*,//')"; }

# fresh_db NAME: a new database with a user `bench`; sets DB and TOKEN. Every timed job runs
# on a database of its own: the shared result cache would serve a spec submitted twice.
fresh_db() {
  DB="$TMP/$1.db"
  rm -f "$DB" "$DB-wal" "$DB-shm"
  TOKEN="$("$BIN" user add bench --db "$DB" | tail -n 1)"
}

# build_examples: the release load generators of crates/remote/examples (sets EXAMPLES).
build_examples() {
  if [ -z "${EXAMPLES:-}" ]; then
    cargo build --release -q -p rotorsweep-remote --examples
    EXAMPLES=target/release/examples
  fi
}

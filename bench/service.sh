#!/usr/bin/env bash
# Service benchmark (not a test). Prints, in one run:
#   1. the fig. 1 sweep (preset fig1, 1,467 points) through the server vs `rotorsweep sweep
#      --preset fig1`, on the same cores, and their ratio (medians of RUNS=5 alternating runs;
#      each server run on a fresh database, since the result cache would serve a repeat);
#   2. GET /api/v1/jobs/{id} latency (p50, p99) with 100 concurrent pollers (wrk) while a
#      fig. 1 sweep runs;
#   3. the server's peak RSS (VmHWM) while it streams the CSV of a 250,000-point job, in a
#      fresh server process that does nothing else.
#
# Usage: bash bench/service.sh            (builds the release binary if BIN is not given)
# Env:   BIN      the rotorsweep binary (default target/release/rotorsweep)
#        THREADS  cores to use for both sides (default: all)
#        WRK_SECONDS  length of the latency run (default 10)
set -euo pipefail
cd "$(dirname "$0")/.."

THREADS="${THREADS:-$(nproc)}"
WRK_SECONDS="${WRK_SECONDS:-10}"
command -v wrk >/dev/null 2>&1 || { apt-get install -y -qq wrk >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq wrk; }; }

# shellcheck source=bench/common.sh
source bench/common.sh
echo "binary: $BIN; cores used: $THREADS of $(nproc)"
machine_load

# 1. fig. 1 locally and through the server, alternating, RUNS times each; medians.
#    "through the server" is the job's own span, created_at -> updated_at of its last result
#    (no client polling in it); the client's submit-to-done (curl polling every POLL_SECONDS,
#    0.25 s, so up to that much late) is shown beside it. (A poller every 10 ms, as this
#    script once had, forks 100 curl processes a second on the very cores being measured.)
RUNS="${RUNS:-5}"
locals=(); servers=(); clients=()
for run in $(seq 1 "$RUNS"); do
  t0="$(now)"
  "$BIN" sweep --preset fig1 --threads "$THREADS" --out "$TMP/fig1.json" 2>/dev/null
  t1="$(now)"
  locals+=("$(python3 -c "print($t1 - $t0)")")
  fresh_db "fig1-$run"
  start_server "$DB" "$THREADS"
  t0="$(now)"
  JOB="$(curl -sf -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
    "$URL/api/v1/jobs" -d '{"preset": "fig1"}' | sed -n 's/.*"id":"\([0-9]*\)".*/\1/p')"
  wait_done "$JOB"
  t1="$(now)"
  clients+=("$(python3 -c "print($t1 - $t0)")")
  servers+=("$(curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB" | python3 -c '
import json, sys
from datetime import datetime
j = json.load(sys.stdin)
t = lambda s: datetime.fromisoformat(s.replace("Z", "+00:00")).timestamp()
print(t(j["updated_at"]) - t(j["created_at"]))')")
  stop_server
done
POLL="${POLL_SECONDS:-0.25}" python3 - "${locals[*]}" "${servers[*]}" "${clients[*]}" <<'PY'
import os, statistics, sys
POLL = os.environ["POLL"]
loc, srv, cli = ([float(x) for x in a.split()] for a in sys.argv[1:4])
ml, ms, mc = (statistics.median(v) for v in (loc, srv, cli))
print(f"fig1 (1467 points), medians of {len(loc)} alternating runs: local sweep {ml:.2f} s, "
      f"through the server {ms:.2f} s (job created -> last result; {mc:.2f} s submit to done "
      f"seen by a client polling every {POLL} s); ratio {ms / ml:.2f} ({mc / ml:.2f} client-side)")
print("  runs: local " + " ".join(f"{x:.2f}" for x in loc) + "; server " +
      " ".join(f"{x:.2f}" for x in srv) + "; client " + " ".join(f"{x:.2f}" for x in cli))
PY

# 2. Latency of GET /api/v1/jobs/{id} with 100 pollers while another fig. 1 sweep runs.
fresh_db latency
start_server "$DB" "$THREADS"
JOB2="$(submit '{"preset": "fig1", "name": "under load"}')"
wrk -t 2 -c 100 -d "${WRK_SECONDS}s" --latency -H "Authorization: Bearer $TOKEN" \
  "$URL/api/v1/jobs/$JOB2" >"$TMP/wrk.txt"
done_pts="$(curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB2" \
  | python3 -c 'import json,sys; p=json.load(sys.stdin)["progress"]; print(p["done"], "of", p["total"])')"
p50="$(awk '$1 == "50%" {print $2}' "$TMP/wrk.txt")"
p99="$(awk '$1 == "99%" {print $2}' "$TMP/wrk.txt")"
rps="$(awk '/Requests\/sec/ {print $2}' "$TMP/wrk.txt")"
errors="$(grep -E 'Non-2xx|Socket errors' "$TMP/wrk.txt" || true)"
echo "GET /api/v1/jobs/{id}, 100 pollers for ${WRK_SECONDS} s during a sweep:" \
  "p50 ${p50}, p99 ${p99}, ${rps} req/s; the sweep got ${done_pts} points done meanwhile" \
  "${errors:+($errors)}"
wait_done "$JOB2"
stop_server

# 3. Peak RSS while streaming the CSV of a 250,000-point job (500 x 500 grid, tiny numerics).
fresh_db big
DB3="$DB"
start_server "$DB3" "$THREADS"
t0="$(now)"
JOB3="$(submit '{"name": "250k", "numerics": {"steps_per_period": 8, "discard": 0, "keep": 1},
  "sweep": [{"param": "s", "start": 0.1, "stop": 5.095, "step": 0.01},
            {"param": "alpha", "start": 0.1, "stop": 1.8965, "step": 0.0036}]}')"
total="$(curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB3" \
  | python3 -c 'import json,sys; print(json.load(sys.stdin)["progress"]["total"])')"
wait_done "$JOB3"
t1="$(now)"
echo "250k job: ${total} points computed and stored in $(python3 -c "print(f'{$t1 - $t0:.1f}')") s"
stop_server
# A fresh process, no workers: its peak RSS is start-up plus the stream.
start_server "$DB3" 0
idle_kb="$(awk '/VmHWM/ {print $2}' "/proc/$PID/status")"
t0="$(now)"
curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB3/points.csv" -o "$TMP/big.csv"
t1="$(now)"
peak_kb="$(awk '/VmHWM/ {print $2}' "/proc/$PID/status")"
rows="$(($(wc -l <"$TMP/big.csv") - 1))"
size_mb="$(python3 -c "import os; print(f'{os.path.getsize(\"$TMP/big.csv\") / 1e6:.1f}')")"
echo "CSV of ${rows} points (${size_mb} MB) streamed in $(python3 -c "print(f'{$t1 - $t0:.1f}')") s:" \
  "server peak RSS ${peak_kb} kB (VmHWM; ${idle_kb} kB before the download)"
stop_server

#!/usr/bin/env bash
# Remote workers benchmark (not a test). One `rotorsweep serve --workers 0` (it computes
# nothing) and 1, 2 and 4 `rotorsweep worker` processes on loopback compute a job at paper
# numerics. Prints, for each worker count, the medians of RUNS alternating runs of:
#   - throughput: points per second over the job's span (created -> last result);
#   - the server's CPU share: the server process's CPU time (utime + stime, /proc/PID/stat)
#     over the CPU time of the server and every worker together, during the job.
# Goal: a share under 5% at paper numerics.
#
# Usage: bash bench/remote.sh          (builds the release binary if BIN is not given)
# Env:   BIN       the rotorsweep binary (default target/release/rotorsweep)
#        RUNS      alternating runs per worker count (default 3)
#        COUNTS    worker counts (default "1 2 4")
#        THREADS   compute threads per worker (default: the cores divided by the worker
#                  count, at least 1, so every count uses the same cores)
#        SPEC      the job (default: fig. 1's sweep, 1,467 points at paper numerics)
set -euo pipefail
cd "$(dirname "$0")/.."

# shellcheck source=bench/common.sh
source bench/common.sh
RUNS="${RUNS:-3}"
COUNTS="${COUNTS:-1 2 4}"
SPEC="${SPEC:-}"
[ -n "$SPEC" ] || SPEC='{"preset": "fig1"}'
echo "binary: $BIN; worker counts: $COUNTS; $RUNS alternating runs each"
machine_load

WPIDS=()
stop_workers() {
  for w in "${WPIDS[@]}"; do kill -TERM "$w" 2>/dev/null || true; done
  for w in "${WPIDS[@]}"; do wait "$w" 2>/dev/null || true; done
  WPIDS=()
}
trap 'stop_workers; stop_server; rm -rf "$TMP"' EXIT

# run_once N: one job on a fresh database, N workers; prints "points_per_s server_share".
run_once() {
  local n="$1" threads
  threads="${THREADS:-$(( $(nproc) / n > 0 ? $(nproc) / n : 1 ))}"
  fresh_db "remote-$n-$RANDOM"
  start_server "$DB" 0
  for i in $(seq 1 "$n"); do
    RUST_LOG=warn ROTORSWEEP_TOKEN="$TOKEN" "$BIN" worker --server "$URL" --threads "$threads" \
      --name "bench-$i" 2>>"$TMP/workers.log" &
    WPIDS+=("$!")
  done
  sleep 0.5 # the workers have started and are polling
  local s0 w0=0 s1 w1=0
  s0="$(cpu_ticks "$PID")"
  for w in "${WPIDS[@]}"; do w0=$((w0 + $(cpu_ticks "$w"))); done
  JOB="$(submit "$SPEC")"
  wait_done "$JOB"
  s1="$(cpu_ticks "$PID")"
  for w in "${WPIDS[@]}"; do w1=$((w1 + $(cpu_ticks "$w"))); done
  curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB" | python3 -c '
import json, sys
from datetime import datetime
j = json.load(sys.stdin)
t = lambda s: datetime.fromisoformat(s.replace("Z", "+00:00")).timestamp()
span = t(j["updated_at"]) - t(j["created_at"])
server, workers = int(sys.argv[1]), int(sys.argv[2])
print(j["progress"]["done"] / span, server / max(server + workers, 1))' \
    "$((s1 - s0))" "$((w1 - w0))"
  stop_workers
  stop_server
}

declare -A RESULTS
for _ in $(seq 1 "$RUNS"); do
  for n in $COUNTS; do
    RESULTS[$n]="${RESULTS[$n]:-} $(run_once "$n" | tr ' ' ':')"
  done
done
for n in $COUNTS; do
  python3 - "$n" "${RESULTS[$n]}" "${THREADS:-$(( $(nproc) / n > 0 ? $(nproc) / n : 1 ))}" <<'PY'
import statistics, sys
n, runs, threads = sys.argv[1], sys.argv[2].split(), sys.argv[3]
pps = [float(r.split(":")[0]) for r in runs]
share = [float(r.split(":")[1]) for r in runs]
print(f"{n} remote worker(s) x {threads} threads: {statistics.median(pps):.0f} points/s, "
      f"server CPU share {100 * statistics.median(share):.2f}% (medians of {len(runs)}; runs: "
      + ", ".join(f"{p:.0f} pt/s {100 * s:.2f}%" for p, s in zip(pps, share)) + ")")
PY
done

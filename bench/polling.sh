#!/usr/bin/env bash
# Polling under load (not a test). While the in-process workers compute a fig. 1 sweep at full
# speed (`serve --workers THREADS`), GET /api/v1/jobs/{id}:
#   1. open loop at a fixed RATE=1000 requests a second for SECONDS_RUN
#      (crates/remote/examples/poll.rs: each request is due on a schedule and its latency
#      counts from the due time, so coordinated omission is counted): p50, p99 (goal p99
#      under 10 ms);
#   2. closed loop, the most requests a second: wrk, 2 threads, 100 connections;
#   3. 100 pollers at 10 requests a second each, as `hey -c 100 -q 10` sends them (the
#      dashboards of a lab's members): p50, p99 (goal p99 10-20 ms or less).
# Then the same two without a sweep running (what the route costs alone), and /healthz closed
# loop as the floor. Medians of RUNS alternating runs; each sweep on a fresh database (the
# result cache would serve a repeat).
#
# Usage: bash bench/polling.sh
# Env:   BIN (default target/release/rotorsweep, built if absent), THREADS (default: all
#        cores), RATE (1000), SECONDS_RUN (10), RUNS (3)
set -euo pipefail
cd "$(dirname "$0")/.."

command -v wrk >/dev/null 2>&1 || { apt-get install -y -qq wrk >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq wrk; }; }
command -v hey >/dev/null 2>&1 || { apt-get install -y -qq hey >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq hey; }; }
# shellcheck source=bench/common.sh
source bench/common.sh
build_examples
THREADS="${THREADS:-$(nproc)}"
RATE="${RATE:-1000}"
SECONDS_RUN="${SECONDS_RUN:-10}"
RUNS="${RUNS:-3}"
echo "binary: $BIN; $THREADS compute threads; open loop at $RATE/s for ${SECONDS_RUN} s"
machine_load

# A sweep long enough to outlast the three measurements (3 x SECONDS_RUN and a second):
# fig. 1's axis at a 150x finer step, 220,001 points, about 150 fig. 1s (70-140 s on 2 idle
# cores, by the host).
SWEEP='{"name": "polled", "model": {"alpha": 0.5}, "sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.00002}]}'

wrk_rps() { # URL: closed-loop requests per second
  wrk -t 2 -c 100 -d "${SECONDS_RUN}s" -H "Authorization: Bearer $TOKEN" "$1" \
    | awk '/Requests\/sec/ {print $2}'
}

hey_latency() { # URL: 100 clients at 10 requests a second each, p50 and p99 in ms
  hey -c 100 -q 10 -z "${SECONDS_RUN}s" -H "Authorization: Bearer $TOKEN" "$1" \
    | awk '/ 50% in / {p50 = $3 * 1000} / 99% in / {p99 = $3 * 1000}
           END {printf "p50_ms=%.2f p99_ms=%.2f", p50, p99}'
}

open_busy=(); closed_busy=(); hey_busy=(); open_idle=(); closed_idle=(); health=()
for run in $(seq 1 "$RUNS"); do
  fresh_db "polling-$run"
  start_server "$DB" "$THREADS"
  JOB="$(submit "$SWEEP")"
  sleep 1 # the workers are at full speed
  open_busy+=("$("$EXAMPLES/poll" --url "$URL/api/v1/jobs/$JOB" --token "$TOKEN" \
    --rate "$RATE" --seconds "$SECONDS_RUN")")
  closed_busy+=("$(wrk_rps "$URL/api/v1/jobs/$JOB")")
  hey_busy+=("$(hey_latency "$URL/api/v1/jobs/$JOB")")
  state="$(curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB" \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')"
  [ "$state" = running ] || echo "  run $run: the sweep was $state before the end: make it longer" >&2
  # The same without compute: the job is paused.
  curl -sf -X POST -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$JOB/pause" >/dev/null
  sleep 0.5
  open_idle+=("$("$EXAMPLES/poll" --url "$URL/api/v1/jobs/$JOB" --token "$TOKEN" \
    --rate "$RATE" --seconds "$SECONDS_RUN")")
  closed_idle+=("$(wrk_rps "$URL/api/v1/jobs/$JOB")")
  health+=("$(wrk_rps "$URL/healthz")")
  echo "  run $run: busy: ${open_busy[-1]} closed ${closed_busy[-1]}/s; hey ${hey_busy[-1]}; idle: ${open_idle[-1]} closed ${closed_idle[-1]}/s; /healthz ${health[-1]}/s"
  stop_server
  rm -f "$DB" "$DB-wal" "$DB-shm"
done
python3 - "$RUNS" "${open_busy[@]}" "${closed_busy[@]}" "${hey_busy[@]}" "${open_idle[@]}" "${closed_idle[@]}" "${health[@]}" <<'PY'
import statistics, sys
n = int(sys.argv[1]); a = sys.argv[2:]
ob, cb, hb, oi, ci, h = (a[i * n:(i + 1) * n] for i in range(6))
kv = lambda runs, k: statistics.median(
    float(dict(x.split("=") for x in r.split())[k].removesuffix("/s")) for r in runs)
num = lambda runs: statistics.median(float(x) for x in runs)
print(f"GET /api/v1/jobs/{{id}} during a sweep on every core: open loop at {kv(ob, 'rate'):.0f} req/s "
      f"p50 {kv(ob, 'p50_ms'):.2f} ms, p99 {kv(ob, 'p99_ms'):.2f} ms (goal < 10), max "
      f"{kv(ob, 'max_ms'):.1f} ms; closed loop (wrk, 100 connections) {num(cb):,.0f} req/s")
print(f"100 pollers at 10 req/s each (hey -c 100 -q 10) during the sweep: p50 {kv(hb, 'p50_ms'):.2f} ms, "
      f"p99 {kv(hb, 'p99_ms'):.2f} ms")
print(f"the same with the job paused: open loop p50 {kv(oi, 'p50_ms'):.2f} ms, p99 "
      f"{kv(oi, 'p99_ms'):.2f} ms; closed loop {num(ci):,.0f} req/s; /healthz {num(h):,.0f} req/s")
print(f"medians of {n} runs")
PY

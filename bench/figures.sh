#!/usr/bin/env bash
# The figure routes on 250,000-point jobs: the server's peak RSS (VmHWM) and the time of each
# figure, in a fresh server process that does nothing else (no workers), so that its peak RSS
# is start-up plus the figure. One job has one axis (the bifurcation diagram: 250,000 points x
# 4 Poincare samples, drawn as pixels; in SVG as merged runs), one has two (the regime map).
#
# Usage: bash bench/figures.sh            (builds the release binary if BIN is not given)
# Env:   BIN  the rotorsweep binary (default target/release/rotorsweep)
set -euo pipefail
cd "$(dirname "$0")/.."


# shellcheck source=bench/common.sh
source bench/common.sh

DB="$TMP/big.db"
TOKEN="$("$BIN" user add bench --db "$DB" | tail -n 1)"
start_server "$DB" "$(nproc)"
ONE="$(submit '{"name": "250k diagram", "numerics": {"steps_per_period": 8, "discard": 0, "keep": 4},
  "sweep": [{"param": "s", "start": 0.1, "stop": 5.09998, "step": 0.00002}]}')"
TWO="$(submit '{"name": "250k map", "numerics": {"steps_per_period": 8, "discard": 0, "keep": 1},
  "sweep": [{"param": "s", "start": 0.1, "stop": 5.095, "step": 0.01},
            {"param": "alpha", "start": 0.1, "stop": 1.8965, "step": 0.0036}]}')"
wait_done "$ONE"
wait_done "$TWO"
stop_server

# figure NAME PATH: one figure from a fresh server; prints its time, size and peak RSS.
figure() {
  start_server "$DB" 0
  idle_kb="$(awk '/VmHWM/ {print $2}' "/proc/$PID/status")"
  t0="$(now)"
  code="$(curl -s -o "$TMP/out" -w '%{http_code}' -H "Authorization: Bearer $TOKEN" "$URL$2")"
  t1="$(now)"
  peak_kb="$(awk '/VmHWM/ {print $2}' "/proc/$PID/status")"
  bytes="$(stat -c %s "$TMP/out")"
  echo "$1: HTTP $code, $bytes bytes in $(python3 -c "print(f'{$t1 - $t0:.2f}')") s;" \
    "server peak RSS ${peak_kb} kB (${idle_kb} kB before)"
  stop_server
}

figure "diagram.png 1200x900, 250,000 points x 4 samples" "/api/v1/jobs/$ONE/diagram.png"
figure "diagram.svg 1200x900, same job" "/api/v1/jobs/$ONE/diagram.svg"
figure "diagram.png 4096x4096, same job" "/api/v1/jobs/$ONE/diagram.png?width=4096&height=4096"
figure "regime map png 1200x900, 500 x 500 points" "/api/v1/jobs/$TWO/diagram.png"
figure "point figure png 1000x900" "/api/v1/jobs/$ONE/points/1000/figure.png"

#!/usr/bin/env bash
# Reads of stored results (not a test): how long one point, a page of points and a results.bin
# page take to serve, for BIN and, run for run, an earlier build BASE_BIN, so that a change of
# how results are stored is seen on what readers wait for.
#
# Each run: a fresh database, a job of POINTS points (tiny numerics, KEEP=100 Poincare rows, so
# every stored point is paper-sized) computed by the load generator over the real lease routes,
# then, with nothing else running, REQUESTS GETs of a point at a random index, REQUESTS / 5 pages
# of 100 points at random offsets, and REQUESTS / 25 results.bin pages of 2,000 points from a
# random cursor, one at a time on one keep-alive connection. Prints p50 and p99 of each (ms),
# medians over RUNS runs, and BIN's over BASE_BIN's.
#
# Usage: bash bench/reads.sh
# Env:   BIN (default target/release/rotorsweep), BASE_BIN (optional), POINTS (default
#        20000), KEEP (100), REQUESTS (1000), RUNS (3)
set -euo pipefail
cd "$(dirname "$0")/.."

# shellcheck source=bench/common.sh
source bench/common.sh
build_examples
POINTS="${POINTS:-20000}"
KEEP="${KEEP:-100}"
REQUESTS="${REQUESTS:-1000}"
RUNS="${RUNS:-3}"
BASE_BIN="${BASE_BIN:-}"
NEW_BIN="$BIN"
echo "binary: $BIN${BASE_BIN:+ beside $BASE_BIN}; $POINTS points of $KEEP rows, $REQUESTS requests a kind, $RUNS runs"
machine_load

spec="$(python3 - "$POINTS" "$KEEP" <<'PY'
import json, sys
n, keep = int(sys.argv[1]), int(sys.argv[2])
print(json.dumps({"name": "reads", "numerics": {"steps_per_period": 8, "discard": 0, "keep": keep},
                  "sweep": [{"param": "s", "start": 0.1, "stop": round(0.1 + (n - 1) * 0.0001, 6),
                             "step": 0.0001}]}))
PY
)"

lines=()
builds="new"
[ -n "$BASE_BIN" ] && builds="base new"
for run in $(seq 1 "$RUNS"); do
  for build in $builds; do
    if [ "$build" = base ]; then BIN="$BASE_BIN"; else BIN="$NEW_BIN"; fi
    fresh_db "reads-$run-$build"
    start_server "$DB" 0
    job="$(submit "$spec")"
    until curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$job" | grep -q '"state":"done"'; do
      "$EXAMPLES/loadgen" --server "$URL" --token "$TOKEN" --workers 16 --batch 256 --seconds 5 \
        >/dev/null 2>>"$TMP/loadgen.log"
    done
    line="$(python3 - "$URL" "$TOKEN" "$job" "$POINTS" "$REQUESTS" <<'PY'
import http.client, random, sys, time, urllib.parse
url, token, job, n, requests = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5])
u = urllib.parse.urlparse(url)
conn = http.client.HTTPConnection(u.hostname, u.port)
headers = {"Authorization": f"Bearer {token}"}
random.seed(7)
def timed(path):
    t = time.perf_counter()
    conn.request("GET", path, headers=headers)
    r = conn.getresponse()
    body = r.read()
    assert r.status == 200, (path, r.status, body[:200])
    return (time.perf_counter() - t) * 1e3
def q(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, int(p * len(v)))]
out = []
for kind, count, path in [
    ("point", requests, lambda: f"/api/v1/jobs/{job}/points/{random.randrange(n)}"),
    ("page", requests // 5, lambda: f"/api/v1/jobs/{job}/points?offset={random.randrange(n - 100)}&limit=100"),
    ("bin", max(1, requests // 25), lambda: f"/api/v1/jobs/{job}/results.bin?after={random.randrange(n - 2000)}&limit=2000"),
]:
    times = [timed(path()) for _ in range(count)]
    out.append(f"{kind}_p50_ms={q(times, 0.5):.3f} {kind}_p99_ms={q(times, 0.99):.3f}")
print(" ".join(out))
PY
)"
    echo "  run $run ($build): $line"
    lines+=("$line build=$build")
    stop_server
    rm -f "$DB" "$DB-wal" "$DB-shm"
  done
done
BIN="$NEW_BIN"
python3 - "${lines[@]}" <<'PY'
import statistics, sys
runs = [dict(kv.split("=") for kv in line.split()) for line in sys.argv[1:]]
builds = list(dict.fromkeys(r["build"] for r in runs))
med = {}
for b in builds:
    rs = [r for r in runs if r["build"] == b]
    med[b] = {k: statistics.median(float(r[k]) for r in rs) for k in rs[0] if k != "build"}
    print(f"{b}: " + ", ".join(f"{k} {v:.3f}" for k, v in med[b].items()) + f" (medians of {len(rs)} runs)")
if len(builds) == 2:
    print("new / base: " + ", ".join(f"{k} x{med['new'][k] / med['base'][k]:.2f}" for k in med["new"]))
PY

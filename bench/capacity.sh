#!/usr/bin/env bash
# Coordinator capacity (not a test): how many worker cores one server can keep fed.
#
# One `rotorsweep serve --workers 0` on loopback; a load generator
# (crates/remote/examples/loadgen.rs) runs WORKERS=256 simulated remote workers for SECONDS,
# each leasing BATCH points, computing them with the kernel and reporting them over the real
# lease routes. The job's numerics are tiny to compute (8 RK4 steps a period, no discard) but
# keep KEEP=100 Poincare rows, so every report is as large as one at paper numerics and the
# server parses, checks and stores what it would for a real worker. Prints leases/s, points
# stored/s, p50/p99 of the lease and complete calls, the CPU used by the server and the load
# generator (they share the machine), and then the arithmetic:
#
#   seconds per paper point per core = `rotorsweep sweep --preset fig1 --threads 1` / 1,467
#   cores fed = points stored per second x seconds per paper point per core
#
# (a paper point is 75,000 RK4 steps; `cargo run --release -p rotorsweep-kernel --example perf`
# gives the same figure as ns per point-step). Goal: at least 10,000 cores. Medians of RUNS
# runs (each on a fresh database).
#
# PREFILL=N first stores N results (jobs of 250,000 points, computed by the same load generator,
# so the bench never writes the schema itself) into a template database, and every run starts
# from a copy of it (synced before the run starts), so that the figure is that of a store in use:
# a stored result that lands among a million others can touch index leaves an empty database
# never has. PREFILL=1000000 is 3.3 GB, built in about 5 minutes once per invocation (or once
# for all with PREFILL_DB).
#
# Usage: bash bench/capacity.sh
# Env:   BIN      the rotorsweep binary (default target/release/rotorsweep, built if absent)
#        WORKERS  simulated workers (default 256); BATCH points a lease (default 16)
#        SECONDS_RUN  length of each run (default 10); RUNS (default 3); KEEP (default 100)
#        BASE_BIN an earlier build to compare with, run for run (see below)
#        BASE_REPORTS the report bodies the earlier build sends (default json; "chunk" for a
#                 build that takes the binary report)
#        REPORTS  the report bodies to compare (default "json chunk"; one of them alone is fine)
#        FASTEST  the timed job's fastest axis: alpha (default; its axes are [s, alpha]) or s
#                 ([alpha, s]: consecutive points differ in s, as in every diagram of the paper;
#                 the cache keys of such a job lie together in the index)
#        PREFILL  results stored before the runs (default 0: an empty database)
#        PREFILL_DB  keep the prefilled template at this path and reuse it when it exists. A
#                 template made by an older build is migrated on each run's copy as the server
#                 starts, and that migration's WAL is checkpointed inside the run: to compare
#                 builds, migrate a copy once first (`rotorsweep user add x --db COPY`, then
#                 `sqlite3 COPY 'PRAGMA wal_checkpoint(TRUNCATE)'`) and give that as PREFILL_DB
set -euo pipefail
cd "$(dirname "$0")/.."

# shellcheck source=bench/common.sh
source bench/common.sh
build_examples
WORKERS="${WORKERS:-256}"
BATCH="${BATCH:-16}"
SECONDS_RUN="${SECONDS_RUN:-10}"
RUNS="${RUNS:-3}"
KEEP="${KEEP:-100}"
PREFILL="${PREFILL:-0}"
# The report forms compared, each run once per form on its own copy: the chunk record (what
# a remote worker sends) and JSON (what it sends to a server that takes no chunk record).
REPORTS="${REPORTS:-json chunk}"
# BASE_BIN: an earlier build to run beside BIN, run for run (its reports in JSON, which every
# build takes); the prefill is then stored by it, so its template has its schema, and BIN runs
# on a copy of the template migrated once by BIN (not inside the timed runs).
BASE_BIN="${BASE_BIN:-}"
NEW_BIN="$BIN"
echo "binary: $BIN${BASE_BIN:+ beside $BASE_BIN}; $WORKERS simulated workers, leases of $BATCH points, keep $KEEP, ${SECONDS_RUN} s a run, $PREFILL results stored before each run"
machine_load

# job_spec K: the capacity job. K = 0, the timed job: 500 x 1,996 points (998,000: more than
# a minute's run at 15,000 points/s uses up). K > 0, the prefill's jobs: 500 x 500, their s axis
# moved by K x 0.0001 so that they are other specs than the timed one (the result cache would
# serve a spec stored before). FASTEST=s swaps the timed job's axes.
job_spec() {
  python3 - "$1" "$KEEP" "${FASTEST:-alpha}" <<'PY'
import json, sys
k, keep, fastest = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
start = round(0.1 + k * 0.0001, 6)
axes = [{"param": "s", "start": start, "stop": round(start + 4.995, 6), "step": 0.01},
        {"param": "alpha", "start": 0.1, "stop": 1.8965, "step": 0.0036 if k else 0.0009}]
if fastest == "s" and k == 0:
    axes.reverse()
elif fastest not in ("s", "alpha"):
    sys.exit("FASTEST is alpha or s")
print(json.dumps({"name": "capacity", "numerics": {"steps_per_period": 8, "discard": 0, "keep": keep},
                  "sweep": axes}))
PY
}

TEMPLATE=""
if [ "$PREFILL" -gt 0 ] && [ -n "${PREFILL_DB:-}" ] && [ -f "$PREFILL_DB" ]; then
  # A template kept from an earlier invocation (PREFILL_DB): its user and token are reused.
  TEMPLATE="$PREFILL_DB"
  DB="$TEMPLATE"
  TOKEN="$(cat "$TEMPLATE.token")"
  echo "prefill: reusing $TEMPLATE ($(du -h "$TEMPLATE" | cut -f1))"
elif [ "$PREFILL" -gt 0 ]; then
  BIN="${BASE_BIN:-$NEW_BIN}"
  if [ -n "${PREFILL_DB:-}" ]; then
    # Built under another name and renamed when complete: an interrupted prefill is never reused.
    DB="$PREFILL_DB.partial"
    rm -f "$DB" "$DB-wal" "$DB-shm"
    TOKEN="$("$BIN" user add bench --db "$DB" | tail -n 1)"
    echo "$TOKEN" > "$PREFILL_DB.token"
  else
    fresh_db template
  fi
  TEMPLATE="$DB"
  start_server "$DB" 0
  jobs=$(( (PREFILL + 249999) / 250000 ))
  for k in $(seq 1 "$jobs"); do submit "$(job_spec "$k")" >/dev/null; done
  t0="$(now)"
  # Large leases: the prefill is set-up, not measured; loop until every prefill job is done.
  until curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs?state=done&limit=100" \
      | python3 -c "import json,sys; sys.exit(0 if len(json.load(sys.stdin)['jobs']) >= $jobs else 1)"; do
    "$EXAMPLES/loadgen" --server "$URL" --token "$TOKEN" --workers 64 --batch 256 --seconds 20 \
      >/dev/null 2>>"$TMP/loadgen.log"
  done
  echo "prefill: $(( jobs * 250000 )) results stored in $(python3 -c "print(f'{$(now) - $t0:.0f}')") s ($(du -h "$DB" | cut -f1) database)"
  stop_server
  sqlite3 "$DB" "PRAGMA wal_checkpoint(TRUNCATE);" >/dev/null
  if [ -n "${PREFILL_DB:-}" ]; then
    mv "$DB" "$PREFILL_DB"
    TEMPLATE="$PREFILL_DB"
  fi
  BIN="$NEW_BIN"
fi
NEW_TEMPLATE="$TEMPLATE"
if [ -n "$TEMPLATE" ] && [ -n "$BASE_BIN" ]; then
  NEW_TEMPLATE="$TEMPLATE.migrated"
  if [ ! -f "$NEW_TEMPLATE" ] || [ "$NEW_TEMPLATE" -ot "$TEMPLATE" ]; then
    cp "$TEMPLATE" "$NEW_TEMPLATE.partial"
    t0="$(now)"
    # Any command that opens the database migrates it; a fresh user name each time.
    "$NEW_BIN" user add "migrate-$(date +%s%N)" --db "$NEW_TEMPLATE.partial" >/dev/null
    sqlite3 "$NEW_TEMPLATE.partial" "PRAGMA wal_checkpoint(TRUNCATE);" >/dev/null
    echo "template migrated by $NEW_BIN in $(python3 -c "print(f'{$(now) - $t0:.1f}')") s"
    mv "$NEW_TEMPLATE.partial" "$NEW_TEMPLATE"
  fi
fi

# Seconds per paper point per core: fig. 1 on one thread, the median of three.
per_point="$(for _ in 1 2 3; do
  t0="$(now)"; "$BIN" sweep --preset fig1 --threads 1 --out "$TMP/fig1.json" 2>/dev/null; t1="$(now)"
  python3 -c "print(($t1 - $t0) / 1467)"
done | sort -g | sed -n 2p)"

lines=()
builds="new"
[ -n "$BASE_BIN" ] && builds="base new"
for run in $(seq 1 "$RUNS"); do
for build in $builds; do
if [ "$build" = base ]; then BIN="$BASE_BIN"; forms="${BASE_REPORTS:-json}"; template="$TEMPLATE"
else BIN="$NEW_BIN"; forms="$REPORTS"; template="$NEW_TEMPLATE"; fi
for report in $forms; do
  label="$report"
  [ -n "$BASE_BIN" ] && label="$build-$report"
  if [ -n "$template" ]; then
    DB="$TMP/capacity-$run.db"
    cp "$template" "$DB"
    # The copy's gigabytes are dirty pages the kernel would write back during the timed run.
    sync
  else
    fresh_db "capacity-$run"
  fi
  start_server "$DB" 0
  # loadgen's `empty` counts leases that found none; if it is not 0, the run ran dry and its
  # rate is a lower bound.
  submit "$(job_spec 0)" >/dev/null
  s0="$(cpu_ticks "$PID")"
  line="$("$EXAMPLES/loadgen" --server "$URL" --token "$TOKEN" --workers "$WORKERS" \
    --batch "$BATCH" --seconds "$SECONDS_RUN" --report "$report" 2>>"$TMP/loadgen.log")"
  s1="$(cpu_ticks "$PID")"
  line="$line server_cpu_s=$(python3 -c "print(f'{($s1 - $s0) / $CLK_TCK:.2f}')") report=$label"
  echo "  run $run ($label reports): $line"
  lines+=("$line")
  stop_server
  # A run stores up to gigabytes of results: gone before the next one.
  rm -f "$DB" "$DB-wal" "$DB-shm"
done
done
done
BIN="$NEW_BIN"
python3 - "$per_point" "${lines[@]}" <<'PY'
import statistics, sys
per_point = float(sys.argv[1])
every = [dict(kv.split("=") for kv in line.split()) for line in sys.argv[2:]]
# Server CPU a stored point, microseconds.
for r in every:
    r["server_us_per_point"] = float(r["server_cpu_s"]) * 1e6 / max(
        1.0, float(r["points_stored_per_s"]) * float(r["seconds"]))
forms = list(dict.fromkeys(r["report"] for r in every))
summary = {}
for form in forms:
  runs = [r for r in every if r["report"] == form]
  med = lambda k: statistics.median(float(r[k]) for r in runs)
  stored = med("points_stored_per_s")
  summary[form] = (stored, med("server_us_per_point"))
  print(f"{form} reports: capacity, medians of {len(runs)} runs: {med('leases_per_s'):.0f} leases/s, "
      f"{stored:.0f} points stored/s; lease p50 {med('lease_p50_ms'):.2f} ms, p99 "
      f"{med('lease_p99_ms'):.2f} ms; complete p50 {med('complete_p50_ms'):.2f} ms, p99 "
      f"{med('complete_p99_ms'):.2f} ms; server CPU {med('server_cpu_s'):.1f} s and load "
      f"generator CPU {med('loadgen_cpu_s'):.1f} s per {med('seconds'):.1f} s run; errors "
      f"{med('errors'):.0f}; {med('server_us_per_point'):.1f} us of server CPU a stored point")
  print(f"  cores fed = {stored:.0f} points/s x {per_point:.5f} s per point per core = "
        f"{stored * per_point:,.0f} cores (goal >= 10,000)")
for b in forms[1:]:
    a = forms[0]
    print(f"{b} vs {a} (runs alternating in this invocation): points/s x"
          f"{summary[b][0] / summary[a][0]:.2f}, server CPU a point x{summary[b][1] / summary[a][1]:.2f}")
print(f"a paper point costs {per_point * 1e3:.2f} ms of one core (fig. 1 on one thread / 1467)")
PY

#!/usr/bin/env bash
# A real Slurm in CI: a single-node cluster on loopback (Debian's slurm-wlm and munge), set up
# and torn down by this script, runs deploy/slurm/workers.sbatch as a job array against
# `rotorsweep serve --workers 0`. The sweep must be computed by the array's tasks alone and be
# bitwise equal to `rotorsweep sweep` of the same spec.
#
# Usage: bash .ci/slurm.sh      (as root; from anywhere; builds the debug binary if needed)
# Env:   SLURM_PORT  slurmctld's port (default 16817; slurmd uses the next one)
#
# Everything runs as root (this is a throwaway cluster in a CI machine): SlurmUser=root, and the
# array is submitted by root, so no --uid handling is needed. deploy/README.md says why and how
# a real cluster differs.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n--> %s\n' "$*"; }

if [ "$(id -u)" -ne 0 ]; then
  echo "slurm.sh: needs root (it starts munged, slurmctld and slurmd)" >&2
  exit 1
fi

step "packages"
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
  || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null \
  || ! command -v sqlite3 >/dev/null || ! command -v jq >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge sqlite3 jq curl
fi
slurmctld -V

T="$(mktemp -d /tmp/rotorsweep-slurm.XXXXXX)"
chmod 755 "$T"
SERVER_PID=""
JOB=""
export SLURM_CONF="$T/slurm.conf"

# Stops what this script started, in reverse order, whatever happened: the array's tasks, the
# server, slurmd, slurmctld, munged. Each daemon is stopped by the pid it wrote, never by name.
stop_pid() { # pid
  local pid="$1"
  [ -n "$pid" ] || return 0
  kill -TERM "$pid" 2>/dev/null || return 0
  for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null || true
}
teardown() {
  local status=$?
  set +e
  # A second signal must not cut the teardown short.
  trap '' INT TERM
  if [ -n "$JOB" ]; then
    scancel "$JOB" 2>/dev/null
    for _ in $(seq 1 50); do [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  if [ "$status" -ne 0 ]; then
    for f in "$T"/server.log "$T"/rotorsweep-worker-*.out "$T"/slurmctld.log "$T"/slurmd.log; do
      [ -f "$f" ] && { echo "=== $f"; tail -n 40 "$f"; }
    done
  fi
  stop_pid "$SERVER_PID"
  for d in slurmd slurmctld munge/munged; do
    [ -f "$T/$d.pid" ] && stop_pid "$(cat "$T/$d.pid")"
  done
  rm -rf "$T"
  exit "$status"
}
trap teardown EXIT
# A signal ends the script through `exit`, so that the EXIT trap tears down all the same.
trap 'exit 130' INT
trap 'exit 143' TERM

step "munge"
mkdir -p "$T/munge" "$T/state" "$T/spool"
chmod 700 "$T/munge"
# A key of its own and a socket of its own: nothing of a munged the host may run is touched.
mungekey --create --keyfile="$T/munge/munge.key"
munged --force --socket="$T/munge/munge.sock" --key-file="$T/munge/munge.key" \
  --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" \
  --seed-file="$T/munge/munged.seed"

step "slurm.conf"
HOST="$(hostname -s)"
CPUS="$(nproc)"
# Half the machine's memory: RealMemory above what slurmd finds would drain the node.
MEM_MB="$(( $(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024 / 2 ))"
PORT="${SLURM_PORT:-16817}"
cat >"$SLURM_CONF" <<CONF
ClusterName=rotorsweep-ci
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.sock
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
# No cgroups: a CI container rarely lets slurmd manage them.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
# Finished jobs stay visible to scontrol long enough to read their exit codes.
MinJobAge=600
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=ci Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
cat "$SLURM_CONF" | grep -E '^(NodeName|SelectType|ProctrackType|TaskPlugin)'

step "slurmctld, slurmd"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for i in $(seq 1 100); do
  [ "$(sinfo -h -n "$HOST" -o '%T' 2>/dev/null)" = idle ] && break
  [ "$i" -eq 100 ] && { sinfo; echo "the node is not idle after 20 s" >&2; exit 1; }
  sleep 0.2
done
sinfo

step "rotorsweep serve --workers 0"
cargo build -q -p rotorsweep
BIN="$PWD/target/debug/rotorsweep"
DB="$T/lab.db"
TOKEN="$("$BIN" user add slurm-ci --db "$DB" | tail -n 1)"
"$BIN" serve --db "$DB" --bind 127.0.0.1:0 --workers 0 >"$T/server.out" 2>"$T/server.log" &
SERVER_PID=$!
URL=""
for _ in $(seq 1 100); do
  URL="$(sed -n 's/^listening on \(http:[^ ]*\)$/\1/p' "$T/server.out" | head -n 1)"
  [ -n "$URL" ] && break
  kill -0 "$SERVER_PID" 2>/dev/null || { echo "the server died at start" >&2; exit 1; }
  sleep 0.1
done
[ -n "$URL" ] || { echo "no 'listening on' line" >&2; exit 1; }
echo "server: $URL"

cat >"$T/spec.json" <<'SPEC'
{"name": "slurm array", "model": {"alpha": 0.5},
 "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
 "outputs": {"lyapunov": true},
 "sweep": [{"param": "s", "start": 0.5, "stop": 3.5, "step": 0.01}]}
SPEC
ID="$(curl -sf -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
  --data-binary @"$T/spec.json" "$URL/api/v1/jobs" | jq -r .id)"
TOTAL="$(curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$ID" | jq .progress.total)"
echo "job $ID: $TOTAL points"

step "sbatch --array=0-1 deploy/slurm/workers.sbatch"
# As docs/api.md's Deploy section says, sized as a user would for a 2-CPU node: two tasks of one
# CPU each run side by side.
export ROTORSWEEP_SERVER="$URL" ROTORSWEEP_TOKEN="$TOKEN" ROTORSWEEP_BIN="$BIN"
export ROTORSWEEP_IDLE_SECONDS=5
JOB="$(sbatch --parsable --array=0-1 --cpus-per-task=1 --mem-per-cpu=256M \
  --chdir="$T" deploy/slurm/workers.sbatch)"
JOB="${JOB%%;*}"
echo "array job $JOB"

step "waiting for the array"
state=""
for i in $(seq 1 600); do
  state="$(curl -sf -H "Authorization: Bearer $TOKEN" "$URL/api/v1/jobs/$ID" | jq -r .state)"
  if [ "$state" = done ] && [ -z "$(squeue -h -j "$JOB")" ]; then break; fi
  [ "$i" -eq 600 ] && { squeue; echo "not finished after 120 s (job: $state)" >&2; exit 1; }
  sleep 0.2
done
scontrol show job "$JOB" | grep -E 'JobId=|JobState=|ExitCode=' | paste - - - 
# Every task ran and exited 0 by itself (idle), none was cancelled.
for task in 0 1; do
  scontrol show job "${JOB}_$task" | grep -q 'JobState=COMPLETED' \
    || { scontrol show job "${JOB}_$task"; echo "array task $task did not complete" >&2; exit 1; }
  grep 'points computed' "$T/rotorsweep-worker-${JOB}_$task.out"
done

step "every point computed by the array"
# The stored worker of each point is the last lease's holder: remote:USER:slurm-JOB-TASK-HOST-LOOP.
sqlite3 "$DB" "SELECT worker, count(*) FROM points WHERE job_id = $ID GROUP BY worker"
others="$(sqlite3 "$DB" "SELECT count(*) FROM points WHERE job_id = $ID \
  AND (state <> 'done' OR worker NOT LIKE 'remote:slurm-ci:slurm-${JOB}-_-${HOST}-%')")"
[ "$others" -eq 0 ] || { echo "$others points not done by the array's tasks" >&2; exit 1; }

step "bitwise equal to rotorsweep sweep"
"$BIN" sweep --spec "$T/spec.json" --threads "$CPUS" --out "$T/local.json" 2>/dev/null
jq -c '.points[]' "$T/local.json" >"$T/local.jsonl"
: >"$T/served.jsonl"
offset=0
while [ "$offset" != null ]; do
  curl -sf -H "Authorization: Bearer $TOKEN" \
    "$URL/api/v1/jobs/$ID/points?offset=$offset&limit=100" >"$T/page.json"
  # Who computed a point is the server's record, not part of the result (the sweep has none):
  # checked apart, then left out of the comparison.
  jq -e '[.points[].computed_by | .user == "slurm-ci" and .trust == "owner"] | all' \
    "$T/page.json" >/dev/null || { echo "a point not computed by slurm-ci's workers" >&2; exit 1; }
  jq -c '.points[] | del(.computed_by)' "$T/page.json" >>"$T/served.jsonl"
  offset="$(jq -r .next_offset "$T/page.json")"
done
[ "$(wc -l <"$T/served.jsonl")" -eq "$TOTAL" ] || { echo "not $TOTAL points served" >&2; exit 1; }
# jq writes both sides' numbers the same way, so equal lines are equal floats.
cmp "$T/local.jsonl" "$T/served.jsonl"
echo "slurm: $TOTAL points computed by array job $JOB, bitwise equal to rotorsweep sweep"

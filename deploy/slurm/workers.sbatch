#!/usr/bin/env bash
# rotorsweep remote workers as a Slurm job array: each array task is one worker that leases
# points from the server, computes them on its CPUs, and exits once the server has had no work
# for ROTORSWEEP_IDLE_SECONDS (default 30).
#
#   export ROTORSWEEP_SERVER=http://lab-server:8080 ROTORSWEEP_TOKEN=rs_...
#   export ROTORSWEEP_BIN=/path/to/rotorsweep      # default: rotorsweep on PATH
#   sbatch --array=0-15 deploy/slurm/workers.sbatch                       # 16 tasks of 1 CPU
#   sbatch --array=0-3 --cpus-per-task=16 deploy/slurm/workers.sbatch     # 4 tasks of 16 CPUs
#
# The defaults below fit the smallest node (one CPU, 256 MB); sbatch's own flags override
# them, and the worker computes on as many threads as the task has CPUs
# (SLURM_CPUS_PER_TASK). deploy/README.md has the sizing arithmetic.
#
# On SIGTERM (scancel, the end of --time, a node drained) the worker gives its leases back at
# once, so that other workers take the points without waiting for the leases to expire.
#SBATCH --job-name=rotorsweep-worker
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=256M
#SBATCH --time=04:00:00
#SBATCH --output=rotorsweep-worker-%A_%a.out
#SBATCH --export=ALL
set -euo pipefail

: "${ROTORSWEEP_SERVER:?export ROTORSWEEP_SERVER, the URL of the server, before sbatch}"
: "${ROTORSWEEP_TOKEN:?export ROTORSWEEP_TOKEN (an API token) before sbatch}"
bin="${ROTORSWEEP_BIN:-rotorsweep}"
threads="${SLURM_CPUS_PER_TASK:-1}"
idle="${ROTORSWEEP_IDLE_SECONDS:-30}"
# ROTORSWEEP_BATCH (optional): points per lease, default 32 per thread (deploy/README.md).

# The token travels in the environment (ROTORSWEEP_TOKEN), not on the command line, so that it
# does not show in `ps` or in Slurm's accounting. `exec`: the worker itself gets Slurm's
# SIGTERM, not a shell that would ignore it until the worker ends.
exec "$bin" worker ${ROTORSWEEP_BATCH:+--batch "$ROTORSWEEP_BATCH"} \
  --server "$ROTORSWEEP_SERVER" \
  --threads "$threads" \
  --exit-when-idle "$idle"

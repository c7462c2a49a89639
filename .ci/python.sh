#!/usr/bin/env bash
# The Python client (python/): a venv with the package and its test tools from PyPI, mypy
# --strict, pytest against the real server (tests under python/tests start their own
# `rotorsweep serve` and `rotorsweep worker`), and the example notebook executed against a
# server this script starts, its executed copy kept in target/python-notebook/.
#
# Expects the binary that `cargo test --workspace` built (target/debug/rotorsweep, or
# $ROTORSWEEP_BIN) and builds it when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS

export ROTORSWEEP_BIN="${ROTORSWEEP_BIN:-$PWD/target/debug/rotorsweep}"
if [ ! -x "$ROTORSWEEP_BIN" ]; then
  echo "no $ROTORSWEEP_BIN: building it"
  cargo build --workspace --all-targets
fi

venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
# The package as a user installs it (not editable), its test tools, and what the notebook needs.
"$venv/bin/python" -m pip install -q "./python[test]" matplotlib nbclient nbformat ipykernel
echo "installed in $((SECONDS - start)) s"

echo "--- mypy --strict"
(cd python && "../$venv/bin/python" -m mypy --strict src tests)

echo "--- pytest python/tests"
(cd python && "../$venv/bin/python" -m pytest -q -p no:cacheprovider tests)

echo "--- the example notebook"
work=$(mktemp -d)
server_pid=
cleanup() {
  if [ -n "$server_pid" ]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
token=$("$ROTORSWEEP_BIN" user add notebook --db "$work/nb.db" | tail -n 1)
"$ROTORSWEEP_BIN" serve --bind 127.0.0.1:0 --db "$work/nb.db" --workers 2 \
  >"$work/serve.out" 2>"$work/serve.log" &
server_pid=$!
for _ in $(seq 100); do
  grep -q '^listening on ' "$work/serve.out" 2>/dev/null && break
  sleep 0.1
done
url=$(sed -n 's/^listening on //p' "$work/serve.out" | head -n 1)
[ -n "$url" ] || { echo "the server did not start:"; cat "$work/serve.log"; exit 1; }
out=target/python-notebook
mkdir -p "$out"
# Small numerics so that the run takes seconds; the notebook's defaults are the paper's.
ROTORSWEEP_URL="$url" ROTORSWEEP_TOKEN="$token" \
ROTORSWEEP_EXAMPLE_NUMERICS='{"steps_per_period": 100, "discard": 60, "keep": 24}' \
ROTORSWEEP_EXAMPLE_STEP=0.1 ROTORSWEEP_EXAMPLE_SAMPLES=8 \
  "$venv/bin/python" - "$out" <<'PY'
import sys
from pathlib import Path

import nbclient
import nbformat

out = Path(sys.argv[1])
nb = nbformat.read("python/examples/fig1_and_basins.ipynb", as_version=4)
nbclient.NotebookClient(nb, timeout=600, kernel_name="python3").execute()
nbformat.write(nb, out / "fig1_and_basins.ipynb")
images = sum(1 for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {}))
print(f"executed: {out / 'fig1_and_basins.ipynb'} ({images} figures)")
assert images >= 3, "the notebook should draw fig. 1, the server's diagram and the basins"
PY
echo "python client CI: $((SECONDS - start)) s"

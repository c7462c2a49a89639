#!/usr/bin/env bash
# The dashboard in a real headless Chromium (Debian's package, driven by Python playwright with
# executable_path; nothing downloads a browser) against a real `rotorsweep serve` with its
# in-process workers on a temporary database: tests/browser/*.py. Screenshots: target/browser/.
# The accessibility audit's axe-core is installed from the npm registry into target/axe.
#
# Usage: bash .ci/browser.sh          (from anywhere; builds the debug binary if needed)
# Env:   BROWSER_VENV  where playwright is installed when the system has none
#                      (default target/browser-venv)
#        BROWSER_TESTS which test files to run (default tests/browser/test_*.py)
set -euo pipefail
cd "$(dirname "$0")/.."

BIN=target/debug/rotorsweep
OUT=target/browser
PY=python3

if [ ! -x /usr/bin/chromium ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium
fi
if ! "$PY" -c 'import playwright.sync_api' 2>/dev/null; then
  VENV="${BROWSER_VENV:-target/browser-venv}"
  if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV" || {
      apt-get install -y -qq python3-venv >/dev/null 2>&1 \
        || { apt-get update -qq && apt-get install -y -qq python3-venv; }
      rm -rf "$VENV"; python3 -m venv "$VENV"; }
    # The Python package only: the browser is Debian's (never `playwright install`).
    "$VENV/bin/pip" install -q --disable-pip-version-check playwright
  fi
  PY="$VENV/bin/python"
fi

# axe-core, the accessibility audit the test injects into every page (from the npm registry,
# into target/; nothing of it reaches the product).
AXE_DIR=target/axe
if [ ! -f "$AXE_DIR/node_modules/axe-core/axe.min.js" ]; then
  command -v npm >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq npm; }
  mkdir -p "$AXE_DIR"
  npm install --silent --no-audit --no-fund --prefix "$AXE_DIR" axe-core@4 >/dev/null
fi

cargo build -q -p rotorsweep

TMP="$(mktemp -d)"
PID=""
cleanup() {
  if [ -n "$PID" ] && kill -0 "$PID" 2>/dev/null; then
    kill -TERM "$PID" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$PID" 2>/dev/null || true
  fi
  rm -rf "$TMP"
}
trap cleanup EXIT

TOKEN_ALICE="$("$BIN" user add alice --db "$TMP/browser.db" | tail -n 1)"
TOKEN_BOB="$("$BIN" user add bob --db "$TMP/browser.db" | tail -n 1)"
"$BIN" serve --db "$TMP/browser.db" --bind 127.0.0.1:0 --workers "${BROWSER_WORKERS:-1}" \
  >"$TMP/stdout" 2>"$TMP/server.log" &
PID=$!
URL=""
for _ in $(seq 1 100); do
  URL="$(sed -n 's/^listening on \(http:[^ ]*\)$/\1/p' "$TMP/stdout" | head -n 1)"
  [ -n "$URL" ] && break
  kill -0 "$PID" 2>/dev/null || { cat "$TMP/server.log"; echo "the server died at start" >&2; exit 1; }
  sleep 0.1
done
[ -n "$URL" ] || { cat "$TMP/server.log"; echo "no 'listening on' line" >&2; exit 1; }
echo "server: $URL (pid $PID)"

mkdir -p "$OUT"
status=0
for test in ${BROWSER_TESTS:-tests/browser/test_*.py}; do
  echo "--> $test"
  BASE_URL="$URL" TOKEN_ALICE="$TOKEN_ALICE" TOKEN_BOB="$TOKEN_BOB" OUT="$OUT" ROTORSWEEP_BIN="$BIN" \
    AXE_JS="$AXE_DIR/node_modules/axe-core/axe.min.js" \
    timeout 300 "$PY" "$test" || status=1
done
if grep -q "internal error" "$TMP/server.log"; then
  echo "the server logged internal errors:" >&2
  grep "internal error" "$TMP/server.log" | head -n 20 >&2
  status=1
fi
[ "$status" = 0 ] || { echo "server log (tail):" >&2; tail -n 30 "$TMP/server.log" >&2; }
exit "$status"

#!/usr/bin/env bash
# The guide: builds the mdBook of docs/ (book.toml) into target/book, checks every relative link
# and #fragment of the rendered pages (.ci/book_links.py), and checks that no tracked file
# refers to a file the repository does not hold (.ci/refs.py, after its own test).
#
# mdBook comes from crates.io, pinned, built without its file watcher and web server (only the
# search index is kept), when this version is not installed yet.
#
# Usage: bash .ci/docs.sh          (from anywhere)
set -euo pipefail
cd "$(dirname "$0")/.."

MDBOOK_VERSION=0.5.4

# cargo install puts it here; the shell's PATH may not name the directory.
PATH="$PATH:${CARGO_HOME:-$HOME/.cargo}/bin"

if [ "$(mdbook --version 2>/dev/null)" != "mdbook v$MDBOOK_VERSION" ]; then
  echo "installing mdbook $MDBOOK_VERSION from crates.io"
  start=$(date +%s)
  # Its own build directory, so that the workspace's target is left alone.
  CARGO_TARGET_DIR="${MDBOOK_BUILD_DIR:-$(mktemp -d)}" \
    cargo install mdbook --locked --version "$MDBOOK_VERSION" \
      --no-default-features --features search --quiet
  echo "mdbook installed in $(( $(date +%s) - start )) s"
fi

rm -rf target/book
mdbook build
python3 .ci/book_links.py target/book
python3 .ci/refs_test.py
python3 .ci/refs.py --verbose

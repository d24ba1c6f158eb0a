#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace (unit, integration and
# property tests), then the Python package's pytest suite. Needs cargo and
# python3 (with venv); it installs everything else itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --locked

# The Python wheel: pip builds it from scratch (maturin) in a fresh virtual
# environment (needs python3 with venv), then its pytest suite runs against
# the `coop` CLI built above.
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install --quiet "./crates/coop-py[test]"
target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$PWD/$target" ;; esac
if [ -z "${COOP_BIN:-}" ] && [ -x "$target/debug/coop" ]; then
    export COOP_BIN="$target/debug/coop"
fi
"$tmp/venv/bin/python" -m pytest -q crates/coop-py/tests

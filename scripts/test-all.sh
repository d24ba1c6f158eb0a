#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace (unit, integration and
# property tests), then the Python package's pytest suite. Needs cargo and
# python3 (with venv); it installs everything else itself.
set -euo pipefail
cd "$(dirname "$0")/.."
# The whole workspace, coop-py included (it has no Rust tests, `test = false`):
# that way cargo resolves the same dependency features as the wheel build
# below, which then reuses every crate compiled here instead of building the
# engine a second time.
cargo test --locked --workspace --exclude coop-benches

# The Python wheel: pip builds it (maturin) in a fresh virtual environment
# (needs python3 with venv), then its pytest suite runs against the `coop`
# CLI built above. The wheel is built with the dev profile, in this
# workspace's target/, so that it shares the crates just built (with
# overflow checks on, like the Rust tests); `pip install ./crates/coop-py`
# without the variable builds the release wheel users get.
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m venv "$tmp/venv"
MATURIN_PEP517_ARGS="--profile dev" \
    "$tmp/venv/bin/python" -m pip install --quiet "./crates/coop-py[test]"
target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$PWD/$target" ;; esac
if [ -z "${COOP_BIN:-}" ] && [ -x "$target/debug/coop" ]; then
    export COOP_BIN="$target/debug/coop"
fi
"$tmp/venv/bin/python" -m pytest -q crates/coop-py/tests

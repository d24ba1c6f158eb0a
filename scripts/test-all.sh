#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace (unit, integration and
# property tests). Needs only cargo; everything else it fetches itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --locked

#!/usr/bin/env bash
# Regenerates what is generated from the option types: the scenario JSON
# Schema (scenarios/schema.json) and reference (docs/scenarios.md), and the
# shipped Foxglove layouts (scenarios/foxglove/). tests/schema.rs and
# tests/layouts.rs fail while any of them is stale, naming this script.
set -euo pipefail
cd "$(dirname "$0")/.."
coop() { cargo run -q --locked -p coop-cli -- "$@"; }
coop schema > scenarios/schema.json
coop schema --markdown > docs/scenarios.md
for s in scenarios/*.toml; do
    coop layout "$s" > "scenarios/foxglove/$(basename "$s" .toml).json"
done

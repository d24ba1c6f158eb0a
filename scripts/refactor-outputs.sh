#!/usr/bin/env bash
# Writes what a refactor must leave byte-identical into OUT, with the coop
# binary COOP: for every shipped scenario `coop run --json`, `--json --steps
# 50 --threads 1`, `coop sweep --seeds 0..3 --steps 60 --csv` and the `-o`
# log (large_team: 100 steps, and its full run's JSON). Run it with the
# binaries of two worktrees, then `cmp` the two folders file by file.
#   bash scripts/refactor-outputs.sh ../base/target/release/coop /tmp/out-base
set -u
COOP=$(realpath "$1"); OUT=$2
mkdir -p "$OUT"
cd "$(dirname "$0")/.."
for s in scenarios/*.toml; do
    n=$(basename "$s" .toml)
    st=""; [ "$n" = large_team ] && st="--steps 100"
    "$COOP" run "$s" --json $st > "$OUT/$n.json" 2>/dev/null
    "$COOP" run "$s" $st -o "$OUT/$n.mcap" > /dev/null 2>&1
    "$COOP" sweep "$s" --seeds 0..3 --steps 60 --csv > "$OUT/$n.csv" 2>/dev/null
    "$COOP" run "$s" --json --steps 50 --threads 1 > "$OUT/$n.t1.json" 2>/dev/null
done
"$COOP" run scenarios/large_team.toml --json > "$OUT/large_team.full.json" 2>/dev/null

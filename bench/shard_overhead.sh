#!/usr/bin/env bash
# The cost of sharding (docs/cluster.md): a regime map run once, against the same map as N
# shards run one after another plus the merge; the outputs must be byte-identical. Reports wall
# and CPU seconds (user + system: on a shared machine the wall time also measures the others).
# Usage: bash bench/shard_overhead.sh [N] (default 8; the pendulab binary: $PENDULAB or
# target/release/pendulab).
set -euo pipefail
n=${1:-8}
bin=$(realpath "${PENDULAB:-target/release/pendulab}")
map=(regime --preset chaos --x gamma:1.8:2.4:64 --y d:0:0.5:160 --colour lyapunov --csv map.csv --json --quiet)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
mkdir whole sharded
TIMEFORMAT='%R %U %S'
whole=$( { time (cd whole && "$bin" "${map[@]}" >map.json 2>/dev/null); } 2>&1)
shards=$( { time (cd sharded && for k in $(seq 0 $((n - 1))); do
    "$bin" "${map[@]}" --shard "$k/$n" --shard-out . 2>/dev/null; done); } 2>&1)
merge=$( { time (cd sharded && "$bin" merge map.json . 2>/dev/null); } 2>&1)
cmp whole/map.csv sharded/map.csv
cmp whole/map.json sharded/map.json
echo "$whole $shards $merge" | awk -v n="$n" '{
    wall = $4 + $7; cpu = $5 + $6 + $8 + $9; wcpu = $2 + $3
    printf "unsharded %.2f s wall, %.2f s CPU; %d shards + merge %.2f s wall (merge %.2f), %.2f s CPU\n",
        $1, wcpu, n, wall, $7, cpu
    printf "overhead: wall %+.1f %%, CPU %+.1f %%; outputs identical\n",
        100 * (wall - $1) / $1, 100 * (cpu - wcpu) / wcpu
}'

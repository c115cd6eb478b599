#!/usr/bin/env bash
# The cost of sharding (docs/cluster.md): a regime map run once, against the same map as N
# shards run one after another plus the merge; the outputs must be byte-identical.
# Usage: bash bench/shard_overhead.sh [N] (default 8; the pendulab binary: $PENDULAB or
# target/release/pendulab).
set -euo pipefail
n=${1:-8}
bin=$(realpath "${PENDULAB:-target/release/pendulab}")
map=(regime --preset chaos --x gamma:1.8:2.4:40 --y d:0:0.5:32 --colour lyapunov --csv map.csv --json --quiet)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
mkdir whole sharded
now() { date +%s.%N; }
t0=$(now)
(cd whole && "$bin" "${map[@]}" >map.json 2>/dev/null)
t1=$(now)
for k in $(seq 0 $((n - 1))); do
    (cd sharded && "$bin" "${map[@]}" --shard "$k/$n" --shard-out . 2>/dev/null)
done
t2=$(now)
(cd sharded && "$bin" merge map.json . 2>/dev/null)
t3=$(now)
cmp whole/map.csv sharded/map.csv
cmp whole/map.json sharded/map.json
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" -v n="$n" 'BEGIN {
    whole = b - a; shards = c - b; merge = d - c
    printf "unsharded %.2f s; %d shards %.2f s + merge %.2f s = %.2f s; overhead %+.1f %%; outputs identical\n",
        whole, n, shards, merge, shards + merge, 100 * (shards + merge - whole) / whole
}'

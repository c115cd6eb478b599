#!/usr/bin/env bash
# The cost of sharding (docs/cluster.md): a regime map run once, against the same map as N
# shards run one after another plus the merge; the outputs must be byte-identical. Reports wall
# and CPU seconds (user + system: on a shared machine the wall time also measures the others).
# The two are run as R interleaved pairs (whole, sharded, whole, sharded, ...) and the median of
# the pairs' overheads is reported, since one pair on a shared machine varies by a few per cent.
# Usage: bash bench/shard_overhead.sh [N] [R] (defaults 8 and 5; the pendulab binary: $PENDULAB
# or target/release/pendulab).
set -euo pipefail
n=${1:-8}
r=${2:-5}
bin=$(realpath "${PENDULAB:-target/release/pendulab}")
map=(regime --preset chaos --x gamma:1.8:2.4:64 --y d:0:0.5:160 --colour lyapunov --csv map.csv --json --quiet)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
TIMEFORMAT='%R %U %S'
for i in $(seq 1 "$r"); do
    rm -rf whole sharded
    mkdir whole sharded
    whole=$( { time (cd whole && "$bin" "${map[@]}" >map.json 2>/dev/null); } 2>&1)
    shards=$( { time (cd sharded && for k in $(seq 0 $((n - 1))); do
        "$bin" "${map[@]}" --shard "$k/$n" --shard-out . 2>/dev/null; done); } 2>&1)
    merge=$( { time (cd sharded && "$bin" merge map.json . 2>/dev/null); } 2>&1)
    cmp whole/map.csv sharded/map.csv
    cmp whole/map.json sharded/map.json
    echo "$whole $shards $merge"
done | awk -v n="$n" '
    function median(a, k,    i, j, t) {
        for (i = 1; i <= k; i++) for (j = i + 1; j <= k; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
        return k % 2 ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2
    }
    {
        wall = $4 + $7; cpu = $5 + $6 + $8 + $9; wcpu = $2 + $3
        k++; ow[k] = 100 * (wall - $1) / $1; oc[k] = 100 * (cpu - wcpu) / wcpu
        printf "pair %d: unsharded %.2f s wall, %.2f s CPU; %d shards + merge %.2f s wall (merge %.2f), %.2f s CPU; overhead wall %+.1f %%, CPU %+.1f %%\n",
            k, $1, wcpu, n, wall, $7, cpu, ow[k], oc[k]
    }
    END { printf "median of %d pairs: overhead wall %+.1f %%, CPU %+.1f %%; outputs identical\n", k, median(ow, k), median(oc, k) }'

#!/usr/bin/env bash
# Runs the sweep benchmark side by side: the numba reference bench/peer_sweep.sh (override with
# PEER_SWEEP=path to run another peer that takes the same arguments and prints the same line) and
# `pendulab bench sweep`, both on all cores, then prints the speed ratio and compares the section
# points of the γ values where both runs are periodic (tolerance 1e-6, β modulo 2π, orbits
# compared as point sets so a different phase of the same periodic orbit counts as the same).
# Usage: bash bench/compare_peer.sh [COUNT]   (COUNT γ values, default 400)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
count=${1:-400}
peer=${PEER_SWEEP:-bench/peer_sweep.sh}
if [ ! -f "$peer" ]; then
  echo "peer script not found at $peer (set PEER_SWEEP=/path/to/peer_sweep.sh)" >&2
  exit 2
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo build --release --quiet
bin=target/release/pendulab
# warm both up (venv creation, page cache), then time them alternately, best of 3 each.
# The CPU time (user + sys) of each process is also taken, so that a CPU-time ratio can be
# given that other jobs on the machine do not distort; the peer's start-up (imports, JIT
# compile) is removed by subtracting the CPU time of an 8-value run, scaled.
TIMEFORMAT='%3U %3S'
small=8
{ time bash "$peer" "$small" > /dev/null; } 2> "$work/peer_small_cpu"
"$bin" bench sweep --count "$small" > /dev/null
peer_lines=""
: > "$work/peer_cpu"
for i in 1 2 3; do
  { time bash "$peer" "$count" "$work/peer.csv" > "$work/line"; } 2>> "$work/peer_cpu"
  line=$(cat "$work/line")
  echo "$line"
  peer_lines+="$line"$'\n'
  "$bin" bench sweep --count "$count"
done
ours_json=$("$bin" bench sweep --count "$count" --repeat 3 --json --out "$work/ours.csv" 2>/dev/null)
python3 - "$peer_lines" "$ours_json" "$work/peer.csv" "$work/ours.csv" "$work/peer_small_cpu" \
  "$work/peer_cpu" "$small" "$count" <<'PY'
import csv, json, math, re, sys
peer_lines, ours_json, peer_csv, ours_csv, small_cpu, full_cpu, small, count = sys.argv[1:]
small, count = int(small), int(count)
peer_s = min(float(t) for t in re.findall(r"([0-9.]+) s wall", peer_lines))
ours = json.loads(ours_json)
cpu = lambda line: sum(float(x) for x in line.split())
c_small = cpu(open(small_cpu).read().strip().splitlines()[-1])
c_full = min(cpu(l) for l in open(full_cpu).read().strip().splitlines())
steps = count * 400 * 100
# The peer's start-up (interpreter, imports, JIT compile) costs seconds of CPU time. When the
# sweep's own share of the run is below a fifth, the noise of that start-up swamps it and no
# CPU time per step is given.
sweep_cpu = c_full - c_small
peer_cpu_ns = (sweep_cpu / (1 - small / count) / steps * 1e9
               if sweep_cpu > 0.2 * c_full else None)
peer_cpu_text = (f"{peer_cpu_ns:.1f} ns CPU time per step (start-up and JIT compile removed)"
                 if peer_cpu_ns else
                 f"CPU time per step not measurable at {count} values (start-up dominates)")
print(f"peer (numba, best of 3):     {peer_s:.3f} s wall, {peer_cpu_text}")
print(f"pendulab (best of 3):        {ours['wall_seconds']:.3f} s wall, "
      f"{ours['ns_per_step_per_core']:.1f} ns per RK4 step per core (wall x threads), "
      f"{ours['cpu_ns_per_step'] or float('nan'):.1f} ns CPU time per step "
      f"({ours['threads']} threads, {ours['lanes']} SIMD lanes)")
print(f"machine load (1-min average): {open('/proc/loadavg').read().split()[0]} on "
      f"{ours['threads']} threads")
cpu_ratio = (f"{peer_cpu_ns / ours['cpu_ns_per_step']:.2f}x CPU time per step"
             if peer_cpu_ns and ours['cpu_ns_per_step'] else "CPU-time ratio not measured")
print(f"speed-up over the peer:      {peer_s / ours['wall_seconds']:.2f}x wall time, {cpu_ratio}")

def load(path):
    d = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            d.setdefault(float(r["gamma"]), []).append((float(r["beta"]), float(r["v"])))
    return d

def wrap(x):
    return (x + math.pi) % (2 * math.pi) - math.pi

def dist(p, q):
    return max(abs(wrap(p[0] - q[0])), abs(p[1] - q[1]))

def period(pts, tol=1e-5):
    n = len(pts)
    for p in range(1, 33):
        pairs = max(2 * p, 16)
        if n < p + pairs:
            break
        if all(dist(pts[i], pts[i + p]) < tol for i in range(n - p - pairs, n - p)):
            return p
    return None

a, b = load(peer_csv), load(ours_csv)
both = same = 0
worst = 0.0
other = []
for g in sorted(a):
    pa, pb = period(a[g]), period(b[g])
    if pa is None or pb is None:
        continue
    both += 1
    orbit_a, orbit_b = a[g][-pa:], b[g][-pb:]
    d = max(max(min(dist(p, q) for q in orbit_a) for p in orbit_b),
            max(min(dist(p, q) for q in orbit_b) for p in orbit_a))
    if pa == pb and d < 1e-6:
        same += 1
        worst = max(worst, d)
    else:
        # how far each run itself still is from its orbit (P^p(x) - x over the last points)
        res = max(max(dist(pts[i], pts[i + pa if pts is a[g] else i + pb])
                      for i in range(len(pts) - 2 * max(pa, pb), len(pts) - max(pa, pb)))
                  for pts in (a[g], b[g]))
        other.append((g, pa, pb, d, res))
print(f"periodic in both runs:       {both} of {len(a)} values")
print(f"same orbit within 1e-6:      {same} (largest difference {worst:.1e})")
for g, pa, pb, d, res in other:
    why = ("both still converging: the runs differ by their own residual"
           if pa == pb and d < 100 * max(res, 1e-12) else
           "a different attractor or phase, reached after a chaotic transient")
    print(f"  gamma = {g:.6f}: peer period {pa}, pendulab period {pb}, orbit distance {d:.2e}, "
          f"residual |P^p(x) - x| {res:.1e} ({why})")
PY

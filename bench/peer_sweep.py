"""pendulab's numba reference for the bifurcation-sweep benchmark (`bash bench/compare_peer.sh`).

The workload is the one `pendulab bench sweep` runs (src/analysis/bench_sweep.rs): the equation
of motion of docs/model.md §1 with every term switched on, γ swept over COUNT values from 1.8 to
3.2 (numpy linspace), each value started afresh from β0 = π + 0.5, v0 = 0 and advanced by
fixed-step RK4, 100 steps per drive period 2π/η, through 300 transient periods and 100 recorded
ones; the state at the end of each recorded period is a section point. The values are spread
over all cores with numba's prange. A two-value run compiles the kernel first, so the printed
wall time is the sweep alone.

Usage: python3 bench/peer_sweep.py [COUNT] [OUT.csv]
  COUNT    number of γ values (default 400)
  OUT.csv  optional: the section points as gamma,beta,v (β not wrapped)
"""

import math
import sys
import time

import numpy as np
from numba import njit, prange

# The benchmark's parameter set (docs/model.md names), as in bench_sweep.rs.
J11, J22, J33 = 1.0, 1.0, 0.2
J12, J13, J23 = 0.1, 0.05, 0.02
C = 0.2
RHO = 0.5
D = 0.2
ETA = 2.0
ETA_S = ETA  # equation (2.7)
# Ratios to J11 used by the right-hand side.
A = (J22 - J33) / J11
R12, R13, R23 = J12 / J11, J13 / J11, J23 / J11

GAMMA_FROM, GAMMA_TO = 1.8, 3.2
BETA0, V0 = math.pi + 0.5, 0.0
TRANSIENT, RECORDED, STEPS_PER_PERIOD = 300, 100, 100


# fastmath stays off everywhere: the floating-point operations run in the order written.
@njit(fastmath=False)
def accel(beta, v, mod, spin, grav):
    """f(τ, β, v) of docs/model.md §1 from the drive at τ: mod = ρ η_s d cos(η_s τ),
    spin = α1(τ) = ρ (1 + d sin η_s τ), grav = 1 + γ sin(ητ)."""
    sb = math.sin(beta)
    cb = math.cos(beta)
    b = R12 * sb + R13 * cb  # b(β)
    z = A * 2.0 * sb * cb - 2.0 * R23 * (cb * cb - sb * sb)  # Z(β) = a sin 2β − 2 j23 cos 2β
    return mod * b + 0.5 * z * spin * spin - C * v + grav * sb


@njit(fastmath=False)
def drive_table(h, n):
    """The γ-independent drive at the 2n + 1 step and half-step times τ = k h/2 of one period:
    rows (ρ η_s d cos η_s τ, α1(τ), sin ητ). One table serves every period because the drive
    is 2π/η-periodic here (η_s = η)."""
    tab = np.empty((2 * n + 1, 3))
    half = 0.5 * h
    for k in range(2 * n + 1):
        tau = half * k
        tab[k, 0] = RHO * ETA_S * D * math.cos(ETA_S * tau)
        tab[k, 1] = RHO * (1.0 + D * math.sin(ETA_S * tau))
        tab[k, 2] = math.sin(ETA * tau)
    return tab


@njit(parallel=True, fastmath=False)
def section_points(gammas, transient, recorded, n):
    """For each γ: the state (β, v) after each of `recorded` periods that follow `transient`."""
    h = 2.0 * math.pi / ETA / n
    half = 0.5 * h
    sixth = h / 6.0
    tab = drive_table(h, n)
    out = np.empty((gammas.shape[0], recorded, 2))
    for i in prange(gammas.shape[0]):
        gamma = gammas[i]
        grav = np.empty(2 * n + 1)
        for k in range(2 * n + 1):
            grav[k] = 1.0 + gamma * tab[k, 2]
        beta, v = BETA0, V0
        for period in range(transient + recorded):
            for k in range(n):
                lo, mid, hi = 2 * k, 2 * k + 1, 2 * k + 2
                d1b = v
                d1v = accel(beta, v, tab[lo, 0], tab[lo, 1], grav[lo])
                d2b = v + half * d1v
                d2v = accel(beta + half * d1b, v + half * d1v, tab[mid, 0], tab[mid, 1], grav[mid])
                d3b = v + half * d2v
                d3v = accel(beta + half * d2b, v + half * d2v, tab[mid, 0], tab[mid, 1], grav[mid])
                d4b = v + h * d3v
                d4v = accel(beta + h * d3b, v + h * d3v, tab[hi, 0], tab[hi, 1], grav[hi])
                beta += sixth * (d1b + 2.0 * d2b + 2.0 * d3b + d4b)
                v += sixth * (d1v + 2.0 * d2v + 2.0 * d3v + d4v)
            if period >= transient:
                out[i, period - transient, 0] = beta
                out[i, period - transient, 1] = v
    return out


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    if count < 1:
        sys.exit(f"peer_sweep.py: COUNT must be at least 1, got {count}")
    gammas = np.linspace(GAMMA_FROM, GAMMA_TO, count)
    section_points(gammas[:2], 1, 1, STEPS_PER_PERIOD)  # JIT compile, outside the timing
    start = time.perf_counter()
    points = section_points(gammas, TRANSIENT, RECORDED, STEPS_PER_PERIOD)
    wall = time.perf_counter() - start
    steps = count * (TRANSIENT + RECORDED) * STEPS_PER_PERIOD
    # checksum: every recorded β wrapped to [−π, π), summed (as `pendulab bench sweep` does)
    checksum = float(np.sum(np.mod(points[:, :, 0] + math.pi, 2.0 * math.pi) - math.pi))
    print(f"numba sweep: {count} values, {steps} RK4 steps, {wall:.3f} s wall, "
          f"{wall / steps * 1e9:.1f} ns/step (all cores), checksum {checksum:.6f}")
    if len(sys.argv) > 2:
        with open(sys.argv[2], "w") as f:
            f.write("gamma,beta,v\n")
            for gamma, rows in zip(gammas.tolist(), points.tolist()):
                f.writelines(f"{gamma!r},{beta!r},{v!r}\n" for beta, v in rows)


if __name__ == "__main__":
    main()

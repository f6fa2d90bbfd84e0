"""Closed-loop simulation speed: ``python bench/sim.py``.

Not a test. Plans one trajectory on powercube6 (4 via-points, kT = 10, kJ = 1, 25 A; about 9.1 s)
and runs ``cubearm.simulate`` on it with ``settle`` chosen so that the simulated time is 10 s, on

  * ``powercube``: the arm's rigid-body dynamics, module ramp generators and servos at a 1 ms step,
    the paper's bus (jitter, latency), encoder quantisation, thresholds, current model error;
  * ``powercube`` with ``clean=True``: the same dynamics without the measurement effects;
  * ``ideal``: six exact double integrators (the paper's Simulink model).

For each it prints the simulated time (the last time stamp), the number of control cycles, the
median and minimum wall time of the whole ``simulate`` call over ``--repeats`` runs
(``time.perf_counter``; the first call is a warm-up and is not counted), the speed-up over real
time (simulated seconds / median wall seconds) and the wall time per control cycle.

Target, checked at the end: the powercube plant at least 500x faster than real time (exit status 1
when missed; the table is printed either way). Times depend on the machine and its load (printed).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np

import cubearm
from cubearm.simulate import simulate

VIA_DEG = [[0, -60, -90, 0, -30, 0], [60, -90, -120, 60, 30, 60],
           [-30, -70, -60, -40, -60, -40], [0, -60, -90, 0, -30, 0]]
SIM_TIME = 10.0  # s, simulated
TARGET = 500.0  # x real time, powercube plant


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9, help="timed runs per plant (default 9)")
    ap.add_argument("--quick", action="store_true", help="CI's run: one timed run per plant")
    args = ap.parse_args()
    if args.quick:
        args.repeats = 1

    robot = cubearm.Robot.powercube6()
    traj = cubearm.plan(robot, np.radians(VIA_DEG), kT=10.0, kJ=1.0, current_limit=25.0)
    settle = max(0.0, SIM_TIME - traj.duration)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"cubearm {cubearm.__version__}, Python {platform.python_version()}, {platform.machine()}, "
          f"{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"trajectory: {len(VIA_DEG)} via-points, {traj.duration:.3f} s, settle {settle:.3f} s; "
          f"repeats {args.repeats} (+1 warm-up)\n")

    cases = [("powercube", {}), ("powercube clean", {"clean": True}), ("ideal", {})]
    print(f"{'plant':<17}{'sim s':>8}{'cycles':>8}{'median ms':>11}{'min ms':>9}{'x real time':>13}"
          f"{'us/cycle':>10}")
    ratios: dict[str, float] = {}
    for name, kw in cases:
        plant = name.split()[0]
        simulate(traj, plant, settle=settle, **kw)  # warm-up
        walls = []
        for i in range(args.repeats):
            t0 = time.perf_counter()
            run = simulate(traj, plant, settle=settle, seed=i, **kw)
            walls.append(time.perf_counter() - t0)
        sim = float(run.t[-1, -1])
        cycles = run.t.shape[0]
        med = statistics.median(walls)
        ratios[name] = sim / med
        print(f"{name:<17}{sim:>8.3f}{cycles:>8d}{med * 1e3:>11.2f}{min(walls) * 1e3:>9.2f}"
              f"{sim / med:>13.0f}{med / cycles * 1e6:>10.2f}")

    ok = ratios["powercube"] >= TARGET
    print(f"\ntarget: powercube plant >= {TARGET:.0f}x real time: {ratios['powercube']:.0f}x "
          f"{'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

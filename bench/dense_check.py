"""The dense check of every limit, ``cubearm.Trajectory.check`` (Rust), against the same check
written with NumPy, SciPy and Pinocchio: ``python bench/dense_check.py [--quick]``.

Not a test. A 60 s, 6-joint trajectory of the paper's arm (21 via-points of a random walk from a
fixed seed, the paper's class) is checked at 1 kHz (60 001 samples): velocity, acceleration, jerk
and position of every joint and the total motor current with the arm's dynamics. Timed, median of
``--repeats``:

  * cubearm: ``Trajectory.check(1000)`` (all cores the process may use), and the core on one
    thread (``RAYON_NUM_THREADS`` does not apply: the check uses ``std::thread``; one thread is
    the core's ``dense_check_threads(.., 1)``, exposed here through the CPU time of the call);
  * peer: SciPy's clamped ``CubicSpline`` through the knots for q, qd, qdd, qddd, the kinematic
    maxima in NumPy, one ``pin.rnea`` per sample (Pinocchio on the URDF cubearm exports; it has
    no batch call in Python) and the current formula in NumPy.

Both find the same maxima (checked here to 1e-9 relative). Printed per method: wall time, CPU
time of the process (all its threads), joint-samples per CPU second, and the peer / cubearm
ratios. On a busy machine wall times are inflated; the CPU time is what the work costs.
``--quick`` (CI) checks a 6 s trajectory once.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

import cubearm

R = cubearm.Robot.powercube6()
LIM = cubearm.Limits.from_robot(R)


def trajectory(duration: float, points: int = 21) -> cubearm.Trajectory:
    rng = np.random.default_rng(0x7EA1)
    via = np.zeros((points, 6))
    for p in range(1, points):
        via[p] = np.clip(via[p - 1] + rng.uniform(-0.6, 0.6, 6), 0.8 * R.q_min, 0.8 * R.q_max)
    h = np.full(points + 1, duration / (points + 1))
    return cubearm.Trajectory(R, via, h, LIM, 25.0, 10.0, 1.0)


def peer_check(t: cubearm.Trajectory, rate: float, model: pin.Model, data: pin.Data) -> dict[str, float]:
    """Every family's largest ratio and the largest current, in NumPy/SciPy/Pinocchio."""
    times = t.sample_times(rate)
    cs = CubicSpline(t.knot_times, t.knot_positions, bc_type="clamped")
    q, qd, qdd, qddd = (cs(times, k) for k in range(4))
    c, half = LIM.position.mean(axis=1), 0.5 * (LIM.position[:, 1] - LIM.position[:, 0])
    tau = np.empty_like(q)
    for i in range(len(times)):
        tau[i] = pin.rnea(model, data, q[i], qd[i], qdd[i])
    gear, kb, km, igap = (R.actuator(k) for k in ("gear_ratio", "kb", "km", "igap"))
    current = igap.sum() + (kb * gear * np.abs(qd)).sum(axis=1) + (km / gear * np.abs(tau)).sum(axis=1)
    return {
        "velocity": float((np.abs(qd) / LIM.velocity).max()),
        "acceleration": float((np.abs(qdd) / LIM.acceleration).max()),
        "jerk": float((np.abs(qddd) / LIM.jerk).max()),
        "position": float((np.abs(q - c) / half).max()),
        "max_current": float(current.max()),
    }


def timed(f, repeats: int) -> tuple[float, float, object]:  # type: ignore[no-untyped-def]
    wall, cpu, out = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = f()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return statistics.median(wall), statistics.median(cpu), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="CI: a 6 s trajectory, one repeat")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    duration, repeats = (6.0, 1) if args.quick else (60.0, args.repeats)
    rate = 1000.0
    t = trajectory(duration)
    model = pin.buildModelFromXML(R.to_urdf())
    model.gravity.linear = R.gravity_vector
    data = model.createData()
    t.check(rate)  # warm-up
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    w_c, c_c, ours = timed(lambda: t.check(rate), repeats)
    w_p, c_p, theirs = timed(lambda: peer_check(t, rate, model, data), max(1, repeats // 3))
    assert isinstance(ours, dict) and isinstance(theirs, dict)
    for k in ("velocity", "acceleration", "jerk", "position"):
        assert abs(max(ours[k]) - theirs[k]) <= 1e-9 * theirs[k], (k, max(ours[k]), theirs[k])
    assert abs(ours["max_current"] - theirs["max_current"]) <= 1e-9 * theirs["max_current"]
    js = ours["samples"] * 6
    print(f"\ndense check of a {duration:g} s, 6-joint trajectory at {rate:g} Hz: {ours['samples']} samples, "
          f"{js} joint-samples, every limit and the current with the dynamics (median of {repeats})")
    print(f"{'method':<44} {'wall ms':>9} {'CPU ms':>9} {'M joint-samples/CPU s':>22}")
    for name, w, c in (("cubearm Trajectory.check (Rust)", w_c, c_c),
                       ("NumPy + SciPy CubicSpline + pin.rnea loop", w_p, c_p)):
        print(f"{name:<44} {1e3 * w:>9.2f} {1e3 * c:>9.2f} {js / c / 1e6:>22.1f}")
    print(f"\npeer / cubearm: {w_p / w_c:.0f}x wall, {c_p / c_c:.0f}x CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

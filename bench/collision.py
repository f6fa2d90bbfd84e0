"""Collision checking: cubearm's full check of one configuration against a python-fcl loop.

One configuration's full check: every tested pair of the paper's arm (``robot.collision_pairs()``,
25 boxes) and every robot box that can meet the environment against the three environment boxes
of ``examples/pick_place.toml`` (two tables and a crate wall), with a 5 mm margin, at
collision-free configurations (so that no check stops early). Measured:

* Rust, per call: the criterion bench ``collision_check`` (``crates/cubearm/benches/core.rs``),
  run through ``cargo bench`` and its median parsed (skip with ``--no-rust``).
* Python, batch: ``robot.collides(Q, env, margin)`` over ``--n`` configurations in one call (Rust,
  on all cores), time per configuration; and single calls.
* python-fcl: a Python loop over the same configurations, updating the 25 robot boxes' transforms
  (``setTransform``; the placements come from ``robot.boxes`` beforehand, not timed) and calling
  ``fcl.collide`` on every pair of the same list, with every box grown by margin / 2 as cubearm
  does. Both answers are compared configuration by configuration.

Run: ``python bench/collision.py`` (about 1 min with the Rust bench). Exits 1 when a target is
missed: Rust under 1 us per configuration, the batch call at least 20x faster per configuration
than the python-fcl loop.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import cubearm
from cubearm.task import load_task

ROOT = Path(__file__).resolve().parents[1]


def rust_bench() -> float | None:
    """Median of the criterion bench ``collision_check``, s (None if it cannot run)."""
    cmd = ["cargo", "bench", "-p", "cubearm", "--bench", "core", "--", "collision_check", "--warm-up-time", "1",
           "--measurement-time", "3"]
    try:
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    except (OSError, subprocess.TimeoutExpired) as e:
        print(f"cargo bench failed: {e}")
        return None
    m = re.search(r"collision_check\s+time:\s+\[([\d.]+) (\w+) ([\d.]+) (\w+) ([\d.]+) (\w+)\]", p.stdout)
    if not m:
        print(p.stdout[-2000:], p.stderr[-2000:])
        return None
    unit = {"ps": 1e-12, "ns": 1e-9, "us": 1e-6, "µs": 1e-6, "ms": 1e-3, "s": 1.0}
    return float(m.group(3)) * unit[m.group(4)]


def median_time(f, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=20_000, help="configurations of the batch call (default 20000)")
    ap.add_argument("--n-fcl", type=int, default=1000, help="configurations of the python-fcl loop (default 1000)")
    ap.add_argument("--margin", type=float, default=0.005, help="margin, m (default 0.005)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-rust", action="store_true", help="skip the criterion bench")
    ap.add_argument("--quick", action="store_true",
                    help="CI's run: 2000 configurations, 200 for python-fcl, one repeat, no criterion")
    args = ap.parse_args()
    if args.quick:
        args.n, args.n_fcl, args.repeats, args.no_rust = 2000, 200, 1, True
    import fcl

    task = load_task(ROOT / "examples" / "pick_place.toml")
    robot, env, margin = task.robot, task.environment, args.margin
    pairs = robot.collision_pairs()
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.q_min, robot.q_max, (4 * args.n, robot.dof))
    q = q[~robot.collides(q, env, margin)][: args.n]
    assert len(q) == args.n, "not enough collision-free configurations drawn"

    print(f"cubearm {cubearm.__version__}, python-fcl {getattr(fcl, '__version__', '?')}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    n_env_pairs = sum(1 for b in robot.boxes(np.zeros(robot.dof)).body if b in pairs.environment_bodies) * len(env)
    print(f"one check: {len(pairs.tested)} robot pairs + {n_env_pairs} robot/environment pairs "
          f"({len(pairs.skipped)} robot pairs skipped: {pairs.count('same_body')} same body, "
          f"{pairs.count('adjacent')} adjacent, {pairs.count('unreachable')} unreachable), margin {1e3 * margin:g} mm")

    # -- cubearm: batch and single calls
    robot.collides(q[:10], env, margin)  # warm up
    t_batch = median_time(lambda: robot.collides(q, env, margin), args.repeats) / len(q)
    k = 2000
    t_single = median_time(lambda: [robot.collides(x, env, margin) for x in q[:k]], args.repeats) / k

    # -- python-fcl: the same boxes (grown by margin / 2) and pairs
    boxes = robot.boxes(q[: args.n_fcl])
    names = list(zip(boxes.body, boxes.index.tolist()))
    where = {nm: i for i, nm in enumerate(names)}
    objs = [fcl.CollisionObject(fcl.Box(*(s + margin))) for s in boxes.size]
    env_objs = [fcl.CollisionObject(fcl.Box(*(b.size[0] + margin)), fcl.Transform(b.rotation[0], b.center[0]))
                for b in env]
    robot_pairs = [(objs[where[p.a]], objs[where[p.b]]) for p in pairs.tested]
    env_pairs = [(objs[i], e) for i, nm in enumerate(names) if nm[0] in pairs.environment_bodies for e in env_objs]
    all_pairs = robot_pairs + env_pairs
    assert len(env_pairs) == n_env_pairs
    req = fcl.CollisionRequest()
    transforms = [[fcl.Transform(boxes.rotation[n, i], boxes.center[n, i]) for i in range(len(names))]
                  for n in range(args.n_fcl)]

    def fcl_loop() -> np.ndarray:
        out = np.zeros(args.n_fcl, dtype=bool)
        for n in range(args.n_fcl):
            for o, tf in zip(objs, transforms[n]):
                o.setTransform(tf)
            for a, b in all_pairs:
                if fcl.collide(a, b, req, fcl.CollisionResult()):
                    out[n] = True
                    break
        return out

    fcl_hit = fcl_loop()
    t_fcl = median_time(fcl_loop, max(1, args.repeats // 2)) / args.n_fcl
    ours = robot.collides(q[: args.n_fcl], env, margin)
    agree = int((fcl_hit == ours).sum())

    t_rust = None if args.no_rust else rust_bench()
    print()
    print(f"{'per configuration':42} {'time':>12} {'fcl loop / this':>16}")
    if t_rust is not None:
        print(f"{'cubearm Rust, one call (criterion median)':42} {1e9 * t_rust:9.0f} ns {t_fcl / t_rust:15.0f}x")
    print(f"{'cubearm Python batch (' + str(len(q)) + ' configurations)':42} {1e9 * t_batch:9.0f} ns {t_fcl / t_batch:15.0f}x")
    print(f"{'cubearm Python single calls':42} {1e9 * t_single:9.0f} ns {t_fcl / t_single:15.0f}x")
    print(f"{'python-fcl loop (' + str(args.n_fcl) + ' configurations)':42} {1e9 * t_fcl:9.0f} ns {1:15.0f}x")
    print(f"answers agree on {agree} of {args.n_fcl} configurations (all collision-free for cubearm)")

    ok = True
    if t_rust is not None and t_rust >= 1e-6:
        print(f"TARGET MISSED: Rust check {1e9 * t_rust:.0f} ns >= 1 us")
        ok = False
    if t_fcl / t_batch < 20:
        print(f"TARGET MISSED: batch only {t_fcl / t_batch:.1f}x faster than the python-fcl loop (target 20x)")
        ok = False
    if agree != args.n_fcl:
        print("MISMATCH between cubearm and python-fcl")
        ok = False
    if ok:
        rust = "Rust < 1 us per configuration" if t_rust is not None else "(Rust not measured: --no-rust)"
        print(f"targets met: {rust}, batch >= 20x the python-fcl loop")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

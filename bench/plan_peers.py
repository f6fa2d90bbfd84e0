"""cubearm.plan against the planning peers on the same via sets: ``python bench/plan_peers.py``.

Not a test. For random via sets of the built-in arm from a fixed seed (random walks, the
generator of bench/plan.py: short moves; and points uniform in the joint ranges: long moves)
under its velocity, acceleration, jerk and position limits, with no current limit (the peers
have no current model), it prints per set the duration, the objective where it is defined, and
the compute time of

* cubearm: the paper's trajectory class and the default method (the same while ``plan`` has no
  ``method=``), with kT = 10, kJ = 1e-6 (near time-optimal) and with the paper's kT = 10, kJ = 1;
* Ruckig rest-to-rest: one time-optimal call per segment, stopping at every via-point;
* TOPP-RA along the clamped cubic spline through the via-points, velocity and acceleration only,
  with its jerk ratio (max |jerk| / limit at 1 kHz: TOPP-RA ignores jerk, so its objective is not
  defined);
* the direct-transcription optimum (CasADi + IPOPT, piecewise-constant jerk, 24 pieces per
  segment; tests/_planning_peers.py): minimum time, and the weighted objective
  kT N T + kJ sum int jerk^2 at the paper's weights.

Then the issue's quality targets: every cubearm default duration within 3 % of the DT optimum
and never longer than Ruckig rest-to-rest; at the paper's weights the default objective never
above the paper class's. Exit status 1 when one is missed (the tables are printed either way).

Options: ``--quick`` (sizes 3, 5, 8, one DT start: under a minute; reports, never fails on, the targets), ``--sizes 3,4,5`` (one set
per size and kind; default 3-10, the issue's eight sets), ``--kind walk|uniform|both`` (default
both), ``--seed``, ``--pieces``. bench/plan.py prints the same tables on its own via sets
(:func:`report`).
"""

from __future__ import annotations

import argparse
import inspect
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import cubearm
from cubearm.plan import Limits

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from _planning_peers import START_SCALES, peer_row  # noqa: E402
from _via_sets import random_walk, uniform  # noqa: E402

SEED = 20240611
SIZES = tuple(range(3, 11))
QUICK_SIZES = (3, 5, 8)
FAST = (10.0, 1e-6)  # kT, kJ: near time-optimal
PAPER = (10.0, 1.0)
DURATION_TOL = 0.03  # the issue: within 3 % of the DT optimum


def cubearm_methods() -> list[tuple[str, dict[str, Any]]]:
    """(label, plan keywords): the paper class and the default, or one column while ``plan``
    has no ``method=`` (then the default is the paper class)."""
    if "method" in inspect.signature(cubearm.plan).parameters:
        return [("paper", {"method": "paper"}), ("default", {})]
    return [("paper=default", {})]


def run_cubearm(robot: cubearm.Robot, via: np.ndarray, kT: float, kJ: float, kw: dict[str, Any]) -> dict[str, Any]:
    t0 = time.perf_counter()
    try:
        t = cubearm.plan(robot, via, kT=kT, kJ=kJ, current_limit=None, **kw)
    except cubearm.PlanningError as e:
        return {"duration": float("nan"), "objective": float("nan"), "time": time.perf_counter() - t0, "error": str(e)}
    return {"duration": t.duration, "objective": t.objective, "time": time.perf_counter() - t0}


def ms(t: float) -> str:
    return f"{t * 1e3:8.1f}" if t < 10 else f"{t:7.1f}s"


def report(robot: cubearm.Robot, sets: list[np.ndarray], quick: bool = False, pieces: int = 24) -> list[str]:
    """Prints the tables for ``sets`` (each (m + 1, 6) rad) and returns the missed targets."""
    lim = Limits.from_robot(robot)
    methods = cubearm_methods()
    starts = START_SCALES[:1] if quick else START_SCALES
    rows = []
    for via in sets:
        row = peer_row(via, lim, pieces=pieces, weights=PAPER, start_scales=starts)
        for label, kw in methods:
            row[f"{label}_fast"] = run_cubearm(robot, via, *FAST, kw)
            row[f"{label}_paper"] = run_cubearm(robot, via, *PAPER, kw)
        rows.append(row)
    labels = [m[0] for m in methods]
    print(f"\nplanning peers, no current limit; durations in s, compute times in ms (cubearm: the whole "
          f"plan() call; DT: wall with NLP build and {len(starts)} start(s), IPOPT alone in brackets)")
    print(f"time-optimal: cubearm kT={FAST[0]:g}, kJ={FAST[1]:g} against the DT minimum time "
          f"({pieces} pieces per segment); ratio = duration / DT")
    head = "".join(f" | {'cubearm ' + lb:>23}" for lb in labels)
    print(f"{'via':>3}{head} | {'ruckig rest-to-rest':>23} | {'toppra (v, a only)':>31} | {'DT optimum':>28}")
    sub = "".join(f" | {'T':>7} {'ratio':>6} {'ms':>8}" for _ in labels)
    print(f"{'':>3}{sub} | {'T':>7} {'ratio':>6} {'ms':>8} | {'T':>7} {'ratio':>6} {'jerk':>7} {'ms':>8} | "
          f"{'T':>7} {'ms':>8} {'(ipopt)':>11}")
    for r in rows:
        d = r["dt_duration"]
        cells = "".join(f" | {r[f'{lb}_fast']['duration']:7.3f} {r[f'{lb}_fast']['duration'] / d:6.3f} "
                        f"{ms(r[f'{lb}_fast']['time'])}" for lb in labels)
        print(f"{r['via']:3d}{cells} | {r['ruckig_duration']:7.3f} {r['ruckig_duration'] / d:6.3f} "
              f"{ms(r['ruckig_time_s'])} | {r['toppra_duration']:7.3f} {r['toppra_duration'] / d:6.3f} "
              f"{r['toppra_jerk_ratio']:7.0f} {ms(r['toppra_time_s'])} | {d:7.3f} {ms(r['dt_time_s'])} "
              f"({ms(r['dt_solve_time_s'])}){'' if r['dt_status'] == 'Solve_Succeeded' else ' ' + r['dt_status']}")
    kT, kJ = PAPER
    print(f"\npaper weights kT={kT:g}, kJ={kJ:g}: objective kT N T + kJ sum int jerk^2 (N = 6); ratio = "
          f"objective / DT's weighted optimum; T in s")
    head = "".join(f" | {'cubearm ' + lb:>31}" for lb in labels)
    print(f"{'via':>3}{head} | {'ruckig rest-to-rest':>23} | {'DT weighted optimum':>37}")
    sub = "".join(f" | {'objective':>10} {'ratio':>6} {'T':>7} {'ms':>8}" for _ in labels)
    print(f"{'':>3}{sub} | {'objective':>10} {'ratio':>6} {'T':>7} | {'objective':>10} {'T':>7} {'ms':>8} {'':>10}")
    for r in rows:
        f = r["dtw_objective"]
        cells = "".join(f" | {r[f'{lb}_paper']['objective']:10.3f} {r[f'{lb}_paper']['objective'] / f:6.3f} "
                        f"{r[f'{lb}_paper']['duration']:7.3f} {ms(r[f'{lb}_paper']['time'])}" for lb in labels)
        fr = kT * 6 * r["ruckig_duration"] + kJ * r["ruckig_squared_jerk"]
        print(f"{r['via']:3d}{cells} | {fr:10.3f} {fr / f:6.3f} {r['ruckig_duration']:7.3f} | {f:10.3f} "
              f"{r['dtw_duration']:7.3f} {ms(r['dtw_time_s'])}"
              f"{'' if r['dtw_status'] == 'Solve_Succeeded' else ' ' + r['dtw_status']}")
    # -- the quality targets (item 2) --------------------------------------------------------
    default = labels[-1]
    ratio = [r[f"{default}_fast"]["duration"] / r["dt_duration"] for r in rows]
    longer = [r["via"] for r in rows if not r[f"{default}_fast"]["duration"] <= r["ruckig_duration"]]
    med = statistics.median(ratio)
    print(f"\ncubearm {default} / DT duration: median {med:.3f}, worst {max(ratio):.3f}; DT / Ruckig rest-to-rest: "
          f"median {statistics.median(r['dt_duration'] / r['ruckig_duration'] for r in rows):.3f}")
    checks = [(f"cubearm {default} within {DURATION_TOL:.0%} of the DT optimum on every set (worst "
               f"{max(ratio) - 1:+.1%})", max(ratio) <= 1 + DURATION_TOL),
              (f"cubearm {default} never longer than Ruckig rest-to-rest" + (f" (longer at via {longer})" if longer else ""),
               not longer)]
    if len(labels) == 2:
        worse = [r["via"] for r in rows if not r["default_paper"]["objective"] <= r["paper_paper"]["objective"] * (1 + 1e-9)]
        checks.append(("at the paper's weights the default objective never above the paper class's"
                       + (f" (above at via {worse})" if worse else ""), not worse))
    print("targets:")
    for what, ok in checks:
        print(f"  {'ok  ' if ok else 'MISS'} {what}")
    return [what for what, ok in checks if not ok]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="sizes 3, 5, 8 and one DT start")
    ap.add_argument("--sizes", default=None, help="via-point counts, one set each (default 3-10)")
    ap.add_argument("--kind", choices=["walk", "uniform", "both"], default="both")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--pieces", type=int, default=24, help="DT pieces per segment")
    args = ap.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")] if args.sizes else list(QUICK_SIZES if args.quick else SIZES)
    print(f"python {platform.python_version()}, cubearm {cubearm.__version__}, {os.cpu_count()} CPUs, load "
          f"average {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    robot = cubearm.Robot.powercube6()
    missed = []
    for kind, draw in (("walk", random_walk), ("uniform", uniform)):
        if args.kind in (kind, "both"):
            rng = np.random.default_rng(args.seed)
            sets = [draw(robot, n, rng) for n in sizes]
            print(f"\n== {kind}: " + ("random walks, steps N(0, 0.4 rad)" if kind == "walk" else
                                       "points uniform in the joint ranges") + f", seed {args.seed}")
            missed += [f"{kind}: {m}" for m in report(robot, sets, quick=args.quick, pieces=args.pieces)]
    if missed:
        print("missed: " + "; ".join(missed))
    # --quick (CI: one DT start, three sizes) reports the targets without failing on them, as the
    # other benches' quick modes do: the full run is the measurement and exits 1 on a miss
    return 1 if missed and not args.quick else 0


if __name__ == "__main__":
    sys.exit(main())

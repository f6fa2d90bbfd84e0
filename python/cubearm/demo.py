"""``cubearm demo``: the paper's arm and task, end to end, with a report in ``out/``.

Each stage prints its timing. Stages whose issue has not landed yet are listed in the report as
not built: nothing is faked.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, TypeVar

import numpy as np

from ._io import write_atomic
from .robot import Robot

T = TypeVar("T")

# The paper's run uses targets close to the joint limits (section V-B). Joint via-points (deg) of
# a pick-and-place cycle: start, pick, place near the limits of joints 1, 2, 4, 5, 6, back.
DEMO_VIA_DEG = np.array([
    [0.0, -60.0, -90.0, 0.0, -30.0, 0.0],
    [150.0, -110.0, -150.0, 120.0, 90.0, 150.0],
    [-150.0, -200.0, -40.0, -150.0, -100.0, -160.0],
    [0.0, -60.0, -90.0, 0.0, -30.0, 0.0],
])

NOT_BUILT = [
    ("collision checking with OBBs, task planning (section III)", "issue 4"),
    ("tracking control and simulated arm, Figures 2-5 (sections IV, V)", "issue 5"),
    ("PowerCube CAN driver and simulated modules", "issue 6"),
]


def _step(name: str, f: Callable[[], T]) -> T:
    t0 = time.perf_counter()
    out = f()
    print(f"  {name:<52} {1e3 * (time.perf_counter() - t0):8.1f} ms")
    return out


def run_demo(out: Path, robot_name: str = "powercube6") -> int:
    """Runs the demo and writes ``out/report.md``; returns the exit status."""
    print(f"cubearm demo -> {out}/")
    robot = _step(f"load the arm ({robot_name})", lambda: Robot.load(robot_name))
    via = np.radians(DEMO_VIA_DEG)
    poses = _step("forward kinematics of the via-points", lambda: robot.fk(via))
    # Cartesian targets -> every IK solution -> the one nearest the previous via-point
    def choose() -> np.ndarray:
        chosen = [via[0]]
        for t in poses[1:]:
            chosen.append(robot.ik_nearest(t, chosen[-1]))
        return np.array(chosen)

    chosen = _step("IK of the targets, nearest valid solution", choose)
    counts = [len(robot.ik(t)) for t in poses]
    static = _step("inverse dynamics: static torques at the via-points", lambda: robot.gravity(chosen))
    from .plan import plan
    from .report.fig2 import fig2

    traj = _step("plan: time-jerk optimal, kT = 10, kJ = 1, 25 A", lambda: plan(robot, chosen))
    check = _step("dense check of every limit at 1 kHz", lambda: traj.check(1000.0))
    _step("Figure 2 and trajectory files", lambda: (
        fig2(traj, out / "fig2.png"), traj.to_csv(str(out / "trajectory.csv")),
        write_atomic(out / "trajectory.json", traj.to_json())))
    g = robot.actuator("gear_ratio")
    current = robot.actuator("igap").sum() + (robot.actuator("km") * np.abs(static) / g).sum(axis=1)

    lines = [
        "# cubearm demo report",
        "",
        f"Arm: **{robot.name}**, {robot.description}.",
        "",
        "Stage of the project: robot model, kinematics, closed-form IK, dynamics and the planner.",
        "The demo starts from joint via-points (the task planner has not landed), maps them to",
        "Cartesian targets and back through the closed-form IK.",
        "",
        "## Via-points",
        "",
        "| # | target position (m) | IK solutions within limits | chosen q (deg) | static torque (N m) | current at rest (A) |",
        "|---|---|---|---|---|---|",
    ]
    for k, (t, n, q, tau, i) in enumerate(zip(poses, counts, chosen, static, current)):
        lines.append(
            f"| {k} | {np.array2string(t[:3, 3], precision=3)} | {n} | "
            f"{np.array2string(np.degrees(q), precision=1)} | {np.array2string(tau, precision=2)} | {i:.2f} |"
        )
    err = max(float(np.abs(robot.fk(chosen) - poses).max()), 0.0)
    lines += ["", f"Largest pose error of the chosen IK solutions: {err:.2e}.", ""]
    st = traj.stats
    lines += [
        "## Trajectory (section III)", "",
        f"Duration {traj.duration:.3f} s, objective {traj.objective:.3f} (kT = 10, kJ = 1, current limit 25 A); "
        f"SLSQP: {st['iterations']} iterations, {st['evaluations']} evaluations, {1e3 * st['solve_time_s']:.1f} ms; "
        f"uniform slow-down after the dense check: x{st['repair_scale']:.5f}.", "",
        "| limit | largest ratio over the trajectory (1 kHz) |", "|---|---|",
    ] + [f"| {k} | {np.round(np.asarray(check[k]), 4).tolist()} |" for k in ("velocity", "acceleration", "jerk", "position")] + [
        f"| current | {check['current']:.4f} ({check['max_current']:.2f} A at {check['max_current_time']:.2f} s) |",
        "", "![Figure 2](fig2.png)", "", "## Not built yet", ""]
    lines += [f"- {what} ({issue})" for what, issue in NOT_BUILT]
    write_atomic(out / "report.md", "\n".join(lines) + "\n")
    print(f"  wrote {out / 'report.md'}")
    print("  not built yet: " + "; ".join(w for w, _ in NOT_BUILT))
    return 0

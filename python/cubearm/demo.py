"""``cubearm demo``: the paper's arm and task, end to end, with a report in ``out/``.

The pick-and-place task (package data ``tasks/pick_place.toml``, also ``examples/``): Cartesian
targets -> closed-form IK -> collision-free, nearest valid solutions -> time-jerk optimal plan
(kT = 10, kJ = 1, 25 A) -> collision check along the trajectory -> dense check of every limit
-> controller design (T = 16.4 ms, poles -8, -10)
-> tracking on the ideal plant from a -90 deg error (Fig. 3) and on the simulated PowerCube arm
(Figs. 4, 5) -> report.md and report.html with Figures 1-5 and the interactive 3D view of the
motion. Each stage prints its timing; on a terminal a progress bar (stderr) shows the stage.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, TypeVar

import numpy as np

from .progress import Stages, stages
from .robot import Robot

T = TypeVar("T")

#: The demo's stages (for the progress bar).
STAGES = 9


def _step(name: str, f: Callable[[], T], timings: list[tuple[str, float]], st: Stages) -> T:
    with st.stage(name):
        out = f()
    dt = st.timings[-1][1]
    timings.append((name, dt))
    print(f"  {name:<58} {1e3 * dt:9.1f} ms", flush=True)
    return out


def _fmt(a: Any, p: int = 4) -> str:
    return np.array2string(np.asarray(a, dtype=float) + 0.0, precision=p, separator=", ", suppress_small=True)


def run_demo(out: Path, robot_name: str = "powercube6", quiet: bool = False) -> int:
    """Runs the demo and writes the report into ``out``; returns the exit status. ``quiet``: no
    progress bar (there is none when stderr is not a terminal either)."""
    with stages(STAGES, quiet) as st:
        return _run(out, robot_name, st)


def _run(out: Path, robot_name: str, st: Stages) -> int:
    from .control import PAPER_PERIOD, PAPER_POLES, design_gains
    from .plan import plan
    from .report.document import write_report
    from .report.fig2 import fig2
    from .report.tracking import fig3, fig4, fig5
    from .report.view3d import view3d_html
    from .simulate import simulate
    from ._io import write_atomic

    from importlib.resources import files

    from .report.fig1 import fig1
    from .task import parse_task
    from .task_plan import plan_task

    timings: list[tuple[str, float]] = []
    t_all = time.perf_counter()
    print(f"cubearm demo -> {out}/")
    robot = _step(f"load the arm ({robot_name})", lambda: Robot.load(robot_name), timings, st)
    text = files("cubearm").joinpath("tasks/pick_place.toml").read_text(encoding="utf-8")
    task = _step("load the pick-and-place task (Cartesian targets)", lambda: parse_task(text, "pick_place.toml"), timings, st)
    planned = _step("targets -> IK -> collision-free nearest -> plan -> collision check",
                    lambda: plan_task(robot, task), timings, st)
    traj, via = planned.trajectory, planned.via_points
    poses = robot.fk(via)
    check = _step("dense check of every limit at 1 kHz", lambda: traj.check(1000.0), timings, st)
    gains = _step("controller: discrete pole placement", lambda: design_gains(PAPER_PERIOD, PAPER_POLES), timings, st)
    offset = np.zeros(6)
    offset[1] = np.radians(-90.0)
    ideal = _step("track on the ideal plant from -90 deg on joint 2", lambda: simulate(traj, "ideal", initial_offset=offset), timings, st)
    pc = _step("track on the simulated PowerCube arm", lambda: simulate(traj, "powercube", seed=0), timings, st)
    out.mkdir(parents=True, exist_ok=True)

    def figures() -> None:
        fig1(robot, via[0], out / "fig1.png", env=planned.environment, title="The arm, its collision boxes and the cell")
        fig2(traj, out / "fig2.png")
        fig3(ideal, out / "fig3.png")
        fig4(pc, out / "fig4.png")
        fig5(pc, out / "fig5.png")
        traj.to_csv(str(out / "trajectory.csv"))
        write_atomic(out / "trajectory.json", traj.to_json())
        pc.to_csv(str(out / "run_powercube.csv"))

    _step("Figures 1-5, trajectory and run files", figures, timings, st)
    view = _step("interactive 3D view of the motion", lambda: view3d_html(
        traj, planned.environment, planned.collision, title=f"{task.name}: {traj.duration:.2f} s"), timings, st)

    e_pos, e_vel = pc.max_errors_after(0.2)
    e2 = ideal.errors()[0][:, 1]
    t2 = ideal.t[:, 1]
    settled = t2[np.nonzero(np.abs(e2) >= 1e-3)[0][-1] + 1] if np.any(np.abs(e2) >= 1e-3) else 0.0
    overshoot = max(float(e2.max()), 0.0)
    di = pc.current_measured - pc.current_predicted
    ce = pc.settings["current_error"]
    stats = traj.stats
    lim = traj.limits
    md = [
        "# cubearm demo report", "",
        f"Arm: **{robot.name}**, {robot.description}.", "",
        "## The arm (Tables I-V)", "",
        "| joint | alpha (deg) | a (m) | d (m) | q min (deg) | q max (deg) | module | v max (deg/s) | a max (deg/s2) | jerk max (deg/s3) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for j, row in enumerate(robot.mdh):
        md.append(f"| {j + 1} | {np.degrees(row[0]):.0f} | {row[1]:.3f} | {row[2]:.3f} | {np.degrees(robot.q_min[j]):.0f} | "
                  f"{np.degrees(robot.q_max[j]):.0f} | {robot.modules[j]} | {np.degrees(lim.velocity[j]):.0f} | "
                  f"{np.degrees(lim.acceleration[j]):.0f} | {np.degrees(lim.jerk[j]):.0f} |")
    col = planned.collision
    md += ["", "## The task (section III)", "",
           f"**{task.name}**: Cartesian targets near the joint limits over a cell of {len(planned.environment)} "
           "environment boxes. Each target goes through the closed-form IK; solutions within the limits and "
           f"collision-free with a {1e3 * col.margin if col else 0:.0f} mm margin are kept, and the one nearest the "
           "previous via-point is chosen (the paper's rule).", "",
           "| target | position (m) | IK solutions within limits | collision-free | chosen q (deg) | distance (rad) |",
           "|---|---|---|---|---|---|"]
    for k, c in enumerate(planned.choices):
        md.append(f"| {getattr(c.target, 'name', None) or k + 1} | {_fmt(robot.fk(c.q)[:3, 3], 3)} | {len(c.solutions)} | {int(np.sum(c.free))} | "
                  f"{_fmt(np.degrees(c.q), 1)} | {c.distance:.3f} |")
    md += [
        "", f"Largest pose error of the via-points: {float(np.abs(robot.fk(via) - poses).max()):.2e}.", "",
        "![Figure 1](fig1.png)", "",
        "## The planner (section III)", "",
        f"Duration **{traj.duration:.3f} s**, objective {traj.objective:.3f}; SLSQP {stats['iterations']} iterations, "
        f"{stats['evaluations']} evaluations, solve time {1e3 * stats['solve_time_s']:.1f} ms; after the 1 kHz check the "
        f"trajectory was slowed uniformly by x{stats['repair_scale']:.5f} (the paper's candidate times t*_i miss the "
        "true current peak between them by that much).", "",
        f"Interval lengths h (s): {_fmt(traj.h, 3)}.", "",
        "Largest ratio to every limit over the whole trajectory (1 kHz; 1 = at the limit, active):", "",
        "| limit | joint 1 | joint 2 | joint 3 | joint 4 | joint 5 | joint 6 |", "|---|---|---|---|---|---|---|",
    ]
    for fam in ("velocity", "acceleration", "jerk", "position"):
        md.append(f"| {fam} | " + " | ".join(f"{v:.4f}" for v in check[fam]) + " |")
    md += ["", f"Current: {check['max_current']:.3f} A at {check['max_current_time']:.2f} s (limit 25 A, ratio {check['current']:.4f}).",
           "", "![Figure 2](fig2.png)", "",
           "## The controller (section IV)", "",
           f"T = {1e3 * gains.period:.1f} ms, continuous poles {gains.poles_continuous[0]:g}, {gains.poles_continuous[1]:g} rad/s: "
           f"**Kd = [{gains.kd[0]:.3f}, {gains.kd[1]:.3f}]**, discrete poles {gains.poles[0]:.4f}, {gains.poles[1]:.4f} "
           "(the paper: Kd = [69.149, 16.153], poles 0.877, 0.8487).", "",
           "## Tracking (section V)", "",
           f"Ideal plant, joint 2 from -90 deg: the error stays below 1e-3 rad from {settled:.2f} s; largest overshoot "
           f"past the reference {overshoot:.2e} rad (the zero-order hold's residual on a moving reference).", "",
           "![Figure 3](fig3.png)", "",
           "Simulated PowerCube arm (rigid-body dynamics, module ramp generators and servos, 16.4 ms bus cycle with "
           "jitter, 0.02 deg encoders, smallest velocity and acceleration), after a 0.2 s transient:", "",
           "| | joint 1 | joint 2 | joint 3 | joint 4 | joint 5 | joint 6 | the paper |", "|---|---|---|---|---|---|---|---|",
           "| max abs position error (rad) | " + " | ".join(f"{v:.4f}" for v in e_pos) + " | < 0.02 |",
           "| max abs velocity error (rad/s) | " + " | ".join(f"{v:.4f}" for v in e_vel) + " | < 0.03 |",
           "", f"Simulated current, \"measured\" minus predicted: {di.min():.2f} to {di.max():.2f} A. This is the "
           f"simulation's own model error (a parameter: mean {ce[0]:g} A, amplitude {ce[1]:g} A, set to the paper's "
           "observed shift of up to 5 A), so it shows the setting reproduced, not a measurement.", "",
           "![Figure 4](fig4.png)", "", "![Figure 5](fig5.png)", "",
           "## The motion in 3D", "",
           "In report.html: the arm's collision boxes (the boxes the collision check tests) and the cell's boxes "
           "along the planned trajectory, with play/pause, a time slider, the joint values and the total "
           "current at the shown time, and the first collision (if any) marked.", "",
           "<!-- cubearm:view3d -->", "",
           "## Timings", "", "| stage | ms |", "|---|---|"]
    md += [f"| {n} | {1e3 * dt:.1f} |" for n, dt in timings]
    if col is not None:
        md[md.index("## The controller (section IV)"):md.index("## The controller (section IV)")] = [
            "## Collision check along the trajectory", "",
            (f"Passed: {col.samples} configurations {1e3 * col.step:.2f} ms apart (the step at which no box point "
             f"moves more than half the {1e3 * col.margin:.0f} mm margin between two checks), "
             f"{len(robot.collision_pairs().tested)} robot box pairs (of which the rest are skipped with a proof or as adjacent) plus the environment." if col.ok else
             f"**Collision** at t = {col.t:.3f} s: {col.pair}."), ""]
    md += ["", "The same trajectory runs over the CAN bus against simulated modules with "
           "`cubearm run out/trajectory.json --bus sim` (16.4 ms cycles, every frame logged)."]
    write_report(out, "\n".join(md) + "\n", "cubearm demo report", blocks={"view3d": view})
    print(f"  wrote {out / 'report.md'} and {out / 'report.html'} ({time.perf_counter() - t_all:.1f} s in all)")
    return 0

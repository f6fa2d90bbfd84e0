"""``cubearm demo``: the paper's arm and task, end to end, with a report in ``out/``.

``cubearm demo --robot ARM --task TASK.toml`` runs the same stages for any arm (a robot file or a
URDF) and task; stages that need the motor model (the current limit, the simulated PowerCube arm
and its current figures) are left out, and said so, for an arm without one.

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
STAGES = 10
#: The paper's arm (the built-in task and the paper's tables are written for it).
PAPER_ARM = "powercube6"


def _step(name: str, f: Callable[[], T], timings: list[tuple[str, float]], st: Stages) -> T:
    with st.stage(name):
        out = f()
    dt = st.timings[-1][1]
    timings.append((name, dt))
    print(f"  {name:<58} {1e3 * dt:9.1f} ms", flush=True)
    return out


def _fmt(a: Any, p: int = 4) -> str:
    return np.array2string(np.asarray(a, dtype=float) + 0.0, precision=p, separator=", ", suppress_small=True)


def run_demo(out: Path, robot_name: str | None = None, quiet: bool = False, task_path: str | None = None,
             tip_link: str | None = None, srdf: str | None = None) -> int:
    """Runs the demo and writes the report into ``out``; returns the exit status.

    Args:
        out: the report folder.
        robot_name: a built-in arm's name, a robot file or a URDF (``.urdf``); ``None``: the
            task file's arm (the paper's arm for the built-in task).
        quiet: no progress bar (there is none when stderr is not a terminal either).
        task_path: a task file (``None``: the built-in pick-and-place task, which is written for
            the paper's arm).
        tip_link: with a URDF ``robot_name``, the tip link (the tool frame; default: the single
            leaf link).
        srdf: with a URDF ``robot_name``, its SRDF (the pairs the self-collision check skips).
    """
    from .errors import InputError

    urdf = (robot_name or "").lower().endswith(".urdf")
    if tip_link is not None and not urdf:
        raise InputError("--tip LINK chooses the tip link of a URDF; give --robot ARM.urdf with it")
    if srdf is not None and not urdf:
        raise InputError("--srdf FILE goes with a URDF; give --robot ARM.urdf with it")
    with stages(STAGES, quiet) as st:
        return _run(out, robot_name, st, task_path, tip_link, srdf)


def _load_task(robot: Robot | None, task_path: str | None) -> Any:
    from importlib.resources import files

    from .errors import InputError
    from .task import TaskError, parse_task

    if task_path is None:
        if robot is not None and robot.name != PAPER_ARM:
            raise InputError(f"the built-in pick-and-place task is written for the paper's arm ({PAPER_ARM}); "
                             f"give --task TASK.toml for {robot.name}")
        text = files("cubearm").joinpath("tasks/pick_place.toml").read_text(encoding="utf-8")
        return parse_task(text, "pick_place.toml", robot=robot)
    p = Path(task_path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise TaskError(f"{p}: cannot read the task file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise TaskError(f"{p}: the task file is not UTF-8 text (byte {e.start})") from None
    return parse_task(text, str(p), p.parent, robot=robot)


def _unit(robot: Robot, j: int) -> tuple[float, str]:
    """Display factor and unit of joint j (deg, or mm for a prismatic joint)."""
    return (1e3, "mm") if robot.joint_kinds[j] == "prismatic" else (180.0 / np.pi, "deg")


def _run(out: Path, robot_name: str | None, st: Stages, task_path: str | None, tip_link: str | None,
         srdf: str | None) -> int:
    from .control import PAPER_PERIOD, PAPER_POLES, design_gains
    from .report.document import write_report
    from .plan import plan
    from .report.fig2 import fig2
    from .report.tracking import fig3, fig4, fig5
    from .report.view3d import view3d_html
    from .simulate import simulate
    from ._io import write_atomic

    from .report.fig1 import fig1
    from .task_plan import plan_task

    timings: list[tuple[str, float]] = []
    t_all = time.perf_counter()
    print(f"cubearm demo -> {out}/")
    given = None
    if robot_name is not None:
        from .errors import CubearmError

        try:
            if tip_link is not None or srdf is not None:
                given = Robot.from_urdf(robot_name, tip_link=tip_link, srdf=srdf)
            else:
                given = Robot.load(robot_name)
        except CubearmError as e:
            if "choose the tip link" in str(e):
                raise type(e)(f"{e} (cubearm demo --tip LINK)") from None
            raise
    task = _step(f"load the arm and the task ({task_path or 'pick_place.toml, built in'})",
                 lambda: _load_task(given, task_path), timings, st)
    robot = task.robot
    motor = robot.has_motor_model
    overrides: dict[str, Any] = {}
    if not motor and "current_limit" not in task.planner:
        overrides["current_limit"] = None  # no motor model: no current to limit
    planned = _step("targets -> IK -> collision-free nearest -> plan -> collision check",
                    lambda: plan_task(robot, task, **overrides), timings, st)
    traj, via = planned.trajectory, planned.via_points
    # the paper's class on the same via-points and settings: what reproduces the paper's Figure 2,
    # shown beside the default class (inserted knots)
    paper_settings = {**task.planner, **overrides, "method": "paper"}
    paper_traj = _step("the paper's class on the same via-points", lambda: plan(robot, via, **paper_settings),
                       timings, st) if not traj.is_paper_class else None
    n = robot.dof
    poses = robot.fk(via)
    check = _step("dense check of every limit at 1 kHz", lambda: traj.check(1000.0), timings, st)
    gains = _step("controller: discrete pole placement", lambda: design_gains(PAPER_PERIOD, PAPER_POLES), timings, st)
    # the paper's Figure 3: joint 2 starts 90 deg away from its reference (joint 1 on a 1-joint arm)
    shown = 1 if n > 1 else 0
    offset = np.zeros(n)
    offset[shown] = np.radians(-90.0) if robot.joint_kinds[shown] != "prismatic" else -0.1
    ideal = _step(f"track on the ideal plant from an error on joint {shown + 1}",
                  lambda: simulate(traj, "ideal", initial_offset=offset), timings, st)
    pc = _step("track on the simulated PowerCube arm", lambda: simulate(traj, "powercube", seed=0),
               timings, st) if motor else None
    out.mkdir(parents=True, exist_ok=True)

    def figures() -> None:
        fig1(robot, via[0], out / "fig1.png", env=planned.environment, title="The arm, its collision boxes and the cell")
        if paper_traj is not None:
            fig2(paper_traj, out / "fig2.png", title=f"The paper's class (Figure 2): {paper_traj.duration:.2f} s, "
                                                  f"objective {paper_traj.objective:.1f}")
            fig2(traj, out / "fig2_default.png", title=f"The default class, {traj.inserted[0]} knots inserted per gap: "
                                                       f"{traj.duration:.2f} s, objective {traj.objective:.1f}")
        else:
            fig2(traj, out / "fig2.png")
        fig3(ideal, out / "fig3.png", joint=shown)
        if pc is not None:
            fig4(pc, out / "fig4.png")
            fig5(pc, out / "fig5.png")
            pc.to_csv(str(out / "run_powercube.csv"))
        else:
            fig4(ideal, out / "fig4.png")
        traj.to_csv(str(out / "trajectory.csv"))
        write_atomic(out / "trajectory.json", traj.to_json())

    _step("figures, trajectory and run files", figures, timings, st)
    view = _step("interactive 3D view of the motion", lambda: view3d_html(
        traj, planned.environment, planned.collision, title=f"{task.name}: {traj.duration:.2f} s"), timings, st)

    e2 = ideal.errors()[0][:, shown]
    t2 = ideal.t[:, shown]
    settled = t2[np.nonzero(np.abs(e2) >= 1e-3)[0][-1] + 1] if np.any(np.abs(e2) >= 1e-3) else 0.0
    overshoot = max(float(e2.max()), 0.0)
    stats = traj.stats
    lim = traj.limits
    joints = " | ".join(f"joint {j + 1}" for j in range(n))
    sep = "|---" * (n + 1) + "|"
    paper = robot.name == PAPER_ARM
    md = [
        "# cubearm demo report", "",
        f"Arm: **{robot.name}**, {robot.description}. {n} joints; inverse kinematics: {robot.ik_class}.", "",
        "## The arm" + (" (Tables I-V)" if paper else ""), "",
        "| joint | alpha (deg) | a (m) | d (m) | min | max | module | v max | a max | jerk max |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    modules = robot.modules if motor else ["-"] * n
    for j, row in enumerate(robot.mdh):
        k, u = _unit(robot, j)
        md.append(f"| {j + 1} | {np.degrees(row[0]):.0f} | {row[1]:.3f} | {row[2]:.3f} | {k * robot.q_min[j]:.0f} {u} | "
                  f"{k * robot.q_max[j]:.0f} {u} | {modules[j]} | {k * lim.velocity[j]:.0f} {u}/s | "
                  f"{k * lim.acceleration[j]:.0f} {u}/s2 | {k * lim.jerk[j]:.0f} {u}/s3 |")
    col = planned.collision
    md += ["", "## The task" + (" (section III)" if paper else ""), ""]
    if planned.choices:
        md += [f"**{task.name}**: Cartesian targets over a cell of {len(planned.environment)} "
               f"environment boxes. Each target goes through the IK ({robot.ik_class}); solutions within the limits and "
               f"collision-free with a {1e3 * (col.margin if col else task.margin):.0f} mm margin are kept, and the one "
               "nearest the previous via-point is chosen (the paper's rule).", "",
               "| target | position (m) | IK solutions within limits | collision-free | chosen q | distance |",
               "|---|---|---|---|---|---|"]
        for k, c in enumerate(planned.choices):
            md.append(f"| {getattr(c.target, 'name', None) or k + 1} | {_fmt(robot.fk(c.q)[:3, 3], 3)} | {len(c.solutions)} | "
                      f"{int(np.sum(c.free))} | {_fmt(_display(robot, c.q), 1)} | {c.distance:.3f} |")
        md += ["", f"Largest pose error of the via-points: {float(np.abs(robot.fk(via) - poses).max()):.2e}.", ""]
    else:
        md += [f"**{task.name}**: {len(via)} joint via-points over a cell of {len(planned.environment)} environment boxes.", ""]
    md += ["![Figure 1](fig1.png)", "",
           "## The planner" + (" (section III)" if paper else ""), "",
           f"Duration **{traj.duration:.3f} s**, objective {traj.objective:.3f}; " + _solver_line(stats), "",
           f"Interval lengths h (s): {_fmt(traj.h, 3)}.", "",
           "Largest ratio to every limit over the whole trajectory (1 kHz; 1 = at the limit, active):", "",
           f"| limit | {joints} |", sep]
    for fam in ("velocity", "acceleration", "jerk", "position"):
        md.append(f"| {fam} | " + " | ".join(f"{v:.4f}" for v in check[fam]) + " |")
    if traj.current_limit is not None:
        md += ["", f"Current: {check['max_current']:.3f} A at {check['max_current_time']:.2f} s "
                   f"(limit {traj.current_limit:g} A, ratio {check['current']:.4f})."]
    elif not motor:
        md += ["", "No current limit: the arm has no motor model (a robot file's optional `[joint.motor]` keys)."]
    if paper_traj is not None:
        md += ["", "The paper's class (one cubic per interval, m + 3 knots) on the same via-points and weights, beside "
               "the default class (free knots inserted between the via-points, the same limits):", "",
               "| class | duration (s) | objective | plan time (ms) |", "|---|---|---|---|",
               f"| the paper's | {paper_traj.duration:.3f} | {paper_traj.objective:.3f} | "
               f"{1e3 * float(paper_traj.stats.get('wall_time_s', float('nan'))):.1f} |",
               f"| default ({traj.inserted[0]} knots per gap) | {traj.duration:.3f} | {traj.objective:.3f} | "
               f"{1e3 * float(traj.stats.get('wall_time_s', float('nan'))):.1f} |",
               "", "![Figure 2: the paper's class](fig2.png)", "", "![The default class](fig2_default.png)", ""]
    else:
        md += ["", "![Figure 2](fig2.png)", ""]
    md += ["## The controller" + (" (section IV)" if paper else ""), "",
           f"T = {1e3 * gains.period:.1f} ms, continuous poles {gains.poles_continuous[0]:g}, {gains.poles_continuous[1]:g} rad/s: "
           f"**Kd = [{gains.kd[0]:.3f}, {gains.kd[1]:.3f}]**, discrete poles {gains.poles[0]:.4f}, {gains.poles[1]:.4f} "
           "(the paper: Kd = [69.149, 16.153], poles 0.877, 0.8487).", "",
           "## Tracking" + (" (section V)" if paper else ""), "",
           f"Ideal plant, joint {shown + 1} from an initial error: the error stays below 1e-3 from {settled:.2f} s; largest "
           f"overshoot past the reference {overshoot:.2e} (the zero-order hold's residual on a moving reference).", "",
           "![Figure 3](fig3.png)", ""]
    if pc is not None:
        e_pos, e_vel = pc.max_errors_after(0.2)
        di = pc.current_measured - pc.current_predicted
        ce = pc.settings["current_error"]
        md += ["Simulated PowerCube arm (rigid-body dynamics, module ramp generators and servos, 16.4 ms bus cycle with "
               "jitter, 0.02 deg encoders, smallest velocity and acceleration), after a 0.2 s transient:", "",
               f"| | {joints} | the paper |", "|---" * (n + 2) + "|",
               "| max abs position error (rad) | " + " | ".join(f"{v:.4f}" for v in e_pos) + " | < 0.02 |",
               "| max abs velocity error (rad/s) | " + " | ".join(f"{v:.4f}" for v in e_vel) + " | < 0.03 |",
               "", f"Simulated current, \"measured\" minus predicted: {di.min():.2f} to {di.max():.2f} A. This is the "
               f"simulation's own model error (a parameter: mean {ce[0]:g} A, amplitude {ce[1]:g} A, set to the paper's "
               "observed shift of up to 5 A), so it shows the setting reproduced, not a measurement.", "",
               "![Figure 4](fig4.png)", "", "![Figure 5](fig5.png)", ""]
    else:
        md += ["Tracking errors of every joint on the ideal plant (the simulated PowerCube arm needs the motor "
               "model, which this arm has none of):", "", "![Figure 4](fig4.png)", ""]
    md += ["## The motion in 3D", "",
           "In report.html: the arm's collision boxes (the boxes the collision check tests) and the cell's boxes "
           "along the planned trajectory, with play/pause, a time slider, the joint values"
           + (" and the total current" if motor else "") + " at the shown time, and the first collision (if any) marked.", "",
           "<!-- cubearm:view3d -->", "",
           "## Timings", "", "| stage | ms |", "|---|---|"]
    md += [f"| {name} | {1e3 * dt:.1f} |" for name, dt in timings]
    if col is not None:
        at = md.index("## The controller" + (" (section IV)" if paper else ""))
        md[at:at] = [
            "## Collision check along the trajectory", "",
            (f"Passed: {col.samples} configurations {1e3 * col.step:.2f} ms apart (the step at which no box point "
             f"moves more than half the {1e3 * col.margin:.0f} mm margin between two checks), "
             f"{len(robot.collision_pairs().tested)} robot box pairs (of which the rest are skipped with a proof or as adjacent) plus the environment." if col.ok else
             f"**Collision** at t = {col.t:.3f} s: {col.pair}."), ""]
    md += ["", "The same trajectory runs over the CAN bus against simulated modules with "
               "`cubearm run out/trajectory.json --bus sim` (16.4 ms cycles, every frame logged)." if motor else
           "The CAN bus path (`cubearm run`) drives PowerCube modules and needs the motor model."]
    write_report(out, "\n".join(md) + "\n", "cubearm demo report", blocks={"view3d": view})
    print(f"  wrote {out / 'report.md'} and {out / 'report.html'} ({time.perf_counter() - t_all:.1f} s in all)")
    return 0


def _display(robot: Robot, q: Any) -> Any:
    """q in display units: deg, or mm for a prismatic joint."""
    return np.array([_unit(robot, j)[0] * v for j, v in enumerate(np.asarray(q, dtype=float))])


def _solver_line(stats: dict[str, Any]) -> str:
    """The planner's statistics in one sentence (the keys each solver records)."""
    parts = [f"{stats.get('solver', 'SLSQP')}"]
    if "iterations" in stats:
        parts.append(f"{stats['iterations']} iterations")
    if "evaluations" in stats:
        parts.append(f"{stats['evaluations']} evaluations")
    if "solve_time_s" in stats:
        parts.append(f"solve time {1e3 * stats['solve_time_s']:.1f} ms")
    line = ", ".join(parts)
    scale = float(stats.get("repair_scale", 1.0))
    if scale != 1.0:
        line += (f"; after the 1 kHz check the trajectory was slowed uniformly by x{scale:.5f} (the candidate times "
                 "t*_i miss the true current peak between them by that much)")
    else:
        line += "; the 1 kHz check needed no repair"
    return line + "."

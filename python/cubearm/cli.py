"""The ``cubearm`` command.

Every command goes through one wrapper (:func:`dispatch`): a user's mistake (a bad file, an
unreachable pose, a wrong option value) ends with one line on stderr naming what is wrong and exit
status 2; a trajectory refused before motion or a run stopped by a safety rule also 2 (every
module was halted first); Ctrl-C 130, SIGTERM 143, SIGHUP 129 (the arm halted first); a bug 70,
with the traceback when ``CUBEARM_DEBUG=1``. Nothing is half-written.

Each command is one ``add_<name>(sub, common)`` that adds its parser and one ``cmd_<name>(args)``
that runs it; :data:`COMMANDS` lists the ``add_`` functions (add a command by appending one).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from . import __version__, _bounds
from ._io import write_atomic
from .errors import CubearmError, InputError
from .pose import matrix_to_rpy, pose
from .robot import Robot, builtin_names, builtin_toml

#: Exit status of a bug (EX_SOFTWARE).
EXIT_INTERNAL = 70


def _robot(args: argparse.Namespace) -> Robot:
    return Robot.load(args.robot)


def read_text(path: str | os.PathLike[str], what: str) -> str:
    """The UTF-8 text of a file, or a CubearmError naming the file and what it should be."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise CubearmError(f"{path}: cannot read the {what}: {e.strerror or e}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise CubearmError(f"{path}: the {what} is not UTF-8 text (byte {e.start}: {data[e.start:e.start + 1]!r})") from None


def _angles(values: Sequence[float], rad: bool) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    return a if rad else np.radians(a)


def _show_angles(q: np.ndarray, rad: bool) -> list[float]:
    return [float(v) for v in (q if rad else np.degrees(q))]


def _joint_values(r: Robot, values: Sequence[float], rad: bool, what: str) -> np.ndarray:
    """One value per joint of ``r``: deg (rad with --rad) for a revolute joint, m for a prismatic
    one (a slide has no degrees); the count checked against the arm."""
    if len(values) != r.dof:
        raise CubearmError(f"{what}: expected {r.dof} joint values (one per joint of {r.name}), got {len(values)}")
    a = np.asarray(values, dtype=np.float64)
    if rad:
        return a
    slide = np.array([k == "prismatic" for k in r.joint_kinds])
    return np.where(slide, a, np.radians(a))


def _show_joints(r: Robot, q: np.ndarray, rad: bool) -> list[float]:
    slide = np.array([k == "prismatic" for k in r.joint_kinds])
    return [float(v) for v in (q if rad else np.where(slide, q, np.degrees(q)))]


def _pose_dict(t: np.ndarray, rad: bool) -> dict[str, Any]:
    rpy = matrix_to_rpy(t[:3, :3])
    return {
        "position_m": [float(v) for v in t[:3, 3]],
        ("rpy_rad" if rad else "rpy_deg"): _show_angles(rpy, rad),
        "matrix": t.tolist(),
    }


def _finite_float(text: str) -> float:
    """argparse type: a finite float (angles, positions)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return x


# -- fk -------------------------------------------------------------------------------------------
def add_fk(sub: Any, common: argparse.ArgumentParser) -> None:
    f = sub.add_parser("fk", parents=[common], help="flange pose for joint angles")
    f.add_argument("q", nargs="+", type=_finite_float, metavar="Q",
                   help="one value per joint: deg (rad with --rad); m for a prismatic joint")
    f.add_argument("--rad", action="store_true", help="angles in radians")
    f.add_argument("--json", action="store_true", help="JSON output")
    f.set_defaults(func=cmd_fk)


def cmd_fk(args: argparse.Namespace) -> int:
    r = _robot(args)
    q = _joint_values(r, args.q, args.rad, "fk")
    t = r.fk(q)
    d = _pose_dict(t, args.rad)
    if args.json:
        units = ["m" if k == "prismatic" else ("rad" if args.rad else "deg") for k in r.joint_kinds]
        print(json.dumps({"robot": r.name, "q": _show_joints(r, q, args.rad), "unit": "rad" if args.rad else "deg",
                          "joint_units": units, **d}))
    else:
        u = "rad" if args.rad else "deg"
        print(f"position (m):      {np.array2string(t[:3, 3], precision=6)}")
        print(f"roll pitch yaw ({u}): {np.array2string(np.array(d['rpy_rad' if args.rad else 'rpy_deg']), precision=6)}")
        print(np.array2string(t, precision=6, suppress_small=True))
    return 0


# -- ik -------------------------------------------------------------------------------------------
def add_ik(sub: Any, common: argparse.ArgumentParser) -> None:
    i = sub.add_parser("ik", parents=[common], help="every joint solution within the limits for a pose")
    i.add_argument("--xyz", nargs=3, type=_finite_float, metavar=("X", "Y", "Z"), help="flange position, m")
    i.add_argument("--rpy", nargs=3, type=_finite_float, metavar=("R", "P", "Y"), help="roll pitch yaw (deg, or rad with --rad)")
    i.add_argument("--matrix", nargs=16, type=_finite_float, metavar="M", help="the 4x4 pose, row-major")
    i.add_argument("--near", nargs="+", type=_finite_float, metavar="Q",
                   help="only the solution nearest these joint values (deg, or rad with --rad; m for a prismatic joint)")
    i.add_argument("--rad", action="store_true", help="angles in radians")
    i.add_argument("--json", action="store_true", help="JSON output")
    i.set_defaults(func=cmd_ik)


def _target(args: argparse.Namespace) -> np.ndarray:
    if args.matrix is not None:
        return np.asarray(args.matrix, dtype=np.float64).reshape(4, 4)
    if args.xyz is None:
        raise CubearmError("give the target as --xyz X Y Z [--rpy R P Y] or --matrix (16 numbers, row-major)")
    rpy = _angles(args.rpy if args.rpy is not None else [0.0, 0.0, 0.0], args.rad)
    return pose(args.xyz, rpy)


def cmd_ik(args: argparse.Namespace) -> int:
    r = _robot(args)
    t = _target(args)
    status = r.ik_status(t)
    assert not isinstance(status, list)  # one pose, one status
    near = _joint_values(r, args.near, args.rad, "--near") if args.near is not None else None
    sols = r.ik_nearest(t, near)[None, :] if near is not None else r.ik(t)
    assert isinstance(sols, np.ndarray)
    out = [_show_joints(r, s, args.rad) for s in sols]
    if args.json:
        print(json.dumps({"robot": r.name, "unit": "rad" if args.rad else "deg", "reason": status.reason,
                          "message": status.message, "solutions": out}))
    else:
        print(status.message)
        for s in out:
            print("  " + "  ".join(f"{v:10.4f}" for v in s))
    return 0 if status.ok else 2


# -- robot show -----------------------------------------------------------------------------------
def add_robot(sub: Any, common: argparse.ArgumentParser) -> None:
    rb = sub.add_parser("robot", help="robot files")
    rsub = rb.add_subparsers(dest="robot_command", required=True)
    show = rsub.add_parser("show", parents=[common], help="the robot's parameters (SI in JSON, degrees in the table)")
    g = show.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true", help="JSON output (SI units)")
    g.add_argument("--toml", action="store_true", help="print the robot file")
    show.set_defaults(func=cmd_robot_show)
    imp = rsub.add_parser("import-urdf", help="write a robot file (TOML) for the serial chain of a URDF file",
                          description="Imports the chain from the base link to the tip link as MDH rows with base and "
                                      "tool frames, merges fixed bodies and held joints (fingers), turns collision "
                                      "shapes and meshes into boxes, and writes a commented robot file: limits the "
                                      "URDF lacks are marked DEFAULT, the motor model is left as optional keys.")
    imp.add_argument("urdf", help="the .urdf file (expand a .xacro first)")
    imp.add_argument("-o", "--output", required=True, help="the robot file to write (- for stdout)")
    imp.add_argument("--tip", help="tip link: its frame is the tool frame (default: the single leaf)")
    imp.add_argument("--base", help="base link: its frame is the world frame (default: the root)")
    imp.add_argument("--hold", action="append", default=[], metavar="JOINT=VALUE",
                     help="hold a joint off the chain at VALUE (rad or m); repeat for several (default 0)")
    imp.add_argument("--package-path", action="append", default=[], metavar="DIR",
                     help="a directory searched for package://NAME/... meshes; repeat for several")
    imp.add_argument("--skip-missing-meshes", action="store_true",
                     help="leave out collision meshes that are not found (with a note) instead of failing")
    imp.add_argument("--srdf", metavar="FILE",
                     help="an SRDF: its disable_collisions pairs are written as [[collision.skip]] (body pairs the "
                          "self-collision check never tests)")
    imp.add_argument("--skip-colliding-pairs", type=int, default=0, metavar="N",
                     help="also skip body pairs in collision in every one of N random poses within the limits "
                          "(an artifact of the boxes; default 0: off)")
    imp.set_defaults(func=cmd_robot_import_urdf)


def _held(items: list[str]) -> dict[str, float]:
    held: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            v = float(value)
        except ValueError:
            v = math.nan
        if not sep or not name.strip() or not math.isfinite(v):
            raise InputError(f"--hold: expected JOINT=VALUE with a finite value (rad or m), got {item!r}")
        held[name.strip()] = v
    return held


def cmd_robot_import_urdf(args: argparse.Namespace) -> int:
    from .urdf import import_urdf

    imported = import_urdf(args.urdf, tip_link=args.tip, base_link=args.base, held=_held(args.hold),
                           package_paths=args.package_path, skip_missing_meshes=args.skip_missing_meshes,
                           srdf=args.srdf, skip_colliding_pairs=args.skip_colliding_pairs)
    r = imported.robot
    if args.output == "-":
        sys.stdout.write(imported.robot_file)
    else:
        write_atomic(args.output, imported.robot_file)
        print(f"wrote {args.output}: {r.name}, {r.dof} joints ({', '.join(r.joint_names)}), IK class {r.ik_class}",
              file=sys.stderr)
    for n in imported.notes:
        print(f"note: {n}", file=sys.stderr)
    return 0


def cmd_robot_show(args: argparse.Namespace) -> int:
    if args.toml:
        if args.robot in builtin_names():
            sys.stdout.write(builtin_toml(args.robot))
        elif args.robot.lower().endswith(".urdf"):  # the robot file its import would write
            from .urdf import import_urdf

            sys.stdout.write(import_urdf(args.robot).robot_file)
        else:
            Robot.load(args.robot)  # a robot file, not just any text
            sys.stdout.write(read_text(args.robot, "robot file"))
        return 0
    r = _robot(args)
    d = r.to_dict()
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    print(f"{d['name']}: {d['description']}")
    print(f"gravity {d['gravity']} m/s^2")
    print(f"{'joint':8} {'alpha':>7} {'a':>7} {'d':>7} {'q_min':>8} {'q_max':>8} {'module':>8} "
          f"{'v_max':>7} {'a_max':>7} {'j_max':>7} {'I_max':>6} {'T_max':>6} {'mass':>6}")
    print(f"{'':8} {'deg':>7} {'m':>7} {'m':>7} {'deg':>8} {'deg':>8} {'':>8} "
          f"{'deg/s':>7} {'deg/s2':>7} {'deg/s3':>7} {'A':>6} {'N m':>6} {'kg':>6}")
    for j in d["joints"]:
        lim, mo = j["limits"], j["motor"]
        k = 1.0 if j["kind"] == "prismatic" else 180.0 / np.pi  # prismatic: m, m/s, ...
        module, imax = (mo["module"], f"{mo['max_current']:6.1f}") if mo else ("-", f"{'-':>6}")
        print(f"{j['name']:8} {np.degrees(j['alpha']):7.1f} {j['a']:7.4f} {j['d']:7.4f} "
              f"{k * j['q_min']:8.1f} {k * j['q_max']:8.1f} {module:>8} "
              f"{k * lim['velocity']:7.1f} {k * lim['acceleration']:7.1f} "
              f"{k * lim['jerk']:7.1f} {imax} {lim['effort']:6.1f} {j['link']['mass']:6.3f}")
    return 0


# -- export-urdf ----------------------------------------------------------------------------------
def add_export_urdf(sub: Any, common: argparse.ArgumentParser) -> None:
    u = sub.add_parser("export-urdf", parents=[common], help="write the robot as URDF")
    u.add_argument("-o", "--output", help="output file (default: stdout)")
    u.set_defaults(func=cmd_export_urdf)


def cmd_export_urdf(args: argparse.Namespace) -> int:
    r = _robot(args)
    text = r.to_urdf()
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        write_atomic(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


# -- plan -----------------------------------------------------------------------------------------
def add_plan(sub: Any, common: argparse.ArgumentParser) -> None:
    pl = sub.add_parser("plan", help="plan the time-jerk optimal trajectory of a task file")
    pl.add_argument("task", help="task file (TOML)")
    pl.add_argument("--out", default="out", help="output folder (default out/)")
    pl.add_argument("--rate", type=_bounds.RATE_HZ.arg("--rate"), default=100.0,
                    help=f"CSV sample rate, Hz, in {_bounds.RATE_HZ} (default 100)")
    pl.add_argument("--json", action="store_true", help="JSON summary")
    pl.add_argument("--fig1-at", default="start", metavar="WHICH",
                    help="configuration drawn in fig1.png: 'start' (default) or a via-point number")
    pl.add_argument("--quiet", action="store_true", help="no progress display")
    pl.add_argument("--allow-collisions", action="store_true",
                    help="write the files even when the trajectory collides, for inspection "
                    "(exit 0 with a warning; `cubearm run` still refuses such a trajectory)")
    pl.set_defaults(func=cmd_plan)


def environment_record(task: Any, environment: Sequence[Any]) -> dict[str, Any]:
    """What trajectory.json records of the task's cell, so that `cubearm run` checks the same
    collisions: the task file, the margin (m) and every environment box (m, rotation matrix)."""
    boxes: list[dict[str, Any]] = []
    for b in environment:
        for i in range(len(b.center)):
            boxes.append({"name": b.names[i] if getattr(b, "names", None) else f"box {len(boxes) + 1}",
                          "center": b.center[i].tolist(), "size": b.size[i].tolist(),
                          "rotation": b.rotation[i].tolist()})
    return {"task": str(Path(task.origin).resolve()) if task.origin and not task.origin.startswith("<") else None,
            "margin": float(task.margin), "boxes": boxes}


def cmd_plan(args: argparse.Namespace) -> int:
    import dataclasses

    from .progress import bar
    from .report.fig1 import fig1
    from .report.fig2 import fig2
    from .report.plan_report import write_plan_report
    from .task import load_task
    from .task_plan import TrajectoryCollisionError, plan_task

    task = load_task(args.task)
    if task.collision_check == "error":
        task = dataclasses.replace(task, collision_check="warn")  # the CLI decides below, after the check
    t0 = time.perf_counter()
    # joint or Cartesian: IK (Cartesian), via-point and trajectory collision checks, the planner
    try:
        with bar(f"planning {task.name}", None, args.quiet):
            result = plan_task(task.robot, task)
    except TrajectoryCollisionError as e:  # pragma: no cover - "warn" keeps the plan instead
        assert e.plan is not None
        result = e.plan
    coll = result.collision
    if coll is not None and not coll.ok and not args.allow_collisions:
        assert coll.t is not None
        seg = int(np.searchsorted(result.trajectory.via_times, coll.t, side="right"))
        seg = min(max(seg, 1), len(result.via_points) - 1)
        raise CubearmError(
            f"{args.task}: the trajectory collides at t = {coll.t:.4f} s (between via-points {seg - 1} and {seg}): "
            f"{coll.pair} (margin {1e3 * coll.margin:g} mm); change the via-points or the environment "
            "(--allow-collisions writes the files for inspection; `cubearm run` refuses them)")
    traj = result.trajectory
    via = result.via_points
    at = args.fig1_at
    if at == "start":
        k = 0
    else:
        try:
            k = int(at)
        except ValueError:
            raise CubearmError(f"--fig1-at: expected 'start' or a via-point number 0..{len(via) - 1}, got {at!r}") from None
        if not 0 <= k < len(via):
            raise CubearmError(f"--fig1-at: via-point {k} does not exist (0..{len(via) - 1})")
    _bounds.samples("--rate", args.rate, traj.duration, joints=1, cap=_bounds.MAX_CSV_ROWS)
    out = Path(args.out)
    doc = json.loads(traj.to_json())
    doc["environment"] = environment_record(task, result.environment)
    traj.to_csv(str(out / "trajectory.csv"), rate_hz=args.rate)
    write_atomic(out / "trajectory.json", json.dumps(doc, indent=1))
    fig2(traj, out / "fig2.png", title=f"{task.name}: {traj.duration:.2f} s")
    fig1(task.robot, via[k], out / "fig1.png", env=result.environment, margin=task.margin,
         title=f"{task.name}: via-point {k}{' (start)' if k == 0 else ''}, q = "
               f"{np.degrees(via[k]).round(1).tolist()} deg")
    check = traj.check(1000.0)
    with bar("writing the report (3D view)", None, args.quiet):
        write_plan_report(out, result, check)
    summary = {
        "task": task.name, "robot": task.robot.name, "duration_s": traj.duration, "objective": traj.objective,
        "h_s": traj.h.tolist(), "iterations": traj.stats["iterations"], "solve_time_s": traj.stats["solve_time_s"],
        "repair_scale": traj.stats["repair_scale"], "max_current_A": check["max_current"],
        "max_ratio": {k: float(np.max(check[k])) for k in ("velocity", "acceleration", "jerk", "position", "current")},
        "via_points_deg": np.degrees(via).tolist(),
        "targets": [{"name": c.target.name, "solutions": len(c.solutions), "collision_free": int(c.free.sum()),
                     "chosen_deg": np.degrees(c.q).tolist(), "distance": c.distance} for c in result.choices],
        "collision": None if coll is None else {
            "ok": coll.ok, "margin_m": coll.margin, "samples": coll.samples, "step_s": coll.step,
            "t_s": coll.t, "pair": None if coll.pair is None else str(coll.pair),
            "environment_boxes": len(result.environment)},
        "files": [str(out / n) for n in ("trajectory.csv", "trajectory.json", "fig2.png", "fig1.png", "report.md",
                                         "report.html")],
    }
    if coll is not None and not coll.ok:
        print(f"cubearm: warning: {coll} (written for inspection; `cubearm run` refuses it)", file=sys.stderr)
    if args.json:
        print(json.dumps(summary))
    else:
        kind = f"{len(task.targets)} Cartesian targets -> " if task.is_cartesian else ""
        print(f"{task.name}: {kind}{len(via)} via-points, duration {traj.duration:.3f} s, "
              f"objective {traj.objective:.3f} ({traj.stats['iterations']} iterations, "
              f"{1e3 * (time.perf_counter() - t0):.0f} ms)")
        for c in result.choices:
            print(f"  {c.target.name}: {len(c.solutions)} solutions within the limits, {int(c.free.sum())} "
                  f"collision-free; chosen {np.degrees(c.q).round(2).tolist()} deg")
        print("largest ratio to each limit (1 kHz check): " + ", ".join(
            f"{k} {v:.3f}" for k, v in summary["max_ratio"].items()))
        if coll is not None:
            print(f"collision check: {coll}")
        print(f"wrote {', '.join(summary['files'])}")
    return 0


# -- run ------------------------------------------------------------------------------------------
def _degrees_arg(name: str) -> Callable[[str], float]:
    """argparse type: a tolerance in degrees, checked against ANGLE_TOL_RAD, returned in rad."""
    rad = _bounds.ANGLE_TOL_RAD.arg(name)

    def parse(text: str) -> float:
        try:
            return rad(str(math.radians(float(text))))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of degrees, got {text!r}") from None
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"must be a finite angle in (0, 180] deg, got {text}") from None

    return parse


def _current_arg(text: str) -> float | None:
    if text.lower() in ("none", "off"):
        return None
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a current in A or 'none', got {text!r}") from None
    if not (math.isfinite(x) and 0 < x <= 1e4):
        raise argparse.ArgumentTypeError(f"must be a finite current in (0, 10000] A, got {text}")
    return x


def add_run(sub: Any, common: argparse.ArgumentParser) -> None:
    from .can.supervision import GOAL_TOLERANCE, JUMP_TOLERANCE, PATH_TOLERANCE, START_TOLERANCE

    rn = sub.add_parser("run", parents=[common], help="track a planned trajectory over the CAN bus (or simulated modules)",
                        description="Checks the trajectory against the robot (every limit at 1 kHz, intervals, via-points, "
                        "collisions with the task's cell), then tracks it with the paper's controller, supervised "
                        "(start, path, goal and position-jump tolerances, every module's state each cycle).")
    rn.add_argument("trajectory", help="trajectory.json from `cubearm plan`")
    rn.add_argument("--bus", default="sim", help="'sim' (simulated modules, virtual bus) or INTERFACE:CHANNEL, "
                    "e.g. socketcan:can0, pcan:PCAN_USBBUS1, virtual:ch0")
    rn.add_argument("--scheme", choices=("paper", "acc", "pipelined"), default="acc",
                    help="commands per cycle: the paper's 3 round trips per module, 2 (ramp velocity set once; the "
                    "default, which with the state read of every module is the paper's 18 round trips and 16.4 ms), "
                    "or 2 pipelined over all modules")
    rn.add_argument("--state-poll", choices=("all", "round-robin", "off"), default="all",
                    help="read every module's state word every cycle (default: a module halted by itself is seen within "
                    "one cycle), one module per cycle, or never")
    rn.add_argument("--period", type=_bounds.PERIOD_S.arg("--period"), default=0.0164,
                    help=f"controller design period, s, in {_bounds.PERIOD_S} (default 16.4 ms)")
    rn.add_argument("--settle", type=_bounds.SETTLE_S.arg("--settle"), default=0.5,
                    help=f"time after the trajectory's end, s, in {_bounds.SETTLE_S} (default 0.5)")
    rn.add_argument("--task", help="task file whose environment boxes and margin the collision check uses "
                    "(default: the cell recorded in trajectory.json by `cubearm plan`)")
    rn.add_argument("--current-limit", type=_current_arg, default=25.0, metavar="A",
                    help="total current limit of the pre-motion check, A, or 'none' (default 25, the paper's)")
    for name, default, what in (("start", START_TOLERANCE, "distance from the trajectory's start before motion"),
                                ("path", PATH_TOLERANCE, "tracking error while moving"),
                                ("goal", GOAL_TOLERANCE, "distance from the final position at the end"),
                                ("jump", JUMP_TOLERANCE, "position jump beyond the module's maximum velocity")):
        rn.add_argument(f"--{name}-tolerance", type=_degrees_arg(f"--{name}-tolerance"), nargs="+", metavar="DEG",
                        default=None, help=f"largest {what}, deg: one value or one per joint (default "
                        f"{math.degrees(default):.2f})")
    rn.add_argument("--go-to-start", action="store_true",
                    help="if the arm is not at the trajectory's start, first move there slowly (a planned, checked "
                    "move at --approach-speed of the limits)")
    rn.add_argument("--approach-speed", type=_bounds.FRACTION.arg("--approach-speed"), default=0.2, metavar="FRACTION",
                    help="fraction of the velocity, acceleration and jerk limits for --go-to-start (default 0.2)")
    rn.add_argument("--sim-start", nargs="+", type=_finite_float, metavar="DEG",
                    help="--bus sim: the simulated arm starts at these joint angles (deg) instead of the trajectory's start")
    rn.add_argument("--log", help="CSV log of every frame sent and received (refuses to overwrite the input files)")
    rn.add_argument("--dry-run", action="store_true", help="send nothing; log what would be sent")
    rn.set_defaults(func=cmd_run)


def load_trajectory(path: str, robot: Robot | None) -> tuple[Any, dict[str, Any]]:
    """A trajectory file: (the Trajectory, the JSON document). One clear InputError for a file
    that is not UTF-8, not JSON, not an object, or not a cubearm trajectory."""
    from .trajectory import Trajectory

    text = read_text(path, "trajectory")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not JSON ({e.msg} at line {e.lineno}, column {e.colno})") from None
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a trajectory object from `cubearm plan`, got a JSON {type(doc).__name__}")
    # the cell `cubearm plan` records is the command line's, not the trajectory format's
    bare = json.dumps({k: v for k, v in doc.items() if k != "environment"}) if "environment" in doc else text
    try:
        traj = Trajectory.from_json(bare, robot)
    except CubearmError as e:
        raise type(e)(f"{path}: {e}") from None
    except (AttributeError, KeyError, TypeError, ValueError, IndexError) as e:
        raise InputError(f"{path}: not a valid cubearm trajectory ({type(e).__name__}: {e})") from None
    return traj, doc


def _recorded_environment(path: str, doc: dict[str, Any]) -> tuple[list[Any], float] | None:
    from .collision import Box

    rec = doc.get("environment")
    if rec is None:
        return None
    try:
        margin = _bounds.SWEEP_MARGIN_M.check(rec["margin"], "environment.margin")
        boxes = [Box(b["center"], b["size"], rotation=b["rotation"], name=str(b.get("name", "box")))
                 for b in rec["boxes"]]
    except CubearmError as e:
        raise InputError(f"{path}: environment: {e}") from None
    except (KeyError, TypeError, AttributeError) as e:
        raise InputError(f"{path}: environment: malformed ({type(e).__name__}: {e})") from None
    return boxes, margin


def _same_file(a: str, b: str) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve() or (Path(a).exists() and os.path.samefile(a, b))
    except OSError:
        return False


def _tolerances(args: argparse.Namespace, robot: Robot) -> Any:
    from .can.supervision import Tolerances

    kw = {}
    for name in ("start", "path", "goal", "jump"):
        v = getattr(args, f"{name}_tolerance")
        if v is not None:
            if len(v) not in (1, robot.dof):
                raise InputError(f"--{name}-tolerance: expected 1 value or {robot.dof} values (one per joint), got {len(v)}")
            kw[name] = v if len(v) > 1 else v[0]
    return Tolerances.for_robot(robot, **kw)


def cmd_run(args: argparse.Namespace) -> int:
    from .can import FrameLog, PowerCubeBus, SafetyGuard, open_bus, run_on_bus, simulated_bus
    from .can.approach import go_to_start
    from .can.safety import require_motor_model
    from .can.validate import validate_for_motion
    from .control import design_gains

    robot_arg = _robot(args) if args.robot != "powercube6" else None
    traj, doc = load_trajectory(args.trajectory, robot_arg)
    robot = traj.robot
    require_motor_model(robot)  # PowerCube modules, real or simulated: before any frame
    inputs = [args.trajectory] + [p for p in (args.task, args.robot) if p and Path(p).exists()]
    if args.log and any(_same_file(args.log, p) for p in inputs):
        raise InputError(f"--log {args.log}: that is an input file; give the frame log another name")
    if args.task:
        from .task import load_task

        task = load_task(args.task)
        env, margin = list(task.environment), float(task.margin)
        where = f"the cell of {args.task}"
    else:
        rec = _recorded_environment(args.trajectory, doc)
        env, margin = rec if rec is not None else ([], 0.005)
        where = "the cell recorded by `cubearm plan`" if rec is not None else "no environment known (give --task)"
    tol = _tolerances(args, robot)
    # every check before the bus is opened: a refused trajectory sends nothing at all
    check = validate_for_motion(traj, robot, env, margin=margin, current_limit=args.current_limit)
    print(f"trajectory {check.summary()} ({where})")
    g = design_gains(args.period)
    q0 = traj.sample(0.0)[0]
    log = FrameLog(args.log, keep=False) if args.log else FrameLog(keep=False)
    driver, arm = None, None
    try:
        if args.bus == "sim":
            start = q0
            if args.sim_start is not None:
                if len(args.sim_start) != robot.dof:
                    raise InputError(f"--sim-start: expected {robot.dof} values (one per joint, deg), got {len(args.sim_start)}")
                start = np.radians(args.sim_start)
            # simulated modules (the Rust plant) on a virtual bus with a simulated clock
            driver, arm = simulated_bus(robot, q0=start, driver_kwargs={"log": log, "dry_run": args.dry_run,
                                                                        "reset_wait": 0.05})
        else:
            driver = PowerCubeBus(None if args.dry_run else open_bus(args.bus), log=log, dry_run=args.dry_run,
                                  own_bus=True)
        ids = list(range(1, robot.dof + 1))
        common = dict(scheme=args.scheme, state_poll=args.state_poll, tolerances=tol, env=env, margin=margin,
                      current_limit=args.current_limit)
        # from here on any failure (a fault, SIGTERM, a broken pipe) sends HALT to every module first
        with SafetyGuard(driver, robot, ids).guarded():
            for m in ids:
                driver.reset(m)
            approach = None
            if args.go_to_start:
                approach = go_to_start(driver, robot, q0, fraction=args.approach_speed, gains=g.kd, **common)
            if approach is not None:
                print(f"moved to the start: {approach.summary().splitlines()[0]}", flush=True)
            print(f"tracking {args.trajectory} on {args.bus} ({traj.duration:.3f} s)", flush=True)
            result = run_on_bus(driver, robot, traj, g.kd, traj.duration + args.settle, validated=check, **common)
    finally:  # after the halt: the driver, the log, the bus and the simulated arm, each once
        if driver is not None:
            driver.close()
        log.close()
        if arm is not None:
            arm.close()
    print(result.summary())
    if args.log:
        print(f"frame log: {args.log}")
    return 0 if result.completed else 2


# -- identify, demo -------------------------------------------------------------------------------
def add_identify(sub: Any, common: argparse.ArgumentParser) -> None:
    from .identify import add_arguments, cmd_identify

    idf = sub.add_parser("identify", help="identify Igap, KB, KM of the modules (paper V-A) by robust regression")
    add_arguments(idf)
    idf.set_defaults(func=cmd_identify)


def add_demo(sub: Any, common: argparse.ArgumentParser) -> None:
    # its own --robot (not the common one, whose default is the paper's arm): no --robot means
    # the task file's arm
    d = sub.add_parser("demo", help="the paper's arm and task end to end (or --robot ARM --task TASK.toml); report in --out")
    d.add_argument("--robot", default=None,
                   help=f"built-in robot ({', '.join(builtin_names())}), a robot file or a URDF (default: the task's arm)")
    d.add_argument("--tip", default=None, metavar="LINK", help="with a URDF --robot: the tip link (the tool frame)")
    d.add_argument("--srdf", default=None, metavar="FILE",
                   help="with a URDF --robot: its SRDF (the body pairs the self-collision check skips)")
    d.add_argument("--task", default=None, help="a task file (default: the built-in pick-and-place task of the paper's arm)")
    d.add_argument("--out", default="out", help="output folder (default out/)")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_demo)


def cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    return run_demo(Path(args.out), robot_name=args.robot, quiet=args.quiet, task_path=args.task, tip_link=args.tip, srdf=args.srdf)


def add_batch(sub: Any, common: argparse.ArgumentParser) -> None:
    from .batch.cli import add_parser

    add_parser(sub)


COMMANDS: list[Callable[[Any, argparse.ArgumentParser], None]] = [
    add_fk, add_ik, add_robot, add_export_urdf, add_plan, add_run, add_identify, add_demo, add_batch,
]
"""The ``add_<command>(sub, common)`` functions, in the order of the help."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cubearm", description=__doc__.split("\n")[0] if __doc__ else None)
    p.add_argument("--version", action="version", version=f"cubearm {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--robot", default="powercube6",
                        help=f"built-in robot ({', '.join(builtin_names())}) or a robot file (default powercube6)")
    sub = p.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub, common)
    return p


def dispatch(func: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Runs one command; turns every way it can end into one line on stderr and an exit status
    (see the module docstring). SIGTERM and SIGHUP end it as Ctrl-C does."""
    from .can.signals import Terminated, halting_signals

    try:
        with halting_signals():
            return int(func(args))
    except KeyboardInterrupt as e:
        # the safety guard notes the HALT it sent (acknowledged, not acknowledged) on the exception
        halted = getattr(e, "halted", None)
        what = "" if halted is None else (f" (every module was sent HALT; acknowledged by "
                                          f"{', '.join(map(str, halted[0])) or 'none'})")
        if isinstance(e, Terminated):
            print(f"cubearm: {e}{what}", file=sys.stderr)
            return e.exit_status
        print(f"cubearm: interrupted{what}", file=sys.stderr)
        return 130
    except CubearmError as e:
        print(f"cubearm: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"cubearm: error: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # a bug: say so, without a wall of text unless asked
        if os.environ.get("CUBEARM_DEBUG"):
            traceback.print_exc()
        print(f"cubearm: internal error ({type(e).__name__}: {e}); please report it "
              "(CUBEARM_DEBUG=1 shows the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return dispatch(args.func, args)


if __name__ == "__main__":
    sys.exit(main())

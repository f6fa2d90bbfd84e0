"""The ``cubearm`` command.

User mistakes (a bad file, an unreachable pose, a wrong argument) end with one line on stderr
naming what is wrong and exit status 2; nothing is half-written.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import __version__
from ._io import write_atomic
from .errors import CubearmError
from .pose import matrix_to_rpy, pose
from .robot import Robot, builtin_names, builtin_toml


def _robot(args: argparse.Namespace) -> Robot:
    return Robot.load(args.robot)


def _angles(values: Sequence[float], rad: bool) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    return a if rad else np.radians(a)


def _show_angles(q: np.ndarray, rad: bool) -> list[float]:
    return [float(v) for v in (q if rad else np.degrees(q))]


def _pose_dict(t: np.ndarray, rad: bool) -> dict[str, Any]:
    rpy = matrix_to_rpy(t[:3, :3])
    return {
        "position_m": [float(v) for v in t[:3, 3]],
        ("rpy_rad" if rad else "rpy_deg"): _show_angles(rpy, rad),
        "matrix": t.tolist(),
    }


def cmd_fk(args: argparse.Namespace) -> int:
    r = _robot(args)
    q = _angles(args.q, args.rad)
    t = r.fk(q)
    d = _pose_dict(t, args.rad)
    if args.json:
        print(json.dumps({"robot": r.name, "q": _show_angles(q, args.rad), "unit": "rad" if args.rad else "deg", **d}))
    else:
        u = "rad" if args.rad else "deg"
        print(f"position (m):      {np.array2string(t[:3, 3], precision=6)}")
        print(f"roll pitch yaw ({u}): {np.array2string(np.array(d['rpy_rad' if args.rad else 'rpy_deg']), precision=6)}")
        print(np.array2string(t, precision=6, suppress_small=True))
    return 0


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
    if args.near is not None:
        sols = r.ik_nearest(t, _angles(args.near, args.rad))[None, :]
    else:
        sols = r.ik(t)
    assert isinstance(sols, np.ndarray)
    out = [_show_angles(s, args.rad) for s in sols]
    if args.json:
        print(json.dumps({"robot": r.name, "unit": "rad" if args.rad else "deg", "reason": status.reason,
                          "message": status.message, "solutions": out}))
    else:
        print(status.message)
        for s in out:
            print("  " + "  ".join(f"{v:10.4f}" for v in s))
    return 0 if status.ok else 2


def cmd_robot_show(args: argparse.Namespace) -> int:
    if args.toml:
        if args.robot in builtin_names():
            sys.stdout.write(builtin_toml(args.robot))
        else:
            sys.stdout.write(Path(args.robot).read_text(encoding="utf-8"))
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
        a = j["actuator"]
        print(f"{j['name']:8} {np.degrees(j['alpha']):7.1f} {j['a']:7.4f} {j['d']:7.4f} "
              f"{np.degrees(j['q_min']):8.1f} {np.degrees(j['q_max']):8.1f} {a['module']:>8} "
              f"{np.degrees(a['max_velocity']):7.1f} {np.degrees(a['max_acceleration']):7.1f} "
              f"{np.degrees(a['max_jerk']):7.1f} {a['max_current']:6.1f} {a['max_torque']:6.1f} {j['link']['mass']:6.3f}")
    return 0


def cmd_export_urdf(args: argparse.Namespace) -> int:
    r = _robot(args)
    text = r.to_urdf()
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        write_atomic(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    from .report.fig1 import fig1
    from .report.fig2 import fig2
    from .task import load_task
    from .task_plan import plan_task

    from .progress import bar
    from .report.plan_report import write_plan_report

    task = load_task(args.task)
    t0 = time.perf_counter()
    with bar(f"planning {task.name}", None, args.quiet):
        # joint or Cartesian: IK (Cartesian), via-point and trajectory collision checks, the planner
        result = plan_task(task.robot, task)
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
    out = Path(args.out)
    traj.to_csv(str(out / "trajectory.csv"), rate_hz=args.rate)
    write_atomic(out / "trajectory.json", traj.to_json())
    fig2(traj, out / "fig2.png", title=f"{task.name}: {traj.duration:.2f} s")
    fig1(task.robot, via[k], out / "fig1.png", env=result.environment, margin=task.margin,
         title=f"{task.name}: via-point {k}{' (start)' if k == 0 else ''}, q = "
               f"{np.degrees(via[k]).round(1).tolist()} deg")
    check = traj.check(1000.0)
    with bar("writing the report (3D view)", None, args.quiet):
        write_plan_report(out, result, check)
    coll = result.collision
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
        print(f"cubearm: warning: {coll}", file=sys.stderr)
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


def cmd_run(args: argparse.Namespace) -> int:
    from .can import FrameLog, PowerCubeBus, open_bus, run_on_bus, simulated_bus
    from .control import design_gains
    from .trajectory import Trajectory

    try:
        text = Path(args.trajectory).read_text(encoding="utf-8")
    except OSError as e:
        raise CubearmError(f"{args.trajectory}: cannot read the trajectory: {e.strerror}") from None
    robot = _robot(args) if args.robot != "powercube6" else None
    traj = Trajectory.from_json(text, robot)
    robot = traj.robot
    q0 = traj.sample(0.0)[0]
    log = FrameLog(args.log, keep=False) if args.log else FrameLog(keep=False)
    if args.bus == "sim":
        # simulated modules on a virtual bus with a simulated clock, placed at the start
        driver, arm = simulated_bus(robot, q0=q0, driver_kwargs={"log": log, "dry_run": args.dry_run})
    else:
        driver = PowerCubeBus(None if args.dry_run else open_bus(args.bus), log=log, dry_run=args.dry_run,
                              own_bus=True)
    g = design_gains(args.period)
    result = run_on_bus(driver, robot, lambda t: traj.sample(t)[:3], g.kd, traj.duration + args.settle,
                        scheme=args.scheme)
    print(result.summary())
    if args.log:
        print(f"frame log: {args.log}")
    return 0 if result.completed else 2


def cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    return run_demo(Path(args.out), robot_name=args.robot, quiet=args.quiet)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cubearm", description=__doc__.split("\n")[0] if __doc__ else None)
    p.add_argument("--version", action="version", version=f"cubearm {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--robot", default="powercube6",
                        help=f"built-in robot ({', '.join(builtin_names())}) or a robot file (default powercube6)")
    sub = p.add_subparsers(dest="command", required=True)

    f = sub.add_parser("fk", parents=[common], help="flange pose for joint angles")
    f.add_argument("q", nargs=6, type=float, metavar="Q", help="six joint angles (deg, or rad with --rad)")
    f.add_argument("--rad", action="store_true", help="angles in radians")
    f.add_argument("--json", action="store_true", help="JSON output")
    f.set_defaults(func=cmd_fk)

    i = sub.add_parser("ik", parents=[common], help="every joint solution within the limits for a pose")
    i.add_argument("--xyz", nargs=3, type=float, metavar=("X", "Y", "Z"), help="flange position, m")
    i.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"), help="roll pitch yaw (deg, or rad with --rad)")
    i.add_argument("--matrix", nargs=16, type=float, metavar="M", help="the 4x4 pose, row-major")
    i.add_argument("--near", nargs=6, type=float, metavar="Q", help="only the solution nearest these angles")
    i.add_argument("--rad", action="store_true", help="angles in radians")
    i.add_argument("--json", action="store_true", help="JSON output")
    i.set_defaults(func=cmd_ik)

    rb = sub.add_parser("robot", help="robot files")
    rsub = rb.add_subparsers(dest="robot_command", required=True)
    show = rsub.add_parser("show", parents=[common], help="the robot's parameters (SI in JSON, degrees in the table)")
    g = show.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true", help="JSON output (SI units)")
    g.add_argument("--toml", action="store_true", help="print the robot file")
    show.set_defaults(func=cmd_robot_show)

    u = sub.add_parser("export-urdf", parents=[common], help="write the robot as URDF")
    u.add_argument("-o", "--output", help="output file (default: stdout)")
    u.set_defaults(func=cmd_export_urdf)

    pl = sub.add_parser("plan", help="plan the time-jerk optimal trajectory of a task file")
    pl.add_argument("task", help="task file (TOML)")
    pl.add_argument("--out", default="out", help="output folder (default out/)")
    pl.add_argument("--rate", type=float, default=100.0, help="CSV sample rate, Hz (default 100)")
    pl.add_argument("--json", action="store_true", help="JSON summary")
    pl.add_argument("--fig1-at", default="start", metavar="WHICH",
                    help="configuration drawn in fig1.png: 'start' (default) or a via-point number")
    pl.add_argument("--quiet", action="store_true", help="no progress display")
    pl.set_defaults(func=cmd_plan)

    rn = sub.add_parser("run", parents=[common], help="track a planned trajectory over the CAN bus (or simulated modules)")
    rn.add_argument("trajectory", help="trajectory.json from `cubearm plan`")
    rn.add_argument("--bus", default="sim", help="'sim' (simulated modules, virtual bus) or INTERFACE:CHANNEL, "
                    "e.g. socketcan:can0, pcan:PCAN_USBBUS1, virtual:ch0")
    rn.add_argument("--scheme", choices=("paper", "acc", "pipelined"), default="paper",
                    help="commands per cycle: the paper's 3 round trips per module, 2 (ramp velocity set once), "
                    "or 2 pipelined over all modules")
    rn.add_argument("--period", type=float, default=0.0164, help="controller design period, s (default 16.4 ms)")
    rn.add_argument("--settle", type=float, default=0.5, help="time after the trajectory's end, s")
    rn.add_argument("--physics", choices=("powercube", "kinematic"), default="powercube",
                    help="physics of the simulated modules (--bus sim): the rigid-body arm with module servos "
                    "(default) or each module following its ramp exactly")
    rn.add_argument("--log", help="CSV log of every frame sent and received")
    rn.add_argument("--dry-run", action="store_true", help="send nothing; log what would be sent")
    rn.set_defaults(func=cmd_run)

    from .identify import add_arguments as identify_arguments, cmd_identify

    idf = sub.add_parser("identify", help="identify Igap, KB, KM of the modules (paper V-A) by robust regression")
    identify_arguments(idf)
    idf.set_defaults(func=cmd_identify)

    d = sub.add_parser("demo", parents=[common], help="the paper's arm and task end to end; report in --out")
    d.add_argument("--out", default="out", help="output folder (default out/)")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_demo)

    from .batch.cli import add_parser as batch_parser

    batch_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except CubearmError as e:
        print(f"cubearm: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"cubearm: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cubearm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

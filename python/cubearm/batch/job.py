"""One job of a batch: a task file at one sweep point, and the function a worker runs for it.

A :class:`Job` carries the task file's text and its robot file's text, not their paths, so a
worker on another machine needs no shared file system. Its :attr:`Job.key` is a function of
that content, the sweep point and the settings alone: the same key means the same result.
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import json
import os
import socket
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from .._build import fingerprint
from ..errors import CubearmError
from ..robot import builtin_names
from .columns import empty_row
from .sweep import Point, canonical

#: Rate of the dense check of every limit, Hz (as ``cubearm plan``).
CHECK_RATE_HZ = 1000.0
FORMAT = "cubearm-batch-1"


@dataclass(frozen=True)
class Job:
    """A task file at one sweep point.

    Attributes:
        path: the task file as given. text: its text (None when it could not be read; then
            ``read_error`` says why). robot_text: the text of its robot file when ``task.robot``
            names a file (None for a built-in robot). robot_origin: that file's path.
        base: the task file's folder (where a relative robot path starts, for a worker that
            shares the file system). point: the planner overrides. rate_hz: dense check rate.
    """

    path: str
    text: str | None
    point: Point = field(default_factory=dict)
    robot_text: str | None = None
    robot_origin: str = ""
    base: str = "."
    read_error: str = ""
    rate_hz: float = CHECK_RATE_HZ

    @property
    def task_sha256(self) -> str:
        return hashlib.sha256((self.text or "").encode("utf-8")).hexdigest()

    @property
    def key(self) -> str:
        """sha256 (hex) of the format, cubearm's version and build (:func:`cubearm._build.fingerprint`),
        the task and robot file contents, the sweep point and the check rate."""
        robot = None if self.robot_text is None else hashlib.sha256(self.robot_text.encode("utf-8")).hexdigest()
        blob = json.dumps({"format": FORMAT, "cubearm": __version__, "build": fingerprint(), "task": self.task_sha256, "robot": robot,
                           "point": canonical(self.point), "rate_hz": self.rate_hz,
                           "unreadable": self.read_error if self.text is None else ""}, sort_keys=True)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()


def make_job(path: str | os.PathLike[str], point: Point, rate_hz: float = CHECK_RATE_HZ) -> Job:
    """Reads a task file (and its robot file, when it names one) into a :class:`Job`.

    Never raises for a bad file: an unreadable task file gives a job with ``text=None`` and
    ``read_error`` set; a malformed one is reported when the job runs."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        why = e.strerror if isinstance(e, OSError) else "not UTF-8 text"
        return Job(path=str(path), text=None, point=dict(point), read_error=f"{p}: cannot read the task file: {why}",
                   rate_hz=rate_hz)
    robot_text, robot_origin = None, ""
    try:
        ref = tomllib.loads(text).get("task", {}).get("robot", "powercube6")
    except (tomllib.TOMLDecodeError, AttributeError):
        ref = "powercube6"  # the worker's parse reports the error
    if isinstance(ref, str) and ref not in builtin_names():
        rp = Path(ref) if Path(ref).is_absolute() else p.parent / ref
        try:
            robot_text, robot_origin = rp.read_text(encoding="utf-8"), str(rp)
        except (OSError, UnicodeDecodeError):
            pass  # the worker's load reports it, naming the file
    return Job(path=str(path), text=text, point=dict(point), robot_text=robot_text, robot_origin=robot_origin,
               base=str(p.parent.resolve()), rate_hz=rate_hz)


@dataclass
class Outcome:
    """What a job gives back: its row (see :mod:`cubearm.batch.columns`) and the trajectory
    JSON (None when no trajectory was planned)."""

    row: dict[str, Any]
    trajectory: str | None


def _defaults() -> dict[str, Any]:
    from ..plan import ARM_DEFAULT, DEFAULT_CURRENT_LIMIT, plan

    ps = inspect.signature(plan).parameters
    d = {k: ps[k].default for k in ("kT", "kJ", "current_limit", "current_mode") if k in ps}
    if d.get("current_limit") is ARM_DEFAULT:  # a task's planner section names it (task.py: 25 A)
        d["current_limit"] = DEFAULT_CURRENT_LIMIT
    return d


def trajectory_json(traj: Any) -> str:
    """The trajectory's JSON without its wall-clock stats (``*_time_s``), so the same job gives
    the same file byte for byte; the timings are in the row instead."""
    t = copy.copy(traj)
    t.stats = {k: v for k, v in traj.stats.items() if not k.endswith("_time_s")}
    return str(t.to_json())


def run_jobs(jobs: list[Job]) -> list[Outcome]:
    """Runs a chunk of jobs one after another (one Dask task; see
    :data:`cubearm.batch.engine.MAX_CHUNK`)."""
    return [run_job(j) for j in jobs]


def run_job(job: Job) -> Outcome:
    """Runs one job: parse -> IK -> plan -> collision check -> dense check. A failure of the
    task (bad file, unreachable target, collision, no feasible plan, or a bug) is recorded in
    the row with its type and message; nothing is raised."""
    from ..robot import Robot
    from ..task import TaskError, parse_task
    from ..task_plan import TrajectoryCollisionError, plan_task

    t_start = time.perf_counter()
    row = empty_row()
    row.update(key=job.key, task_path=job.path, task_sha256=job.task_sha256, sweep=canonical(job.point),
               worker=f"{socket.gethostname()}:{os.getpid()}")
    settings = {**_defaults(), **job.point}
    traj_text: str | None = None
    stage = "parse"
    try:
        if job.text is None:
            raise TaskError(job.read_error)
        robot = Robot.from_toml(job.robot_text, job.robot_origin) if job.robot_text is not None else None
        task = parse_task(job.text, job.path, Path(job.base), robot=robot)
        row["task_name"] = task.name
        settings = {**_defaults(), **task.planner, **job.point}
        row["time_parse_s"] = time.perf_counter() - t_start
        stage = "plan"
        try:
            planned = plan_task(None, task, **job.point)
        except TrajectoryCollisionError as e:
            if e.plan is not None:
                _planned(row, e.plan)
                traj_text = trajectory_json(e.plan.trajectory)
            raise
        _planned(row, planned)
        traj = planned.trajectory
        traj_text = trajectory_json(traj)
        stage = "dense check"
        t0 = time.perf_counter()
        c = traj.check(job.rate_hz)
        row["time_dense_check_s"] = time.perf_counter() - t0
        row.update(peak_current_A=float(c["max_current"]), peak_current_time_s=float(c["max_current_time"]),
                   **{f"max_ratio_{k}": float(max(c[k])) for k in ("velocity", "acceleration", "jerk", "position")},
                   max_ratio_current=float(c["current"]))
        row["status"] = "ok"
    except Exception as e:  # a task's failure is a result, not the end of the batch
        row.update(status="error", error_type=type(e).__name__, error_message=str(e).strip() or type(e).__name__)
        if not isinstance(e, CubearmError):
            row["traceback"] = f"during {stage}:\n" + traceback.format_exc(limit=8)
    row.update(kT=_float(settings.get("kT")), kJ=_float(settings.get("kJ")),
               current_limit=_float(settings.get("current_limit")),
               current_mode=None if settings.get("current_mode") is None else str(settings["current_mode"]))
    row["time_total_s"] = time.perf_counter() - t_start
    return Outcome(row=row, trajectory=traj_text)


def _float(v: Any) -> float | None:
    return None if v is None else float(v)


def _planned(row: dict[str, Any], planned: Any) -> None:
    traj = planned.trajectory
    st = traj.stats
    t = getattr(planned, "timings", {}) or {}
    row.update(duration_s=float(traj.duration), objective=float(traj.objective),
               iterations=_int(st.get("iterations")), iterations_all_attempts=_int(st.get("iterations_all_attempts")),
               evaluations=_int(st.get("evaluations")), repair_scale=_float(st.get("repair_scale")),
               plan_current_mode=st.get("current_mode"), via_points=int(len(planned.via_points)),
               time_ik_s=t.get("ik_s"), time_plan_s=t.get("plan_s"), time_collision_s=t.get("collision_s"))
    col = planned.collision
    if col is not None:
        row.update(collision_ok=bool(col.ok), collision_t_s=col.t, collision_samples=int(col.samples),
                   collision_pair=None if col.pair is None else str(col.pair))


def _int(v: Any) -> int | None:
    return None if v is None else int(v)

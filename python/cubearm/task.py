"""Task files: what the arm should do, in TOML, every key checked.

A task names the robot, the planner settings and the motion: joint via-points in degrees
(``[[via]] q_deg = [...]``). Angles are degrees in the file and radians in code.

Example::

    [task]
    name = "near the limits"
    robot = "powercube6"            # built-in name or a robot file, relative to the task file

    [planner]
    kT = 10.0
    kJ = 1.0
    current_limit = 25.0            # A; false turns the current constraint off
    current_mode = "candidates"     # or "dense"
    # jerk_deg_s3 = [...]           # per-joint overrides of the robot file's limits

    [[via]]
    q_deg = [0, -60, -90, 0, -30, 0]
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import CubearmError
from .robot import Robot, builtin_names


class TaskError(CubearmError):
    """A task file is malformed: the message names the file and the key."""


@dataclass
class Task:
    """A parsed task: the robot, joint via-points (rad) and planner keyword arguments."""

    name: str
    robot: Robot
    via_points: np.ndarray
    planner: dict[str, Any] = field(default_factory=dict)
    origin: str = "<string>"


_PLANNER_KEYS = {"kT", "kJ", "current_limit", "current_mode", "solver", "abs_torque",
                 "velocity_deg_s", "acceleration_deg_s2", "jerk_deg_s3"}


def _numbers(origin: str, key: str, v: Any, n: int | None = None) -> np.ndarray:
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise TaskError(f"{origin}: {key}: expected a list of numbers")
    a = np.asarray(v, dtype=np.float64)
    if n is not None and a.shape != (n,):
        raise TaskError(f"{origin}: {key}: expected {n} numbers, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise TaskError(f"{origin}: {key}: must be finite")
    return a


def parse_task(text: str, origin: str = "<string>", base: Path | None = None) -> Task:
    """Parses task-file text; ``base`` is the folder relative robot paths start from."""
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise TaskError(f"{origin}: (syntax): {e}") from None
    unknown = set(d) - {"task", "planner", "via"}
    if unknown:
        raise TaskError(f"{origin}: {sorted(unknown)[0]}: unknown key; known: task, planner, via")
    head = d.get("task", {})
    if not isinstance(head, dict):
        raise TaskError(f"{origin}: task: expected a table")
    for k in head:
        if k not in ("name", "robot"):
            raise TaskError(f"{origin}: task.{k}: unknown key; known: name, robot")
    name = str(head.get("name", Path(origin).stem))
    robot_ref = str(head.get("robot", "powercube6"))
    if robot_ref in builtin_names():
        robot = Robot.builtin(robot_ref)
    else:
        p = Path(robot_ref)
        robot = Robot.from_file(p if p.is_absolute() or base is None else base / p)
    planner: dict[str, Any] = {}
    pl = d.get("planner", {})
    if not isinstance(pl, dict):
        raise TaskError(f"{origin}: planner: expected a table")
    limits: dict[str, np.ndarray] = {}
    for k, v in pl.items():
        if k not in _PLANNER_KEYS:
            raise TaskError(f"{origin}: planner.{k}: unknown key; known: {', '.join(sorted(_PLANNER_KEYS))}")
        if k in ("kT", "kJ"):
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise TaskError(f"{origin}: planner.{k}: expected a number")
            planner[k] = float(v)
        elif k == "current_limit":
            if v is False:
                planner[k] = None
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                planner[k] = float(v)
            else:
                raise TaskError(f"{origin}: planner.current_limit: expected a number of A, or false")
        elif k in ("current_mode", "solver"):
            planner[k] = str(v)
        elif k == "abs_torque":
            if not isinstance(v, bool):
                raise TaskError(f"{origin}: planner.abs_torque: expected true or false")
            planner[k] = v
        else:
            limits[k.rsplit("_deg", 1)[0]] = np.radians(_numbers(origin, f"planner.{k}", v, 6))
    if limits:
        planner["limits"] = limits
    vias = d.get("via", [])
    if not isinstance(vias, list) or not vias:
        raise TaskError(f"{origin}: via: give the motion as [[via]] tables with q_deg = [6 angles]")
    rows = []
    for i, v in enumerate(vias):
        if not isinstance(v, dict):
            raise TaskError(f"{origin}: via {i + 1}: expected a table")
        for k in v:
            if k != "q_deg":
                raise TaskError(f"{origin}: via {i + 1}.{k}: unknown key; known: q_deg")
        if "q_deg" not in v:
            raise TaskError(f"{origin}: via {i + 1}.q_deg: missing")
        rows.append(np.radians(_numbers(origin, f"via {i + 1}.q_deg", v["q_deg"], 6)))
    return Task(name=name, robot=robot, via_points=np.array(rows), planner=planner, origin=origin)


def load_task(path: str | os.PathLike[str]) -> Task:
    """Reads a task file; errors name the file and the key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise TaskError(f"{p}: cannot read the task file: {e.strerror}") from None
    return parse_task(text, str(p), p.parent)

"""Task files: what the arm should do, in TOML, every key checked.

A task names the robot, the planner settings and the motion, given one of two ways:

* joint via-points in degrees (``[[via]] q_deg = [...]``, one value per joint of the robot), or
* a start configuration (``[start] q_deg``) and a sequence of Cartesian target frames of the
  tool in the world frame (``[[target]]``: ``position`` in m, orientation as ``rpy_deg`` (roll,
  pitch, yaw, deg, ``Rz Ry Rx``) or ``quaternion = [w, x, y, z]``, optional ``q_hint_deg``),
  which :func:`cubearm.plan_task` turns into joint via-points (the paper's section III).

Either kind may list environment boxes (``[[environment.box]]``: ``center`` and ``size`` in m,
``rpy_deg``, world frame) and a ``[collision]`` table (``margin`` in m). Angles are degrees in the
file and radians in code. Joint values may also be given in SI as ``q = [...]`` (``q_hint``):
rad for revolute joints, m for prismatic ones, which an arm with prismatic joints needs (degrees
mean nothing for a slide).

Example::

    [task]
    name = "near the limits"
    robot = "powercube6"            # built-in name or a robot file, relative to the task file

    [planner]
    kT = 10.0
    kJ = 1.0
    current_limit = 25.0            # A; false turns the current constraint off
    current_mode = "exact"          # or "candidates" (the paper's t*), "dense"
    method = "knots"                # or "paper" (the paper's class); knots = 3 per segment
    # jerk_deg_s3 = [...]           # per-joint overrides of the robot file's limits

    [[via]]
    q_deg = [0, -60, -90, 0, -30, 0]

A Cartesian task::

    [task]
    name = "pick and place"
    distance = "joint"              # IK choice: nearest in joint space; "weighted": each joint
                                    # weighted by 1 / its max speed
    return_to_start = true          # end at the start configuration

    [start]
    q_deg = [0, -60, -90, 0, -30, 0]

    [collision]
    margin = 0.005                  # m, for the via-points and along the trajectory
    check = "error"                 # "error" (default), "warn" or "off"

    [[target]]
    name = "pick"
    position = [0.45, 0.2, -0.05]   # m, tool frame origin in the world frame
    rpy_deg = [180, 0, 0]           # or quaternion = [w, x, y, z]
    # q_hint_deg = [...]            # choose the solution nearest this instead of the previous one

    [[environment.box]]
    name = "table"
    center = [0.55, 0.0, -0.22]     # m
    size = [0.5, 1.2, 0.04]         # m, full edge lengths
    rpy_deg = [0, 0, 0]
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _bounds
from .collision import Box
from .errors import CubearmError, InputError
from .pose import rpy_to_matrix
from .robot import Robot, builtin_names


class TaskError(CubearmError):
    """A task file is malformed: the message names the file and the key."""


@dataclass
class Target:
    """One Cartesian target: the tool pose ``T`` (4, 4) in the world frame (m), an optional
    joint hint (rad or m) and a name for messages."""

    name: str
    T: np.ndarray
    q_hint: np.ndarray | None = None


@dataclass
class Task:
    """A parsed task: the robot, the motion and the settings.

    Attributes:
        via_points: joint via-points (m + 1, dof), rad, for a joint task; None for a Cartesian one.
        start: the start configuration (dof,), rad, of a Cartesian task (None for a joint task).
        targets: the Cartesian targets, in order (empty for a joint task).
        environment: environment boxes (each a :class:`cubearm.Box`), world frame.
        margin: collision margin, m.
        collision_check: ``"error"``, ``"warn"`` or ``"off"``: what a collision along the
            trajectory does (default ``"error"``, and ``"warn"`` for a joint task without a
            ``[collision]`` table or environment, as before collision checking existed).
        distance: IK choice metric, ``"joint"`` or ``"weighted"`` (by 1 / max joint speed).
        return_to_start: whether a Cartesian task ends at its start configuration.
        planner: keyword arguments of :func:`cubearm.plan`.
    """

    name: str
    robot: Robot
    via_points: np.ndarray | None
    planner: dict[str, Any] = field(default_factory=dict)
    origin: str = "<string>"
    start: np.ndarray | None = None
    targets: list[Target] = field(default_factory=list)
    environment: list[Box] = field(default_factory=list)
    margin: float = 0.005
    collision_check: str = "error"
    distance: str = "joint"
    return_to_start: bool = False

    @property
    def is_cartesian(self) -> bool:
        """Whether the motion is given as Cartesian targets."""
        return bool(self.targets)


_PLANNER_KEYS = {"kT", "kJ", "current_limit", "current_mode", "solver", "abs_torque", "method", "knots",
                 "velocity_deg_s", "acceleration_deg_s2", "jerk_deg_s3"}


def _joint_values(origin: str, where: str, t: dict[str, Any], robot: Robot, key: str = "q") -> np.ndarray | None:
    """Exactly one of ``{key}_deg`` (degrees, revolute joints only) and ``{key}`` (SI: rad, m)
    of table ``t``, one value per joint; None if neither is given."""
    deg, si = f"{key}_deg", key
    if deg in t and si in t:
        raise TaskError(f"{origin}: {where}: give {deg} or {si}, not both")
    n = robot.dof
    if si in t:
        return _numbers(origin, f"{where}.{si}", t[si], n)
    if deg not in t:
        return None
    prismatic = [i + 1 for i, k in enumerate(robot.joint_kinds) if k == "prismatic"]
    if prismatic:
        raise TaskError(f"{origin}: {where}.{deg}: joint {prismatic[0]} is prismatic; give {si} = [...] "
                        "in SI units (rad, m)")
    return np.radians(_numbers(origin, f"{where}.{deg}", t[deg], n))


def _numbers(origin: str, key: str, v: Any, n: int | None = None) -> np.ndarray:
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise TaskError(f"{origin}: {key}: expected a list of numbers")
    a = np.asarray(v, dtype=np.float64)
    if n is not None and a.shape != (n,):
        raise TaskError(f"{origin}: {key}: expected {n} numbers, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise TaskError(f"{origin}: {key}: must be finite")
    return a


def parse_task(text: str, origin: str = "<string>", base: Path | None = None, robot: Robot | None = None) -> Task:
    """Parses task-file text; ``base`` is the folder relative robot paths start from.

    ``robot`` is the arm to use instead of loading ``task.robot`` (a batch worker on another
    machine gets the robot file's text, not the file)."""
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise TaskError(f"{origin}: (syntax): {e}") from None
    top = ("task", "planner", "via", "start", "target", "environment", "collision")
    unknown = set(d) - set(top)
    if unknown:
        raise TaskError(f"{origin}: {sorted(unknown)[0]}: unknown key; known: {', '.join(top)}")
    head = d.get("task", {})
    if not isinstance(head, dict):
        raise TaskError(f"{origin}: task: expected a table")
    head_keys = ("name", "robot", "distance", "return_to_start")
    for k in head:
        if k not in head_keys:
            raise TaskError(f"{origin}: task.{k}: unknown key; known: {', '.join(head_keys)}")
    name = str(head.get("name", Path(origin).stem))
    robot_ref = str(head.get("robot", "powercube6"))
    if robot is not None:
        pass
    elif robot_ref in builtin_names():
        robot = Robot.builtin(robot_ref)
    else:
        p = Path(robot_ref)
        # Robot.load: a robot file, or a URDF by its suffix
        robot = Robot.load(p if p.is_absolute() or base is None else base / p)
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
        elif k == "method":
            if v not in ("knots", "paper"):
                raise TaskError(f"{origin}: planner.method: expected \"knots\" or \"paper\", got {v!r}")
            planner[k] = v
        elif k == "knots":
            if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= 16:
                raise TaskError(f"{origin}: planner.knots: expected an integer from 1 to 16 (knots inserted per segment), got {v!r}")
            planner[k] = v
        elif k == "abs_torque":
            if not isinstance(v, bool):
                raise TaskError(f"{origin}: planner.abs_torque: expected true or false")
            planner[k] = v
        else:
            limits[k.rsplit("_deg", 1)[0]] = np.radians(_numbers(origin, f"planner.{k}", v, robot.dof))
    if limits:
        planner["limits"] = limits
    distance = head.get("distance", "joint")
    if distance not in ("joint", "weighted"):
        raise TaskError(f"{origin}: task.distance: expected \"joint\" or \"weighted\", got {distance!r}")
    back = head.get("return_to_start", False)
    if not isinstance(back, bool):
        raise TaskError(f"{origin}: task.return_to_start: expected true or false")
    env = _environment(origin, d.get("environment"))
    margin, check = _collision(origin, d.get("collision"))
    if check is None:
        check = "error" if ("collision" in d or env or "target" in d) else "warn"
    common = dict(name=name, robot=robot, planner=planner, origin=origin, environment=env, margin=margin,
                  collision_check=check, distance=distance, return_to_start=back)
    if "target" in d or "start" in d:
        if "via" in d:
            raise TaskError(f"{origin}: via: give joint via-points or [start] with [[target]] frames, not both")
        start, targets = _cartesian(origin, d, robot)
        return Task(via_points=None, start=start, targets=targets, **common)  # type: ignore[arg-type]
    if back:
        raise TaskError(f"{origin}: task.return_to_start: only for Cartesian tasks ([start] and [[target]])")
    vias = d.get("via", [])
    if not isinstance(vias, list) or not vias:
        raise TaskError(f"{origin}: via: give the motion as [[via]] tables with q_deg = [{robot.dof} angles], "
                        f"or as [start] q_deg = [{robot.dof} angles] and [[target]] frames")
    rows = []
    for i, v in enumerate(vias):
        v = _keys(origin, f"via {i + 1}", v, ("q_deg", "q"))
        q = _joint_values(origin, f"via {i + 1}", v, robot)
        if q is None:
            raise TaskError(f"{origin}: via {i + 1}.q_deg: missing")
        rows.append(q)
    return Task(via_points=np.array(rows), **common)  # type: ignore[arg-type]


def _number(origin: str, key: str, v: Any) -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v):
        raise TaskError(f"{origin}: {key}: expected a finite number")
    return float(v)


def _keys(origin: str, where: str, v: Any, known: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise TaskError(f"{origin}: {where}: expected a table")
    for k in v:
        if k not in known:
            raise TaskError(f"{origin}: {where}.{k}: unknown key; known: {', '.join(known)}")
    return v


def _collision(origin: str, c: Any) -> tuple[float, str | None]:
    if c is None:
        return 0.005, None
    c = _keys(origin, "collision", c, ("margin", "check"))
    margin = _number(origin, "collision.margin", c.get("margin", 0.005))
    if not _bounds.SWEEP_MARGIN_M.contains(margin):
        raise TaskError(f"{origin}: collision.margin: must be in {_bounds.SWEEP_MARGIN_M}, got {margin}")
    check = c.get("check", "error")
    if check not in ("error", "warn", "off"):
        raise TaskError(f"{origin}: collision.check: expected \"error\", \"warn\" or \"off\", got {check!r}")
    return margin, check


def _environment(origin: str, e: Any) -> list[Box]:
    if e is None:
        return []
    e = _keys(origin, "environment", e, ("box",))
    boxes = e.get("box", [])
    if not isinstance(boxes, list):
        raise TaskError(f"{origin}: environment.box: give boxes as [[environment.box]] tables")
    out = []
    for i, b in enumerate(boxes):
        where = f"environment.box {i + 1}"
        b = _keys(origin, where, b, ("name", "center", "size", "rpy_deg"))
        for k in ("center", "size"):
            if k not in b:
                raise TaskError(f"{origin}: {where}.{k}: missing")
        c = _numbers(origin, f"{where}.center", b["center"], 3)
        sz = _numbers(origin, f"{where}.size", b["size"], 3)
        if np.any(sz <= 0):
            raise TaskError(f"{origin}: {where}.size: every size must be > 0 m, got {sz.tolist()}")
        rpy = np.radians(_numbers(origin, f"{where}.rpy_deg", b.get("rpy_deg", [0, 0, 0]), 3))
        try:
            out.append(Box(c, sz, rpy, name=str(b.get("name", f"box {i + 1}"))))
        except InputError as err:
            raise TaskError(f"{origin}: {where}: {err}") from None
    return out


def quaternion_to_matrix(q: Any) -> np.ndarray:
    """Rotation of a unit quaternion ``[w, x, y, z]`` (normalised first)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _cartesian(origin: str, d: dict[str, Any], robot: Robot) -> tuple[np.ndarray, list[Target]]:
    if "start" not in d:
        raise TaskError(f"{origin}: start: a Cartesian task needs [start] q_deg = [{robot.dof} angles]")
    st = _keys(origin, "start", d["start"], ("q_deg", "q"))
    start = _joint_values(origin, "start", st, robot)
    if start is None:
        raise TaskError(f"{origin}: start.q_deg: missing")
    ts = d.get("target", [])
    if not isinstance(ts, list) or not ts:
        raise TaskError(f"{origin}: target: give the targets as [[target]] tables (position, rpy_deg or quaternion)")
    targets = []
    for i, t in enumerate(ts):
        where = f"target {i + 1}"
        t = _keys(origin, where, t, ("name", "position", "rpy_deg", "quaternion", "q_hint_deg", "q_hint"))
        name = str(t.get("name", where))
        if "position" not in t:
            raise TaskError(f"{origin}: {where}.position: missing (m)")
        pos = _numbers(origin, f"{where}.position", t["position"], 3)
        if ("rpy_deg" in t) == ("quaternion" in t):
            raise TaskError(f"{origin}: {where}: give the orientation as rpy_deg = [roll, pitch, yaw] "
                            "or quaternion = [w, x, y, z] (exactly one)")
        if "rpy_deg" in t:
            rot = rpy_to_matrix(*np.radians(_numbers(origin, f"{where}.rpy_deg", t["rpy_deg"], 3)))
        else:
            qu = _numbers(origin, f"{where}.quaternion", t["quaternion"], 4)
            norm = float(np.linalg.norm(qu))
            if not 0.99 < norm < 1.01:
                raise TaskError(f"{origin}: {where}.quaternion: must be a unit quaternion [w, x, y, z], "
                                f"got norm {norm:.6g}")
            rot = quaternion_to_matrix(qu)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = rot, pos
        hint = _joint_values(origin, where, t, robot, "q_hint")
        targets.append(Target(name=name, T=T, q_hint=hint))
    return start, targets


def load_task(path: str | os.PathLike[str]) -> Task:
    """Reads a task file; errors name the file and the key."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise TaskError(f"{p}: cannot read the task file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise TaskError(f"{p}: the task file is not UTF-8 text (byte {e.start})") from None
    return parse_task(text, str(p), p.parent)

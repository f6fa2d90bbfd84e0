"""A planned trajectory: a C2 piecewise-cubic joint trajectory through via-points, at rest at
both ends, with its limits and settings; sampling, the predicted motor current, the dense check
of every limit, collisions, and files (JSON ``cubearm-trajectory-2``, CSV).

The trajectory is the core's (``cubearm._native.Trajectory``, Rust): knot times (s), knot
positions (rad) and knot accelerations (rad/s^2) per joint, and which knots are the real
via-points. The paper's class has two inserted *virtual* knots (second and second-to-last) and
is built from via-points and interval lengths; a planner may insert any number of knots
(:meth:`Trajectory.from_native`). SI units throughout.

>>> import numpy as np, cubearm
>>> robot = cubearm.Robot.powercube6()
>>> via = np.radians([[0, 0, 0, 0, 0, 0], [20, -30, 40, 0, 10, 0]])
>>> t = cubearm.Trajectory(robot, via, [0.5, 2.0, 0.5], cubearm.Limits.from_robot(robot), 25.0, 10.0, 1.0)
>>> t.duration, t.via_times.tolist()
(3.0, [0.0, 3.0])
>>> t.check(1000.0)["ok"]
True
>>> print(t.scaled(0.2).check(1000.0)["worst"]["message"])
jerk limit of joint 3 exceeded by 168% at t = 0.000 s (139.626 rad/s^3, limit 52.0108 rad/s^3)
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _bounds, _native
from ._io import write_atomic
from .errors import InputError
from .limits import Limits
from .robot import Robot

Array = NDArray[np.float64]

#: Relative slack of the dense check: a ratio up to 1 + CHECK_TOL passes (``check()["ok"]``).
CHECK_TOL = 1e-6

_SAME: Any = object()  # "keep the trajectory's own value" for keyword defaults


def _flag(value: Any, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name}: expected True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def _current_limit(value: Any) -> float | None:
    if value is None:
        return None
    x = _bounds.number(value, "current_limit", "A")
    if not (math.isfinite(x) and x > 0):
        raise InputError(f"current_limit must be finite and > 0 A (or None), got {x:g}")
    return x


def _times(t: ArrayLike) -> tuple[Array, bool]:
    """``t`` as a flat float array and whether it was a scalar."""
    try:
        ta = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"t: expected a time or an array of times (s), got {type(t).__name__}") from None
    return np.ascontiguousarray(np.atleast_1d(ta).ravel()), ta.ndim == 0


class Trajectory:
    """A planned trajectory: the knots, the limits it was planned under, its settings and how it
    was found.

    Build the paper's class with ``Trajectory(robot, via_points, h, limits, current_limit, kT,
    kJ)``, any class from a core trajectory with :meth:`from_native` or :meth:`from_knots`, or
    read one with :meth:`from_json`.

    Attributes:
        robot: the arm (motor model and dynamics of :meth:`current` and :meth:`check`).
        limits: the :class:`Limits` it was planned under (what :meth:`check` checks by default).
        current_limit: total current limit, A, or ``None``.
        kT, kJ: the planner's weights (NaN when unknown). abs_torque: the current's torque term
            ``|tau|`` (True) or the paper's signed ``tau``.
        objective: the planner's objective (NaN when unknown).
        settings: further planner settings (e.g. ``method``), JSON values.
        environment: the cell it was checked in, as ``cubearm plan`` records it (boxes and
            margin, JSON values), or None.
        stats (from :func:`cubearm.plan`): ``solver`` (``sqp``, ``slsqp``, ``trust-constr``),
            ``method`` (``knots`` or ``paper``), ``current_mode``, ``iterations`` (all stages),
            ``evaluations``, ``message``, ``wall_time_s``, ``solve_time_s``, ``check_time_s``,
            ``repair_scale`` (the uniform slow-down after the check, 1 if none),
            ``objective_before_repair`` and ``t_star`` (s; the paper class with a current
            limit only); the Rust solver adds ``iterations_paper``, ``iterations_knots``,
            ``message_knots``, ``paper_objective`` (the paper stage's optimum) and
            ``check_ratio`` (largest ratio to a limit in the final 1 kHz check).
    """

    robot: Robot
    limits: Limits
    current_limit: float | None
    kT: float
    kJ: float
    abs_torque: bool
    objective: float
    settings: dict[str, Any]
    stats: dict[str, Any]
    environment: dict[str, Any] | None

    def __init__(self, robot: Robot, via_points: ArrayLike, h: ArrayLike, limits: Limits,
                 current_limit: float | None, kT: float, kJ: float, abs_torque: bool = True,
                 objective: float = float("nan"), stats: dict[str, Any] | None = None) -> None:
        """The paper's class: the rest-to-rest cubic spline through ``via_points`` ((m + 1, n),
        rad) with interval lengths ``h`` ((m + 2,), s; two virtual knots)."""
        try:
            v = np.ascontiguousarray(via_points, dtype=np.float64)
            hs = [float(x) for x in np.asarray(h, dtype=np.float64).ravel()]
        except (TypeError, ValueError):
            raise InputError("via_points and h must be arrays of numbers (rad, s)") from None
        self._setup(_native.Trajectory.paper(v, hs), robot, limits, current_limit, kT, kJ, abs_torque,
                    objective, stats, None)

    def _setup(self, native: Any, robot: Robot, limits: Limits | None, current_limit: float | None, kT: float,
               kJ: float, abs_torque: bool, objective: float, stats: dict[str, Any] | None,
               settings: Mapping[str, Any] | None) -> None:
        if not isinstance(robot, Robot):
            raise InputError(f"robot: expected a cubearm.Robot, got {type(robot).__name__}")
        self._t = native
        self.robot = robot
        _same_joints(native, robot)
        self.limits = limits if limits is not None else Limits.from_robot(robot)
        if not isinstance(self.limits, Limits):
            raise InputError(f"limits: expected a cubearm.Limits, got {type(self.limits).__name__}")
        self.current_limit = _current_limit(current_limit)
        self.kT = _bounds.number(kT, "kT")
        self.kJ = _bounds.number(kJ, "kJ")
        self.abs_torque = _flag(abs_torque, "abs_torque")
        self.objective = _bounds.number(objective, "objective")
        self.stats = dict(stats or {})
        self.settings = dict(settings or {})
        self.environment = None

    @classmethod
    def from_native(cls, native: Any, robot: Robot, *, limits: Limits | None = None,
                    current_limit: float | None = None, kT: float = float("nan"), kJ: float = float("nan"),
                    abs_torque: bool = True, objective: float = float("nan"), stats: dict[str, Any] | None = None,
                    settings: Mapping[str, Any] | None = None) -> "Trajectory":
        """Wraps a core trajectory (``cubearm._native.Trajectory``, any knot class) with its
        robot and metadata; ``limits`` default to the robot's."""
        if not isinstance(native, _native.Trajectory):
            raise InputError(f"native: expected a cubearm._native.Trajectory, got {type(native).__name__}")
        t = cls.__new__(cls)
        t._setup(native, robot, limits, current_limit, kT, kJ, abs_torque, objective, stats, settings)
        return t

    @classmethod
    def from_knots(cls, robot: Robot, times: ArrayLike, positions: ArrayLike, accelerations: ArrayLike,
                   via_knots: ArrayLike, **metadata: Any) -> "Trajectory":
        """A trajectory from its knots: ``times`` (k,) s from 0, strictly increasing;
        ``positions`` (k, n) rad; ``accelerations`` (k, n) rad/s^2 (zero at both ends);
        ``via_knots``: indices of the real via-points (first 0, last k - 1). The knots must form
        a rest-to-rest C2 trajectory (InputError naming the knot and joint otherwise);
        ``metadata`` as in :meth:`from_native`."""
        try:
            tt = [float(x) for x in np.asarray(times, dtype=np.float64).ravel()]
            p = np.ascontiguousarray(positions, dtype=np.float64)
            a = np.ascontiguousarray(accelerations, dtype=np.float64)
            via = [_bounds.integer(k, "via_knots[]") for k in np.asarray(via_knots).ravel()]
        except (TypeError, ValueError):
            raise InputError("times, positions, accelerations and via_knots must be arrays of numbers") from None
        if any(k < 0 for k in via):
            raise InputError(f"via_knots: knot indices must be >= 0, got {via}")
        return cls.from_native(_native.Trajectory(tt, p, a, via), robot, **metadata)

    def replace(self, **changes: Any) -> "Trajectory":
        """The same knots with other metadata: any of ``robot``, ``limits``, ``current_limit``,
        ``kT``, ``kJ``, ``abs_torque``, ``objective``, ``stats``, ``settings`` (checked as on
        construction; e.g. a run checks a file's trajectory on the robot it drives)."""
        keys = ("robot", "limits", "current_limit", "kT", "kJ", "abs_torque", "objective", "stats", "settings")
        unknown = sorted(set(changes) - set(keys))
        if unknown:
            raise InputError(f"replace: unknown field {unknown[0]!r}; fields: {', '.join(keys)}")
        v = {k: changes.get(k, getattr(self, k)) for k in keys}
        if "robot" in changes and "limits" not in changes:
            v["limits"] = None  # the new robot's own
        t = Trajectory.__new__(Trajectory)
        t._setup(self._t, v["robot"], v["limits"], v["current_limit"], v["kT"], v["kJ"], v["abs_torque"],
                 v["objective"], v["stats"], v["settings"])
        t.environment = self.environment
        return t

    def retimed(self, h: ArrayLike, objective: float = float("nan")) -> "Trajectory":
        """The paper's class through the same via-points, with interval lengths ``h`` (s); the
        same limits and settings, no stats. (For any class, :meth:`scaled` slows down.)"""
        if not self.is_paper_class:
            raise InputError("retimed: new interval lengths need the paper's class; use scaled(c) to slow down")
        t = Trajectory(self.robot, self.via_points, h, self.limits, self.current_limit, self.kT, self.kJ,
                       self.abs_torque, objective)
        t.settings = dict(self.settings)
        return t

    def scaled(self, c: float) -> "Trajectory":
        """The same path ``c`` times slower (``c`` > 0): times ``c t``, velocities ``/ c``,
        accelerations ``/ c^2``, jerks ``/ c^3``; the same limits and settings, no stats."""
        k = _bounds.number(c, "c")
        return Trajectory.from_native(self._t.scaled(k), self.robot, limits=self.limits,
                                      current_limit=self.current_limit, kT=self.kT, kJ=self.kJ,
                                      abs_torque=self.abs_torque, settings=self.settings)

    def __repr__(self) -> str:
        return (f"Trajectory({self.robot.name!r}, {self.dof} joints, {len(self.via_knots)} via-points, "
                f"{len(self.knot_times)} knots, {self.duration:.6g} s)")

    # -- shape of the trajectory ----------------------------------------------------------------
    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self._t.joints)

    @property
    def is_paper_class(self) -> bool:
        """Whether it is the paper's class (two virtual knots, second and second-to-last)."""
        return bool(self._t.is_paper_class)

    @property
    def knot_times(self) -> Array:
        """Knot times (inserted knots included), s, (k,)."""
        return np.asarray(self._t.knot_times)

    @property
    def knot_positions(self) -> Array:
        """Knot positions (inserted knots included), rad, (k, n)."""
        return np.asarray(self._t.knot_positions)

    @property
    def knot_accelerations(self) -> Array:
        """Knot accelerations, rad/s^2, (k, n); zero at both ends."""
        return np.asarray(self._t.knot_accelerations)

    @property
    def h(self) -> Array:
        """Interval lengths between knots, s, (k - 1,) (the paper's ``h``: m + 2 of them)."""
        return np.asarray(self._t.intervals)

    @property
    def via_knots(self) -> list[int]:
        """Knot indices of the real via-points."""
        return list(self._t.via_knots)

    @property
    def inserted(self) -> list[int]:
        """Knots between each two consecutive via-points, (m,): the paper's class has
        ``[1, 0, ..., 0, 1]`` (its virtual knots; ``[2]`` for one segment), ``plan(knots=K)``
        ``[K] * m`` (the virtual knots are the first inserted one of the first segment and the
        last one of the last)."""
        return [int(d) - 1 for d in np.diff(self.via_knots)]

    @property
    def via_points(self) -> Array:
        """The real via-points, rad, (m + 1, n)."""
        return self.knot_positions[self.via_knots]

    @property
    def via_times(self) -> Array:
        """Times of the real via-points, s, (m + 1,)."""
        return self.knot_times[self.via_knots]

    @property
    def duration(self) -> float:
        """Total duration, s."""
        return float(self._t.duration)

    def integrated_squared_jerk(self) -> Array:
        """integral(jerk_j^2) dt per joint, rad^2/s^5."""
        return np.asarray(self._t.squared_jerk())

    def sample(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """Position (rad), velocity (rad/s), acceleration (rad/s^2), jerk (rad/s^3) at times
        ``t`` (s), each (k, n) (or (n,) for a scalar ``t``); at rest outside [0, duration].
        At most 2e7 joint-samples per call."""
        ta, scalar = _times(t)
        out = self._t.sample(ta)
        if scalar:
            return tuple(np.asarray(o)[0] for o in out)  # type: ignore[return-value]
        return tuple(np.asarray(o) for o in out)  # type: ignore[return-value]

    def current(self, t: ArrayLike) -> tuple[Array, Array]:
        """Predicted total motor current at times ``t`` (s), A: the Igap + velocity part
        (the paper's dash-dot line) and the total with the torque term (dashed line).
        Needs the robot's motor model (ModelError naming the first joint without one)."""
        ta, _ = _times(t)
        v, tot = _native.trajectory_current(self.robot._r, self._t, ta, self.abs_torque)
        return np.asarray(v), np.asarray(tot)

    @property
    def t_star(self) -> Array:
        """The paper's t*_i: per interval, where the weighted velocity sum peaks, s, (m + 2,)
        (paper class only)."""
        return np.array([t for t, _, _ in _native.trajectory_t_star(self.robot._r, self._t)])

    def check(self, rate_hz: float = 1000.0, *, limits: Limits | None = None,
              current_limit: float | None = _SAME) -> dict[str, Any]:
        """Dense check of every limit at ``rate_hz`` (samples ``k / rate`` and the end), in Rust.

        Args:
            rate_hz: 1 Hz .. 100 kHz, at most 2e7 joint-samples in all.
            limits: the limits to check against (default: the ones it was planned under; a run
                passes the robot's, :meth:`Limits.from_robot`).
            current_limit: A, or None for no current limit (default: the trajectory's).

        Returns:
            ``velocity``, ``acceleration``, ``jerk``, ``position``: the largest ratio to the
            limit per joint (position: distance from the range's centre over its half-width);
            ``current``: the largest total current (``|tau|`` term) over its limit (0 without
            one); ``max_current`` (A) and ``max_current_time`` (s), None for a robot without a
            motor model (which needs one only with a current limit); ``samples``, ``rate_hz``;
            ``peaks``: per family and joint ``{ratio, t, value, limit}``; ``worst``: the largest
            ratio of all (``family``, ``joint`` from 1 or None, ``ratio``, ``t``, ``value``,
            ``limit``, ``message`` such as "velocity limit of joint 3 exceeded by 4.1% at
            t = 2.315 s (...)"); ``ok``: whether every ratio is at most 1 + CHECK_TOL.
        """
        _bounds.samples("rate_hz", rate_hz, self.duration, joints=self.dof)
        lim = self.limits if limits is None else limits
        if not isinstance(lim, Limits):
            raise InputError(f"limits: expected a cubearm.Limits, got {type(lim).__name__}")
        cur = self.current_limit if current_limit is _SAME else _current_limit(current_limit)
        d = dict(_native.trajectory_check(self.robot._r, self._t, lim.native(), cur, float(rate_hz)))
        d["ok"] = bool(d["worst"]["ratio"] <= 1 + CHECK_TOL)
        return d

    def check_collisions(self, env: Any = None, margin: float = 0.005, v_max: ArrayLike | None = None) -> Any:
        """The collision check along the whole trajectory (see :func:`cubearm.check_collisions`):
        samples close enough that no box point moves more than ``margin / 2`` (m) between two."""
        from .collision import check_collisions

        return check_collisions(self, env, margin, v_max)

    # -- files ----------------------------------------------------------------------------------
    def sample_times(self, rate_hz: float) -> Array:
        """The times the dense check samples at ``rate_hz``: ``k / rate_hz`` up to the duration,
        and the duration itself, s."""
        _bounds.samples("rate_hz", rate_hz, self.duration, joints=self.dof)
        return np.asarray(self._t.sample_times(float(rate_hz)))

    def to_csv(self, path: str, rate_hz: float = 100.0) -> None:
        """Writes time, q, qd, qdd, qddd of every joint and the predicted current (only for a
        robot with a motor model), sampled at ``rate_hz`` (the times of :meth:`sample_times`,
        at most 2e6 rows), SI units; written whole or not at all."""
        _bounds.samples("rate_hz", rate_hz, self.duration, joints=1, cap=_bounds.MAX_CSV_ROWS)
        t = self.sample_times(rate_hz)
        q, qd, qdd, qddd = self.sample(t)
        n = self.dof
        cols = ["t"] + [f"{c}{j}" for c in ("q", "qd", "qdd", "qddd") for j in range(1, n + 1)]
        columns = [t, q, qd, qdd, qddd]
        if self.robot.has_motor_model:
            cols += ["current_velocity", "current_total"]
            columns += list(self.current(t))
        data = np.column_stack(columns)
        lines = [",".join(cols)] + [",".join(f"{v:.10g}" for v in row) for row in data]
        write_atomic(path, "\n".join(lines) + "\n")

    def to_json(self) -> str:
        """The knots, via-points, limits, settings and stats as JSON (format
        ``cubearm-trajectory-2``, written by the core; numbers read back bit for bit);
        :meth:`from_json` loads it back."""
        settings = {"kT": self.kT, "kJ": self.kJ, "abs_torque": self.abs_torque, **self.settings}
        objective = self.objective if math.isfinite(self.objective) else None
        return str(self._t.to_json(self.robot.name, self.limits.native(), self.current_limit, objective,
                                   settings, self.stats, self.environment))

    @classmethod
    def from_json(cls, text: str, robot: Robot | None = None) -> "Trajectory":
        """A trajectory from :meth:`to_json` output (``cubearm-trajectory-2``) or an older
        ``cubearm-trajectory-1`` file; the robot by its name in the file unless given.

        Raises:
            InputError: a malformed file, naming the field (``knots.positions[3][1]: expected a
                number, got null``), or a robot with another number of joints.
        """
        if not isinstance(text, str):
            raise InputError(f"trajectory JSON: expected the file's text (str), got {type(text).__name__}")
        native, meta = _native.Trajectory.from_json(text)
        if robot is None:
            if not meta["robot"]:
                raise InputError("trajectory JSON: the file names no robot; pass robot=")
            robot = Robot.load(meta["robot"])
        if not isinstance(robot, Robot):
            raise InputError(f"robot: expected a cubearm.Robot, got {type(robot).__name__}")
        _same_joints(native, robot)  # before the file's limits are read for it
        settings = dict(meta["settings"])
        kT, kJ = settings.pop("kT", None), settings.pop("kJ", None)
        abs_torque = settings.pop("abs_torque", True)
        for name, v in (("kT", kT), ("kJ", kJ)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise InputError(f"trajectory JSON: settings.{name}: expected a number, got {json.dumps(v)}")
        if not isinstance(abs_torque, bool):
            raise InputError(f"trajectory JSON: settings.abs_torque: expected true or false, got {json.dumps(abs_torque)}")
        lim = meta["limits"]
        limits = None if lim is None else Limits.from_robot(robot, {k: lim[k] for k in ("velocity", "acceleration", "jerk", "position")})
        objective = meta["objective"]
        t = cls.from_native(native, robot, limits=limits, current_limit=None if lim is None else lim["current"],
                            kT=float("nan") if kT is None else float(kT), kJ=float("nan") if kJ is None else float(kJ),
                            abs_torque=abs_torque, objective=float("nan") if objective is None else objective,
                            stats=meta["stats"], settings=settings)
        t.environment = meta["environment"]
        return t


def _same_joints(native: Any, robot: Robot) -> None:
    if native.joints != robot.dof:
        raise InputError(f"trajectory: expected {robot.dof} joints (the robot's, {robot.name!r}), got {native.joints}")


__all__ = ["Trajectory", "CHECK_TOL"]

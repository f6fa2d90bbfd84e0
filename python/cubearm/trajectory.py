"""A planned trajectory: the rest-to-rest cubic spline through the via-points, its limits and
settings, with sampling, the predicted motor current, the dense limit check and files."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _bounds, _native
from ._io import write_atomic
from .errors import InputError
from .limits import LIMIT_KEYS, Limits
from .robot import Robot

Array = NDArray[np.float64]


@dataclass
class Trajectory:
    """A planned trajectory: the spline, its settings and how it was found.

    Times in s, positions in rad. ``knot_times``/``knot_positions`` include the two virtual
    knots (second and second-to-last); ``via_times`` are the times of the real via-points.

    ``stats`` (from :func:`cubearm.plan`): ``solver``, ``iterations`` (of the attempt returned),
    ``iterations_all_attempts``, ``evaluations``, ``message``, ``wall_time_s``, ``solve_time_s``,
    ``check_time_s``, ``repair_scale`` (the uniform slow-down, 1 if none),
    ``objective_before_repair``, ``current_mode`` (``candidates``, ``candidates (restarted)``,
    ``dense`` or ``dense (fallback from candidates)``) and ``t_star`` (s).
    """

    robot: Robot
    via_points: Array
    h: Array
    limits: Limits
    current_limit: float | None
    kT: float
    kJ: float
    abs_torque: bool = True
    objective: float = float("nan")
    stats: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.h = np.asarray(self.h, dtype=np.float64)
        self._s = _native.Spline(np.ascontiguousarray(self.via_points, dtype=np.float64), self.h.tolist())

    def retimed(self, h: ArrayLike, objective: float = float("nan")) -> "Trajectory":
        """The same via-points, limits and settings with interval lengths ``h`` (s)."""
        return dataclasses.replace(self, h=np.asarray(h, dtype=np.float64), objective=objective, stats={})

    # -- shape of the trajectory ----------------------------------------------------------------
    @property
    def knot_times(self) -> Array:
        """Knot times (virtual knots included), s, (m + 3,)."""
        return np.asarray(self._s.knot_times)

    @property
    def knot_positions(self) -> Array:
        """Knot positions (virtual knots included), rad, (m + 3, 6)."""
        return np.asarray(self._s.knot_positions)

    @property
    def via_times(self) -> Array:
        """Times of the real via-points, s, (m + 1,)."""
        t = self.knot_times
        return np.concatenate([[t[0]], t[2:-2], [t[-1]]])

    @property
    def duration(self) -> float:
        """Total duration, s."""
        return float(self._s.duration)

    def integrated_squared_jerk(self) -> Array:
        """integral(jerk_j^2) dt per joint, rad^2/s^5."""
        return np.asarray(self._s.squared_jerk())

    def sample(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """Position (rad), velocity (rad/s), acceleration (rad/s^2), jerk (rad/s^3) at times
        ``t`` (s), each (k, 6) (or (6,) for a scalar ``t``); at rest outside [0, duration]."""
        ta = np.asarray(t, dtype=np.float64)
        out = self._s.sample(np.atleast_1d(ta).ravel().tolist())
        if ta.ndim == 0:
            return tuple(np.asarray(o)[0] for o in out)  # type: ignore[return-value]
        return tuple(np.asarray(o) for o in out)  # type: ignore[return-value]

    def current(self, t: ArrayLike) -> tuple[Array, Array]:
        """Predicted total motor current at times ``t`` (s), A: the Igap + velocity part
        (the paper's dash-dot line) and the total with the torque term (dashed line)."""
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64)).ravel()
        v, tot = _native.spline_current(self.robot._r, self._s, ta.tolist(), self.abs_torque)
        return np.asarray(v), np.asarray(tot)

    @property
    def t_star(self) -> Array:
        """The paper's t*_i: per interval, where the weighted velocity sum peaks, s, (m + 2,)."""
        return np.array([t for t, _, _ in _native.spline_t_star(self.robot._r, self._s)])

    def check(self, rate_hz: float = 1000.0) -> dict[str, Any]:
        """Dense check at ``rate_hz``: the largest ratio to every limit (<= 1 passes), joint by
        joint for velocity, acceleration, jerk and position (position: distance from the range's
        centre over its half-width), and the full current (with |torque|) over its limit."""
        _bounds.samples("rate_hz", rate_hz, self.duration, joints=self.via_points.shape[1])
        lim = self.current_limit if self.current_limit is not None else 1e9
        d = dict(_native.spline_dense_check(self.robot._r, self._s, self.limits.native(), lim, float(rate_hz)))
        if self.current_limit is None:
            d["current"] = 0.0
        return d

    def check_collisions(self, env: Any = None, margin: float = 0.005, v_max: ArrayLike | None = None) -> Any:
        """The collision check along the whole trajectory (see :func:`cubearm.check_collisions`):
        samples close enough that no box point moves more than ``margin / 2`` (m) between two."""
        from .collision import check_collisions

        return check_collisions(self, env, margin, v_max)

    # -- files ----------------------------------------------------------------------------------
    def to_csv(self, path: str, rate_hz: float = 100.0) -> None:
        """Writes time, q, qd, qdd, qddd of every joint and the predicted current, sampled at
        ``rate_hz``, SI units; written whole or not at all."""
        _bounds.samples("rate_hz", rate_hz, self.duration, joints=1, cap=_bounds.MAX_CSV_ROWS)
        t = np.arange(0.0, self.duration, 1.0 / rate_hz)
        t = np.append(t, self.duration)
        q, qd, qdd, qddd = self.sample(t)
        iv, it = self.current(t)
        cols = ["t"] + [f"{n}{j}" for n in ("q", "qd", "qdd", "qddd") for j in range(1, 7)] + ["current_velocity", "current_total"]
        data = np.column_stack([t, q, qd, qdd, qddd, iv, it])
        lines = [",".join(cols)] + [",".join(f"{v:.10g}" for v in row) for row in data]
        write_atomic(path, "\n".join(lines) + "\n")

    def to_json(self) -> str:
        """Knots, h, via-points, limits and settings as JSON; :meth:`from_json` loads it back."""
        return json.dumps({
            "format": "cubearm-trajectory-1",
            "robot": self.robot.name,
            "via_points": self.via_points.tolist(),
            "h": self.h.tolist(),
            "knot_times": self.knot_times.tolist(),
            "knot_positions": self.knot_positions.tolist(),
            "duration": self.duration,
            "objective": self.objective,
            "settings": {"kT": self.kT, "kJ": self.kJ, "current_limit": self.current_limit,
                         "abs_torque": self.abs_torque},
            "limits": {k: getattr(self.limits, k).tolist() for k in LIMIT_KEYS},
            "stats": {k: v for k, v in self.stats.items() if isinstance(v, (int, float, str, bool, type(None)))},
        }, indent=1)

    @classmethod
    def from_json(cls, text: str, robot: Robot | None = None) -> "Trajectory":
        """A trajectory from :meth:`to_json` output (the robot by name unless given)."""
        try:
            d = json.loads(text)
            if d.get("format") != "cubearm-trajectory-1":
                raise InputError("trajectory JSON: format must be 'cubearm-trajectory-1'")
            r = robot if robot is not None else Robot.load(d["robot"])
            s = d["settings"]
            return cls(robot=r, via_points=np.asarray(d["via_points"], dtype=np.float64),
                       h=np.asarray(d["h"], dtype=np.float64),
                       limits=Limits.from_robot(r, d["limits"]), current_limit=s["current_limit"],
                       kT=s["kT"], kJ=s["kJ"], abs_torque=s.get("abs_torque", True),
                       objective=d.get("objective", float("nan")), stats=d.get("stats", {}))
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            if isinstance(e, InputError):
                raise
            raise InputError(f"trajectory JSON: malformed ({type(e).__name__}: {e})") from None


__all__ = ["Trajectory"]

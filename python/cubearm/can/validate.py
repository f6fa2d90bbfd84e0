"""The check a trajectory passes before it moves an arm: :func:`validate_for_motion`.

A trajectory file carries the limits it was planned under, but a file can be edited, planned with
overridden limits or for another arm; so before the first motion command the trajectory is checked
again against the robot that will move, never against the limits stored with it:

1. the joint count, and every interval length within the planner's range ``[H_MIN, H_MAX]``;
2. every via-point within the robot's position limits;
3. at ``rate_hz`` (1 kHz by default) over the whole trajectory: velocity, acceleration and jerk of
   every joint within the robot's limits (times ``scale``, for a slow move), positions within the
   joint limits, joint torques (inverse dynamics) within each module's ``max_torque``, each
   module's motor current within its ``max_current`` and the total within ``current_limit``;
4. no collision of the robot's boxes with each other or with the environment boxes (``env``),
   with the margin, by the sweep that misses nothing between samples.

A failure raises :class:`~cubearm.can.errors.TrajectoryRefused` naming the limit, the joint and the
time of the worst violation; a pass returns a :class:`MotionCheck` with the ratios. The ratios come
from :meth:`cubearm.Trajectory.check` (with the robot's limits); the time and joint of a violation
are located here on the same grid (one function, :func:`_worst`, to be replaced by the dense
check's own report once it gives them).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _bounds, _native
from ..collision import Box, CollisionCheck, check_collisions
from ..limits import Limits
from ..plan import CHECK_TOL, H_MAX, H_MIN
from ..trajectory import Trajectory
from ..robot import Robot
from .errors import TrajectoryRefused

Array = NDArray[np.float64]

#: The paper's total current limit, A (30 A supply less the 5 A model error it observed).
SUPPLY_LIMIT = 25.0

_UNITS = {"velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3", "torque": "N m",
          "module current": "A"}


@dataclass(frozen=True)
class MotionCheck:
    """A trajectory that passed :func:`validate_for_motion`.

    Attributes:
        trajectory: the trajectory as checked (on the robot that moves).
        robot: that robot. ratios: per family (``velocity``, ``acceleration``, ``jerk``,
            ``position``, ``torque``, ``module current``) the largest ratio to its limit per joint
            (<= 1), and ``current`` the total current's ratio (0 without a limit).
        collision: the collision sweep. environment: the environment boxes it used. margin: m.
        rate_hz, samples: the grid of the limit check. scale: the fraction of the limits checked.
    """

    trajectory: Trajectory
    robot: Robot
    ratios: dict[str, Any]
    collision: CollisionCheck
    environment: list[Box] = field(default_factory=list)
    margin: float = 0.005
    rate_hz: float = 1000.0
    samples: int = 0
    scale: float = 1.0

    def summary(self) -> str:
        worst = max(((k, float(np.max(v))) for k, v in self.ratios.items()), key=lambda kv: kv[1])
        env = f"{sum(len(b.center) for b in self.environment)} environment boxes" if self.environment else "no environment"
        return (f"checked against {self.robot.name} at {self.rate_hz:g} Hz ({self.samples} samples): largest ratio "
                f"{worst[1]:.3f} ({worst[0]}); {self.collision} with {env}")


def _refuse(message: str, limit: str, joint: int | None = None, t: float | None = None,
            value: float | None = None, bound: float | None = None) -> TrajectoryRefused:
    return TrajectoryRefused(f"refused before any motion: {message}", limit=limit, joint=joint, t=t,
                             value=value, bound=bound)


def _grid(duration: float, rate_hz: float, joints: int) -> Array:
    n = _bounds.samples("rate_hz", rate_hz, duration, joints=joints)
    t = np.arange(n - 1, dtype=np.float64) / rate_hz if n > 1 else np.zeros(0)
    return np.append(t[t < duration], duration)


def _worst(ratio: Array) -> tuple[int, int, float]:
    """(sample, joint, ratio) of the largest entry of a (samples, joints) ratio array."""
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return int(k), int(j), float(ratio[k, j])


def _on_robot(traj: Trajectory, robot: Robot, current_limit: float | None, scale: float) -> Trajectory:
    """The trajectory's spline on ``robot`` with the robot's limits (times ``scale`` for the
    velocity, acceleration and jerk) and the run's current limit, |torque| in the current."""
    lim = Limits.from_robot(robot)
    if scale != 1.0:
        lim = dataclasses.replace(lim, velocity=lim.velocity * scale, acceleration=lim.acceleration * scale,
                                  jerk=lim.jerk * scale)
    return traj.replace(robot=robot, limits=lim, current_limit=current_limit, abs_torque=True, stats={})


def validate_for_motion(
    traj: Trajectory,
    robot: Robot,
    env: Any = None,
    *,
    margin: float = 0.005,
    current_limit: float | None = SUPPLY_LIMIT,
    rate_hz: float = 1000.0,
    scale: float = 1.0,
) -> MotionCheck:
    """Checks ``traj`` against ``robot`` (see the module docstring) before it moves the arm.

    Args:
        traj: the trajectory (its stored limits are ignored).
        robot: the robot that will move.
        env: environment boxes (:class:`cubearm.Box` or a list of them), base frame, or None.
        margin: collision margin, m (> 0).
        current_limit: total motor current limit, A, or None for no total limit (the per-module
            ``max_current`` limits hold regardless).
        rate_hz: rate of the limit check, Hz.
        scale: fraction of the velocity, acceleration and jerk limits to hold (e.g. a slow move).

    Returns:
        The :class:`MotionCheck`.

    Raises:
        TrajectoryRefused: naming the limit, joint and time of the worst violation.
        InputError: bad arguments (margin, rate, scale, current limit, boxes).
    """
    margin = _bounds.SWEEP_MARGIN_M.check(margin, "margin")
    rate = _bounds.RATE_HZ.check(rate_hz, "rate_hz")
    scale = _bounds.FRACTION.check(scale, "scale")
    if current_limit is not None:
        current_limit = _bounds.Range(0.0, 1e4, "A", lo_open=True).check(current_limit, "current_limit")
    dof = robot.dof
    via = np.asarray(traj.via_points, dtype=np.float64)
    if via.ndim != 2 or via.shape[1] != dof:
        raise _refuse(f"the trajectory has {via.shape[-1]} joints, the robot {robot.name!r} {dof}", "robot")
    h = np.asarray(traj.h, dtype=np.float64)
    for i, hi in enumerate(h):
        if not (math.isfinite(hi) and H_MIN * (1 - 1e-12) <= hi <= H_MAX * (1 + 1e-12)):
            raise _refuse(f"interval {i + 1} lasts {hi:g} s, outside the planner's range [{H_MIN:g}, {H_MAX:g}] s",
                          "interval", value=float(hi), bound=H_MAX if hi > H_MAX else H_MIN)
    lo, hi_ = robot.q_min, robot.q_max
    for k, q in enumerate(via):
        for j in range(dof):
            if not lo[j] <= q[j] <= hi_[j]:
                raise _refuse(f"via-point {k}: joint {j + 1} at {math.degrees(q[j]):.3f} deg is outside its limits "
                              f"[{math.degrees(lo[j]):.1f}, {math.degrees(hi_[j]):.1f}] deg", "via-point",
                              joint=j + 1, value=float(q[j]), bound=float(hi_[j] if q[j] > hi_[j] else lo[j]))
    tr = _on_robot(traj, robot, current_limit, scale)
    t = _grid(tr.duration, rate, dof)
    dense = tr.check(rate)
    ratios: dict[str, Any] = {k: np.asarray(dense[k], dtype=np.float64)
                              for k in ("velocity", "acceleration", "jerk", "position")}
    ratios["current"] = float(dense["current"]) if current_limit is not None else 0.0
    q, qd, qdd, qddd = tr.sample(t)
    tau = robot.rnea(q, qd, qdd)
    cur = np.asarray(_native.motor_currents(robot._r, np.ascontiguousarray(qd), np.ascontiguousarray(tau)))
    lim = tr.limits
    per_sample = {
        "velocity": (np.abs(qd), lim.velocity),
        "acceleration": (np.abs(qdd), lim.acceleration),
        "jerk": (np.abs(qddd), lim.jerk),
        "torque": (np.abs(tau), robot.actuator("max_torque")),
        "module current": (cur, robot.actuator("max_current")),
    }
    for name, (val, bound) in per_sample.items():
        r = val / bound
        ratios.setdefault(name, r.max(axis=0))
        k, j, worst = _worst(r)
        if max(worst, float(np.max(ratios[name]))) > 1 + CHECK_TOL:
            of = f" ({100 * scale:g}% of the robot's)" if scale != 1.0 and name in ("velocity", "acceleration", "jerk") else ""
            raise _refuse(f"{name} limit of joint {j + 1}{of} exceeded by {100 * (worst - 1):.3g}% at t = {t[k]:.4f} s "
                          f"({val[k, j]:.6g} > {bound[j]:.6g} {_UNITS[name]})", name, joint=j + 1, t=float(t[k]),
                          value=float(val[k, j]), bound=float(bound[j]))
    pr = np.maximum(q - hi_, lo - q) / ((hi_ - lo) / 2)  # > 0 outside, relative as check()'s ratio - 1
    k, j, worst = _worst(pr)
    if worst > CHECK_TOL or float(np.max(ratios["position"])) > 1 + CHECK_TOL:
        b = hi_[j] if q[k, j] > hi_[j] else lo[j]
        raise _refuse(f"position limit of joint {j + 1} left between via-points at t = {t[k]:.4f} s "
                      f"({math.degrees(q[k, j]):.3f} deg, limit {math.degrees(b):.1f} deg)", "position",
                      joint=j + 1, t=float(t[k]), value=float(q[k, j]), bound=float(b))
    if current_limit is not None:
        _, total = tr.current(t)
        k = int(np.argmax(total))
        if total[k] > current_limit * (1 + CHECK_TOL) or ratios["current"] > 1 + CHECK_TOL:
            raise _refuse(f"total current limit exceeded by {100 * (total[k] / current_limit - 1):.3g}% at "
                          f"t = {t[k]:.4f} s ({total[k]:.3f} A > {current_limit:g} A)", "current",
                          t=float(t[k]), value=float(total[k]), bound=current_limit)
    boxes = _env_list(env)
    col = check_collisions(tr, boxes or None, margin)
    if not col.ok:
        assert col.t is not None and col.q is not None
        raise _refuse(f"collision at t = {col.t:.4f} s: {col.pair} (margin {1e3 * margin:g} mm, "
                      f"q = {np.degrees(col.q).round(2).tolist()} deg)", "collision", t=col.t)
    return MotionCheck(trajectory=tr, robot=robot, ratios=ratios, collision=col, environment=boxes, margin=margin,
                       rate_hz=rate, samples=len(t), scale=scale)


def _env_list(env: Any) -> list[Box]:
    if env is None:
        return []
    if isinstance(env, Box):
        return [env]
    return list(env)


__all__ = ["validate_for_motion", "MotionCheck", "SUPPLY_LIMIT"]

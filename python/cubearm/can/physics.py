"""Physics backends of the simulated arm: what the modules' joints do under their commands.

A backend is any object with

* ``reset(t, q, qd=None)``: set the time (s) and the joint state,
* ``step(t, commands) -> (q, qd, current)``: advance from its time to ``t`` (s) with one
  :class:`ModuleCommand` per joint held constant over the step, and return joint positions
  (rad), velocities (rad/s) and motor currents (A), each shape (6,).

The default physics of :class:`~cubearm.can.sim.SimulatedArm` is the Rust PowerCube plant
(:class:`~cubearm.can.plant_backend.PowerCubeBackend`): the same rigid-body arm, ramp generators,
servos and thresholds as :func:`cubearm.simulate.simulate`, so a run over the simulated bus and a
direct simulation are one physics.

:class:`KinematicBackend` is for what the plant does not model: modules on a bench in current
mode (the first phase of :mod:`cubearm.identify`). Each module follows its ramp command exactly
(accelerate at the ramp acceleration toward the target up to the ramp velocity, decelerate to
stop at the target; an acceleration below the modules' smallest, 0.04 rad/s^2, is not taken, as
in the plant), and the current is the core's motor model (:func:`cubearm._native.motor_currents`,
the one formula) with ``tau`` from ``robot.rnea(q, qd, qdd)`` (or ``robot.gravity(q)``).

Deterministic: no randomness here (sensor noise is the simulated modules' business).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _native
from ..errors import InputError
from ..robot import Robot

Array = NDArray[np.float64]

MODES = ("hold", "ramp", "step", "velocity", "current", "halt", "brake")

MIN_ACCELERATION = 0.04
"""The modules' smallest acceleration, rad/s^2 (paper V-D; the plant's ``MIN_ACCELERATION``):
a smaller ramp or velocity-mode acceleration is not taken (the velocity does not change)."""


@dataclass
class ModuleCommand:
    """What one module is doing, as its controller sees it.

    ``mode``: ``hold`` (stand still), ``ramp`` (to ``target`` with ``velocity`` and
    ``acceleration`` limits), ``step`` (reach ``target`` at time ``step_end``), ``velocity``
    (reach ``velocity`` with ``acceleration``), ``current`` (motor current ``current``, A),
    ``halt`` / ``brake`` (decelerate with ``acceleration`` to rest, then hold).
    """

    mode: str = "hold"
    target: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0
    current: float = 0.0
    step_end: float = 0.0


class PhysicsBackend(Protocol):
    def reset(self, t: float, q: ArrayLike, qd: ArrayLike | None = None) -> None: ...

    def step(self, t: float, commands: Sequence[ModuleCommand]) -> tuple[Array, Array, Array]: ...


def ramp_step(p: float, v: float, target: float, vmax: float, amax: float, h: float) -> tuple[float, float, float]:
    """One step of length ``h`` of a trapezoidal ramp toward ``target``: returns the new
    position, velocity and the (mean) acceleration over the step. Lands exactly on the target."""
    d = target - p
    if d == 0.0 and v == 0.0:
        return p, 0.0, 0.0
    dirn = 1.0 if d > 0 else (-1.0 if d < 0 else -math.copysign(1.0, v))
    if v * dirn < 0:  # moving away from the target: brake (then come back)
        a = dirn * amax
        return p + v * h + 0.5 * a * h * h, v + a * h, a
    sp, dist = abs(v), abs(d)
    sp_next = min(sp + amax * h, vmax) if sp <= vmax else max(sp - amax * h, vmax)
    dist_next = dist - 0.5 * (sp + sp_next) * h
    if sp_next * sp_next / (2.0 * amax) >= dist_next:  # brake so as to stop on the target
        if dist <= 1e-12:
            return target, 0.0, 0.0
        ab = sp * sp / (2.0 * dist)
        if sp <= ab * h or ab <= 0.0:
            return target, 0.0, (-dirn * sp / h if h > 0 else 0.0)
        return p + dirn * (sp * h - 0.5 * ab * h * h), dirn * (sp - ab * h), -dirn * ab
    if sp < vmax:
        t1 = min(h, (vmax - sp) / amax)
        sp2 = sp + amax * t1
        p2 = p + dirn * (sp * t1 + 0.5 * amax * t1 * t1 + sp2 * (h - t1))
        return p2, dirn * sp2, dirn * amax * t1 / h
    if sp > vmax:
        t1 = min(h, (sp - vmax) / amax)
        sp2 = sp - amax * t1
        p2 = p + dirn * (sp * t1 - 0.5 * amax * t1 * t1 + sp2 * (h - t1))
        return p2, dirn * sp2, -dirn * amax * t1 / h
    return p + v * h, v, 0.0


def _const_acc_to(p: float, v: float, goal: float, amax: float, h: float) -> tuple[float, float, float]:
    """Constant acceleration ``amax`` from velocity v toward ``goal``, then constant velocity,
    over h: exact (position, velocity, mean acceleration)."""
    dv = goal - v
    if dv == 0.0:
        return p + v * h, v, 0.0
    a = math.copysign(amax, dv)
    t1 = abs(dv) / amax
    if t1 >= h:
        return p + v * h + 0.5 * a * h * h, v + a * h, a
    return p + v * t1 + 0.5 * a * t1 * t1 + goal * (h - t1), goal, dv / h


class KinematicBackend:
    """Each module follows its command exactly; currents from the paper's motor model.

    Args:
        robot: the arm (limits, gear ratios and, unless given, the motor parameters).
        igap, kb, km: the "true" motor parameters of the simulated modules, (6,) (default:
            the robot file's), A, s A / rad (motor side), A / N m (motor side).
        load_robot: the robot whose dynamics load the motors (e.g. ``robot.with_payload``);
            default ``robot``.
        loaded: False models unloaded modules (no joint torque), as the paper's constant-current
            tests; settable at any time (:attr:`loaded`).
        torque: ``"rnea"`` (tau = rnea(q, qd, qdd)) or ``"gravity"`` (tau = gravity(q)).
        dt: largest integration step near a ramp's target, s (elsewhere the motion is
            integrated in closed form).
        current_time_constant: time constant of the velocity in current mode, s.
        min_acceleration: the smallest ramp acceleration a module takes (paper-notes: about
            0.04 rad/s^2); a smaller one is not taken (the velocity stays), as in the plant.

    In current mode an unloaded module settles at the motor velocity
    ``sign(I) * max(0, |I| - igap) / kb`` (so that the motor model holds); a loaded one
    (crudely) at ``max(0, |I| - igap - km |tau_g| / G) / kb``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        igap: ArrayLike | None = None,
        kb: ArrayLike | None = None,
        km: ArrayLike | None = None,
        load_robot: Robot | None = None,
        loaded: bool = True,
        torque: str = "rnea",
        dt: float = 5e-4,
        current_time_constant: float = 0.03,
        min_acceleration: float = MIN_ACCELERATION,
    ) -> None:
        if torque not in ("rnea", "gravity"):
            raise InputError(f"torque must be 'rnea' or 'gravity', got {torque!r}")
        self.robot = robot
        self.load_robot = load_robot if load_robot is not None else robot
        self.loaded = loaded
        self.torque = torque
        self.dt = float(dt)
        self.tau_m = float(current_time_constant)
        self.min_acceleration = float(min_acceleration)
        self.gear = robot.actuator("gear_ratio")
        self.igap = np.asarray(robot.actuator("igap") if igap is None else igap, dtype=float).copy()
        self.kb = np.asarray(robot.actuator("kb") if kb is None else kb, dtype=float).copy()
        self.km = np.asarray(robot.actuator("km") if km is None else km, dtype=float).copy()
        self.v_max = robot.actuator("max_velocity")
        self.a_max = robot.actuator("max_acceleration")
        self.i_max = robot.actuator("max_current")
        self.t = 0.0
        self.q = np.zeros(6)
        self.qd = np.zeros(6)
        self.qdd = np.zeros(6)

    def reset(self, t: float, q: ArrayLike, qd: ArrayLike | None = None) -> None:
        self.t = float(t)
        self.q = np.array(q, dtype=float).reshape(6).copy()
        self.qd = np.zeros(6) if qd is None else np.array(qd, dtype=float).reshape(6).copy()
        self.qdd = np.zeros(6)

    def joint_torque(self) -> Array:
        """Joint torques (N m) that load the motors now (zero when unloaded)."""
        if not self.loaded:
            return np.zeros(6)
        if self.torque == "gravity":
            return self.load_robot.gravity(self.q)
        return self.load_robot.rnea(self.q, self.qd, self.qdd)

    def currents(self, commands: Sequence[ModuleCommand] | None = None) -> Array:
        """Motor currents now: the commanded current in current mode, else the motor model."""
        cur = np.asarray(_native.motor_currents(self.robot._r, np.ascontiguousarray(self.qd),
                                                np.ascontiguousarray(self.joint_torque()),
                                                self.igap.tolist(), self.kb.tolist(), self.km.tolist()))
        if commands is not None:
            for j, c in enumerate(commands):
                if c.mode == "current":
                    cur[j] = math.copysign(min(abs(c.current), self.i_max[j]), c.current)
        return cur

    def _current_mode_velocity(self, j: int, current: float, tau_g: float) -> float:
        i = min(abs(current), self.i_max[j])
        excess = i - self.igap[j] - (self.km[j] * abs(tau_g) / self.gear[j] if self.loaded else 0.0)
        w = max(0.0, excess) / self.kb[j]  # motor side, rad/s
        return math.copysign(min(w / self.gear[j], self.v_max[j]), current)

    def step(self, t: float, commands: Sequence[ModuleCommand]) -> tuple[Array, Array, Array]:
        span = float(t) - self.t
        if span > 0:
            tau_g = None
            if self.loaded and any(c.mode == "current" for c in commands):
                tau_g = self.load_robot.gravity(self.q)
            for j, c in enumerate(commands):
                tg = 0.0 if tau_g is None else float(tau_g[j])
                self.q[j], self.qd[j], self.qdd[j] = self._joint(j, c, float(self.q[j]), float(self.qd[j]), self.t, span, tg)
            self.t = float(t)
        return self.q.copy(), self.qd.copy(), self.currents(commands)

    def _taken(self, j: int, acceleration: float) -> float:
        """The acceleration module ``j`` applies: at most its maximum, 0 below the smallest."""
        a = min(abs(acceleration), float(self.a_max[j]))
        return 0.0 if a < self.min_acceleration else a

    def _joint(self, j: int, c: ModuleCommand, p: float, v: float, t0: float, span: float, tau_g: float) -> tuple[float, float, float]:
        """Joint ``j`` over ``span`` s from (p, v) at time t0: exact closed forms where the
        motion has one, steps of at most :attr:`dt` near a ramp's target."""
        m = c.mode
        if m == "hold":
            return p, 0.0, 0.0
        if m == "current":
            goal = self._current_mode_velocity(j, c.current, tau_g)
            e = math.exp(-span / self.tau_m)
            p2 = p + goal * span + (v - goal) * self.tau_m * (1.0 - e)
            v2 = goal + (v - goal) * e
            return p2, v2, (v2 - v) / span
        if m in ("velocity", "halt", "brake"):
            if m == "velocity":
                amax = self._taken(j, c.acceleration)
                goal = max(-self.v_max[j], min(self.v_max[j], c.velocity))
                if amax == 0.0:
                    return p + v * span, v, 0.0
            else:
                amax = self.a_max[j] if c.acceleration <= 0 else min(c.acceleration, self.a_max[j])
                goal = 0.0
            return _const_acc_to(p, v, goal, amax, span)
        if m == "step":
            n = max(1, math.ceil(span / self.dt - 1e-9))
            h = span / n
            v0 = v
            for k in range(n):
                remaining = c.step_end - (t0 + k * h)
                if remaining > h:
                    vg = max(-self.v_max[j], min(self.v_max[j], (c.target - p) / remaining))
                    p, v = p + vg * h, vg
                else:
                    p, v = c.target, 0.0
            return p, v, (v - v0) / span
        # ramp
        amax = self._taken(j, c.acceleration)
        vmax = min(max(c.velocity, 0.0), self.v_max[j])
        if amax == 0.0:  # not taken: the velocity stays
            return p + v * span, v, 0.0
        d = c.target - p
        if d == 0.0 and v == 0.0:
            return p, 0.0, 0.0
        top = max(abs(v), vmax)
        if v * d >= 0 and abs(d) > top * top / (2.0 * amax) + top * span + 1e-9:
            # far from the target, moving toward it or at rest: accelerate / slow to vmax, cruise
            s = 1.0 if d > 0 else -1.0
            return _const_acc_to(p, v, s * vmax, amax, span)
        n = max(1, math.ceil(span / self.dt - 1e-9))
        h = span / n
        v0 = v
        for _ in range(n):
            p, v, _a = ramp_step(p, v, c.target, vmax, amax, h)
        return p, v, (v - v0) / span

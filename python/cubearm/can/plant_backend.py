"""The rigid-body PowerCube arm (Rust, :mod:`cubearm.simulate`'s ``powercube`` plant) as the
physics of the simulated CAN modules, so a run over the simulated bus and
:func:`cubearm.simulate.simulate` share the ramp generators, servos and thresholds.

Each module's command (:class:`~cubearm.can.physics.ModuleCommand`) becomes an extended ramp
for that module's ramp generator, which its servo tracks against the arm's dynamics, or, in
current mode, the motor current the module drives (the core's motor model as a torque source;
on the bench, :attr:`PowerCubeBackend.loaded` False, the velocity goes to the motor model's
unloaded velocity with a first-order time constant). The modules report the true positions and
velocities (the simulated modules add their own sensor noise) and the motor current per module.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _native
from ..robot import Robot
from .errors import CanError
from .physics import ModuleCommand

Array = NDArray[np.float64]


class PowerCubeBackend:
    """Physics backend: the arm's rigid-body dynamics driven by the modules' ramp generators
    and servos, or by their currents in current mode (1 ms steps in Rust), with the paper's
    thresholds (smallest velocity and acceleration) as in :func:`cubearm.simulate.simulate`.

    Args:
        robot: the arm whose dynamics load the modules (e.g. ``robot.with_payload(...)`` for a
            test mass); needs its motor model.
        seed: seeds the plant's randomness.
        clean: drops the thresholds.
        igap, kb, km: the "true" motor parameters of the simulated modules, (dof,) each, A,
            s A / rad and A / N m (motor side); default the robot file's.
        loaded: False puts the modules on the bench (no joint torque, the paper's constant-current
            tests); settable at any time (:attr:`loaded`).

    Encoder steps are the simulated modules' ``position_resolution``; the currents are the motor
    model (the commanded current in current mode) without the simulated model error.
    """

    def __init__(
        self,
        robot: Robot,
        seed: int = 0,
        clean: bool = False,
        *,
        igap: ArrayLike | None = None,
        kb: ArrayLike | None = None,
        km: ArrayLike | None = None,
        loaded: bool = True,
    ) -> None:
        self.robot = robot
        n = robot.dof
        motor = {k: None if v is None else np.asarray(v, dtype=float).tolist() for k, v in (("igap", igap), ("kb", kb), ("km", km))}
        self._arm = _native.PowerCubeArm(robot._r, [0.0] * n, int(seed), bool(clean), **motor)
        if not loaded:
            self._arm.set_loaded(False)
        self._t0 = 0.0
        self._last: list[ModuleCommand | None] = [None] * n
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.qdd = np.zeros(n)
        self.setpoint = np.zeros(n)
        """The modules' ramp set-points, rad (what their MOTION and RAMP_END bits follow)."""
        self.setpoint_velocity = np.zeros(n)
        """Their velocities, rad/s."""
        self._vmax = robot.actuator("max_velocity")
        self._amax = robot.actuator("max_acceleration")
        self._lo, self._hi = robot.q_min, robot.q_max

    @property
    def loaded(self) -> bool:
        """True while the modules are in the arm; setting False puts them on the bench (and True
        mounts them), at rest where they are."""
        return bool(self._arm.loaded)

    @loaded.setter
    def loaded(self, value: bool) -> None:
        self._arm.set_loaded(bool(value))
        self.qd = np.zeros(self.robot.dof)
        self.setpoint, self.setpoint_velocity = self.q.copy(), np.zeros(self.robot.dof)
        self._last = [None] * self.robot.dof

    def reset(self, t: float, q: ArrayLike, qd: ArrayLike | None = None) -> None:
        """At rest at ``q`` (rad) at time ``t`` (s); an initial velocity is not supported."""
        n = self.robot.dof
        if qd is not None and np.any(np.asarray(qd) != 0):
            raise CanError("the rigid-body backend starts at rest (qd = 0)")
        self.q = np.asarray(q, dtype=np.float64).reshape(n).copy()
        self.qd = np.zeros(n)
        self._arm.reset(self.q.tolist())
        self.setpoint, self.setpoint_velocity = self.q.copy(), np.zeros(n)
        self._t0 = float(t)
        self._last = [None] * n

    def _ramp(self, j: int, c: ModuleCommand, t: float) -> tuple[float, float, float]:
        p, v = float(self.q[j]), float(self.qd[j])
        acc = c.acceleration if c.acceleration > 0 else float(self._amax[j])
        if c.mode == "ramp":
            return c.target, c.velocity, c.acceleration
        if c.mode == "hold":
            return p, float(self._vmax[j]), float(self._amax[j])
        if c.mode == "velocity":
            return (float(self._hi[j]) if c.velocity > 0 else float(self._lo[j])), abs(c.velocity), acc
        if c.mode == "step":
            return c.target, abs(c.target - p) / max(c.step_end - t, 1e-3), float(self._amax[j])
        if c.mode in ("halt", "brake"):
            return p + np.sign(v) * v * v / (2.0 * acc), abs(v), acc
        raise CanError(f"module mode {c.mode!r} is not modelled")

    def step(self, t: float, commands: Sequence[ModuleCommand]) -> tuple[Array, Array, Array]:
        """Advances to ``t`` (s) with these commands: (q rad, qd rad/s, currents A), each (dof,)."""
        t_from = self._t0 + self._arm.time  # the commands hold from the start of the step
        for j, c in enumerate(commands):
            last = self._last[j]
            if last is None or c != last:
                if c.mode == "current":
                    self._arm.command_current(j, float(c.current))
                else:
                    self._arm.command_ramp(j, *self._ramp(j, c, t_from))
                self._last[j] = ModuleCommand(**vars(c))
        qd_before = self.qd
        t_before = self._arm.time
        q, qd, cur = self._arm.advance(t - self._t0)
        self.q, self.qd = np.asarray(q), np.asarray(qd)
        sp, spd = self._arm.set_points()
        self.setpoint, self.setpoint_velocity = np.asarray(sp), np.asarray(spd)
        dt = max(self._arm.time - t_before, 1e-9)
        self.qdd = (self.qd - qd_before) / dt
        return self.q.copy(), self.qd.copy(), np.asarray(cur)

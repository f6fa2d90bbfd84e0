"""What a simulated module is told to do, and the interface of the physics behind the modules.

A backend is any object with

* ``reset(t, q, qd=None)``: set the time (s) and the joint state,
* ``step(t, commands) -> (q, qd, current)``: advance from its time to ``t`` (s) with one
  :class:`ModuleCommand` per joint held constant over the step, and return joint positions
  (rad), velocities (rad/s) and motor currents (A), each shape (dof,).

The physics of :class:`~cubearm.can.sim.SimulatedArm` is the Rust PowerCube plant
(:class:`~cubearm.can.plant_backend.PowerCubeBackend`): the same rigid-body arm, ramp generators,
servos and thresholds as :func:`cubearm.simulate.simulate`, and current mode from the core's
motor model, in the arm or on the bench. There is no second physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

MODES = ("hold", "ramp", "step", "velocity", "current", "halt", "brake")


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

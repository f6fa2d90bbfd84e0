"""A slow, checked move to a trajectory's start: :func:`go_to_start` (``cubearm run --go-to-start``).

A run refuses to start farther than its start tolerance from the trajectory's first point; this
moves the arm there first, as a trajectory of its own: planned rest to rest from the measured
position at a fraction of the velocity, acceleration and jerk limits, checked like any other
(:func:`~cubearm.can.validate.validate_for_motion`, at that fraction, with the collision check),
and tracked under the same supervision, ending within the goal tolerance of the start.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .. import _bounds
from ..limits import Limits
from ..plan import plan
from ..robot import Robot
from .driver import PowerCubeBus
from .loop import RunResult, run_on_bus
from .safety import SafetyGuard
from .supervision import Tolerances
from .validate import SUPPLY_LIMIT, validate_for_motion


def go_to_start(
    driver: PowerCubeBus,
    robot: Robot,
    q_start: ArrayLike,
    *,
    gains: Any,
    fraction: float = 0.2,
    env: Any = None,
    margin: float = 0.005,
    current_limit: float | None = SUPPLY_LIMIT,
    tolerances: Tolerances | None = None,
    module_ids: Sequence[int] | None = None,
    **run: Any,
) -> RunResult | None:
    """Moves the arm from where it stands to ``q_start`` (rad) at ``fraction`` of its limits.

    Args:
        driver, robot, gains: as :func:`~cubearm.can.run_on_bus`.
        q_start: the configuration to reach, rad (dof,).
        fraction: of the velocity, acceleration and jerk limits, in (0, 1] (default 0.2).
        env, margin, current_limit: of the move's collision and limit check.
        tolerances: the run's tolerances (the move must end within ``goal`` of ``q_start``).
        module_ids: module id of each joint.
        run: further options of :func:`~cubearm.can.run_on_bus` (``scheme``, ``state_poll``).

    Returns:
        The move's :class:`~cubearm.can.RunResult`, or None when the arm already stands within
        the start tolerance.

    Raises:
        TrajectoryRefused: the move breaks a limit or collides (nothing moved).
        PlanningError: no move within the limits (e.g. the arm stands outside them).
        SafetyError: a fault during the move (every module halted).
    """
    f = _bounds.FRACTION.check(fraction, "fraction")
    n = robot.dof
    target = np.asarray(q_start, dtype=np.float64).reshape(n)
    tol = tolerances if tolerances is not None else Tolerances.for_robot(robot)
    ids = list(module_ids) if module_ids is not None else (list(driver.modules) or list(range(1, n + 1)))
    guard = SafetyGuard(driver, robot, ids)
    with guard.guarded():  # a failure to read, plan or check halts every module first
        here = np.array([driver.read_position(m) for m in ids])
        for j in range(n):
            guard.check_position(j, here[j])
        if np.all(np.abs(here - target) <= tol.start):
            return None
        lim = Limits.from_robot(robot)
        move = plan(robot, np.array([np.clip(here, robot.q_min, robot.q_max), target]), kT=10.0, kJ=1.0,
                    current_limit=None,
                    limits={"velocity": lim.velocity * f, "acceleration": lim.acceleration * f, "jerk": lim.jerk * f})
        check = validate_for_motion(move, robot, env, margin=margin, current_limit=current_limit, scale=f)
    return run_on_bus(driver, robot, move, gains, move.duration + 0.5, module_ids=ids, validated=check,
                      tolerances=tol, env=env, margin=margin, current_limit=current_limit, guard=guard, **run)


__all__ = ["go_to_start"]

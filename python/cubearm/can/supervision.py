"""What a run watches while the arm moves: :class:`Tolerances`, as ros2_control's
joint_trajectory_controller does (start, path and goal tolerances per joint), plus a check on
reported positions that jump farther than the module could have moved.

* **start**: before the first motion command every joint must be within ``start`` of the
  trajectory's start (else the run is refused; ``cubearm run --go-to-start`` moves there first).
* **path**: at every reading, ``|q - q_ref|`` within ``path`` (the tracking error) or the run stops
  with HALT to every module.
* **jump**: two consecutive readings of a module may differ by at most what its maximum velocity
  allows over the time between them, plus ``jump`` (encoder steps, time-stamp jitter).
* **goal**: after the finish (``finish="hold"``) every joint within ``goal`` of the final position.

The defaults are chosen here for the PowerCube arm (the robot file has no supervision keys yet):
the paper's tracking errors stay below 0.02 rad after a 0.2 s transient, so a 0.05 rad path
tolerance leaves 2.5x headroom and still stops a stalled joint within about 0.1 s at a tenth of
its speed; 0.01 rad (0.57 deg) at the start and the goal is 30 encoder steps of 0.02 deg.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _bounds
from ..errors import InputError

Array = NDArray[np.float64]

START_TOLERANCE = 0.01
"""Default start tolerance, rad."""
PATH_TOLERANCE = 0.05
"""Default path (tracking error) tolerance, rad."""
GOAL_TOLERANCE = 0.01
"""Default goal tolerance, rad."""
JUMP_TOLERANCE = 0.02
"""Default allowance beyond the module's maximum velocity between two readings, rad."""


def _per_joint(name: str, value: Any, dof: int) -> Array:
    a = np.atleast_1d(np.asarray(value, dtype=object))
    if a.ndim != 1 or a.shape[0] not in (1, dof):
        raise InputError(f"{name}: expected one tolerance or {dof} (one per joint), got shape {a.shape}")
    vals = [_bounds.ANGLE_TOL_RAD.check(v, f"{name}[{j}]" if a.shape[0] > 1 else name) for j, v in enumerate(a)]
    return np.full(dof, vals[0]) if len(vals) == 1 else np.array(vals, dtype=np.float64)


@dataclass(frozen=True)
class Tolerances:
    """Per-joint tolerances of a run, rad, each (dof,); see the module docstring."""

    start: Array
    path: Array
    goal: Array
    jump: Array

    @classmethod
    def for_robot(cls, robot: Any, *, start: Any = START_TOLERANCE, path: Any = PATH_TOLERANCE,
                  goal: Any = GOAL_TOLERANCE, jump: Any = JUMP_TOLERANCE) -> "Tolerances":
        """Tolerances for ``robot``: each a number (every joint) or one per joint, rad, in
        :data:`cubearm._bounds.ANGLE_TOL_RAD`.

        Raises:
            InputError: a value that is not a finite angle in (0, pi] rad, or a wrong count.
        """
        n = int(robot.dof)
        return cls(start=_per_joint("start tolerance", start, n), path=_per_joint("path tolerance", path, n),
                   goal=_per_joint("goal tolerance", goal, n), jump=_per_joint("jump tolerance", jump, n))


__all__ = ["Tolerances", "START_TOLERANCE", "PATH_TOLERANCE", "GOAL_TOLERANCE", "JUMP_TOLERANCE"]

"""cubearm: from Cartesian pick-and-place targets to smooth, limit-respecting, power-aware joint
trajectories for serial arms of any number of joints (the paper's 6-DOF PowerCube arm built in), and
their tracking control.

The core is Rust (``cubearm._native``); this package is the public API. SI units everywhere
(rad, m, s, N m, A); degrees only in files and on display.

>>> import cubearm
>>> robot = cubearm.Robot.powercube6()
>>> robot.fk([0, 0, 0, 0, 0, 0])[:3, 3].round(3).tolist()
[0.29, 0.0, 0.987]
"""

from ._native import __version__
from .errors import (
    CubearmError,
    DynamicsError,
    IkError,
    InputError,
    KinematicsError,
    ModelError,
    PlanningError,
)
from .limits import Limits
from .plan import plan
from .trajectory import Trajectory
from .robot import IkStatus, Robot, builtin_names, builtin_toml
from .collision import Box, CollisionCheck, Contact, check_collisions, obb_intersect  # noqa: E402
from .errors import CollisionError  # noqa: E402
from .task_plan import Plan, TargetError, TrajectoryCollisionError, plan_task  # noqa: E402

__all__ = [
    "__version__",
    "Robot",
    "IkStatus",
    "plan",
    "Trajectory",
    "Limits",
    "builtin_names",
    "builtin_toml",
    "CubearmError",
    "ModelError",
    "InputError",
    "KinematicsError",
    "IkError",
    "DynamicsError",
    "PlanningError",
    "CollisionError",
    "Box",
    "Contact",
    "CollisionCheck",
    "check_collisions",
    "obb_intersect",
    "plan_task",
    "Plan",
    "TargetError",
    "TrajectoryCollisionError",
]

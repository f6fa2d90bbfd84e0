"""The cubearm exception hierarchy.

Every error cubearm raises for a user's mistake is a :class:`CubearmError`; its message names the
file, key, joint, limit or pose at fault. The native module raises these same classes.
"""

from __future__ import annotations

from typing import Any


class CubearmError(Exception):
    """Base of every cubearm error. Extra keyword arguments become attributes."""

    def __init__(self, message: str, **attrs: Any) -> None:
        super().__init__(message)
        self.message = message
        for k, v in attrs.items():
            setattr(self, k, v)


class ModelError(CubearmError):
    """A robot file or robot description is malformed: ``origin`` (file) and ``key`` say where."""

    origin: str = ""
    key: str = ""


class InputError(CubearmError, ValueError):
    """An argument has the wrong shape, or holds NaN or infinite numbers."""


class KinematicsError(CubearmError):
    """A kinematics request cannot be met."""


class IkError(KinematicsError):
    """No inverse kinematics solution: ``reason`` is ``out_of_reach`` or ``outside_limits``."""

    reason: str = ""


class DynamicsError(CubearmError):
    """A dynamics computation failed (e.g. a singular mass matrix)."""


class PlanningError(CubearmError):
    """No trajectory meets the limits, or the solver did not converge."""


class CollisionError(CubearmError):
    """A collision query got invalid input (a bad box, margin or velocity bound)."""


__all__ = [
    "CubearmError",
    "ModelError",
    "InputError",
    "KinematicsError",
    "IkError",
    "DynamicsError",
    "PlanningError",
    "CollisionError",
]

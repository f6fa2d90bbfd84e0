"""Per-joint limits a trajectory is planned and checked under, SI units."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError
from .robot import Robot

Array = NDArray[np.float64]

LIMIT_KEYS = ("velocity", "acceleration", "jerk", "position")


@dataclass(frozen=True)
class Limits:
    """Per-joint limits a trajectory is planned and checked under, SI units (``n`` joints).

    Attributes:
        velocity: (dof,) rad/s (m/s for a prismatic joint). acceleration: (dof,) rad/s^2.
        jerk: (dof,) rad/s^3. position: (dof, 2) rad or m, min and max per joint.
    """

    velocity: Array
    acceleration: Array
    jerk: Array
    position: Array

    @classmethod
    def from_robot(cls, robot: Robot, overrides: Mapping[str, ArrayLike] | None = None) -> "Limits":
        """The robot file's limits, with ``overrides`` (keys ``velocity``, ``acceleration``,
        ``jerk``: (dof,); ``position``: (dof, 2)) replacing them."""
        values: dict[str, Array] = {
            "velocity": robot.actuator("max_velocity"),
            "acceleration": robot.actuator("max_acceleration"),
            "jerk": robot.actuator("max_jerk"),
            "position": np.stack([robot.q_min, robot.q_max], axis=1),
        }
        n = len(values["velocity"])
        if overrides is not None and not isinstance(overrides, Mapping):
            raise InputError(f"limits: expected a mapping of limit names to arrays, got {type(overrides).__name__}")
        for k, v in (overrides or {}).items():
            if k not in LIMIT_KEYS:
                raise InputError(f"limits: unknown key {k!r}; known keys: {', '.join(LIMIT_KEYS)}")
            try:
                a = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError):
                raise InputError(f"limits[{k!r}]: expected an array of numbers, got {type(v).__name__}") from None
            want = (n, 2) if k == "position" else (n,)
            if a.shape != want:
                raise InputError(f"limits[{k!r}]: expected shape {want}, got {a.shape}")
            values[k] = a
        for k in ("velocity", "acceleration", "jerk"):
            a = values[k]
            for j in range(n):
                if not (np.isfinite(a[j]) and a[j] > 0):
                    raise InputError(f"limits[{k!r}]: joint {j + 1} must be finite and > 0, got {a[j]}")
        p = values["position"]
        for j in range(n):
            if not (np.all(np.isfinite(p[j])) and p[j, 0] < p[j, 1]):
                raise InputError(f"limits['position']: joint {j + 1} needs finite min < max, got {p[j].tolist()}")
        return cls(**values)

    def native(self) -> tuple[list[float], list[float], list[float], list[float], list[float]]:
        """(velocity, acceleration, jerk, position min, position max) as lists, for ``_native``."""
        return (self.velocity.tolist(), self.acceleration.tolist(), self.jerk.tolist(),
                self.position[:, 0].tolist(), self.position[:, 1].tolist())


__all__ = ["Limits", "LIMIT_KEYS"]

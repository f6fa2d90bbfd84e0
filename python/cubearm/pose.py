"""Poses from and to position + roll-pitch-yaw (the display edge), and the rpy convention."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (rad), as URDF uses."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def matrix_to_rpy(r: ArrayLike) -> NDArray[np.float64]:
    """Roll, pitch, yaw (rad) of a rotation; inverse of :func:`rpy_to_matrix`."""
    m = np.asarray(r, dtype=np.float64)
    sp = np.clip(-m[2, 0], -1.0, 1.0)
    cp = np.hypot(m[0, 0], m[1, 0])
    if cp < 1e-12:
        return np.array([0.0, np.arctan2(sp, cp), np.arctan2(-m[0, 1], m[1, 1])])
    return np.array([np.arctan2(m[2, 1], m[2, 2]), np.arctan2(sp, cp), np.arctan2(m[1, 0], m[0, 0])])


def pose(xyz: ArrayLike, rpy: ArrayLike) -> NDArray[np.float64]:
    """A 4x4 pose from a position (m) and roll-pitch-yaw (rad)."""
    t = np.eye(4)
    t[:3, :3] = rpy_to_matrix(*np.asarray(rpy, dtype=np.float64))
    t[:3, 3] = np.asarray(xyz, dtype=np.float64)
    return t

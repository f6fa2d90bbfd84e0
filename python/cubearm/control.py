"""Tracking control of the joints (the paper's section IV).

Each joint is a double integrator ``z1' = z2, z2' = u``; the tracking error obeys ``e1' = e2,
e2' = v`` with ``u = v + qdd_ref``. The continuous error poles are mapped to discrete ones by
``z = exp(s T)`` and placed for the zero-order-hold model ``A = [[1, T], [0, 1]], B = [T^2/2, T]``
(in Rust). With ``T = 16.4 ms`` and poles ``-8, -10`` rad/s this gives the paper's
``Kd = [69.149, 16.153]`` and poles ``0.877, 0.8487``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import _bounds, _native
from .errors import InputError

#: The paper's mean period between two commands to the same module with six modules, s.
PAPER_PERIOD = 0.0164
#: The paper's continuous closed-loop poles of the error dynamics, 1/s.
PAPER_POLES = (-8.0, -10.0)


@dataclass(frozen=True)
class Gains:
    """A discrete controller design.

    Attributes:
        kd: ``(kd1, kd2)``: 1/s^2 on the position error (rad), 1/s on the velocity error (rad/s).
        poles: the discrete closed-loop poles. period: the sampling period, s.
        poles_continuous: the continuous poles they come from, 1/s.
    """

    kd: tuple[float, float]
    poles: tuple[float, float]
    period: float
    poles_continuous: tuple[float, float]

    def command(self, e: np.ndarray, ed: np.ndarray, qdd_ref: np.ndarray) -> np.ndarray:
        """The paper's input ``u(k) = -kd1 e1(k) - kd2 e2(k) + qdd_ref(k)``, rad/s^2, per joint."""
        return -self.kd[0] * np.asarray(e) - self.kd[1] * np.asarray(ed) + np.asarray(qdd_ref)


def design_gains(T: float = PAPER_PERIOD, poles: Sequence[float] = PAPER_POLES) -> Gains:
    """Discrete pole placement for the sampled double integrator.

    Args:
        T: sampling period, s, in :data:`cubearm._bounds.PERIOD_S` (0.1 ms .. 1 s).
        poles: two continuous poles, 1/s (real, < 0).

    Returns:
        The :class:`Gains`.
    """
    p = [_bounds.number(x, "poles", "1/s") for x in poles]
    if len(p) != 2:
        raise InputError(f"poles: expected 2 continuous poles, got {len(p)}")
    T = _bounds.PERIOD_S.check(T, "T")
    for i, x in enumerate(p):
        if not (np.isfinite(x) and x < 0):
            raise InputError(f"poles[{i}] must be finite and < 0 (a stable pole), got {x}")
    kd, z = _native.design_gains(float(T), (p[0], p[1]))
    return Gains(kd=(kd[0], kd[1]), poles=(z[0], z[1]), period=float(T), poles_continuous=(p[0], p[1]))

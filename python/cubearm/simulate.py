"""Closed-loop runs of the tracking controller against simulated arms (the paper's IV and V).

Plants (in Rust, one interface): ``"ideal"``, the per-joint double integrator with zero-order
hold (the paper's Simulink run, Fig. 3), and ``"powercube"``, the arm's rigid-body dynamics driven
by each module's own ramp generator and servo, with the bus timing (six modules served one after
another, about 16.4 ms a cycle, jitter), encoder quantisation (0.02 deg), the modules' smallest
velocity and acceleration (1.7e-5 rad/s, 0.04 rad/s^2) and the measured current with a model
error (:data:`PAPER_CURRENT_ERROR`, a simulation parameter). Deterministic for a given seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _bounds, _native
from ._io import write_atomic
from .control import PAPER_PERIOD, PAPER_POLES, design_gains
from .errors import InputError
from .trajectory import Trajectory

Array = NDArray[np.float64]

PAPER_CURRENT_ERROR = (2.0, 3.0)
"""The powercube plant's simulated current error, (mean A, amplitude A): -1 A .. +5 A, the range
of the paper's observed "shift between measured and computed currents" (V-D). The core's
``PAPER_CURRENT_ERROR_MEAN`` / ``_AMPLITUDE``."""


@dataclass
class Run:
    """Time-stamped signals of a closed-loop run; rows are control cycles, columns joints.

    Attributes:
        t: when each joint was read, s. q_ref, qd_ref, qdd_ref: the reference at that time.
        q, qd: measured position (rad) and velocity (rad/s). u: the commanded acceleration
        (rad/s^2). current_t, current_measured, current_predicted: the supply current per cycle, A.
        kd, poles, period: the controller.
    """

    plant: str
    t: Array
    q_ref: Array
    qd_ref: Array
    qdd_ref: Array
    q: Array
    qd: Array
    u: Array
    current_t: Array
    current_measured: Array
    current_predicted: Array
    kd: tuple[float, float]
    poles: tuple[float, float]
    period: float
    settings: dict[str, Any] = field(default_factory=dict)

    def errors(self) -> tuple[Array, Array]:
        """Position (rad) and velocity (rad/s) tracking errors, measured minus reference."""
        return self.q - self.q_ref, self.qd - self.qd_ref

    def max_errors_after(self, t0: float) -> tuple[Array, Array]:
        """Largest |position error| and |velocity error| per joint after time ``t0`` (s)."""
        e, ed = self.errors()
        m = self.t >= t0
        n = self.q.shape[1]
        return (np.array([np.abs(e[m[:, j], j]).max() for j in range(n)]),
                np.array([np.abs(ed[m[:, j], j]).max() for j in range(n)]))

    def to_csv(self, path: str) -> None:
        """Writes every signal per cycle (SI units), whole or not at all."""
        cols = []
        data = []
        for name in ("t", "q_ref", "qd_ref", "qdd_ref", "q", "qd", "u"):
            a = getattr(self, name)
            cols += [f"{name}{j + 1}" for j in range(a.shape[1])]
            data.append(a)
        n = self.t.shape[0]
        cur = np.full((n, 2), np.nan)  # NaN where a plant measures no current (the ideal one)
        for c, a in enumerate((self.current_measured, self.current_predicted)):
            k = min(n, len(a))
            cur[:k, c] = a[:k]
        cols += ["current_measured", "current_predicted"]
        m = np.column_stack(data + [cur])
        lines = [",".join(cols)] + [",".join(f"{v:.10g}" for v in row) for row in m]
        write_atomic(path, "\n".join(lines) + "\n")


def simulate(
    trajectory: Trajectory,
    plant: str = "powercube",
    *,
    initial_offset: ArrayLike | None = None,
    seed: int = 0,
    period: float = PAPER_PERIOD,
    poles: Sequence[float] = PAPER_POLES,
    settle: float = 1.0,
    saturation: bool = False,
    adapt_period: bool = False,
    clean: bool = False,
    current_error: tuple[float, float] = PAPER_CURRENT_ERROR,
) -> Run:
    """Tracks ``trajectory`` with the paper's controller on a simulated plant.

    Args:
        trajectory: the reference (from :func:`cubearm.plan`); its robot is simulated.
        plant: ``"powercube"`` (default) or ``"ideal"``.
        initial_offset: added to the start position, rad, (dof,) (Fig. 3: -90 deg on joint 2).
        seed: seeds the bus jitter and the current model error.
        period, poles: the controller design (see :func:`cubearm.control.design_gains`).
        settle: time after the trajectory's end to keep running, s.
        saturation: clip ``u`` at the modules' acceleration and velocity limits.
        adapt_period: redesign the gains for the measured mean period every cycle.
        clean: exact bus slots at ``period`` and, for the powercube plant, no quantisation,
            thresholds or current error.
        current_error: the simulated error of the "measured" supply current of the powercube
            plant, (mean A, amplitude A): a slowly varying offset within mean +- amplitude. A
            simulation parameter, not a finding: the default, :data:`PAPER_CURRENT_ERROR`, puts
            it where the paper observed it (up to 5 A above the model).

    Returns:
        The :class:`Run`.
    """
    if plant not in ("ideal", "powercube"):
        raise InputError(f"plant must be 'ideal' or 'powercube', got {plant!r}")
    n = trajectory.robot.dof
    try:
        off = np.zeros(n) if initial_offset is None else np.asarray(initial_offset, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(f"initial_offset: expected numbers ({e})") from None
    if off.shape != (n,):
        raise InputError(f"initial_offset: expected shape ({n},), got {off.shape}")
    if not np.all(np.isfinite(off)):
        raise InputError(f"initial_offset: expected {n} finite values (rad), got {off.tolist()}")
    settle = _bounds.SETTLE_S.check(settle, "settle")
    seed = _bounds.integer(seed, "seed")
    ce = (_bounds.number(current_error[0], "current_error[0]", "A"), _bounds.number(current_error[1], "current_error[1]", "A"))
    g = design_gains(period, poles)  # validates period and poles
    d = _native.simulate(trajectory.robot._r, trajectory._t, plant, trajectory.duration + settle,
                         float(period), g.poles_continuous, off.tolist(), int(seed), bool(saturation),
                         bool(adapt_period), bool(clean), ce)
    return Run(plant=plant, t=np.asarray(d["t"]), q_ref=np.asarray(d["q_ref"]), qd_ref=np.asarray(d["qd_ref"]),
               qdd_ref=np.asarray(d["qdd_ref"]), q=np.asarray(d["q"]), qd=np.asarray(d["qd"]), u=np.asarray(d["u"]),
               current_t=np.asarray(d["current_t"]), current_measured=np.asarray(d["current_measured"]),
               current_predicted=np.asarray(d["current_predicted"]), kd=tuple(d["kd"]),
               poles=tuple(d["poles_discrete"]), period=float(d["period"]),
               settings={"seed": seed, "initial_offset": off.tolist(), "saturation": saturation, "clean": clean,
                         "current_error": None if clean else ce})

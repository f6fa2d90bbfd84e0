"""Figures 3, 4 and 5: tracking from an initial error, tracking errors and current, accelerations."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..simulate import Run  # noqa: E402
from ._png import save  # noqa: E402


def fig3(run: Run, path: str | Path, joint: int = 1, t_max: float = 8.0) -> Path:
    """Joint ``joint`` (0-based; the paper shows joint 2) tracking its reference from an initial
    error: position and velocity, reference and measured, over the first ``t_max`` s."""
    m = run.t[:, joint] <= t_max
    t = run.t[m, joint]
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax.plot(t, np.degrees(run.q_ref[m, joint]), "--", label="reference")
    ax.plot(t, np.degrees(run.q[m, joint]), label="joint")
    ax.set_ylabel(f"joint {joint + 1} position (deg)")
    ax.legend()
    ax.grid(alpha=0.3)
    ax.set_title(f"Discrete pole placement, {run.plant} plant, Kd = [{run.kd[0]:.3f}, {run.kd[1]:.3f}]")
    bx.plot(t, np.degrees(run.qd_ref[m, joint]), "--", label="reference")
    bx.plot(t, np.degrees(run.qd[m, joint]), label="joint")
    bx.set_ylabel(f"joint {joint + 1} velocity (deg/s)")
    bx.set_xlabel("time (s)")
    bx.legend()
    bx.grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, path)


def fig4(run: Run, path: str | Path) -> Path:
    """Position (line) and velocity (dashed) tracking errors of every joint, and the current drawn
    against the prediction (a plant that measures no current, the ideal one, gets the error
    panel only)."""
    e, ed = run.errors()
    measured = bool(len(run.current_measured)) and bool(np.isfinite(run.current_measured).any())
    if measured:
        fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    else:
        fig, ax = plt.subplots(1, 1, figsize=(9, 4.5))
    n = e.shape[1]
    for j in range(n):
        (line,) = ax.plot(run.t[:, j], e[:, j], lw=1, label=f"joint {j + 1}")
        ax.plot(run.t[:, j], ed[:, j], "--", lw=0.8, color=line.get_color())
    for y in (0.02, -0.02):
        ax.axhline(y, color="k", lw=0.6, ls=":")
    ax.set_ylim(-0.04, 0.04)
    ax.set_ylabel("error: position (rad, line), velocity (rad/s, dashed)")
    ax.legend(ncol=min(n, 8), fontsize=8, loc="upper center")
    ax.grid(alpha=0.3)
    ax.set_title(f"Tracking errors on the {run.plant} plant")
    if not measured:
        ax.set_xlabel("time (s)")
        fig.tight_layout()
        return save(fig, path)
    if len(run.current_measured):
        bx.plot(run.current_t, run.current_measured, lw=1, label="measured (simulated)")
    if len(run.current_predicted):
        bx.plot(run.current_t, run.current_predicted, "--", lw=1, label="predicted")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("current (A)")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, path)


def fig5(run: Run, path: str | Path) -> Path:
    """Reference acceleration and the controller's input acceleration for each joint."""
    n = run.u.shape[1]
    rows = (n + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(10, 2.7 * rows), sharex=True, squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    for j, ax in zip(range(n), axes.ravel()):
        ax.plot(run.t[:, j], run.u[:, j], lw=0.8, label="input u")
        ax.plot(run.t[:, j], run.qdd_ref[:, j], "--", lw=1, label="reference")
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.set_ylabel("rad/s^2")
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("Reference acceleration and control input")
    fig.tight_layout()
    return save(fig, path)

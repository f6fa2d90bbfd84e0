"""Figure 2: the optimized joint trajectories and the predicted current with t*_i marked."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ._png import save  # noqa: E402
from ..trajectory import Trajectory  # noqa: E402


def fig2(traj: Trajectory, path: str | Path, title: str = "") -> Path:
    """Draws each joint's trajectory (deg) with its via-points (triangles) and, below, the
    predicted total current: Igap + velocity part (dash-dot) and with the torque term (dashed),
    each interval's t*_i marked (squares and circles; the paper's class only), and the current
    limit. An arm without a
    motor model gets the joint panel only."""
    t = np.linspace(0.0, traj.duration, max(int(traj.duration * 200), 400))
    q = traj.sample(t)[0]
    n = q.shape[1]
    # the current panel needs the motor model of every joint (an imported arm may have none)
    with_current = traj.robot.has_motor_model
    if with_current:
        fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    else:
        fig, ax = plt.subplots(1, 1, figsize=(9, 4.5))
    vt = traj.via_times
    prismatic = [k == "prismatic" for k in traj.robot.joint_kinds]
    for j in range(n):
        # joint positions in deg (mm for a prismatic joint) at the display edge
        k = 1e3 if prismatic[j] else 180.0 / np.pi
        (line,) = ax.plot(t, k * q[:, j], label=f"joint {j + 1}")
        ax.plot(vt, k * traj.via_points[:, j], "^", color=line.get_color(), ms=6)
    ax.set_ylabel("joint position (deg" + (", mm" if any(prismatic) else "") + ")")
    ax.legend(ncol=min(n, 8), fontsize=8, loc="upper center")
    ax.grid(alpha=0.3)
    ax.set_title(title or f"Optimized trajectory: {traj.duration:.2f} s, objective {traj.objective:.1f}")
    if not with_current:
        ax.set_xlabel("time (s)")
        fig.tight_layout()
        return save(fig, path)
    iv, it = traj.current(t)
    bx.plot(t, iv, "-.", label="Igap + velocity part")
    bx.plot(t, it, "--", label="with torque term")
    if traj.is_paper_class:  # the paper's t*_i exist for its class only
        ts = traj.t_star
        sv, st = traj.current(ts)
        bx.plot(ts, sv, "s", mfc="none", label="t*_i (velocity part)")
        bx.plot(ts, st, "o", mfc="none", label="t*_i (with torque)")
    for x in traj.knot_times:
        bx.axvline(x, color="0.85", lw=0.8, zorder=0)
    if traj.current_limit is not None:
        bx.axhline(traj.current_limit, color="r", lw=1, label=f"limit {traj.current_limit:g} A")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("predicted current (A)")
    bx.legend(fontsize=8, loc="lower right")
    bx.grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, path)

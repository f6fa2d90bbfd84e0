"""The report of ``cubearm plan --out``: report.md and report.html with the plan's numbers,
Figures 1 and 2 and the interactive 3D view of the motion."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .document import write_report
from .view3d import view3d_html


def write_plan_report(out: Path, planned: Any, check: dict[str, Any]) -> tuple[Path, Path]:
    """Writes ``report.md`` and ``report.html`` into ``out`` (fig1.png and fig2.png must be
    there) for a :class:`cubearm.Plan` and its trajectory's dense check ``check``."""
    task, traj = planned.task, planned.trajectory
    st = traj.stats
    dof = traj.via_points.shape[1]
    md = [f"# {task.name}", "",
          f"Robot **{planned.robot.name}**, {len(planned.via_points)} via-points"
          + (f" from {len(task.targets)} Cartesian targets" if task.is_cartesian else "") + ".", "",
          f"Duration **{traj.duration:.3f} s**, objective {traj.objective:.3f} (kT = {traj.kT:g}, kJ = {traj.kJ:g}); "
          f"{st.get('iterations')} solver iterations; uniform slow-down after the dense check x{st.get('repair_scale', 1.0):.5f}.",
          "", "Largest ratio to every limit over the whole trajectory (1 kHz; 1 = at the limit):", "",
          "| limit | " + " | ".join(f"joint {j + 1}" for j in range(dof)) + " |", "|---|" + "---|" * dof]
    for k in ("velocity", "acceleration", "jerk", "position"):
        md.append(f"| {k} | " + " | ".join(f"{v:.4f}" for v in check[k]) + " |")
    limit = "off" if traj.current_limit is None else f"{traj.current_limit:g} A"
    if check["max_current"] is None:  # no motor model: no current to predict
        md += ["", "No predicted current: the arm has no motor model.", ""]
    else:
        md += ["", f"Peak predicted current {check['max_current']:.3f} A at {check['max_current_time']:.2f} s (limit {limit}).", ""]
    col = planned.collision
    if col is not None:
        md += [f"Collision check along the trajectory: {col}.", ""]
    for c in planned.choices:
        md.append(f"- {c.target.name}: {len(c.solutions)} IK solutions within the limits, {int(c.free.sum())} "
                  f"collision-free; chosen {np.degrees(c.q).round(2).tolist()} deg")
    md += ["", "![Figure 1](fig1.png)", "", "![Figure 2](fig2.png)", "", "## The motion in 3D", "",
           "In report.html: the arm's collision boxes and the cell's boxes along the trajectory, with play/pause, "
           "a time slider, the joint values and total current at the shown time, and the first collision (if any) "
           "marked.", "", "<!-- cubearm:view3d -->", ""]
    view = view3d_html(traj, planned.environment, col, title=f"{task.name}: {traj.duration:.2f} s")
    return write_report(out, "\n".join(md), f"cubearm plan: {task.name}", blocks={"view3d": view})

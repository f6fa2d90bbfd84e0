"""Figure 1: the arm and its collision boxes in one configuration, with the environment."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, Sequence, cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from .._io import write_atomic  # noqa: E402
from ..collision import Box, environment  # noqa: E402
from ..robot import Robot  # noqa: E402

#: The six faces of a box as corner indices (corner k has signs of bits 0, 1, 2 for x, y, z).
FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
BODY_COLORS = {"base": "0.45", **{f"link{i + 1}": f"C{i % 10}" for i in range(16)}}


def _faces(corners: np.ndarray) -> list[np.ndarray]:
    return [corners[list(f)] for f in FACES]


def fig1(robot: Robot, q: ArrayLike, path: str | Path, env: Box | Sequence[Box] | None = None,
         title: str = "", margin: float = 0.0, elev: float = 22.0, azim: float = -55.0) -> Path:
    """Draws the arm at ``q`` (rad) as the paper's Figure 1: every collision box of the base and
    the links (one colour per body), the kinematic chain (link frame origins), and the
    environment boxes (grey). Boxes in collision at ``q`` (with ``margin``, m) are outlined in
    red. Equal aspect on all three axes. Returns the path written."""
    qa = np.asarray(q, dtype=np.float64)
    boxes = robot.boxes(qa)
    corners = boxes.vertices()
    env_boxes = environment(env)
    hits = cast("list[Any]", robot.collisions(qa, env_boxes, margin))  # one configuration: one list
    hit_robot = {(c.a_body, c.a_index) for c in hits} | {(c.b_body, c.b_index) for c in hits if c.b_body != "env"}
    hit_env = {c.b_index for c in hits if c.b_body == "env"}

    fig = plt.figure(figsize=(8, 7.5))
    ax = fig.add_subplot(projection="3d")
    seen: set[str] = set()
    for k in range(len(boxes)):
        body = boxes.body[k]
        bad = (body, int(boxes.index[k])) in hit_robot
        pc = Poly3DCollection(_faces(corners[k]), facecolor=BODY_COLORS.get(body, "0.6"), alpha=0.35,
                              edgecolor="red" if bad else "0.15", linewidths=1.6 if bad else 0.4)
        ax.add_collection3d(pc)
        if body not in seen:
            seen.add(body)
            ax.plot([], [], "s", color=BODY_COLORS.get(body, "0.6"), alpha=0.6, label=body)
    all_pts = [corners.reshape(-1, 3)]
    for i, b in enumerate(env_boxes):
        c = b.vertices()[0]
        all_pts.append(c)
        bad = i in hit_env
        ax.add_collection3d(Poly3DCollection(_faces(c), facecolor="0.7", alpha=0.25,
                                             edgecolor="red" if bad else "0.35", linewidths=1.4 if bad else 0.5))
        if b.names[0]:
            ctr = b.center[0]
            ax.text(ctr[0], ctr[1], ctr[2] + 0.5 * b.size[0][2] + 0.01, b.names[0], fontsize=7, color="0.25")
    if env_boxes:
        ax.plot([], [], "s", color="0.7", alpha=0.6, label="environment")
    poses = robot.link_poses(qa)
    chain = np.vstack([np.zeros(3), poses[:, :3, 3], robot.fk(qa)[:3, 3]])
    ax.plot(chain[:, 0], chain[:, 1], chain[:, 2], "k-o", ms=3, lw=1.5, label="link frames")
    pts = np.vstack(all_pts + [chain])  # an arm without collision boxes still has its chain
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * 1.05
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=elev, azim=azim)
    state = f"{len(hits)} colliding pair(s)" if hits else "collision-free"
    ax.set_title(title or f"{robot.name}: q = {np.degrees(qa).round(1).tolist()} deg, {state}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return write_atomic(path, buf.getvalue())

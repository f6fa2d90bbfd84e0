"""The interactive 3D view of a planned trajectory in ``report.html``: the arm's collision boxes
and the cell's boxes, animated along the trajectory, with play/pause, a time slider, the joint
values and total current at the shown time, and the first collision marked.

Built with plotly (its offline bundle embedded, so the page needs no network): one well-kept
library gives WebGL 3D meshes, animation frames, a slider and play/pause buttons and a
self-contained HTML writer, where three.js would need every control, the camera and the page
written by hand. The robot's boxes of each frame are :meth:`cubearm.Robot.boxes` at that
frame's configuration, the very boxes the collision check tests; the first collision comes from
:func:`cubearm.check_collisions` and is one of the frames. The bundle adds about 4.7 MB to the
page; the frames add 12 triangles' worth of corners per box per frame (base64 float64, exact).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..collision import Box, CollisionCheck, environment
from ..trajectory import Trajectory

#: The corner indices of the 12 triangles of a box (corner k has signs of bits 0, 1, 2 for x, y, z).
TRIANGLES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
BODY_COLORS = {"base": "#737373", "link1": "#1f77b4", "link2": "#ff7f0e", "link3": "#2ca02c",
               "link4": "#d62728", "link5": "#9467bd", "link6": "#8c564b"}
ENV_COLOR = "#b3b3b3"
COLLISION_COLOR = "#ff0000"
#: Most frames a view holds (the page grows by about 5 kB per frame for the paper's arm).
MAX_FRAMES = 200
DIV_ID = "cubearm-view3d"


def frame_times(traj: Trajectory, collision: CollisionCheck | None = None, frames: int = MAX_FRAMES) -> np.ndarray:
    """The times of the frames, s: evenly spaced over the trajectory (about 20 per second, at most
    ``frames``), plus the first collision's time when there is one."""
    n = int(min(max(round(traj.duration * 20) + 1, 2), frames))
    t = np.linspace(0.0, traj.duration, n)
    if collision is not None and not collision.ok and collision.t is not None:
        t = np.union1d(t, [collision.t])
    return t


def _mesh(corners: np.ndarray) -> dict[str, np.ndarray]:
    """Vertex coordinates (x, y, z) and triangles (i, j, k) of boxes given by their corners
    (m, 8, 3): box b's corners are vertices 8 b .. 8 b + 7."""
    m = corners.shape[0]
    tri = (TRIANGLES[None, :, :] + 8 * np.arange(m)[:, None, None]).reshape(-1, 3)
    v = corners.reshape(-1, 3)
    return {"x": v[:, 0], "y": v[:, 1], "z": v[:, 2], "i": tri[:, 0], "j": tri[:, 1], "k": tri[:, 2]}


def _label(t: float, q: np.ndarray, current: float | None, collision: CollisionCheck | None) -> str:
    # no current for an arm without a motor model
    amps = "" if current is None else f"   total current {current:.2f} A"
    text = f"t = {t:.3f} s{amps}<br>q = [" + ", ".join(f"{v:.1f}" for v in np.degrees(q)) + "] deg"
    if collision is not None and not collision.ok and collision.t is not None and t >= collision.t:
        text += f"<br><b>first collision at t = {collision.t:.3f} s: {collision.pair}</b>"
    return text


def figure(traj: Trajectory, env: Box | Sequence[Box] | None = None, collision: CollisionCheck | None = None,
           frames: int = MAX_FRAMES, title: str = "") -> Any:
    """The plotly figure of the view (see the module's docstring).

    Args:
        traj: the planned trajectory. env: the cell's boxes (base frame).
        collision: the check along the trajectory (its first collision is marked), or None.
        frames: most frames. title: the figure's title.

    Returns:
        A ``plotly.graph_objects.Figure``: trace 0 is the robot's boxes (frame by frame),
        trace 1 the flange (frame by frame), trace 2 the flange path, trace 3 the cell's boxes,
        then the first collision's boxes and marker when there is one.
    """
    import plotly.graph_objects as go

    robot = traj.robot
    times = frame_times(traj, collision, frames)
    q = traj.sample(times)[0]
    current = traj.current(times)[1] if robot.has_motor_model else None
    boxes = robot.boxes(q)
    corners = boxes.vertices()  # (n, m, 8, 3)
    flange = robot.fk(q)[:, :3, 3]
    colors = np.repeat([BODY_COLORS.get(b, "#999999") for b in boxes.body], 12).tolist()
    env_boxes = environment(env)
    env_corners = np.concatenate([b.vertices() for b in env_boxes]) if env_boxes else np.zeros((0, 8, 3))

    data = [
        go.Mesh3d(**_mesh(corners[0]), facecolor=colors, flatshading=True, name="arm (collision boxes)",
                  hoverinfo="skip", showlegend=True, lighting={"ambient": 0.55, "diffuse": 0.7}),
        go.Scatter3d(x=flange[:1, 0], y=flange[:1, 1], z=flange[:1, 2], mode="markers", name="flange",
                     marker={"size": 4, "color": "black"}),
        go.Scatter3d(x=flange[:, 0], y=flange[:, 1], z=flange[:, 2], mode="lines", name="flange path",
                     line={"color": "#444444", "width": 2}, hoverinfo="skip"),
        go.Mesh3d(**_mesh(env_corners), color=ENV_COLOR, opacity=0.45, flatshading=True, name="cell",
                  showlegend=bool(env_boxes), hovertext=[b.names[0] for b in env_boxes for _ in range(8)], hoverinfo="text"),
    ]
    hit = None
    if collision is not None and not collision.ok and collision.t is not None and collision.pair is not None:
        hit = int(np.flatnonzero(times == collision.t)[0])
        data += _collision_traces(corners[hit], boxes, env_boxes, env_corners, collision)
    labels = [_label(float(t), q[k], None if current is None else float(current[k]), collision)
              for k, t in enumerate(times)]
    annotation = {"x": 0.0, "y": 1.0, "xref": "paper", "yref": "paper", "xanchor": "left", "yanchor": "top",
                  "align": "left", "showarrow": False, "font": {"family": "monospace", "size": 12}}
    frame_list = [go.Frame(name=str(k), data=[go.Mesh3d(**{a: v for a, v in _mesh(corners[k]).items() if a in "xyz"}),
                                              go.Scatter3d(x=flange[k:k + 1, 0], y=flange[k:k + 1, 1],
                                                           z=flange[k:k + 1, 2])],
                           traces=[0, 1], layout={"annotations": [{**annotation, "text": labels[k]}]})
                  for k in range(len(times))]
    step_ms = 1000.0 * traj.duration / max(len(times) - 1, 1)
    steps = [{"label": ("collision " if k == hit else "") + f"{t:.2f}", "method": "animate",
              "args": [[str(k)], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                  "transition": {"duration": 0}}]} for k, t in enumerate(times)]
    # the flange path too: an arm may have no collision boxes
    pts = np.concatenate([corners.reshape(-1, 3), env_corners.reshape(-1, 3), flange])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * 1.05
    axes = {f"{a}axis": {"range": [mid[i] - half, mid[i] + half], "title": f"{a} (m)", "autorange": False}
            for i, a in enumerate("xyz")}
    layout = go.Layout(
        title={"text": title, "x": 0.5} if title else None, height=720, margin={"l": 0, "r": 0, "t": 40, "b": 0},
        scene={**axes, "aspectmode": "cube", "camera": {"eye": {"x": 1.25, "y": -1.25, "z": 0.75}}},
        annotations=[{**annotation, "text": labels[0]}], showlegend=True, legend={"x": 1.0, "xanchor": "right"},
        updatemenus=[{"type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "xanchor": "left", "yanchor": "top",
                      "pad": {"t": 30}, "buttons": [
                          {"label": "Play", "method": "animate",
                           "args": [None, {"frame": {"duration": step_ms, "redraw": True}, "fromcurrent": True,
                                           "transition": {"duration": 0}}]},
                          {"label": "Pause", "method": "animate",
                           "args": [[None], {"mode": "immediate", "frame": {"duration": 0, "redraw": False},
                                             "transition": {"duration": 0}}]}]}],
        sliders=[{"active": 0, "x": 0.16, "len": 0.84, "y": 0.0, "yanchor": "top", "pad": {"t": 30},
                  "currentvalue": {"prefix": "t = ", "suffix": " s"}, "steps": steps}],
    )
    return go.Figure(data=data, layout=layout, frames=frame_list)


def _collision_traces(corners: np.ndarray, boxes: Any, env_boxes: list[Box], env_corners: np.ndarray,
                      collision: CollisionCheck) -> list[Any]:
    """The two boxes of the first collision as red outlines at its time, and a marker between them."""
    import plotly.graph_objects as go

    pair = collision.pair
    assert pair is not None

    def robot_box(body: str, index: int) -> np.ndarray:
        k = next(b for b in range(len(boxes)) if boxes.body[b] == body and int(boxes.index[b]) == index)
        return corners[k]

    a = robot_box(pair.a_body, pair.a_index)
    b = env_corners[pair.b_index] if pair.b_body == "env" else robot_box(pair.b_body, pair.b_index)
    edges = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
    line = np.array([p for c in (a, b) for e in edges for p in (*c[list(e)], [np.nan] * 3)])
    mid = 0.5 * (a.mean(axis=0) + b.mean(axis=0))
    text = f"first collision at t = {collision.t:.3f} s: {pair}"
    return [go.Scatter3d(x=line[:, 0], y=line[:, 1], z=line[:, 2], mode="lines", name="first collision",
                         line={"color": COLLISION_COLOR, "width": 5}, hoverinfo="skip"),
            go.Scatter3d(x=[mid[0]], y=[mid[1]], z=[mid[2]], mode="markers", showlegend=False, hovertext=[text],
                         hoverinfo="text", marker={"size": 7, "color": COLLISION_COLOR, "symbol": "diamond"})]


def view3d_html(traj: Trajectory, env: Box | Sequence[Box] | None = None, collision: CollisionCheck | None = None,
                frames: int = MAX_FRAMES, title: str = "") -> str:
    """The view as an HTML block (a div and its scripts, plotly's bundle included) for
    :func:`cubearm.report.document.to_html`; needs no network."""
    fig = figure(traj, env, collision, frames, title)
    return str(fig.to_html(full_html=False, include_plotlyjs=True, div_id=DIV_ID, auto_play=False,
                           config={"displaylogo": False, "responsive": True}, post_script=_QUIET_INTERRUPTS))


# plotly.js ends an animation that a newer one interrupts (Pause, or the slider during Play) by
# rejecting its promise with no reason, and its own buttons and slider rethrow that rejection
# uncaught ("Uncaught (in promise)" in the console on every Pause). That is the animation's
# normal end, not an error: only those reason-less rejections are marked handled.
_QUIET_INTERRUPTS = """window.addEventListener("unhandledrejection", function (e) {
  if (e.reason === undefined) { e.preventDefault(); }
});"""

"""Task planning (the paper's section III, first part): Cartesian targets to a checked trajectory.

Each target frame goes through the closed-form IK (every solution), keeps the solutions within
the joint limits and free of collision (with the task's margin), and takes the one closest to
the previous via-point (the paper's rule; a ``q_hint`` replaces the previous via-point for its
target). The joint via-points are planned by :func:`cubearm.plan`, and the whole trajectory is
checked for collisions with a step that misses nothing between samples
(:func:`cubearm.check_collisions`). A collision is never accepted silently: it raises
:class:`TrajectoryCollisionError` naming the time and the pair (or, with the task's
``collision_check = "warn"``, is kept in :attr:`Plan.collision`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .collision import Box, CollisionCheck, Contact, check_collisions
from .errors import PlanningError
from .plan import plan
from .trajectory import Trajectory
from .robot import Robot
from .task import Target, Task

Array = NDArray[np.float64]


class TargetError(PlanningError):
    """A target has no usable joint solution.

    Attributes:
        target: index of the target (0-based; -1 for the start configuration).
        name: the target's name.
        reason: ``"unreachable"`` (no IK solution at all), ``"outside_limits"`` (every solution
            breaks a joint limit), ``"in_collision"`` (every solution within the limits
            collides) or ``"start"`` problems (``"start_outside_limits"``, ``"start_in_collision"``).
        pairs: for ``in_collision``, the colliding pairs of each solution.
        solutions: the solutions considered, rad (m for prismatic joints), (k, dof).
    """

    target: int = -1
    name: str = ""
    reason: str = ""
    pairs: list[list[Contact]] = []
    solutions: Array = np.zeros((0, 0))


class TrajectoryCollisionError(PlanningError):
    """The planned trajectory collides between (or at) via-points.

    Attributes:
        t: time of the first colliding sample, s. pair: the first colliding pair
        (:class:`cubearm.collision.Contact`). q: the configuration there, rad.
        plan: the :class:`Plan` (with its trajectory) that failed the check.
    """

    t: float = float("nan")
    pair: Contact | None = None
    q: Array | None = None
    plan: "Plan | None" = None


@dataclass(frozen=True)
class TargetChoice:
    """How one target's via-point was chosen.

    Attributes:
        target: the target. solutions: every IK solution within the limits (k, dof), rad.
        free: per solution, whether it is collision-free with the margin.
        chosen: index of the chosen solution in ``solutions``.
        q: the chosen via-point, rad. reference: the configuration it is nearest to, rad.
        distance: its distance to the reference (rad, or s with ``distance = "weighted"``).
    """

    target: Target
    solutions: Array
    free: NDArray[np.bool_]
    chosen: int
    q: Array
    reference: Array
    distance: float


@dataclass
class Plan:
    """A planned task.

    Attributes:
        task: the task. robot: the arm. via_points: the joint via-points (m + 1, dof), rad.
        trajectory: the planned :class:`cubearm.Trajectory`.
        choices: per Cartesian target, how its solution was chosen (empty for a joint task).
        collision: the collision check along the whole trajectory.
        environment: the environment boxes.
        timings: wall time of each stage, s: ``ik_s`` (start and via-point checks, IK and the
            choice of solutions), ``plan_s`` (:func:`cubearm.plan`) and ``collision_s`` (the
            check along the trajectory; 0 when it is off).
    """

    task: Task
    robot: Robot
    via_points: Array
    trajectory: Trajectory
    choices: list[TargetChoice] = field(default_factory=list)
    collision: CollisionCheck | None = None
    environment: list[Box] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether the trajectory passed the collision check (True when it was off)."""
        return self.collision is None or self.collision.ok


def _metric(robot: Robot, distance: str) -> Array:
    if distance == "joint":
        return np.ones(robot.dof)
    if distance == "weighted":
        return 1.0 / robot.actuator("max_velocity")
    raise PlanningError(f"distance must be 'joint' or 'weighted', got {distance!r}")


def _pairs_text(pairs: list[list[Contact]], limit: int = 3, solutions: int = 3) -> str:
    """The colliding pairs of the first ``solutions`` solutions (an arm may have hundreds: the
    message stays one readable line; the error's ``pairs`` keeps them all)."""
    parts = []
    for k, ps in enumerate(pairs[:solutions]):
        shown = ", ".join(str(p) for p in ps[:limit]) + (f" and {len(ps) - limit} more" if len(ps) > limit else "")
        parts.append(f"solution {k + 1}: {shown}")
    if len(pairs) > solutions:
        parts.append(f"and {len(pairs) - solutions} more solutions")
    return "; ".join(parts)


def choose_solution(robot: Robot, target: Target, index: int, previous: Array, env: list[Box],
                    margin: float, distance: str = "joint") -> TargetChoice:
    """The via-point of one target: IK, limits, collisions, nearest to the reference.

    Raises:
        TargetError: naming the target and why none is usable.
    """
    ref = previous if target.q_hint is None else target.q_hint
    label = f"target {index + 1} ({target.name!r})" if target.name != f"target {index + 1}" else f"target {index + 1}"
    sols = np.asarray(robot.ik(target.T, q_ref=ref))
    if len(sols) == 0:
        st = robot.ik_status(target.T)
        assert not isinstance(st, list)
        reason = "unreachable" if st.reason == "out_of_reach" else st.reason
        what = {"unreachable": "is unreachable", "not_converged": "was not reached by the numerical IK"}.get(
            reason, "has no solution within the joint limits")
        raise TargetError(f"{label} {what}: {st.message}", target=index, name=target.name, reason=reason,
                          pairs=[], solutions=sols)
    free = ~np.asarray(robot.collides(sols, env, margin), dtype=bool)
    if not free.any():
        pairs = robot.collisions(sols, env, margin)
        raise TargetError(
            f"{label}: every one of its {len(sols)} solutions within the limits collides "
            f"(margin {1e3 * margin:g} mm): {_pairs_text(pairs)}",  # type: ignore[arg-type]
            target=index, name=target.name, reason="in_collision", pairs=pairs, solutions=sols)
    w = _metric(robot, distance)
    d = np.sqrt((((sols - ref) * w) ** 2).sum(axis=1))
    d[~free] = np.inf
    k = int(np.argmin(d))
    return TargetChoice(target=target, solutions=sols, free=free, chosen=k, q=sols[k].copy(),
                        reference=np.asarray(ref, dtype=np.float64).copy(), distance=float(d[k]))


def plan_task(robot: Robot | None, task: Task, **planner: Any) -> Plan:
    """Plans a task: targets -> IK -> valid, collision-free, nearest solutions -> joint via-points
    -> :func:`cubearm.plan` -> collision check along the whole trajectory.

    Args:
        robot: the arm (``None``: the task's robot).
        task: a :class:`cubearm.task.Task` (Cartesian or joint via-points).
        planner: overrides of the task's planner settings (keyword arguments of
            :func:`cubearm.plan`).

    Returns:
        The :class:`Plan`; its ``collision`` is the check along the trajectory.

    Raises:
        TargetError: the start or a target has no usable solution (the message names it, and why:
            unreachable, every solution outside the limits, or every solution in collision with
            the pairs).
        TrajectoryCollisionError: the trajectory collides between via-points (time and pair in
            the message), unless the task's ``collision_check`` is ``"warn"`` or ``"off"``.
        PlanningError: the planner found no trajectory within the limits.
    """
    t0 = time.perf_counter()
    r = task.robot if robot is None else robot
    env, margin = list(task.environment), float(task.margin)
    choices: list[TargetChoice] = []
    if task.is_cartesian:
        assert task.start is not None
        start = np.asarray(task.start, dtype=np.float64)
        lo, hi = r.q_min, r.q_max
        bad = np.flatnonzero((start < lo) | (start > hi))
        if len(bad):
            j = int(bad[0])
            k, unit = (1.0, "m") if r.joint_kinds[j] == "prismatic" else (180.0 / np.pi, "deg")
            raise TargetError(f"start: joint {j + 1} at {k * start[j]:.3f} {unit} is outside its limits "
                              f"[{k * lo[j]:.1f}, {k * hi[j]:.1f}] {unit}",
                              target=-1, name="start", reason="start_outside_limits", pairs=[], solutions=start[None])
        if r.collides(start, env, margin):
            pairs = r.collisions(start, env, margin)
            raise TargetError(f"start configuration collides (margin {1e3 * margin:g} mm): "
                              + ", ".join(str(p) for p in pairs),  # type: ignore[union-attr]
                              target=-1, name="start", reason="start_in_collision", pairs=[pairs],
                              solutions=start[None])
        via = [start]
        for i, t in enumerate(task.targets):
            c = choose_solution(r, t, i, via[-1], env, margin, task.distance)
            choices.append(c)
            via.append(c.q)
        if task.return_to_start:
            via.append(start)
        vias = np.array(via)
    else:
        assert task.via_points is not None
        vias = np.asarray(task.via_points, dtype=np.float64)
        if task.collision_check == "error":
            hit = np.asarray(r.collides(vias, env, margin), dtype=bool)
            if hit.any():
                k = int(np.argmax(hit))
                pairs = r.collisions(vias[k], env, margin)
                raise TargetError(f"via-point {k} collides (margin {1e3 * margin:g} mm): "
                                  + ", ".join(str(p) for p in pairs),  # type: ignore[union-attr]
                                  target=k, name=f"via-point {k}", reason="in_collision", pairs=[pairs],
                                  solutions=vias[k][None])
    settings = {**task.planner, **planner}
    t1 = time.perf_counter()
    traj = plan(r, vias, **settings)
    t2 = time.perf_counter()
    result = Plan(task=task, robot=r, via_points=vias, trajectory=traj, choices=choices, environment=env,
                  timings={"ik_s": t1 - t0, "plan_s": t2 - t1, "collision_s": 0.0})
    if task.collision_check == "off":
        return result
    result.collision = check_collisions(traj, env, margin)
    if not result.collision.ok and "method" not in settings:
        # the default class's free knots move the path between via-points; the paper's class
        # keeps the one cubic per gap that a task's via-points were placed for: try it
        paper = plan(r, vias, **{**settings, "method": "paper"})
        collision = check_collisions(paper, env, margin)
        if collision.ok:
            paper.stats["method_note"] = "paper class: the default class's path collided"
            traj, result.trajectory, result.collision = paper, paper, collision
    result.timings["collision_s"] = time.perf_counter() - t2
    if not result.collision.ok and task.collision_check == "error":
        first = result.collision
        assert first.t is not None and first.q is not None
        seg = int(np.searchsorted(traj.via_times, first.t, side="right"))
        seg = min(max(seg, 1), len(vias) - 1)
        raise TrajectoryCollisionError(
            f"the trajectory collides at t = {first.t:.4f} s (between via-points {seg - 1} and {seg}): {first.pair} "
            f"(margin {1e3 * margin:g} mm, q = {np.degrees(first.q).round(2).tolist()} deg)",
            t=first.t, pair=first.pair, q=first.q, plan=result)
    return result


__all__ = ["plan_task", "Plan", "TargetChoice", "TargetError", "TrajectoryCollisionError", "choose_solution"]

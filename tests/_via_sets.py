"""Random via-point sets shared by the planner tests and bench/plan.py."""

from __future__ import annotations

import numpy as np

import cubearm


def random_walk(robot: cubearm.Robot, n: int, rng: np.random.Generator) -> np.ndarray:
    """n via-points (rad): a random walk inside the joint ranges (10 % margin), steps
    N(0, 0.4 rad) per joint."""
    lo, hi = robot.q_min, robot.q_max
    margin = 0.1 * (hi - lo)
    via = np.zeros((n, 6))
    via[0] = rng.uniform(lo + margin, hi - margin)
    for k in range(1, n):
        via[k] = np.clip(via[k - 1] + rng.normal(0.0, 0.4, 6), lo + margin, hi - margin)
    return via


def uniform(robot: cubearm.Robot, n: int, rng: np.random.Generator) -> np.ndarray:
    """n via-points (rad), each drawn uniformly inside the joint ranges (10 % margin): long
    moves, where the velocity limit binds and stopping at a via-point costs little."""
    lo, hi = robot.q_min, robot.q_max
    margin = 0.1 * (hi - lo)
    return rng.uniform(lo + margin, hi - margin, (n, len(lo)))

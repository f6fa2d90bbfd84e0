"""Example 4: a pick-and-place task from Cartesian targets, checked for collisions (section III).

Run: python examples/04_pick_place.py   (or: cubearm plan examples/pick_place.toml --out out/pp)
"""

from pathlib import Path

import numpy as np

import cubearm
from cubearm.report.fig1 import fig1
from cubearm.task import load_task

here = Path(__file__).resolve().parent
task = load_task(here / "pick_place.toml")
robot = task.robot

# the collision model: which box pairs are tested, which are skipped and why
pairs = robot.collision_pairs()
print(str(pairs).splitlines()[0])

# targets -> IK (all solutions) -> within limits and collision-free -> nearest -> plan -> check
plan = cubearm.plan_task(robot, task)
for c in plan.choices:
    print(f"{c.target.name:22} {len(c.solutions)} solutions, {int(c.free.sum())} free, "
          f"chosen {np.degrees(c.q).round(1).tolist()} deg")
traj = plan.trajectory
print(f"duration {traj.duration:.2f} s; {plan.collision}")
assert plan.ok

# the same checks by hand: via-points, a batch of samples, and the bound-based trajectory check
env, margin = task.environment, task.margin
assert not robot.collides(plan.via_points, env, margin).any()
q = traj.sample(np.linspace(0.0, traj.duration, 2000))[0]
print("closest approach within 2 cm at", int(robot.collides(q, env, 0.02).sum()), "of 2000 samples")
res = cubearm.check_collisions(traj, env, margin)
print(res)

# Figure 1: the arm and its boxes at the pick via-point, with the tables
out = fig1(robot, plan.via_points[2], here.parent / "out" / "fig1_pick.png", env=env, margin=margin)
print(f"wrote {out}")

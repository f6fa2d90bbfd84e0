"""Example 3: a time-jerk optimal trajectory under every limit, and the current it predicts.

Run: python examples/03_plan.py
"""

import numpy as np

import cubearm

robot = cubearm.Robot.powercube6()
via = np.radians([
    [0.0, -60.0, -90.0, 0.0, -30.0, 0.0],
    [90.0, -100.0, -60.0, 90.0, 60.0, 90.0],
    [0.0, -60.0, -90.0, 0.0, -30.0, 0.0],
])
traj = cubearm.plan(robot, via, kT=10.0, kJ=1.0, current_limit=25.0)  # default: 3 free knots per gap
print(f"duration {traj.duration:.3f} s, objective {traj.objective:.3f}, "
      f"{traj.stats['iterations']} SQP iterations in {1e3 * traj.stats['solve_time_s']:.1f} ms")
check = traj.check(rate_hz=1000.0)
print("largest ratio to the limits:", {k: round(float(np.max(check[k])), 4) for k in ("velocity", "acceleration", "jerk", "position", "current")})
assert all(np.max(check[k]) <= 1 + 1e-6 for k in ("velocity", "acceleration", "jerk", "position", "current"))

q, qd, qdd, qddd = traj.sample(traj.via_times)
assert np.allclose(q, via, atol=1e-12)  # exactly through every via-point
paper = cubearm.plan(robot, via, kT=10.0, kJ=1.0, current_limit=25.0, method="paper")  # the paper's class
assert traj.objective <= paper.objective * (1 + 1e-9)
print(f"the paper's class: duration {paper.duration:.3f} s, objective {paper.objective:.3f}")
print("its predicted current at the paper's t*_i (A):", np.round(paper.current(paper.t_star)[1], 2))

"""Example 1: forward and inverse kinematics of the paper's arm.

Run: python examples/01_kinematics.py
"""

import numpy as np

import cubearm

robot = cubearm.Robot.powercube6()
q = np.radians([20.0, -70.0, -100.0, 30.0, 60.0, -10.0])
T = robot.fk(q)
print("flange position (m):", T[:3, 3].round(4))

solutions = robot.ik(T)
print(f"{len(solutions)} IK solutions within the joint limits (deg):")
print(np.degrees(solutions).round(2))
assert any(np.allclose(s, q, atol=1e-9) for s in solutions)

nearest = robot.ik_nearest(T, q_ref=q + 0.05)
assert np.allclose(nearest, q, atol=1e-9)

# an unreachable pose: no solution, and the reason
far = T.copy()
far[0, 3] = 2.0
print(robot.ik_status(far).message)

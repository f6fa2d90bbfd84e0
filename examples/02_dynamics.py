"""Example 2: inverse and forward dynamics, batch calls, and the motor current at rest.

Run: python examples/02_dynamics.py
"""

import numpy as np

import cubearm

robot = cubearm.Robot.powercube6()
rng = np.random.default_rng(0)
q = rng.uniform(robot.q_min, robot.q_max, size=(1000, 6))
qd = rng.uniform(-1, 1, size=(1000, 6))
qdd = rng.uniform(-2, 2, size=(1000, 6))

tau = robot.rnea(q, qd, qdd)  # (1000, 6) N m, one call into Rust
back = robot.forward_dynamics(q, qd, tau)
print("largest forward-dynamics round-trip error:", float(np.abs(back - qdd).max()))
assert np.abs(back - qdd).max() < 1e-8

# the paper's current model at rest: Igap + KM |tau| / gear ratio per module (motor side)
g = robot.gravity(np.zeros(6))
current = robot.actuator("igap") + robot.actuator("km") * np.abs(g) / robot.actuator("gear_ratio")
print("static gravity torques at q = 0 (N m):", g.round(3))
print(f"current at rest at q = 0: {current.sum():.2f} A")

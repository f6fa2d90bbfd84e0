"""examples/ur5_pick_place.toml, the task of an imported arm (examples/ur5.toml, written by
``cubearm robot import-urdf`` from example-robot-data's UR5 and its SRDF): the robot file is the
import of that URDF and SRDF today (every field), each target is the tool pose at its hint, the hints are within the
limits and clear of the tables, and the trajectory through the hints plans within every limit
and passes the collision check along its whole length. (Planning the Cartesian task itself needs
the UR5's IK, the three-parallel class, which IK's wiring adds.)"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import cubearm
from cubearm.task import parse_task

from _robot_data import ROBOTS, urdf
from test_cli_import_urdf import same

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_robot_file_is_the_import_of_the_urdf() -> None:
    direct = cubearm.Robot.from_urdf(urdf("ur_description/urdf/ur5_robot.urdf"), tip_link="tool0",
                                     package_paths=[ROBOTS.parent], srdf=ROBOTS / "ur_description/srdf/ur5.srdf")
    same(cubearm.Robot.from_file(EXAMPLES / "ur5.toml").to_dict(), direct.to_dict())
    assert len(direct.skip_pairs) == 10


def test_targets_hints_and_the_trajectory_through_them() -> None:
    path = EXAMPLES / "ur5_pick_place.toml"
    task = parse_task(path.read_text(), str(path), base=EXAMPLES)
    r = task.robot
    assert r.dof == 6 and not r.has_motor_model
    hints = np.array([t.q_hint for t in task.targets])
    for t, q in zip(task.targets, hints):
        T = r.fk(q)
        assert np.abs(T[:3, 3] - t.T[:3, 3]).max() <= 5e-6, t.name  # positions rounded to 10 um
        assert np.abs(T[:3, :3] - t.T[:3, :3]).max() <= 1e-9, t.name
        assert np.all((q >= r.q_min) & (q <= r.q_max)), t.name
    via = np.vstack([task.start, hints, task.start])
    assert not r.collides(via, task.environment, task.margin).any()
    # the shoulder is tilted: without the SRDF's pairs the upper arm's box meets the base's
    plain = cubearm.Robot.from_urdf(urdf("ur_description/urdf/ur5_robot.urdf"), tip_link="tool0",
                                    package_paths=[ROBOTS.parent])
    assert plain.collides(hints, task.environment, task.margin).all()
    traj = cubearm.plan(r, via, current_limit=None)
    t = np.arange(0.0, traj.duration, 1e-3)
    pos, vel, acc, jerk = traj.sample(t)
    lim = traj.limits
    for x, bound in ((vel, lim.velocity), (acc, lim.acceleration), (jerk, lim.jerk)):
        assert np.all(np.abs(x) <= bound * (1 + 1e-6))
    assert np.all((pos >= lim.position[:, 0]) & (pos <= lim.position[:, 1]))
    check = traj.check_collisions(task.environment, margin=task.margin)
    assert check.ok and check.samples > 1000, check

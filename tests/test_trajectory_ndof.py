"""The Trajectory on arms of 7 and 10 joints (the Panda, no motor model; the snake, a prismatic
rail and nine revolute joints): sampling against SciPy's clamped cubic spline through the
knots, the dense check against a NumPy computation of the same samples, the motor model needed
only where the current is, JSON and CSV round trips, joint-count errors."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import cubearm
from cubearm import InputError, Limits, ModelError, Trajectory

ARMS = Path(__file__).resolve().parents[1] / "crates" / "cubearm" / "tests" / "robots"
PANDA = cubearm.Robot.from_file(ARMS / "panda.toml")
SNAKE = cubearm.Robot.from_file(ARMS / "snake10.toml")


def random_trajectory(r: cubearm.Robot, seed: int, m: int = 3) -> Trajectory:
    rng = np.random.default_rng(seed)
    via = rng.uniform(0.7 * r.q_min, 0.7 * r.q_max, (m + 1, r.dof))
    return Trajectory(r, via, rng.uniform(0.3, 1.5, m + 2), Limits.from_robot(r), None, 10.0, 1.0)


def sample_times(duration: float, rate: float) -> np.ndarray:
    t = np.arange(math.floor(duration * rate) + 2) / rate
    t = t[t <= duration]
    return t if t[-1] == duration else np.append(t, duration)


@pytest.mark.parametrize("r", [PANDA, SNAKE], ids=["panda", "snake10"])
def test_sample_and_check_match_scipy(r: cubearm.Robot) -> None:
    t = random_trajectory(r, r.dof)
    assert t.dof == r.dof and t.knot_positions.shape[1] == r.dof
    cs = CubicSpline(t.knot_times, t.knot_positions, bc_type="clamped")
    times = sample_times(t.duration, 500.0)
    got = t.sample(times)
    for k in range(4):
        want = cs(times, k)
        scale = np.abs(want).max()
        np.testing.assert_allclose(got[k], want, rtol=0, atol=1e-9 * scale, err_msg=f"derivative {k}")
    c = t.check(500.0)
    assert c["samples"] == len(times)
    lim = t.limits
    mid, half = lim.position.mean(axis=1), 0.5 * (lim.position[:, 1] - lim.position[:, 0])
    for fam, x, limit in (("velocity", got[1], lim.velocity), ("acceleration", got[2], lim.acceleration),
                          ("jerk", got[3], lim.jerk)):
        np.testing.assert_allclose(c[fam], np.abs(x).max(axis=0) / limit, rtol=1e-12, err_msg=fam)
        assert len(c["peaks"][fam]) == r.dof
    np.testing.assert_allclose(c["position"], np.abs(got[0] - mid).max(axis=0) / half, rtol=1e-12)
    # no current limit: none is needed (and the Panda has no motor model, so no current at all)
    assert c["current"] == 0.0
    if not r.has_motor_model:
        assert c["max_current"] is None and c["max_current_time"] is None
    every = max(max(c[f]) for f in ("velocity", "acceleration", "jerk", "position"))
    assert c["worst"]["ratio"] == every and c["ok"] == (every <= 1 + cubearm.trajectory.CHECK_TOL)


def test_the_current_needs_a_motor_model() -> None:
    t = random_trajectory(PANDA, 1)
    with pytest.raises(ModelError, match=r"joint 1 \(panda_joint1\) motor"):
        t.check(100.0, current_limit=25.0)
    with pytest.raises(ModelError, match=r"joint 1 \(panda_joint1\) motor"):
        t.current([0.0, 0.5])


def test_json_and_csv_round_trip(tmp_path: Path) -> None:
    t = random_trajectory(SNAKE, 5)
    back = Trajectory.from_json(t.to_json(), robot=SNAKE)
    for name in ("knot_times", "knot_positions", "knot_accelerations"):
        assert np.array_equal(getattr(back, name), getattr(t, name)), name
    assert back.via_knots == t.via_knots
    assert np.array_equal(back.limits.position, t.limits.position)
    with pytest.raises(InputError, match=r"trajectory: expected 7 joints \(the robot's, 'panda'\), got 10"):
        Trajectory.from_json(t.to_json(), robot=PANDA)
    p = tmp_path / "t.csv"
    t.to_csv(str(p), rate_hz=50.0)
    rows = list(csv.reader(p.open()))
    # ten joints times four quantities and the time; no current columns without a motor model
    assert len(rows[0]) == 1 + 4 * 10 and rows[0][-1] == "qddd10"
    times = sample_times(t.duration, 50.0)
    assert len(rows) == 1 + len(times)
    q = np.array([[float(x) for x in row[1:11]] for row in rows[1:]])
    np.testing.assert_allclose(q, t.sample(times)[0], rtol=1e-9, atol=1e-12)


def test_a_trajectory_of_another_joint_count_is_refused() -> None:
    t = random_trajectory(PANDA, 2)
    with pytest.raises(InputError, match=r"trajectory: expected 10 joints \(the robot's, 'snake10'\), got 7"):
        t.replace(robot=SNAKE)
    with pytest.raises(InputError, match=r"velocity limits: expected shape \(7,\), got \(10,\)"):
        t.check(100.0, limits=Limits.from_robot(SNAKE))

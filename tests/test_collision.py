"""Collision checks from Python: single and batch, contacts with body names, boxes against an
independent placement, the pair list, environment boxes and their validation, and the
trajectory check that misses nothing between samples."""

from __future__ import annotations

import numpy as np
import pytest

import cubearm
from cubearm.collision import Box, Contact, check_collisions
from cubearm.pose import rpy_to_matrix


@pytest.fixture(scope="module")
def robot() -> cubearm.Robot:
    return cubearm.Robot.powercube6()


def deg(*q: float) -> np.ndarray:
    return np.radians(np.array(q, dtype=float))


FOLDED_FOREARM = deg(0, 40, -225, 0, 0, 0)
WRIST_FOLD = deg(0, -84, -230, 40, 115, -40)
WRIST_PAST_LIMIT = deg(0, -84, -230, 40, 135, -40)


def test_q_zero_is_free(robot) -> None:
    assert robot.collides(np.zeros(6)) is False
    assert robot.collides(np.zeros(6), margin=0.01) is False
    assert robot.collisions(np.zeros(6), margin=0.01) == []


def test_forearm_folded_into_the_base_names_the_pairs(robot) -> None:
    assert robot.collides(FOLDED_FOREARM) is True
    found = set(robot.collisions(FOLDED_FOREARM))
    assert found == {Contact("base", 0, "link4", 1), Contact("link1", 0, "link4", 1)}
    c = sorted(found)[0]
    assert c.a == ("base", 0) and c.b == ("link4", 1) and str(c) == "base box 0 / link4 box 1"


def test_wrist_folded_toward_the_upper_arm(robot) -> None:
    # within the limits a few cm remain: free at 3 cm, the pipe / gripper pair first at 45 mm
    assert robot.collides(WRIST_FOLD) is False

    def upper_arm(margin: float) -> list[Contact]:
        return [c for c in robot.collisions(WRIST_FOLD, margin=margin)
                if c.a_body == "link2" and c.b_body in ("link5", "link6")]

    assert upper_arm(0.03) == []
    assert upper_arm(0.045) == [Contact("link2", 1, "link6", 2)]
    # 20 deg past the joint-5 limit: gripper body and fingers in the upper-arm pipe
    found = set(robot.collisions(WRIST_PAST_LIMIT))
    assert {Contact("link2", 1, "link6", 2), Contact("link2", 1, "link6", 3)} <= found
    assert all(c.b_body == "link6" for c in found)


def test_batch_matches_single_calls(robot) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.q_min, robot.q_max, (600, 6))  # long enough for the threaded path
    q[:3] = [np.zeros(6), FOLDED_FOREARM, WRIST_PAST_LIMIT]
    hit = robot.collides(q, margin=0.002)
    assert hit.shape == (600,) and hit.dtype == bool
    assert hit[:3].tolist() == [False, True, True]
    assert 0 < hit.sum() < 600
    lists = robot.collisions(q, margin=0.002)
    assert len(lists) == 600
    for k in range(0, 600, 37):
        assert hit[k] == robot.collides(q[k], margin=0.002)
        assert lists[k] == robot.collisions(q[k], margin=0.002)
        assert bool(lists[k]) == hit[k]


def test_boxes_agree_with_an_independent_placement(robot) -> None:
    d = robot.to_dict()
    rng = np.random.default_rng(7)
    qs = rng.uniform(robot.q_min, robot.q_max, (5, 6))
    batch = robot.boxes(qs)
    assert batch.center.shape == (5, len(batch), 3) and batch.rotation.shape == (5, len(batch), 3, 3)
    for n, q in enumerate(qs):
        b = robot.boxes(q)
        poses = robot.link_poses(q)
        k = 0
        for body, local_boxes, pose in [("base", d["base_boxes"], np.eye(4))] + [
                (f"link{i + 1}", j["boxes"], poses[i]) for i, j in enumerate(d["joints"])]:
            for idx, lb in enumerate(local_boxes):
                assert b.body[k] == body and b.index[k] == idx
                want_c = pose[:3, :3] @ np.asarray(lb["center"]) + pose[:3, 3]
                want_r = pose[:3, :3] @ np.asarray(lb["rotation"])
                assert np.allclose(b.center[k], want_c, atol=1e-12)
                assert np.allclose(b.rotation[k], want_r, atol=1e-12)
                assert np.allclose(b.size[k], lb["size"], atol=0)
                assert np.allclose(batch.center[n, k], want_c, atol=1e-12)
                k += 1
        assert k == len(b) == 25
    assert b.vertices().shape == (25, 8, 3)


def test_collision_pairs_lists_tested_and_skipped(robot) -> None:
    p = robot.collision_pairs()
    n = 25
    assert len(p.tested) + len(p.skipped) == n * (n - 1) // 2
    reasons = {s.reason for s in p.skipped}
    assert reasons == {"same_body", "adjacent", "unreachable"}
    assert all(s.clearance is not None and s.clearance > 0 for s in p.skipped if s.reason == "unreachable")
    assert all(s.clearance is None for s in p.skipped if s.reason != "unreachable")
    assert Contact("base", 0, "link4", 1) in p.tested
    assert p.environment_bodies == ["link1", "link2", "link3", "link4", "link5", "link6"]
    assert "tested pairs" in str(p) and "skip base box 0 / base box 1: same body" in str(p)
    # every pair found at random configurations within the limits is a tested one
    rng = np.random.default_rng(1)
    tested = set(p.tested)
    for cs in robot.collisions(rng.uniform(robot.q_min, robot.q_max, (300, 6))):
        assert set(cs) <= tested
    full = robot.collision_model(skip_adjacent=False, skip_unreachable=False, skip_base_vs_environment=False).pairs()
    assert {s.reason for s in full.skipped} == {"same_body"}
    assert full.environment_bodies[0] == "base"


def test_environment_boxes(robot) -> None:
    flange = robot.fk(np.zeros(6))[:3, 3]
    cube = Box(flange + [0.0, 0.0, 0.05], [0.05, 0.05, 0.05], name="cube")
    assert robot.collides(np.zeros(6), env=cube) is True
    found = robot.collisions(np.zeros(6), env=[cube])
    assert found and all(c.b == ("env", 0) and c.a_body == "link6" for c in found)
    # several boxes in one Box, and a list of Box: indices follow the given order
    far = Box([[3.0, 0, 0], [0, 3.0, 0]], [[0.1, 0.1, 0.1], [0.1, 0.1, 0.1]])
    found = robot.collisions(np.zeros(6), env=[far, cube])
    assert {c.b for c in found} == {("env", 2)}
    # margin: 10 cm above the flange's top box
    top = robot.boxes(np.zeros(6)).vertices()[-1][:, 2].max()
    lid = Box([flange[0], 0, top + 0.1 + 0.01], [0.4, 0.4, 0.02])
    assert not robot.collides(np.zeros(6), env=lid, margin=0.05)
    assert robot.collides(np.zeros(6), env=lid, margin=0.11)
    # a rotated box: same as the rotation matrix form
    r = Box([0.5, 0, 0.5], [0.3, 0.1, 0.1], rpy=[0.1, 0.2, 0.3])
    m = Box([0.5, 0, 0.5], [0.3, 0.1, 0.1], rotation=rpy_to_matrix(0.1, 0.2, 0.3))
    assert np.allclose(r.rotation, m.rotation)
    # the base is not tested against the environment by default (the support stands on a table)
    table = Box([0, 0, -0.53], [1.0, 1.0, 0.04])  # top 1 cm below the support's plate
    floor_touch = Box([0, 0, -0.51], [1.0, 1.0, 0.04])  # 1 cm into it
    assert not robot.collides(np.zeros(6), env=floor_touch)
    assert robot.collision_model(skip_base_vs_environment=False).collides(np.zeros(6), env=floor_touch)
    assert not robot.collision_model(skip_base_vs_environment=False).collides(np.zeros(6), env=table)


@pytest.mark.parametrize("kwargs, needle", [
    ({"center": [0, 0], "size": [1, 1, 1]}, r"center: expected shape \(3,\) or \(n, 3\)"),
    ({"center": [0, 0, 0], "size": [1, 0, 1]}, "size must be > 0 m"),
    ({"center": [0, 0, 0], "size": [1, -1, 1]}, "size must be > 0 m"),
    ({"center": [0, np.nan, 0], "size": [1, 1, 1]}, r"center\[0, 1\] must be finite"),
    ({"center": [0, 0, 0], "size": [1, np.inf, 1]}, "must be finite"),
    ({"center": [0, 0, 0], "size": [1, 1, 1], "rpy": [0, np.nan, 0]}, "rpy"),
    ({"center": [0, 0, 0], "size": [1, 1, 1], "rotation": np.diag([1.0, 1.0, -1.0])}, "not a rotation"),
    ({"center": [0, 0, 0], "size": [1, 1, 1], "rotation": 2 * np.eye(3)}, "not a rotation"),
    ({"center": [[0, 0, 0]] * 2, "size": [[1, 1, 1]] * 3}, "same number of boxes"),
])
def test_box_validation(kwargs, needle) -> None:
    with pytest.raises(cubearm.InputError, match=needle):
        Box(**kwargs)


def test_bad_arguments(robot) -> None:
    with pytest.raises(cubearm.InputError, match=r"margin must be a finite number in \[0, 1\] m, got -0.1"):
        robot.collides(np.zeros(6), margin=-0.1)
    with pytest.raises(cubearm.InputError, match=r"margin must be a finite number in \[0, 1\] m, got nan"):
        robot.collides(np.zeros(6), margin=float("nan"))
    with pytest.raises(cubearm.InputError, match=r"q: expected shape \(6,\) or \(n, 6\)"):
        robot.collides(np.zeros(5))
    with pytest.raises(cubearm.InputError, match=r"q\[1, 2\] must be finite"):
        robot.collides(np.array([np.zeros(6), [0, 0, np.nan, 0, 0, 0]]))
    with pytest.raises(cubearm.InputError, match="expected a cubearm.Box"):
        robot.collides(np.zeros(6), env=[(0, 0, 0)])  # type: ignore[list-item]
    with pytest.raises(cubearm.CollisionError, match="limit_padding"):
        robot.collision_model(limit_padding=-1.0)


# -- along a trajectory -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def swing(robot) -> cubearm.Trajectory:
    """Joint 1 turns 80 deg with the arm stretched forward (the gripper sweeps about 0.6 m)."""
    a = deg(-40, -70, -195, 0, 55, 0)
    b = deg(40, -70, -195, 0, 55, 0)
    return cubearm.plan(robot, np.array([a, b]), current_limit=None)


def _thin_plate(robot, traj, thickness: float) -> Box:
    """A thin vertical plate across the gripper's path at joint 1 = 0, clipping the lowest 2 mm of
    the fingers (link 6 box 3) as they sweep past."""
    q_mid = traj.sample(traj.duration / 2)[0]
    tip = robot.boxes(q_mid).vertices()[-1][:, 2].min()
    return Box([0.5, 0.0, tip + 0.002 - 0.005], [0.4, thickness, 0.01], name="plate")


def test_thin_obstacle_between_samples_is_found(robot, swing) -> None:
    plate = _thin_plate(robot, swing, 0.0005)
    dense_t = np.linspace(0.0, swing.duration, 400_001)
    dense = robot.collides(swing.sample(dense_t)[0], env=plate)
    assert dense.any(), "the test plate must lie on the path"
    t0, t1 = dense_t[dense][0], dense_t[dense][-1]
    assert t1 - t0 < 0.1 * swing.duration
    # samples every 2 (t1 - t0) placed around the contact: the plate slips between two of them
    dt = 2.0 * (t1 - t0) + 1e-3
    grid = np.concatenate([np.arange(t0 - dt / 4, -1e-12, -dt)[::-1], np.arange(t0 - dt / 4 + dt, swing.duration, dt)])
    assert np.any((grid < t0) & (grid + dt > t1))
    assert not robot.collides(swing.sample(grid)[0], env=plate).any()
    # the bound-based check finds it, at or before the first touch, and names the pair
    res = check_collisions(swing, env=plate, margin=0.005)
    assert res.ok is False and not res
    assert res.pair == Contact("link6", 3, "env", 0)
    assert res.t is not None and t0 - (t1 - t0) - 0.05 < res.t <= t0 + 1e-9
    assert np.allclose(res.q, swing.sample(res.t)[0], atol=1e-12)
    assert "collision at t =" in str(res) and "link6 box 3 / env box 0" in str(res)
    assert cubearm.check_collisions(swing, plate, 0.005).t == res.t


def test_trajectory_check_never_misses_what_dense_sampling_finds(robot, swing) -> None:
    rng = np.random.default_rng(11)
    for _ in range(6):
        thick = 10 ** rng.uniform(-4, -2)
        plate = _thin_plate(robot, swing, thick)
        plate = Box(plate.center[0] + rng.uniform(-0.05, 0.05, 3), plate.size[0],
                    rpy=[0.0, 0.0, rng.uniform(-0.5, 0.5)])
        dense_t = np.linspace(0.0, swing.duration, 200_001)
        dense = robot.collides(swing.sample(dense_t)[0], env=plate)
        res = check_collisions(swing, env=plate, margin=0.002)
        if dense.any():
            assert not res.ok
            assert res.t <= dense_t[np.argmax(dense)] + 1e-9


def test_trajectory_check_result_when_free(robot, swing) -> None:
    res = check_collisions(swing)
    assert res.ok and res.t is None and res.pair is None and res.q is None
    assert res.samples >= swing.duration / res.step
    assert res.step > 0 and res.margin == 0.005
    # the default speed bounds are the trajectory's own peaks (joint 1 moves, the others not)
    qd = swing.sample(np.linspace(0, swing.duration, 20001))[1]
    peak = np.abs(qd).max(axis=0)
    assert np.all(res.v_max >= peak) and res.v_max[0] < 1.01 * peak[0]
    # with the robot file's speed limits: a shorter step, the same answer
    slow = check_collisions(swing, v_max=robot.actuator("max_velocity"))
    assert slow.ok and slow.step < res.step
    with pytest.raises(cubearm.InputError, match=r"margin must be a finite number in \(0, 1\] m, got 0"):
        check_collisions(swing, margin=0.0)
    # a bound the trajectory breaks is an error, not a silent pass
    with pytest.raises(cubearm.CollisionError, match="above the bound"):
        check_collisions(swing, v_max=np.full(6, 0.1))

"""Cartesian task files and task planning (the paper's section III, first part): parsing, the
nearest valid solution, the errors that name the target, the collision check along the
trajectory, the pick-and-place example and `cubearm plan` with fig1.png."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cubearm
from cubearm.collision import Box, Contact
from cubearm.task import TaskError, load_task, parse_task
from cubearm.task_plan import TargetError, TrajectoryCollisionError, choose_solution, plan_task

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "pick_place.toml"

CART = """
[task]
name = "c"
[start]
q_deg = [0, -70, -195, 0, 55, 165]
[planner]
current_limit = false
[collision]
margin = 0.004
[[target]]
name = "a"
position = [0.5, 0.0, 0.05]
rpy_deg = [180, 0, 15]
[[target]]
position = [0.5, 0.0, -0.05]
quaternion = [0.0, 0.9914449, 0.1305262, 0.0]
q_hint_deg = [0, -60, -190, 0, 40, 165]
[[environment.box]]
name = "table"
center = [0.55, 0.0, -0.27]
size = [0.5, 1.0, 0.04]
rpy_deg = [0, 0, 10]
"""


def deg(*q: float) -> np.ndarray:
    return np.radians(np.array(q, dtype=float))


def test_parse_cartesian_task() -> None:
    t = parse_task(CART, "c.toml")
    assert t.is_cartesian and t.via_points is None
    assert np.allclose(t.start, deg(0, -70, -195, 0, 55, 165))
    assert [x.name for x in t.targets] == ["a", "target 2"]
    assert t.margin == 0.004 and t.collision_check == "error" and t.distance == "joint"
    # rpy (180, 0, 15) deg and the quaternion of a half turn about (cos 7.5, sin 7.5, 0) agree
    assert np.allclose(t.targets[0].T[:3, :3], t.targets[1].T[:3, :3], atol=1e-6)
    assert np.allclose(t.targets[1].T[:3, 3], [0.5, 0.0, -0.05])
    assert t.targets[0].q_hint is None and np.allclose(t.targets[1].q_hint, deg(0, -60, -190, 0, 40, 165))
    (table,) = t.environment
    assert table.names == ["table"] and np.allclose(table.size, [[0.5, 1.0, 0.04]])
    assert np.allclose(table.rotation[0], cubearm.pose.rpy_to_matrix(0, 0, np.radians(10)))
    assert t.planner["current_limit"] is None


def test_joint_tasks_still_parse_and_default_to_warn() -> None:
    t = parse_task("[[via]]\nq_deg = [0, -60, -90, 0, -30, 0]\n[[via]]\nq_deg = [0, -50, -90, 0, -30, 0]\n", "j.toml")
    assert not t.is_cartesian and t.via_points.shape == (2, 6) and t.collision_check == "warn"
    t = parse_task("[collision]\nmargin = 0.01\n[[via]]\nq_deg = [0, -60, -90, 0, -30, 0]\n[[via]]\n"
                   "q_deg = [0, -50, -90, 0, -30, 0]\n", "j.toml")
    assert t.collision_check == "error" and t.margin == 0.01


@pytest.mark.parametrize("edit, needle", [
    (("[start]\nq_deg = [0, -70, -195, 0, 55, 165]\n", ""), "c.toml: start: a Cartesian task needs [start]"),
    (("rpy_deg = [180, 0, 15]", "rpy_deg = [180, 0, 15]\nquaternion = [1, 0, 0, 0]"), "target 1: give the orientation"),
    (("rpy_deg = [180, 0, 15]", ""), "target 1: give the orientation"),
    (("quaternion = [0.0, 0.9914449, 0.1305262, 0.0]", "quaternion = [0, 2, 0, 0]"), "target 2.quaternion: must be a unit"),
    (("position = [0.5, 0.0, 0.05]", "position = [0.5, 0.0]"), "target 1.position: expected 3 numbers"),
    (("position = [0.5, 0.0, 0.05]", "pos = [0.5, 0.0, 0.05]"), "target 1.pos: unknown key"),
    (("size = [0.5, 1.0, 0.04]", "size = [0.5, 0.0, 0.04]"), "environment.box 1.size: every size must be > 0"),
    (("size = [0.5, 1.0, 0.04]", ""), "environment.box 1.size: missing"),
    (("margin = 0.004", "margin = -1"), "collision.margin: must be in (0, 1] m, got -1"),
    (("margin = 0.004", "margin = 0.004\ncheck = \"maybe\""), "collision.check: expected"),
    (("name = \"c\"", "name = \"c\"\ndistance = \"far\""), "task.distance: expected"),
    (("[[target]]\nname = \"a\"", "[[via]]\nq_deg = [0, 0, 0, 0, 0, 0]\n[[target]]\nname = \"a\""), "not both"),
])
def test_cartesian_task_errors_name_the_key(edit, needle) -> None:
    text = CART.replace(*edit, 1)
    assert text != CART
    with pytest.raises(TaskError) as e:
        parse_task(text, "c.toml")
    assert needle in str(e.value)


def test_missing_motion_message_mentions_both_forms() -> None:
    with pytest.raises(TaskError, match=r"via: give the motion .* or as \[start\]"):
        parse_task("[task]\nname = 'x'\n", "x.toml")


# -- choosing the solutions -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def robot() -> cubearm.Robot:
    return cubearm.Robot.powercube6()


def _nearest_free(robot, T, ref, env, margin, w=np.ones(6)):
    sols = robot.ik(T, q_ref=ref)
    free = ~robot.collides(sols, env, margin)
    d = np.sqrt((((sols - ref) * w) ** 2).sum(axis=1))
    d[~free] = np.inf
    return sols[int(np.argmin(d))], sols, free


def test_plan_task_picks_the_nearest_valid_solution(robot) -> None:
    task = parse_task(CART, "c.toml")
    plan = plan_task(robot, task)
    assert isinstance(plan, cubearm.Plan) and plan.ok and plan.collision.ok
    assert plan.via_points.shape == (3, 6) and np.allclose(plan.via_points[0], task.start)
    prev = task.start
    for c, t in zip(plan.choices, task.targets):
        ref = prev if t.q_hint is None else t.q_hint
        want, sols, free = _nearest_free(robot, t.T, ref, task.environment, task.margin)
        assert len(sols) > 1  # a real choice
        assert np.allclose(c.q, want) and np.allclose(c.reference, ref)
        assert np.allclose(robot.fk(c.q), t.T, atol=1e-9)
        assert np.all(c.q >= robot.q_min) and np.all(c.q <= robot.q_max)
        prev = c.q
    assert np.allclose(plan.trajectory.sample(plan.trajectory.via_times)[0], plan.via_points, atol=1e-12)
    assert not robot.collides(plan.via_points, task.environment, task.margin).any()


def test_weighted_distance_and_hints(robot) -> None:
    task = parse_task(CART, "c.toml")
    w = 1.0 / robot.actuator("max_velocity")
    t = task.targets[0]
    c = choose_solution(robot, t, 0, task.start, task.environment, task.margin, "weighted")
    want, _, _ = _nearest_free(robot, t.T, task.start, task.environment, task.margin, w)
    assert np.allclose(c.q, want)
    # a hint near a far solution selects that one
    sols = robot.ik(t.T, q_ref=task.start)
    far = sols[int(np.argmax(np.abs(sols - task.start).sum(axis=1)))]
    t.q_hint = far + 0.01
    c = choose_solution(robot, t, 0, task.start, task.environment, task.margin)
    assert np.allclose(c.q, far) and np.allclose(c.reference, far + 0.01)


def test_nearest_solution_in_collision_is_skipped(robot) -> None:
    task = parse_task(CART, "c.toml")
    t = task.targets[0]
    best, sols, _ = _nearest_free(robot, t.T, task.start, [], task.margin)
    # a small box in the nearest solution's upper-arm pipe (link 2 box 1, 100 mm off the shoulder
    # axis: the mirrored solutions, joint 1 turned by 180 deg, carry the pipe on the other side)
    b = robot.boxes(best)
    k = next(i for i in range(len(b)) if (b.body[i], b.index[i]) == ("link2", 1))
    block = Box(b.center[k], [0.02, 0.02, 0.02], name="block")
    env = task.environment + [block]
    free = ~robot.collides(sols, env, task.margin)
    assert free.any() and not free.all()
    c = choose_solution(robot, t, 0, task.start, env, task.margin)
    want, _, _ = _nearest_free(robot, t.T, task.start, env, task.margin)
    assert np.allclose(c.q, want) and not np.allclose(c.q, best)
    assert c.free.tolist() == free.tolist()


def test_unreachable_target_is_named(robot) -> None:
    task = parse_task(CART.replace("position = [0.5, 0.0, 0.05]", "position = [2.5, 0.0, 0.05]"), "c.toml")
    with pytest.raises(TargetError) as e:
        plan_task(robot, task)
    assert isinstance(e.value, cubearm.PlanningError)
    assert e.value.reason == "unreachable" and e.value.target == 0 and e.value.name == "a"
    assert "target 1 ('a') is unreachable: out of reach: the wrist centre is" in str(e.value)


def test_target_outside_the_limits_is_named(robot) -> None:
    T = robot.fk(deg(0, -60, -90, 0, 130, 0))  # joint 5 at 130 deg, beyond its 115 deg limit
    task = parse_task(CART, "c.toml")
    task.targets[1].T = T
    task.targets[1].q_hint = None
    with pytest.raises(TargetError) as e:
        plan_task(robot, task)
    assert e.value.reason == "outside_limits" and e.value.target == 1
    assert "target 2 has no solution within the joint limits" in str(e.value)
    assert "joint 5" in str(e.value)


def test_target_in_collision_lists_the_pairs(robot) -> None:
    task = parse_task(CART, "c.toml")
    flange = task.targets[1].T[:3, 3]
    # a crate where target 2's fingers go (z from -0.2 to -0.14 m; the start and target 1 clear it)
    task.environment.append(Box(flange + [0, 0, -0.12], [0.2, 0.2, 0.06], name="crate"))
    with pytest.raises(TargetError) as e:
        plan_task(robot, task)
    err = e.value
    assert err.reason == "in_collision" and err.target == 1 and len(err.pairs) == len(err.solutions) > 1
    for ps in err.pairs:
        assert Contact("link6", 3, "env", 1) in ps
    assert "target 2: every one of its" in str(err) and "link6 box 3 / env box 1" in str(err)


def test_start_in_collision_is_named(robot) -> None:
    task = parse_task(CART, "c.toml")
    task.start = deg(0, 40, -225, 0, 0, 0)
    with pytest.raises(TargetError, match="start configuration collides.*base box 0 / link4 box 1") as e:
        plan_task(robot, task)
    assert e.value.reason == "start_in_collision"


SWING = """
[task]
name = "swing"
[start]
q_deg = [-40, -70, -195, 0, 55, 0]
[planner]
current_limit = false
[[target]]
name = "other side"
position = [{x}, {y}, {z}]
rpy_deg = [180, 0, {yaw}]
q_hint_deg = [40, -70, -195, 0, 55, 0]
[[environment.box]]
name = "thin plate"
center = [0.5, 0.0, {pz}]
size = [0.4, 0.0005, 0.01]
"""


def _swing_text(robot) -> str:
    q_end = deg(40, -70, -195, 0, 55, 0)
    T = robot.fk(q_end)
    rpy = cubearm.pose.matrix_to_rpy(T[:3, :3])
    assert np.allclose(np.degrees(rpy[:2]), [180, 0], atol=1e-6) or np.allclose(np.degrees(rpy[:2]), [-180, 0], atol=1e-6)
    mid = robot.boxes(deg(0, -70, -195, 0, 55, 0)).vertices()[-1][:, 2].min()
    return SWING.format(x=T[0, 3], y=T[1, 3], z=T[2, 3], yaw=np.degrees(rpy[2]), pz=mid + 0.002 - 0.005)


def test_collision_between_via_points_raises_with_time_and_pair(robot) -> None:
    task = parse_task(_swing_text(robot), "s.toml")
    assert not robot.collides(task.start, task.environment, task.margin)
    with pytest.raises(TrajectoryCollisionError) as e:
        plan_task(robot, task)
    err = e.value
    assert isinstance(err, cubearm.PlanningError)
    assert err.pair == Contact("link6", 3, "env", 0)
    assert 0 < err.t < err.plan.trajectory.duration
    assert f"t = {err.t:.4f} s" in str(err) and "between via-points 0 and 1" in str(err)
    assert "link6 box 3 / env box 0" in str(err)
    # both via-points are free: the collision is only between them
    assert not robot.collides(err.plan.via_points, task.environment, task.margin).any()
    # with check = "warn" the plan comes back with the failure in it
    task.collision_check = "warn"
    p = plan_task(robot, task)
    assert not p.ok and p.collision.t == err.t and p.collision.pair == err.pair


# -- the example and the CLI ----------------------------------------------------------------------
def test_pick_place_example_plans_and_passes_the_collision_check(robot) -> None:
    task = load_task(EXAMPLE)
    assert task.is_cartesian and len(task.targets) >= 4 and len(task.environment) >= 2
    plan = plan_task(None, task)
    assert plan.ok and plan.collision.ok and plan.collision.margin == task.margin
    assert not robot.collides(plan.via_points, task.environment, task.margin).any()
    assert not robot.collides(np.zeros(6))
    # targets near the joint limits: some via-point comes within 20 deg of a limit
    lo, hi = robot.q_min, robot.q_max
    room = np.minimum(plan.via_points - lo, hi - plan.via_points)
    assert np.degrees(room.min()) < 20
    check = plan.trajectory.check(1000.0)
    assert all(np.max(check[k]) <= 1 + 1e-6 for k in ("velocity", "acceleration", "jerk", "position", "current"))
    # the tables stay clear of the arm's support even when the base is tested too
    full = robot.collision_model(skip_base_vs_environment=False)
    assert not full.collides(plan.via_points, task.environment, task.margin).any()


def test_cli_plans_a_cartesian_task_and_writes_fig1(tmp_path: Path) -> None:
    out = tmp_path / "pp"
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "plan", str(EXAMPLE), "--out", str(out), "--json",
                        "--fig1-at", "2"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["collision"]["ok"] is True and s["collision"]["environment_boxes"] >= 2
    assert len(s["targets"]) == len(load_task(EXAMPLE).targets)
    for name in ("trajectory.csv", "trajectory.json", "fig2.png", "fig1.png"):
        assert (out / name).stat().st_size > 0
    assert (out / "fig1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_collision_between_via_points_is_one_line(tmp_path: Path, robot) -> None:
    f = tmp_path / "s.toml"
    f.write_text(_swing_text(robot))
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "plan", str(f), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert "the trajectory collides at t =" in p.stderr and "link6 box 3 / env box 0" in p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "o").exists()


def test_cli_fig1_at_checks_its_argument(tmp_path: Path) -> None:
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "plan", str(EXAMPLE), "--out", str(tmp_path / "o"),
                        "--fig1-at", "99"], capture_output=True, text=True)
    assert p.returncode == 2 and "--fig1-at: via-point 99 does not exist" in p.stderr
    assert not (tmp_path / "o").exists()

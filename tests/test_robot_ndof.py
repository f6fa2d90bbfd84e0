"""Arms of any number of joints through the Python API: shapes, joint kinds, base and tool
frames, the motor model being optional, and the errors that name the joint and the shapes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cubearm
from cubearm import IkError, InputError, ModelError
from cubearm.collision import body_names
from cubearm.task import TaskError, parse_task

ARMS = Path(__file__).resolve().parents[1] / "crates" / "cubearm" / "tests" / "robots"


def load(name: str) -> cubearm.Robot:
    return cubearm.Robot.from_file(ARMS / f"{name}.toml")


PANDA, UR5, SCARA, PEND, HUNG, SNAKE = (load(n) for n in ("panda", "ur5", "scara4", "pendulum", "puma_ceiling", "snake10"))


def test_dof_kinds_and_classes():
    assert [r.dof for r in (PEND, SCARA, UR5, HUNG, PANDA, SNAKE)] == [1, 4, 6, 6, 7, 10]
    assert SCARA.joint_kinds == ["revolute", "revolute", "prismatic", "revolute"]
    assert PEND.continuous.tolist() == [True] and PEND.q_min[0] == -np.inf and PEND.q_max[0] == np.inf
    assert (cubearm.Robot.powercube6().ik_class, HUNG.ik_class, UR5.ik_class, PANDA.ik_class) == (
        "opw", "opw", "three_parallel", "numerical")
    assert [r.ik_class for r in (PEND, SCARA, SNAKE)] == ["numerical"] * 3
    assert cubearm.Robot.powercube6().has_motor_model and not PANDA.has_motor_model
    assert body_names(7) == ("base", *(f"link{k}" for k in range(1, 8)), "env")


@pytest.mark.parametrize(
    "call, shape",
    [
        (lambda r, q: r.fk(q), (4, 4)),
        (lambda r, q: r.link_poses(q), ("n", 4, 4)),
        (lambda r, q: r.jacobian(q), (6, "n")),
        (lambda r, q: r.rnea(q, q, q), ("n",)),
        (lambda r, q: r.gravity(q), ("n",)),
        (lambda r, q: r.mass_matrix(q), ("n", "n")),
        (lambda r, q: r.forward_dynamics(q, q, q), ("n",)),
    ],
)
@pytest.mark.parametrize("name", ["pendulum", "scara4", "panda", "snake10"])
def test_shapes_follow_the_dof(call, shape, name):
    r = load(name)
    n = r.dof
    want = tuple(n if s == "n" else s for s in shape)
    q = np.full(n, 0.1)
    assert call(r, q).shape == want
    assert call(r, np.tile(q, (3, 1))).shape == (3, *want)
    with pytest.raises(InputError) as e:
        call(r, np.zeros(n + 1))
    assert str(e.value) == f"q: expected shape ({n},) or (n, {n}), got ({n + 1},)"
    with pytest.raises(InputError, match=rf"^q: expected shape \({n},\) or \(n, {n}\), got \(2, {n - 1}\)$"):
        call(r, np.zeros((2, n - 1)))


def test_the_other_arguments_name_their_shapes_too():
    z = np.zeros(7)
    with pytest.raises(InputError, match=r"^qd: expected shape \(7,\) or \(n, 7\), got \(6,\)$"):
        PANDA.rnea(z, np.zeros(6), z)
    with pytest.raises(InputError, match=r"^q and qd must have the same shape, got \(2, 7\) and \(3, 7\)$"):
        PANDA.rnea(np.zeros((2, 7)), np.zeros((3, 7)), np.zeros((2, 7)))
    with pytest.raises(InputError, match=r"^q_ref: expected shape \(6,\) or \(n, 6\), got \(7,\)$"):
        cubearm.Robot.powercube6().ik(np.eye(4), q_ref=z)
    with pytest.raises(InputError, match=r"^weights: expected shape \(6,\), got \(7,\)$"):
        HUNG.ik_nearest(HUNG.fk(np.full(6, 0.2)), np.zeros(6), weights=np.ones(7))
    with pytest.raises(InputError, match=r"^v_max: expected shape \(7,\), got \(6,\)$"):
        PANDA.collision_model().trajectory_step(np.ones(6), 0.01)


def test_ik_of_every_arm_round_trips():
    """Every test arm has an IK solver of its class: the pose's configuration is found, every
    solution reproduces the pose and lies within the limits; ik_nearest from nearby returns it."""
    rng = np.random.default_rng(5)
    for r in (PEND, SCARA, UR5, HUNG, PANDA, SNAKE):
        lo = np.where(np.isfinite(r.q_min), r.q_min, -np.pi)
        hi = np.where(np.isfinite(r.q_max), r.q_max, np.pi)
        for _ in range(20):
            q = lo + rng.random(r.dof) * (hi - lo)
            T = r.fk(q)
            sols = r.ik(T, q_ref=q)
            st = r.ik_status(T)
            assert st.reason == "solved" and len(sols) >= 1, (r.name, st.message)
            for s in sols:
                assert np.abs(r.fk(s) - T).max() < 1e-9, r.name
                assert np.all(s >= r.q_min - 1e-12) and np.all(s <= r.q_max + 1e-12)
            # the nearest to the pose's own configuration is that configuration (a closed form
            # lists it; the numerical search starts from q_ref and is there at once)
            near = r.ik_nearest(T, q)
            assert np.abs(near - q).max() < 1e-9, (r.name, near, q)
    # a batch of the Panda: each pose has solutions
    qs = np.array([[0.1 * k, -0.3, 0.2, -1.5, 0.1, 1.2, 0.3] for k in range(3)])
    q, index = PANDA.ik_batch(np.stack([PANDA.fk(x) for x in qs]))
    assert q.shape[1] == 7 and sorted(set(index.tolist())) == [0, 1, 2]


def test_numerical_ik_says_why_it_fails():
    far = PANDA.fk(np.zeros(7))
    far[0, 3] = 3.0
    st = PANDA.ik_status(far)
    assert st.reason == "out_of_reach" and "reaches at most" in st.message
    with pytest.raises(IkError) as e:
        PANDA.ik_nearest(far, np.zeros(7))
    assert e.value.reason == "out_of_reach"


def test_base_and_tool_frames():
    """fk = base * (MDH product) * tool, and IK of a tool pose in the world finds the
    configuration (the ceiling PUMA: base turned 180 deg about x, a tool 120 mm past the flange)."""
    upright = cubearm.Robot.puma560()
    q = np.array([0.3, -0.6, 0.8, 0.2, -0.5, 1.0])
    assert np.allclose(HUNG.base[:3, 3], [0.5, -0.2, 1.6]) and np.allclose(HUNG.tool[:3, 3], [0, 0, 0.12])
    want = HUNG.base @ upright.fk(q) @ HUNG.tool
    assert np.abs(HUNG.fk(q) - want).max() < 1e-14
    assert np.abs(HUNG.link_poses(q)[-1] - HUNG.base @ upright.fk(q)).max() < 1e-14
    sols = HUNG.ik(HUNG.fk(q))
    assert np.abs(sols - q).max(axis=1).min() < 1e-9
    assert np.abs(HUNG.fk(sols) - HUNG.fk(q)).max() < 1e-9
    # gravity is the world's: hung upside down, the arm's joint 2 torque changes sign
    assert np.sign(HUNG.gravity(q)[1]) == -np.sign(upright.gravity(q)[1])
    assert np.array_equal(cubearm.Robot.powercube6().base, np.eye(4))


def test_the_motor_model_is_optional_and_what_needs_it_names_the_joint():
    assert UR5.actuator("max_velocity").shape == (6,) and UR5.actuator("max_torque")[0] == 150.0
    with pytest.raises(ModelError) as e:
        UR5.actuator("igap")
    assert e.value.key == "joint 1 (ur5_joint1) motor" and "missing" in str(e.value)
    with pytest.raises(ModelError, match=r"joint 1 \(panda_joint1\) motor: missing"):
        PANDA.modules
    from cubearm import _native

    with pytest.raises(ModelError, match=r"joint 1 \(ur5_joint1\) motor: missing"):
        _native.PowerCubeArm(UR5._r, [0.0] * 6)


def test_a_prismatic_joint_slides():
    q = np.array([0.3, -0.5, 0.0, 0.2])
    q2 = q.copy()
    q2[2] = 0.1
    assert np.abs(SCARA.fk(q2)[:3, 3] - SCARA.fk(q)[:3, 3] - [0, 0, -0.1]).max() < 1e-15
    # its column of the Jacobian is the axis; its generalised force holds the weight it carries
    # (quill 1.2 kg and wrist 0.4 kg; z3 points down, so the force is along -z3)
    assert np.abs(SCARA.jacobian(q)[:, 2] - [0, 0, -1, 0, 0, 0]).max() < 1e-15
    assert SCARA.gravity(q)[2] == pytest.approx(-(1.2 + 0.4) * 9.81, rel=1e-12)


def test_collision_names_the_links_of_any_arm():
    r = SNAKE
    assert r.collision_model().bodies[-2] == "link10"
    assert r.collides(np.zeros(10)) is False
    assert r.collides(np.zeros((4, 10))).shape == (4,)
    assert r.boxes(np.zeros(10)).center.shape == (0, 3)


def test_task_files_take_the_robots_joint_count(tmp_path):
    q7 = ", ".join(["10"] * 7)
    t = parse_task(f'[task]\nrobot = "{ARMS / "panda.toml"}"\n[[via]]\nq_deg = [{q7}]\n[[via]]\nq_deg = [{q7}]\n', "t.toml")
    assert t.via_points.shape == (2, 7)
    with pytest.raises(TaskError, match=r"t.toml: via 1.q_deg: expected 7 numbers, got 6"):
        parse_task(f'[task]\nrobot = "{ARMS / "panda.toml"}"\n[[via]]\nq_deg = [1, 2, 3, 4, 5, 6]\n', "t.toml")
    # a prismatic joint's value is not an angle: SI values only
    with pytest.raises(TaskError, match=r"via 1.q_deg: joint 3 is prismatic; give q = \[...\] in SI units"):
        parse_task(f'[task]\nrobot = "{ARMS / "scara4.toml"}"\n[[via]]\nq_deg = [1, 2, 3, 4]\n', "t.toml")
    t = parse_task(f'[task]\nrobot = "{ARMS / "scara4.toml"}"\n[[via]]\nq = [0.1, 0.2, 0.05, 0.3]\n[[via]]\nq = [0.2, 0.1, 0.1, 0.0]\n', "t.toml")
    assert t.via_points[0].tolist() == [0.1, 0.2, 0.05, 0.3]

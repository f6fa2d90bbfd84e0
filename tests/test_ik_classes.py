"""IK of every class through the public API, against roboticstoolbox: the UR5's three-parallel
closed form (FK of every solution = rtb's fkine; the solution count = a brute-force search with
rtb's own numerical IK from many starts) and the Panda's numerical solver (round trips on random
reachable poses, success counted). The robots are built from rtb's own DH tables."""

import numpy as np
import pytest
import roboticstoolbox as rtb
from _robot_data import urdf
from test_urdf_pinocchio import ARMS

import cubearm

TAU = 2.0 * np.pi


def _toml(name: str, rows: list[tuple[float, float, float]], q_lim: np.ndarray, tool: np.ndarray) -> str:
    """A robot file of Craig MDH rows (alpha rad, a m, d m); unit limits and links (IK reads none)."""
    r = tool[:3, :3]
    # roll-pitch-yaw (x, then y, then z, fixed axes) of the tool rotation
    rpy = [float(v) for v in (np.arctan2(r[2, 1], r[2, 2]), np.arcsin(-r[2, 0]), np.arctan2(r[1, 0], r[0, 0]))]
    out = [f'[robot]\nname = "{name}"\n', f"[tool]\nxyz = {list(map(float, tool[:3, 3]))}\nrpy = {rpy}\n"]
    for k, (alpha, a, d) in enumerate(rows):
        out.append(
            f'[[joint]]\nname = "j{k + 1}"\nalpha = {float(alpha)!r}\na = {float(a)!r}\nd = {float(d)!r}\n'
            f"q_min = {float(q_lim[0][k])!r}\nq_max = {float(q_lim[1][k])!r}\n"
            "[joint.limits]\nmax_velocity = 1.0\nmax_acceleration = 1.0\nmax_jerk = 1.0\nmax_torque = 1.0\n"
            "[joint.link]\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\ninertia = { xx = 0.01, yy = 0.01, zz = 0.01, xy = 0, xz = 0, yz = 0 }\n"
        )
    return "\n".join(out)


def _ur5() -> tuple[cubearm.Robot, "rtb.DHRobot"]:
    """rtb's UR5 (standard DH) regrouped into Craig MDH rows: row i is (alpha_{i-1}, a_{i-1}, d_i);
    the last Tx(a_6) Rx(alpha_6) is the identity. Limits +-pi: one representation per branch."""
    ur = rtb.models.DH.UR5()
    alpha = [link.alpha for link in ur.links]
    a = [link.a for link in ur.links]
    d = [link.d for link in ur.links]
    assert a[5] == 0.0 and alpha[5] == 0.0
    rows = [(0.0, 0.0, d[0])] + [(alpha[k - 1], a[k - 1], d[k]) for k in range(1, 6)]
    lim = np.array([[-np.pi] * 6, [np.pi] * 6])
    return cubearm.Robot.from_toml(_toml("ur5", rows, lim, np.eye(4)), "ur5.toml"), ur


def _distinct(sols: np.ndarray, tol: float = 1e-6) -> list[np.ndarray]:
    """Solutions distinct modulo 2 pi (within tol in every joint)."""
    out: list[np.ndarray] = []
    for s in sols:
        if not any(np.all(np.abs((s - k + np.pi) % TAU - np.pi) < tol) for k in out):
            out.append(s)
    return out


def test_ur5_closed_form_against_roboticstoolbox():
    robot, ur = _ur5()
    assert robot.ik_class == "three_parallel", robot.ik_no_closed_form
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 6)
        T = ur.fkine(q).A
        # the same arm: cubearm's FK is rtb's
        assert np.abs(robot.fk(q) - T).max() < 1e-12
        sols = robot.ik(T)
        assert robot.ik_status(T).count == len(sols) >= 1
        assert any(np.abs(s - q).max() < 1e-7 for s in sols), q
        for s in sols:
            assert np.abs(ur.fkine(s).A - T).max() < 1e-9, s
            assert np.all(np.abs(s) <= np.pi + 1e-12)


def test_ur5_solution_count_equals_a_brute_force_search():
    """rtb's Levenberg-Marquardt from 150 random starts per pose finds no solution the closed form
    lacks, and every closed-form solution is found by it: the counts agree (8 for generic poses)."""
    robot, ur = _ur5()
    rng = np.random.default_rng(4)
    for _ in range(4):
        q = rng.uniform(-np.pi, np.pi, 6)
        T = ur.fkine(q)
        ours = _distinct(robot.ik(T.A))
        found = []
        for _ in range(150):
            r = ur.ikine_LM(T, q0=rng.uniform(-np.pi, np.pi, 6), tol=1e-14)
            if r.success and np.abs(ur.fkine(r.q).A - T.A).max() < 1e-9:
                found.append(np.asarray(r.q))
        brute = _distinct(np.array(found), tol=1e-5)
        assert len(brute) == len(ours), (len(brute), len(ours))
        for b in brute:
            assert any(np.all(np.abs((b - s + np.pi) % TAU - np.pi) < 1e-5) for s in ours), b


def test_panda_numerical_round_trips_through_robot():
    """rtb's Panda (modified DH, its tool): random reachable poses within the limits, solved from
    the middle of the joint box; every answer checked with rtb's fkine. Success counted."""
    p = rtb.models.DH.Panda()
    rows = [(link.alpha, link.a, link.d) for link in p.links]
    robot = cubearm.Robot.from_toml(_toml("panda", rows, p.qlim, p.tool.A), "panda.toml")
    assert robot.ik_class == "numerical" and robot.dof == 7
    assert "the arm has 7" in robot.ik_no_closed_form
    rng = np.random.default_rng(5)
    q_mid = 0.5 * (p.qlim[0] + p.qlim[1])
    n, solved = 1000, 0
    for _ in range(n):
        q = rng.uniform(p.qlim[0], p.qlim[1])
        T = p.fkine(q).A
        assert np.abs(robot.fk(q) - T).max() < 1e-12
        try:
            s = robot.ik_nearest(T, q_mid)
        except cubearm.IkError as e:
            assert e.reason in ("not_converged", "outside_limits"), e
            continue
        assert np.abs(p.fkine(s).A - T).max() < 1e-9
        assert np.all(s >= p.qlim[0]) and np.all(s <= p.qlim[1])
        solved += 1
    assert solved >= 0.995 * n, solved
    # several distinct solutions of one pose, each a round trip, the nearest to q_ref first
    q = rng.uniform(p.qlim[0], p.qlim[1])
    T = p.fkine(q).A
    sols = robot.ik(T, q_ref=q)
    assert len(sols) >= 2 and np.abs(sols[0] - q).max() < 1e-9
    d = np.sum((sols - q) ** 2, axis=1)
    assert np.all(np.diff(d) >= -1e-15)
    for s in sols:
        assert np.abs(p.fkine(s).A - T).max() < 1e-9


@pytest.mark.parametrize("arm", ARMS, ids=[a.id for a in ARMS])
def test_every_example_robot_data_arm_round_trips(arm):
    """IK round trips through Robot.from_urdf on every arm that test_urdf_pinocchio checks
    against Pinocchio (FK there to 1e-9, so cubearm's FK is the oracle here): the class from the
    geometry, ik_nearest from the middle of the joint box, success counted."""
    kw = {"tip_link": arm.tip, "skip_missing_meshes": True}
    if arm.base:
        kw["base_link"] = arm.base
    r = cubearm.Robot.from_urdf(urdf(arm.rel), **kw)
    assert r.dof == arm.dof
    lo = np.where(np.isfinite(r.q_min), r.q_min, -np.pi)
    hi = np.where(np.isfinite(r.q_max), r.q_max, np.pi)
    rng = np.random.default_rng(1)
    n, solved = 200, 0
    for _ in range(n):
        T = r.fk(lo + rng.random(r.dof) * (hi - lo))
        try:
            s = r.ik_nearest(T, 0.5 * (lo + hi))
        except cubearm.IkError:
            continue
        assert np.abs(r.fk(s) - T).max() < 1e-9 and np.all(s >= r.q_min) and np.all(s <= r.q_max)
        solved += 1
    assert solved >= 0.995 * n, (r.ik_class, solved)

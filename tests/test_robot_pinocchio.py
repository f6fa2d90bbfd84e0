"""cubearm.robot (kinematics and dynamics) against Pinocchio on the exported URDF.

For each arm, one seeded set of N random states (q uniform within the joint limits, qd and qdd
uniform within the actuators' velocity and acceleration limits) is evaluated by cubearm in single
batch calls and by Pinocchio in a Python loop.

Tolerances (all 1e-9):
  * poses (m, and rotation entries) and Jacobians (m/rad, rad/rad): absolute;
  * torques (N m), mass matrices (kg m^2) and accelerations (rad/s^2): relative to the largest
    entry of the state's reference value, floored at 1 (so absolute for entries below 1), i.e.
    ``max|got - want| <= 1e-9 * max(1, max|want|)`` per state.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pinocchio as pin
import pytest

import cubearm
from _robot_text import set_joint_key

N = 1000
TOL = 1e-9

PAYLOAD = dict(
    mass=1.7,
    com=[0.012, -0.021, 0.065],
    inertia=[[4.0e-3, 2.0e-4, -1.0e-4], [2.0e-4, 5.0e-3, 3.0e-4], [-1.0e-4, 3.0e-4, 3.0e-3]],
)


def make_robot(name: str) -> cubearm.Robot:
    if name == "powercube6+payload":
        return cubearm.Robot.powercube6().with_payload(**PAYLOAD)
    return cubearm.Robot.builtin(name)


def pin_model(r: cubearm.Robot) -> pin.Model:
    m = pin.buildModelFromXML(r.to_urdf())
    m.gravity.linear = r.gravity_vector
    return m


def states(r: cubearm.Robot, seed: int, n: int = N):
    rng = np.random.default_rng(seed)
    q = rng.uniform(r.q_min, r.q_max, (n, 6))
    vmax, amax = r.actuator("max_velocity"), r.actuator("max_acceleration")
    qd = rng.uniform(-vmax, vmax, (n, 6))
    qdd = rng.uniform(-amax, amax, (n, 6))
    return q, qd, qdd


def rel_err(got: np.ndarray, want: np.ndarray) -> float:
    """max |got - want| / max(1, max |want|) (one state)."""
    return float(np.abs(got - want).max() / max(1.0, np.abs(want).max()))


class Case:
    """One arm, its Pinocchio model, N states and cubearm's batch results."""

    def __init__(self, name: str, seed: int) -> None:
        self.name = name
        self.r = r = make_robot(name)
        self.model = pin_model(r)
        self.data = self.model.createData()
        self.q, self.qd, self.qdd = states(r, seed)
        self.flange = self.model.getFrameId("link6")
        self.links = [self.model.getFrameId(f"link{k}") for k in range(1, 7)]


@pytest.fixture(scope="module", params=["powercube6", "puma560", "powercube6+payload"])
def case(request) -> Case:
    return Case(request.param, seed=20240 + request.param_index)


def test_pinocchio_model_has_six_revolute_joints(case: Case):
    m = case.model
    assert (m.nq, m.nv, m.njoints) == (6, 6, 7)
    assert list(m.names)[1:] == case.r.joint_names
    assert np.allclose(m.lowerPositionLimit, case.r.q_min, atol=0, rtol=1e-15)
    assert np.allclose(m.upperPositionLimit, case.r.q_max, atol=0, rtol=1e-15)


def test_fk_flange_and_link_poses(case: Case):
    r, m, d = case.r, case.model, case.data
    T = r.fk(case.q)
    L = r.link_poses(case.q)
    assert T.shape == (N, 4, 4) and L.shape == (N, 6, 4, 4)
    worst_t = worst_l = 0.0
    for i in range(N):
        pin.framesForwardKinematics(m, d, case.q[i])
        worst_t = max(worst_t, np.abs(d.oMf[case.flange].homogeneous - T[i]).max())
        for k, fid in enumerate(case.links):
            worst_l = max(worst_l, np.abs(d.oMf[fid].homogeneous - L[i, k]).max())
    assert worst_t <= TOL, f"{case.name}: flange pose differs by {worst_t:.3e}"
    assert worst_l <= TOL, f"{case.name}: link poses differ by {worst_l:.3e}"
    # the flange is link 6
    assert np.array_equal(L[:, 5], T)


def test_jacobian_local_world_aligned(case: Case):
    r, m, d = case.r, case.model, case.data
    J = r.jacobian(case.q)
    assert J.shape == (N, 6, 6)
    worst = 0.0
    for i in range(N):
        Jp = pin.computeFrameJacobian(m, d, case.q[i], case.flange, pin.LOCAL_WORLD_ALIGNED)
        worst = max(worst, np.abs(Jp - J[i]).max())
    assert worst <= TOL, f"{case.name}: Jacobian differs by {worst:.3e}"


def test_rnea(case: Case):
    r, m, d = case.r, case.model, case.data
    tau = r.rnea(case.q, case.qd, case.qdd)
    assert tau.shape == (N, 6)
    worst = max(
        rel_err(tau[i], pin.rnea(m, d, case.q[i], case.qd[i], case.qdd[i])) for i in range(N)
    )
    assert worst <= TOL, f"{case.name}: rnea differs by {worst:.3e} (relative)"
    # the states are not trivial: torques of several N m
    assert np.abs(tau).max() > 5.0


def test_mass_matrix_crba(case: Case):
    r, m, d = case.r, case.model, case.data
    M = r.mass_matrix(case.q)
    assert M.shape == (N, 6, 6)
    worst = 0.0
    for i in range(N):
        Mp = pin.crba(m, d, case.q[i]).copy()
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        worst = max(worst, rel_err(M[i], Mp))
    assert worst <= TOL, f"{case.name}: mass matrix differs by {worst:.3e} (relative)"
    assert np.array_equal(M, np.swapaxes(M, 1, 2)), "cubearm's mass matrix is not symmetric"


def test_forward_dynamics_aba(case: Case):
    r, m, d = case.r, case.model, case.data
    # torques that are not the cubearm rnea of the states (so the test does not just invert it)
    rng = np.random.default_rng(7)
    tmax = r.actuator("max_torque")
    tau = rng.uniform(-tmax, tmax, (N, 6)) * 0.2
    qdd = r.forward_dynamics(case.q, case.qd, tau)
    assert qdd.shape == (N, 6)
    worst = max(rel_err(qdd[i], pin.aba(m, d, case.q[i], case.qd[i], tau[i])) for i in range(N))
    assert worst <= TOL, f"{case.name}: forward dynamics differs by {worst:.3e} (relative)"


def test_gravity_and_coriolis(case: Case):
    r, m, d = case.r, case.model, case.data
    G = r.gravity(case.q)
    C = r.coriolis(case.q, case.qd)
    H = r.nonlinear_effects(case.q, case.qd)
    wg = wc = wh = 0.0
    for i in range(N):
        g = pin.computeGeneralizedGravity(m, d, case.q[i]).copy()
        h = pin.nonLinearEffects(m, d, case.q[i], case.qd[i]).copy()
        wg = max(wg, rel_err(G[i], g))
        wc = max(wc, rel_err(C[i], h - g))
        wh = max(wh, rel_err(H[i], h))
    assert wg <= TOL, f"{case.name}: gravity differs by {wg:.3e} (relative)"
    assert wc <= TOL, f"{case.name}: coriolis differs by {wc:.3e} (relative)"
    assert wh <= TOL, f"{case.name}: nonlinear effects differ by {wh:.3e} (relative)"
    assert np.abs(G).max() > 1.0 and np.abs(C).max() > 0.1


def test_payload_matches_pinocchio_body_added_by_hand():
    """with_payload against the bare arm's URDF with the payload's inertia added to link 6 in
    Pinocchio (so the payload handling does not rest on cubearm's URDF export)."""
    bare = cubearm.Robot.powercube6()
    r = make_robot("powercube6+payload")
    m = pin_model(bare)
    jid = m.getJointId("joint6")
    m.inertias[jid] = m.inertias[jid] + pin.Inertia(
        PAYLOAD["mass"], np.array(PAYLOAD["com"]), np.array(PAYLOAD["inertia"])
    )
    d = m.createData()
    q, qd, qdd = states(r, seed=99, n=200)
    tau, M = r.rnea(q, qd, qdd), r.mass_matrix(q)
    tau_bare = bare.rnea(q, qd, qdd)
    worst_t = worst_m = 0.0
    for i in range(len(q)):
        worst_t = max(worst_t, rel_err(tau[i], pin.rnea(m, d, q[i], qd[i], qdd[i])))
        Mp = pin.crba(m, d, q[i]).copy()
        worst_m = max(worst_m, rel_err(M[i], np.triu(Mp) + np.triu(Mp, 1).T))
    assert worst_t <= TOL and worst_m <= TOL, (worst_t, worst_m)
    # and the payload changes the torques by more than the tolerance
    assert np.abs(tau - tau_bare).max() > 1.0


def test_friction_adds_viscous_and_coulomb_torque():
    """A robot file with joint friction: rnea = Pinocchio rnea + viscous qd + coulomb sign(qd)
    (the documented model), and forward dynamics inverts it like Pinocchio's aba of the torque
    minus friction."""
    viscous = [0.8, 1.1, 0.6, 0.3, 0.25, 0.1]
    coulomb = [1.5, 2.0, 1.2, 0.5, 0.4, 0.2]
    text = cubearm.builtin_toml("powercube6")
    parts = text.split("[joint.link]")
    assert len(parts) == 7
    text = parts[0] + "".join(
        f"[joint.friction]\nviscous = {viscous[k]}\ncoulomb = {coulomb[k]}\n[joint.link]" + parts[k + 1]
        for k in range(6)
    )
    r = cubearm.Robot.from_toml(text, "friction.toml")
    m = pin_model(r)
    d = m.createData()
    q, qd, qdd = states(r, seed=5, n=200)
    tau = r.rnea(q, qd, qdd)
    h = r.nonlinear_effects(q, qd)
    rng = np.random.default_rng(6)
    tau_in = rng.uniform(-20, 20, q.shape)
    fd = r.forward_dynamics(q, qd, tau_in)
    for i in range(len(q)):
        f = np.array(viscous) * qd[i] + np.array(coulomb) * np.sign(qd[i])
        assert rel_err(tau[i], pin.rnea(m, d, q[i], qd[i], qdd[i]) + f) <= TOL
        assert rel_err(h[i], pin.nonLinearEffects(m, d, q[i], qd[i]) + f) <= TOL
        assert rel_err(fd[i], pin.aba(m, d, q[i], qd[i], tau_in[i] - f)) <= TOL


def test_fk_at_zero_powercube6_paper_notes():
    """paper-notes: at q = 0 the flange of the paper's arm is at (0.29, 0, 0.987) m with the
    base orientation (0.27 + 0.5 + 0.217 = 0.987 along z; a_2 = 0.29 along x)."""
    T = cubearm.Robot.powercube6().fk(np.zeros(6))
    assert np.abs(T[:3, 3] - [0.29, 0.0, 0.987]).max() <= 1e-12
    assert np.abs(T[:3, :3] - np.eye(3)).max() <= 1e-12
    assert np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


# -- the robot files themselves, read independently of cubearm -----------------------------------

UNITS = {"": 1.0, "_deg": math.pi / 180, "_cm": 0.01, "_mm": 0.001, "_cm2kg": 1e-4}


def _get(table: dict, base: str):
    hits = [(k, v) for k, v in table.items() if k == base or (k.startswith(base + "_") and k[len(base):] in UNITS)]
    assert len(hits) == 1, (base, hits)
    k, v = hits[0]
    return v, UNITS[k[len(base):]]


def _file_rows(name: str):
    joints = tomllib.loads(cubearm.builtin_toml(name))["joint"]
    rows = []
    for j in joints:
        vals = []
        for key in ("alpha", "a", "d", "theta_offset"):
            v, f = _get(j, key)
            vals.append(v * f)
        rows.append(vals)
    return joints, np.array(rows)


def _mdh_fk(rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Craig: T = RotX(alpha) TransX(a) RotZ(theta + q) TransZ(d), multiplied out in numpy."""
    out = []
    T = np.eye(4)
    for (alpha, a, d, off), qi in zip(rows, q):
        ca, sa = np.cos(alpha), np.sin(alpha)
        ct, st = np.cos(off + qi), np.sin(off + qi)
        rx = np.array([[1, 0, 0, a], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])
        rz = np.array([[ct, -st, 0, 0], [st, ct, 0, 0], [0, 0, 1, d], [0, 0, 0, 1.0]])
        T = T @ rx @ rz
        out.append(T)
    return np.array(out)


@pytest.mark.parametrize("name", ["powercube6", "puma560"])
def test_fk_matches_numpy_mdh_product_of_robot_file(name):
    r = cubearm.Robot.builtin(name)
    _, rows = _file_rows(name)
    q = states(r, seed=3, n=300)[0]
    L = r.link_poses(q)
    for i in range(len(q)):
        assert np.abs(_mdh_fk(rows, q[i]) - L[i]).max() <= TOL


@pytest.mark.parametrize("name", ["powercube6", "puma560"])
def test_pinocchio_inertias_match_robot_file(name):
    """Mass, COM and inertia about the COM of every link in the Pinocchio model equal the robot
    file's values converted to SI by the test (cm -> m, cm^2 kg -> kg m^2)."""
    joints, _ = _file_rows(name)
    m = pin_model(cubearm.Robot.builtin(name))
    for k, j in enumerate(joints):
        link = j["link"]
        mass = link["mass"]
        com_v, com_f = _get(link, "com")
        inr, inr_f = _get(link, "inertia")
        I = np.array(
            [[inr["xx"], inr["xy"], inr["xz"]], [inr["xy"], inr["yy"], inr["yz"]], [inr["xz"], inr["yz"], inr["zz"]]]
        ) * inr_f
        got = m.inertias[k + 1]
        assert abs(got.mass - mass) <= 1e-12
        assert np.abs(got.lever - np.array(com_v) * com_f).max() <= 1e-12
        assert np.abs(got.inertia - I).max() <= 1e-12

"""Any number of joints against Pinocchio on the exported URDF: the test arms of
``crates/cubearm/tests/robots/`` (1, 4, 6, 6, 7 and 10 joints; prismatic and continuous joints; a
UR5 outside the OPW class; base and tool frames; friction).

For each arm, one seeded set of N random states (q uniform within the limits, a continuous joint
within one turn; qd, qdd uniform within the velocity and acceleration limits) is evaluated by
cubearm in single batch calls and by Pinocchio in a Python loop: FK of the tool frame and of every
link frame, the Jacobian of the tool frame (LOCAL_WORLD_ALIGNED), RNEA, CRBA, forward dynamics
(ABA). Friction (``viscous qd + coulomb sign(qd)``) is not in Pinocchio's RNEA: the test adds it
from the robot file. Tolerances as in test_robot_pinocchio.py: 1e-9, absolute for poses and
Jacobians, relative to ``max(1, max |reference|)`` for torques, inertias and accelerations.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import cubearm

N = 1000
TOL = 1e-9
ARMS = Path(__file__).resolve().parents[1] / "crates" / "cubearm" / "tests" / "robots"
NAMES = ["pendulum", "scara4", "ur5", "puma_ceiling", "panda", "snake10"]


def load(name: str) -> cubearm.Robot:
    return cubearm.Robot.from_file(ARMS / f"{name}.toml")


def pin_model(r: cubearm.Robot) -> pin.Model:
    m = pin.buildModelFromXML(r.to_urdf())
    m.gravity.linear = r.gravity_vector
    return m


def pin_q(m: pin.Model, q: np.ndarray) -> np.ndarray:
    """cubearm's joint values as Pinocchio's configuration (a continuous joint is cos, sin)."""
    out = np.zeros(m.nq)
    for k in range(1, m.njoints):
        j = m.joints[k]
        if j.nq == 2:
            out[j.idx_q : j.idx_q + 2] = np.cos(q[k - 1]), np.sin(q[k - 1])
        else:
            out[j.idx_q] = q[k - 1]
    return out


def rel_err(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.abs(got - want).max() / max(1.0, np.abs(want).max()))


def friction(r: cubearm.Robot, qd: np.ndarray) -> np.ndarray:
    f = [j["friction"] for j in r.to_dict()["joints"]]
    v = np.array([x["viscous"] for x in f])
    c = np.array([x["coulomb"] for x in f])
    return v * qd + c * np.sign(qd)


class Case:
    def __init__(self, name: str, seed: int) -> None:
        self.name = name
        self.r = r = load(name)
        self.n = n = r.dof
        self.model = pin_model(r)
        self.data = self.model.createData()
        rng = np.random.default_rng(seed)
        lo = np.where(r.continuous, -np.pi, r.q_min)
        hi = np.where(r.continuous, np.pi, r.q_max)
        self.q = rng.uniform(lo, hi, (N, n))
        vmax, amax = r.actuator("max_velocity"), r.actuator("max_acceleration")
        self.qd = rng.uniform(-vmax, vmax, (N, n))
        self.qdd = rng.uniform(-amax, amax, (N, n))
        self.pq = [pin_q(self.model, x) for x in self.q]
        self.tool = self.model.getFrameId("tool")
        self.links = [self.model.getFrameId(f"link{k}") for k in range(1, n + 1)]


@pytest.fixture(scope="module", params=NAMES)
def case(request) -> Case:
    return Case(request.param, seed=31000 + request.param_index)


def test_the_pinocchio_model_has_the_arms_joints(case: Case):
    r, m = case.r, case.model
    assert m.nv == r.dof and m.njoints == r.dof + 1
    assert list(m.names)[1:] == r.joint_names
    kinds = [m.joints[k].shortname() for k in range(1, m.njoints)]
    for kind, cont, pk in zip(r.joint_kinds, r.continuous, kinds):
        want = "JointModelPZ" if kind == "prismatic" else ("JointModelRUBZ" if cont else "JointModelRZ")
        assert pk == want, (r.joint_kinds, kinds)


def test_fk_of_the_tool_and_the_links(case: Case):
    r, m, d = case.r, case.model, case.data
    T, L = r.fk(case.q), r.link_poses(case.q)
    assert T.shape == (N, 4, 4) and L.shape == (N, case.n, 4, 4)
    wt = wl = 0.0
    for i in range(N):
        pin.framesForwardKinematics(m, d, case.pq[i])
        wt = max(wt, np.abs(d.oMf[case.tool].homogeneous - T[i]).max())
        for k, fid in enumerate(case.links):
            wl = max(wl, np.abs(d.oMf[fid].homogeneous - L[i, k]).max())
    assert wt <= TOL, f"{case.name}: tool pose differs by {wt:.3e}"
    assert wl <= TOL, f"{case.name}: link poses differ by {wl:.3e}"


def test_jacobian_of_the_tool(case: Case):
    r, m, d = case.r, case.model, case.data
    J = r.jacobian(case.q)
    assert J.shape == (N, 6, case.n)
    worst = 0.0
    for i in range(N):
        Jp = pin.computeFrameJacobian(m, d, case.pq[i], case.tool, pin.LOCAL_WORLD_ALIGNED)
        worst = max(worst, np.abs(Jp.reshape(6, case.n) - J[i]).max())  # (6,) for one joint
    assert worst <= TOL, f"{case.name}: Jacobian differs by {worst:.3e}"


def test_rnea(case: Case):
    r, m, d = case.r, case.model, case.data
    tau = r.rnea(case.q, case.qd, case.qdd)
    f = friction(r, case.qd)
    worst = max(
        rel_err(tau[i], pin.rnea(m, d, case.pq[i], case.qd[i], case.qdd[i]) + f[i]) for i in range(N)
    )
    assert worst <= TOL, f"{case.name}: rnea differs by {worst:.3e} (relative)"
    assert np.abs(tau).max() > 1.0


def test_crba(case: Case):
    r, m, d = case.r, case.model, case.data
    M = r.mass_matrix(case.q)
    assert M.shape == (N, case.n, case.n)
    worst = 0.0
    for i in range(N):
        Mp = np.atleast_2d(pin.crba(m, d, case.pq[i]).copy())
        worst = max(worst, rel_err(M[i], np.triu(Mp) + np.triu(Mp, 1).T))
    assert worst <= TOL, f"{case.name}: mass matrix differs by {worst:.3e} (relative)"


def test_forward_dynamics(case: Case):
    r, m, d = case.r, case.model, case.data
    rng = np.random.default_rng(8)
    emax = r.actuator("max_effort")
    tau = rng.uniform(-emax, emax, (N, case.n)) * 0.2
    qdd = r.forward_dynamics(case.q, case.qd, tau)
    f = friction(r, case.qd)
    worst = max(
        rel_err(qdd[i], pin.aba(m, d, case.pq[i], case.qd[i], tau[i] - f[i])) for i in range(N)
    )
    assert worst <= TOL, f"{case.name}: forward dynamics differs by {worst:.3e} (relative)"


def test_the_export_names_the_frames():
    """A base other than the identity becomes a fixed world_joint under a world root; the tool
    frame is always the fixed tool_joint; prismatic and continuous joints keep their kind."""
    hung, scara, pend = load("puma_ceiling"), load("scara4"), load("pendulum")
    assert '<joint name="world_joint" type="fixed">' in hung.to_urdf()
    assert "world_joint" not in scara.to_urdf()
    for r in (hung, scara, pend):
        assert '<joint name="tool_joint" type="fixed">' in r.to_urdf()
    assert '<joint name="quill" type="prismatic">' in scara.to_urdf()
    u = pend.to_urdf()
    assert '<joint name="hinge" type="continuous">' in u and "lower=" not in u

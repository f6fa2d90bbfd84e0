"""Every 6- and 7-joint arm URDF of example-robot-data, loaded by cubearm (``Robot.from_urdf``)
and by Pinocchio (``buildModelFromUrdf`` of the SAME file, the joints off the chain locked by
``buildReducedModel`` at the values cubearm held them at): FK of the tip frame, Jacobian, RNEA,
CRBA and forward dynamics agree to 1e-9 on 1000 random states each. The collision boxes contain
every point of the URDF's collision geometry as Pinocchio/coal place it; the collision check
agrees with python-fcl on the same boxes; a short via set plans and the planned trajectory passes
its own 1 kHz check; a simulated tracking run's error from an initial offset is python-control's
free response of the designed loop.

Arms mounted on a larger robot (Baxter, TIAGo) are taken from their mount link: cubearm's
world frame is that link's frame, so Pinocchio's poses are read relative to it and its gravity is
given in the root frame so that it is -9.81 z in the mount's frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import control  # oracle of the tracking run: a missing peer fails, never skips
import fcl  # oracle of the collision check
import numpy as np
import pinocchio as pin  # oracle of kinematics and dynamics
import pytest

import cubearm
from cubearm.simulate import simulate
from cubearm.urdf import ImportedUrdf, import_urdf

from _robot_data import ROBOTS, urdf

N_STATES = 1000
TOL = 1e-9


@dataclass(frozen=True)
class Arm:
    rel: str
    tip: str
    dof: int
    base: str | None = None

    @property
    def id(self) -> str:
        return f"{self.rel.split('/')[-1].removesuffix('.urdf')}-{self.tip}"


#: Every 6- and 7-joint arm of example-robot-data (ur3.urdf has no links; the SO-100/101 are
#: 5-joint arms with a jaw, taken with the jaw as the sixth joint), and arms on larger robots.
#: Left out: the Z1 on the B1 quadruped (b1-z1.urdf), which Pinocchio 4.1 cannot reduce
#: ("Several frames match the filter", name gripperStator, in buildReducedModel); the same Z1
#: is here alone, and the Rust import test checks b1-z1 against an independent URDF reading.
ARMS = [
    Arm("ur_description/urdf/ur3_robot.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur3_joint_limited_robot.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur3_gripper.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur5_robot.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur5_joint_limited_robot.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur5_gripper.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur10_robot.urdf", "tool0", 6),
    Arm("ur_description/urdf/ur10_joint_limited_robot.urdf", "tool0", 6),
    Arm("panda_description/urdf/panda.urdf", "panda_hand_tcp", 7),
    Arm("panda_description/urdf/panda_collision.urdf", "panda_hand_tcp", 7),
    Arm("xarm_description/urdf/xarm7.urdf", "link_eef", 7),
    Arm("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", 6),
    Arm("z1_description/urdf/z1.urdf", "link06", 6),
    Arm("z1_description/urdf/z1.urdf", "gripperMover", 7),
    Arm("so_arm_description/urdf/so100.urdf", "jaw", 6),
    Arm("so_arm_description/urdf/so101.urdf", "moving_jaw_so101_v1_link", 6),
    Arm("talos_data/robots/talos_left_arm.urdf", "gripper_left_base_link", 6),
    Arm("baxter_description/urdf/baxter.urdf", "left_gripper_base_link", 7, base="left_arm_mount"),
    Arm("tiago_description/robots/tiago.urdf", "arm_tool_link", 7, base="torso_lift_link"),
]
IDS = [a.id for a in ARMS]


@dataclass
class Pair:
    arm: Arm
    imported: ImportedUrdf
    model: pin.Model
    geom: pin.GeometryModel
    tip: int  # Pinocchio frame id of the tip link
    base: pin.SE3  # the base link in Pinocchio's world (identity when it is the root)
    names: list[str]  # cubearm's joint names, base to tip

    @property
    def robot(self) -> cubearm.Robot:
        return self.imported.robot


def pin_q(model: pin.Model, qs: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of joint values qs (continuous joints are (cos, sin))."""
    q = pin.neutral(model)
    for jid in range(1, model.njoints):
        j = model.joints[jid]
        v = qs[j.idx_v]
        if j.nq == 1:
            q[j.idx_q] = v
        else:
            q[j.idx_q:j.idx_q + 2] = [math.cos(v), math.sin(v)]
    return q


@lru_cache(maxsize=None)
def pair(arm: Arm) -> Pair:
    path = urdf(arm.rel)
    imp = import_urdf(path, tip_link=arm.tip, base_link=arm.base, package_paths=[ROBOTS.parent])
    r = imp.robot
    assert r.dof == arm.dof
    full = pin.buildModelFromUrdf(str(path))
    lock, qref = [], pin.neutral(full)
    for jid in range(1, full.njoints):
        name, j = full.names[jid], full.joints[jid]
        if name in r.joint_names:
            continue
        lock.append(jid)
        v = imp.held.get(name, 0.0)
        if j.nq == 1:
            qref[j.idx_q] = v
        elif j.nq == 2:
            qref[j.idx_q:j.idx_q + 2] = [math.cos(v), math.sin(v)]
        else:
            raise AssertionError(f"{arm.id}: joint {name} off the chain has nq = {j.nq}")
    red = pin.buildReducedModel(full, lock, qref) if lock else full
    # the geometry read onto the reduced model (reducing a geometry model fails on b1-z1's
    # repeated frame names): each object hangs on the frame of its URDF link
    rgeom = pin.buildGeomFromUrdf(red, str(path), pin.GeometryType.COLLISION, package_dirs=[str(ROBOTS.parents[1])])
    assert list(red.names)[1:] == r.joint_names, (list(red.names), r.joint_names)
    base = pin.SE3.Identity()
    if arm.base is not None:
        d = red.createData()
        pin.framesForwardKinematics(red, d, pin.neutral(red))
        base = d.oMf[red.getFrameId(arm.base)].copy()
        red.gravity.linear = base.rotation @ np.array([0.0, 0.0, -9.81])
    return Pair(arm, imp, red, rgeom, red.getFrameId(arm.tip), base, r.joint_names)


def states(p: Pair, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    r = p.robot
    lo = np.where(np.isfinite(r.q_min), r.q_min, -math.pi)
    hi = np.where(np.isfinite(r.q_max), r.q_max, math.pi)
    q = rng.uniform(lo, hi, (N_STATES, r.dof))
    qd = rng.uniform(-2.0, 2.0, (N_STATES, r.dof))
    qdd = rng.uniform(-5.0, 5.0, (N_STATES, r.dof))
    tau = rng.uniform(-5.0, 5.0, (N_STATES, r.dof))
    return q, qd, qdd, tau


def friction(r: cubearm.Robot, qd: np.ndarray) -> np.ndarray:
    """cubearm's joint friction (Pinocchio's algorithms have none)."""
    f = [j["friction"] for j in r.to_dict()["joints"]]
    visc = np.array([x["viscous"] for x in f])
    coul = np.array([x["coulomb"] for x in f])
    return visc * qd + coul * np.sign(qd)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| relative to max(1, |b|): absolute near zero, relative for large torques."""
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_kinematics_and_dynamics_match_pinocchio(arm: Arm) -> None:
    p = pair(arm)
    r, m = p.robot, p.model
    d = m.createData()
    q, qd, qdd, tau = states(p, seed=ARMS.index(arm))
    fk, jac = r.fk(q), r.jacobian(q)
    tau_c = r.rnea(q, qd, qdd) - friction(r, qd)
    mm = r.mass_matrix(q)
    acc = r.forward_dynamics(q, qd, tau + friction(r, qd))
    base_inv = p.base.inverse()
    rot = np.zeros((6, 6))
    rot[:3, :3] = rot[3:, 3:] = base_inv.rotation
    worst = dict(fk=0.0, jacobian=0.0, rnea=0.0, crba=0.0, aba=0.0)
    for k in range(N_STATES):
        x = pin_q(m, q[k])
        pin.framesForwardKinematics(m, d, x)
        worst["fk"] = max(worst["fk"], np.abs((base_inv * d.oMf[p.tip]).homogeneous - fk[k]).max())
        J = pin.computeFrameJacobian(m, d, x, p.tip, pin.LOCAL_WORLD_ALIGNED)
        worst["jacobian"] = max(worst["jacobian"], np.abs(rot @ J - jac[k]).max())
        worst["rnea"] = max(worst["rnea"], rel(tau_c[k], pin.rnea(m, d, x, qd[k], qdd[k])))
        M = pin.crba(m, d, x)
        M = np.triu(M) + np.triu(M, 1).T
        worst["crba"] = max(worst["crba"], rel(mm[k], M))
        worst["aba"] = max(worst["aba"], rel(acc[k], pin.aba(m, d, x, qd[k], tau[k])))
    print(arm.id, {k: f"{v:.1e}" for k, v in worst.items()})
    assert all(v <= TOL for v in worst.values()), {k: f"{v:.1e}" for k, v in worst.items()}


def geometry_points(obj: pin.GeometryObject) -> np.ndarray:
    """Points of a collision object in its own frame: mesh vertices (scaled), box corners,
    points on the rims of cylinders and on spheres."""
    g = obj.geometry
    name = type(g).__name__
    if name.startswith("BVHModel"):
        return np.asarray(g.vertices()) * obj.meshScale
    if name == "Box":
        h = np.asarray(g.halfSide)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    t = np.linspace(0.0, 2 * math.pi, 64, endpoint=False)
    if name == "Cylinder":
        rim = np.column_stack([g.radius * np.cos(t), g.radius * np.sin(t)])
        return np.vstack([np.column_stack([rim, np.full(64, z)]) for z in (-g.halfLength, g.halfLength)])
    if name == "Sphere":
        u = np.column_stack([np.cos(t), np.sin(t), np.zeros(64)])
        return g.radius * np.vstack([u, u[:, [2, 0, 1]], u[:, [1, 2, 0]]])
    raise AssertionError(f"{obj.name}: no points for a {name}")


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_collision_boxes_contain_the_urdf_geometry_and_the_check_agrees_with_fcl(arm: Arm) -> None:
    p = pair(arm)
    r, m = p.robot, p.model
    d, gd = m.createData(), p.geom.createData()
    q, *_ = states(p, seed=100 + ARMS.index(arm))
    q = q[:20]
    boxes = r.boxes(q)
    body = np.array(boxes.body)
    assert len(boxes) > 0
    base_inv = p.base.inverse()
    env = [cubearm.Box(center=r.fk(q[0])[:3, 3] + [0.05, 0.0, 0.0], size=[0.1, 0.1, 0.1])]
    owners = {link: b for b, links in p.imported.bodies.items() for link in links}
    n_points = 0
    for k in range(len(q)):
        pin.updateGeometryPlacements(m, d, p.geom, gd, pin_q(m, q[k]))
        for obj, place in zip(p.geom.geometryObjects, gd.oMg):
            # the cubearm body of the object's URDF link; on a larger robot, links beyond the
            # arm's mount (head, other arm, legs) are not part of the arm
            link = m.frames[obj.parentFrame].name
            owner = owners.get(link)
            if owner is None:
                assert arm.base is not None, f"{arm.id}: link {link} is in no body"
                continue
            assert owner == ("base" if obj.parentJoint == 0 else f"link{obj.parentJoint}"), (link, owner)
            sel = np.flatnonzero(body == owner)
            assert sel.size, f"{arm.id}: {obj.name} on {owner} has no box"
            pts = geometry_points(obj) @ place.rotation.T + place.translation
            pts = pts @ base_inv.rotation.T + base_inv.translation  # cubearm's world
            inside = np.zeros(len(pts), bool)
            for b in sel:
                local = (pts - boxes.center[k, b]) @ boxes.rotation[k, b]
                inside |= np.all(np.abs(local) <= boxes.size[b] / 2 + 1e-9, axis=1)
            assert inside.all(), f"{arm.id} q[{k}]: {obj.name}: {np.count_nonzero(~inside)} points outside its boxes"
            n_points += len(pts)
        # the check against python-fcl on the same boxes: the environment box against each box
        req = fcl.CollisionRequest()
        e = fcl.CollisionObject(fcl.Box(0.1, 0.1, 0.1), fcl.Transform(np.eye(3), env[0].center))
        hit = any(fcl.collide(fcl.CollisionObject(fcl.Box(*boxes.size[b]),
                                                  fcl.Transform(boxes.rotation[k, b], boxes.center[k, b])),
                              e, req, fcl.CollisionResult()) > 0 for b in range(len(boxes)))
        env_hits = [c for c in r.collisions(q[k], env) if c.b_body.startswith("env")]
        assert bool(env_hits) == hit, (arm.id, k, env_hits)
    assert n_points > 0


def closed_loop_free_response(n: int, e0: float, period: float, poles: tuple[float, float]) -> np.ndarray:
    """The error of the designed loop from e(0) = e0 at rest, by python-control alone."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    sysd = control.c2d(control.ss(A, B, np.eye(2), np.zeros((2, 1))), period, "zoh")
    K = control.place(sysd.A, sysd.B, np.exp(np.asarray(poles) * period))
    cl = control.ss(sysd.A - sysd.B @ K, np.zeros((2, 1)), np.eye(2), np.zeros((2, 1)), period)
    out = control.initial_response(cl, T=np.arange(n) * period, X0=[e0, 0.0])
    return np.asarray(out.outputs)[0]


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_plan_and_track(arm: Arm) -> None:
    p = pair(arm)
    r = p.robot
    lo = np.where(np.isfinite(r.q_min), r.q_min, -math.pi)
    hi = np.where(np.isfinite(r.q_max), r.q_max, math.pi)
    mid, span = (lo + hi) / 2, (hi - lo)
    via = np.array([mid, mid + 0.1 * span, mid - 0.05 * span])
    # no motor model in a URDF: no current limit; the limits are the file's and the defaults.
    # The planner needs finite position limits: a continuous joint (Kinova) gets +-2 pi here.
    position = np.column_stack([np.where(np.isfinite(r.q_min), r.q_min, -2 * math.pi),
                                np.where(np.isfinite(r.q_max), r.q_max, 2 * math.pi)])
    traj = cubearm.plan(r, via, current_limit=None, limits={"position": position})
    # the limits at 1 kHz, sampled here (Trajectory.check also predicts the motor current,
    # which an arm without a motor model cannot)
    t = np.arange(0.0, traj.duration, 1e-3)
    pos, vel, acc, jerk = traj.sample(t)
    lim = traj.limits
    for name, x, bound in (("velocity", vel, lim.velocity), ("acceleration", acc, lim.acceleration),
                           ("jerk", jerk, lim.jerk)):
        assert np.all(np.abs(x) <= bound * (1 + 1e-6)), (name, np.abs(x).max(axis=0) / bound)
    assert np.all(pos >= lim.position[:, 0] - 1e-9) and np.all(pos <= lim.position[:, 1] + 1e-9)
    np.testing.assert_allclose(lim.acceleration, 2.0 * lim.velocity)  # the import's defaults
    np.testing.assert_allclose(lim.jerk, 10.0 * lim.acceleration)
    np.testing.assert_allclose(traj.sample(0.0)[0], via[0], atol=1e-12)
    np.testing.assert_allclose(traj.sample(traj.duration)[0], via[-1], atol=1e-9)
    # tracking: the ideal plant is linear, so the run from an offset minus the run without is the
    # offset's free response alone, which python-control computes for the designed gains
    period, poles = 0.0164, (-8.0, -10.0)
    off = np.zeros(r.dof)
    off[1] = 0.2
    r1 = simulate(traj, "ideal", initial_offset=off, clean=True, period=period, poles=poles)
    r0 = simulate(traj, "ideal", clean=True, period=period, poles=poles)
    e = r1.errors()[0] - r0.errors()[0]
    ref = closed_loop_free_response(150, 0.2, period, poles)
    np.testing.assert_allclose(e[:150, 1], ref, rtol=0, atol=1e-9)
    assert np.abs(e[:, [j for j in range(r.dof) if j != 1]]).max() <= 1e-12
    assert np.abs(r0.errors()[0]).max() < 1e-3  # the reference's ZOH residual alone

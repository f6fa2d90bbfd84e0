"""cubearm.robot inverse kinematics: properties checked with forward kinematics (hypothesis),
singular and unreachable poses, and the PUMA 560 against roboticstoolbox's analytic ``ikine_a``.

Tolerances: a solution reproduces its pose when every entry of FK(solution) - T is within 1e-9
(absolute: m and rotation entries); joint angles are compared to 1e-7 rad (FK -> IK round trip)
or, against roboticstoolbox, modulo 2 pi to 1e-6 rad.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import roboticstoolbox as rtb
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import cubearm
from _robot_text import rtb_puma_as_mdh, set_joint_keys

POSE_TOL = 1e-9
Q_TOL = 1e-7
ROBOTS = {n: cubearm.Robot.builtin(n) for n in ("powercube6", "puma560")}
SETTINGS = settings(
    max_examples=250, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much]
)


def joints_within(r: cubearm.Robot):
    return st.tuples(
        *[st.floats(float(lo), float(hi), allow_nan=False) for lo, hi in zip(r.q_min, r.q_max)]
    ).map(np.array)


robot_and_q = st.sampled_from(sorted(ROBOTS)).flatmap(
    lambda n: st.tuples(st.just(n), joints_within(ROBOTS[n]))
)


def pose_error(r: cubearm.Robot, sols: np.ndarray, T: np.ndarray) -> float:
    if len(sols) == 0:
        return 0.0
    return float(np.abs(r.fk(sols) - T).max())


def assert_valid(r: cubearm.Robot, sols: np.ndarray, T: np.ndarray) -> None:
    assert sols.ndim == 2 and sols.shape[1] == 6
    assert np.all(np.isfinite(sols))
    assert np.all(sols >= r.q_min) and np.all(sols <= r.q_max), "a solution is outside the limits"
    err = pose_error(r, sols, T)
    assert err <= POSE_TOL, f"a solution misses the pose by {err:.3e}"


def min_singular_value(r: cubearm.Robot, q: np.ndarray) -> float:
    return float(np.linalg.svd(r.jacobian(q), compute_uv=False).min())


def rotation(quat) -> np.ndarray:
    w, x, y, z = np.asarray(quat) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# -- properties ----------------------------------------------------------------------------------


@SETTINGS
@given(robot_and_q, st.booleans())
def test_solutions_within_limits_reproduce_fk_pose(rq, use_ref):
    name, q = rq
    r = ROBOTS[name]
    T = r.fk(q)
    sols = r.ik(T, q_ref=q if use_ref else None)
    assert len(sols) >= 1, "a pose FK produced from q within the limits has a solution"
    assert_valid(r, sols, T)
    st_ = r.ik_status(T)
    if not use_ref:
        assert st_.reason == "solved" and st_.count == len(sols)


quats = st.tuples(*[st.floats(-1, 1) for _ in range(4)]).filter(lambda v: np.linalg.norm(v) > 0.1)
positions = st.tuples(*[st.floats(-1.3, 1.3) for _ in range(3)])


@SETTINGS
@given(st.sampled_from(sorted(ROBOTS)), quats, positions)
def test_solutions_of_arbitrary_poses_reproduce_pose(name, quat, pos):
    r = ROBOTS[name]
    T = np.eye(4)
    T[:3, :3] = rotation(quat)
    T[:3, 3] = pos
    sols = r.ik(T)
    assert_valid(r, sols, T)
    s = r.ik_status(T)
    event(s.reason)
    assert s.count == len(sols)
    assert (s.reason == "solved") == (len(sols) > 0)
    assert s.reason in ("solved", "out_of_reach", "outside_limits")


@SETTINGS
@given(robot_and_q)
def test_fk_then_ik_contains_q(rq):
    """Away from singularities (smallest singular value of the Jacobian > 1e-3) the solutions
    of FK(q) include q itself, as given (q is within the limits, and every representation within
    the limits is listed)."""
    name, q = rq
    r = ROBOTS[name]
    assume(min_singular_value(r, q) > 1e-3)
    sols = r.ik(r.fk(q))
    d = np.abs(sols - q).max(axis=1).min()
    assert d <= Q_TOL, f"q not among the {len(sols)} solutions (closest {d:.3e} rad)"


@SETTINGS
@given(st.sampled_from(sorted(ROBOTS)).flatmap(
    lambda n: st.tuples(st.just(n), st.lists(joints_within(ROBOTS[n]), min_size=1, max_size=12))
))
def test_batch_ik_equals_single_ik(nq):
    name, qs = nq
    r = ROBOTS[name]
    q = np.array(qs)
    T = r.fk(q)
    batch = r.ik(T)
    assert isinstance(batch, list) and len(batch) == len(q)
    for k in range(len(q)):
        single = r.ik(T[k])
        assert single.shape == batch[k].shape
        assert np.array_equal(single, batch[k])
    # and with a per-pose reference
    ref = q[::-1].copy()
    batch = r.ik(T, q_ref=ref)
    for k in range(len(q)):
        assert np.array_equal(r.ik(T[k], q_ref=ref[k]), batch[k])
    statuses = r.ik_status(T)
    assert [s.count for s in statuses] == [len(r.ik(T[k])) for k in range(len(q))]


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_flat_ik_batch_equals_single_ik(name):
    """ik_batch (blocks of poses on all cores, one flat array) against one ik call per pose,
    on a batch long enough to run in parallel, with and without a per-pose reference."""
    r = ROBOTS[name]
    rng = np.random.default_rng(7)
    q = rng.uniform(r.q_min, r.q_max, (1000, 6))
    T = r.fk(q)
    for ref in (None, q[::-1].copy()):
        flat, index = r.ik_batch(T, q_ref=ref)
        assert flat.shape == (len(index), 6) and np.all(np.diff(index) >= 0)
        for k in range(len(q)):
            single = r.ik(T[k], q_ref=None if ref is None else ref[k])
            assert np.array_equal(flat[index == k], single)


def test_flat_ik_batch_names_the_bad_pose():
    r = ROBOTS["powercube6"]
    T = r.fk(np.zeros((600, 6)))
    T[437, 0, 0] = 2.0
    with pytest.raises(cubearm.InputError, match=r"T\[437\]: pose's rotation must be orthonormal"):
        r.ik_batch(T)
    T[437, 0, 0] = np.nan
    T[512, 3, 3] = 0.5
    with pytest.raises(cubearm.InputError, match=r"T\[437\]: pose must be finite"):
        r.ik_batch(T)


@SETTINGS
@given(
    st.sampled_from(sorted(ROBOTS)).flatmap(
        lambda n: st.tuples(st.just(n), joints_within(ROBOTS[n]), joints_within(ROBOTS[n]))
    ),
    st.one_of(st.none(), st.tuples(*[st.floats(0, 10) for _ in range(6)])),
)
def test_ik_nearest_is_the_minimum_distance_solution(rqq, weights):
    name, q, q_ref = rqq
    r = ROBOTS[name]
    T = r.fk(q)
    sols = r.ik(T, q_ref=q_ref)
    w = np.ones(6) if weights is None else np.array(weights)
    cost = ((sols - q_ref) ** 2 * w).sum(axis=1)
    best = r.ik_nearest(T, q_ref, weights=weights)
    assert best.shape == (6,)
    # best is one of the solutions and none is closer
    k = np.abs(sols - best).max(axis=1).argmin()
    assert np.array_equal(sols[k], best)
    assert cost[k] <= cost.min() + 1e-12 * max(1.0, cost.min())
    # batch form agrees
    both = r.ik_nearest(np.stack([T, T]), np.stack([q_ref, q_ref]), weights=weights)
    assert both.shape == (2, 6) and np.array_equal(both[0], best) and np.array_equal(both[1], best)


# -- singular poses ------------------------------------------------------------------------------

WRIST_CASES = [
    [0.3, -0.8, -1.1, 0.4, None, -0.2],
    [-1.2, -1.9, 0.2, -2.5, None, 2.9],
    [2.0, 0.3, -0.6, 1.3, None, 0.7],
]


@pytest.mark.parametrize("name", sorted(ROBOTS))
@pytest.mark.parametrize("q5", [1e-7, 0.0, -1e-7])
@pytest.mark.parametrize("qc", WRIST_CASES)
def test_wrist_singularity_gives_finite_solutions(name, q5, qc):
    r = ROBOTS[name]
    q = np.array([q5 if v is None else v for v in qc])
    q = np.clip(q, r.q_min, r.q_max)
    T = r.fk(q)
    for ref in (None, q):
        sols = r.ik(T, q_ref=ref)
        assert len(sols) >= 1
        assert_valid(r, sols, T)
        # the wrist axis 5 is (near) straight in some solution
        assert np.abs(np.sin(sols[:, 4])).min() <= 1e-6
    if q5 == 0.0:
        # documented choice: q4 keeps the reference's value, q6 carries the rotation; with the
        # reference q, q itself is a solution
        sols = r.ik(T, q_ref=q)
        assert np.abs(sols - q).max(axis=1).min() <= 1e-9
        sols0 = r.ik(T)
        wrist_straight = np.abs(np.sin(sols0[:, 4])) < 1e-12
        assert np.all(np.abs(np.sin(sols0[wrist_straight, 3])) <= 1e-12)


def test_shoulder_singularity_wrist_centre_on_axis_1_powercube6():
    """The paper's arm has no shoulder offset: a wrist centre on the joint 1 axis leaves q1 free;
    it is taken from the reference (and reference + pi)."""
    r = ROBOTS["powercube6"]
    d6 = r.mdh[5, 2]
    R = rotation([0.9, 0.1, -0.3, 0.2])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.array([0.0, 0.0, 0.95]) + R[:, 2] * d6
    for q1 in (0.0, 0.7, -2.0):
        ref = np.array([q1, 0, 0, 0, 0, 0])
        sols = r.ik(T, q_ref=ref)
        assert len(sols) >= 1
        assert_valid(r, sols, T)
        d = np.abs((sols[:, 0] - q1 + np.pi) % (2 * np.pi) - np.pi)
        dpi = np.abs((sols[:, 0] - q1) % (2 * np.pi) - np.pi)
        assert np.all(np.minimum(d, dpi) <= 1e-12)


# -- no solution ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, p, reach",
    [
        # reach of the wrist centre from the shoulder: |a2 -+ hypot(a3, d4)|
        ("powercube6", [1.5, 0.2, 0.4], (abs(0.29 - 0.5), 0.29 + 0.5)),
        ("puma560", [0.4, -1.4, 0.3], (0.4318 - math.hypot(0.0203, 0.4318), 0.4318 + math.hypot(0.0203, 0.4318))),
    ],
)
def test_unreachable_pose(name, p, reach):
    r = ROBOTS[name]
    T = np.eye(4)
    T[:3, 3] = p
    sols = r.ik(T)
    assert isinstance(sols, np.ndarray) and sols.shape == (0, 6)
    s = r.ik_status(T)
    assert (s.reason, s.count, s.ok) == ("out_of_reach", 0, False)
    assert f"reaches {abs(reach[0]):.4f} to {reach[1]:.4f} m" in s.message
    with pytest.raises(cubearm.IkError) as e:
        r.ik_nearest(T, np.zeros(6))
    assert e.value.reason == "out_of_reach"
    # in a batch the error names the pose
    with pytest.raises(cubearm.IkError) as e:
        r.ik_nearest(np.stack([r.fk(np.zeros(6)), T]), np.zeros(6))
    assert e.value.reason == "out_of_reach" and str(e.value.index) == "1"
    assert str(e.value).startswith("pose 1:")


def test_inside_shoulder_offset_puma():
    """The PUMA's wrist centre cannot come closer to the joint 1 axis than d3 = 0.15005 m."""
    r = ROBOTS["puma560"]
    T = np.eye(4)
    T[:3, 3] = [0.05, 0.02, 0.3]  # d6 = 0: the wrist centre is the flange
    assert r.ik(T).shape == (0, 6)
    s = r.ik_status(T)
    assert s.reason == "out_of_reach"
    assert f"{math.hypot(0.05, 0.02):.4f} m from the joint 1 axis" in s.message
    d3 = ROBOTS["puma560"].mdh[2, 2]  # lateral offset d_3 (d_2 = 0)
    assert d3 == 0.15005
    assert f"inside the shoulder offset of {d3:.4f} m" in s.message


def test_outside_limits_names_the_joint():
    """Narrow joint 1 of the paper's arm to [q1 + 0.01, q1 + 0.5] rad for a pose whose every
    branch is otherwise within the limits: the status names joint 1 and the 0.01 rad miss."""
    base = ROBOTS["powercube6"]
    q = np.array([-1.0, -1.2, -0.9, 0.5, 0.8, 0.3])
    T = base.fk(q)
    assert len(base.ik(T)) == 8, "precondition: all eight branches within the original limits"
    text = set_joint_keys(
        cubearm.builtin_toml("powercube6"), 0, q_min=repr(float(q[0] + 0.01)), q_max=repr(float(q[0] + 0.5))
    )
    r = cubearm.Robot.from_toml(text, "narrow.toml")
    assert r.ik(T).shape == (0, 6)
    s = r.ik_status(T)
    assert (s.reason, s.count) == ("outside_limits", 0)
    assert "joint 1 (joint1)" in s.message
    assert f"by {math.degrees(0.01):.3f} deg" in s.message
    assert f"at {math.degrees(q[0]):.3f} deg" in s.message
    with pytest.raises(cubearm.IkError) as e:
        r.ik_nearest(T, q)
    assert e.value.reason == "outside_limits"
    assert "joint1" in str(e.value)


# -- the PUMA 560 against roboticstoolbox ---------------------------------------------------------

CONFIGS = ["lun", "luf", "ldn", "ldf", "run", "ruf", "rdn", "rdf"]  # rtb: n/f = wrist not flipped/flipped


@pytest.fixture(scope="module")
def puma_pair():
    p = rtb.models.DH.Puma560()
    text, rows = rtb_puma_as_mdh(p)
    r = cubearm.Robot.from_toml(text, "rtb-puma560.toml")
    return p, r, rows


def test_rtb_puma_conversion_is_the_documented_arm(puma_pair):
    p, r, rows = puma_pair
    # rtb's standard DH table (d1 = 0.6718, a2 = 0.4318, d3 = 0.15, a3 = 0.0203, d4 = 0.4318)
    assert np.allclose([lk.d for lk in p.links], [0.6718, 0, 0.15, 0.4318, 0, 0], atol=1e-4)
    assert np.allclose([lk.a for lk in p.links], [0, 0.4318, 0.0203, 0, 0, 0], atol=0)
    assert np.allclose(np.degrees([lk.alpha for lk in p.links]), [90, 0, -90, 90, -90, 0], atol=1e-12)
    assert np.allclose(r.mdh[:, :3], rows, atol=0)
    assert np.allclose(r.q_min, p.qlim[0], atol=0) and np.allclose(r.q_max, p.qlim[1], atol=0)


def _wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def _same_mod_2pi(a, b, tol=1e-6) -> bool:
    return bool(np.abs(_wrap(np.asarray(a) - np.asarray(b))).max() <= tol)


def _representations(q, lo, hi, tol=1e-9) -> int:
    """How many q + 2 pi k (per joint, multiplied) lie within [lo, hi]; 0 if none."""
    n = 1
    for v, a, b in zip(q, lo, hi):
        kmin = math.ceil((a - tol - v) / (2 * math.pi))
        kmax = math.floor((b + tol - v) / (2 * math.pi))
        n *= max(0, kmax - kmin + 1)
    return n


def _puma_qs(p, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(p.qlim[0], p.qlim[1], (n, 6))


def test_rtb_puma_fk_agrees(puma_pair):
    p, r, _ = puma_pair
    qs = _puma_qs(p, 300, seed=11)
    T = r.fk(qs)
    worst = max(np.abs(T[i] - p.fkine(qs[i]).A).max() for i in range(len(qs)))
    assert worst <= 1e-9, f"cubearm FK differs from rtb fkine by {worst:.3e}"


def test_rtb_puma_ikine_a_solutions_are_cubearm_solutions(puma_pair):
    p, r, _ = puma_pair
    lo, hi = p.qlim[0], p.qlim[1]
    qs = _puma_qs(p, 150, seed=12)
    n_rtb_total = 0
    for q in qs:
        T = p.fkine(q).A
        assert np.abs(r.fk(q) - T).max() <= 1e-9, "FK differs: the IK comparison would be moot"
        sols = r.ik(T)
        assert_valid(r, sols, T)
        distinct = []
        for c in CONFIGS:
            s = p.ikine_a(T, c)
            if not s.success or _representations(s.q, lo, hi) == 0:
                continue
            if not any(_same_mod_2pi(s.q, x) for x in distinct):
                distinct.append(np.asarray(s.q))
        for x in distinct:
            assert any(_same_mod_2pi(x, y) for y in sols), (
                f"rtb solution {np.round(x, 9).tolist()} for q = {q.tolist()} is not among cubearm's"
            )
        # cubearm lists every representation within the limits (joint 6 spans 532 deg)
        assert len(sols) == sum(_representations(x, lo, hi) for x in distinct), (q.tolist(), len(sols))
        cubearm_distinct = []
        for y in sols:
            if not any(_same_mod_2pi(y, x) for x in cubearm_distinct):
                cubearm_distinct.append(y)
        assert len(cubearm_distinct) == len(distinct)
        n_rtb_total += len(distinct)
    assert n_rtb_total >= 3 * len(qs), "too few rtb solutions to be a meaningful comparison"

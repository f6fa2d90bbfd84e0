"""cubearm.plan with its default class (free knots inserted between the via-points) and the Rust
SQP, checked against independent sources: the direct-transcription optimum and Ruckig's
rest-to-rest trajectories (tests/_planning_peers.py), the paper class's own optimum, SciPy's
SLSQP and trust-constr on the same problems, the total current recomputed with Pinocchio
torques at 1 kHz, and a hypothesis property on via sets that are feasible by construction.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import cubearm
import _planning_peers as peers
from _blas import single_threaded_blas
from _via_sets import random_walk, uniform
from cubearm import PlanningError
from cubearm.limits import Limits
from cubearm.trajectory import Trajectory

R = cubearm.Robot.powercube6()
LIM = Limits.from_robot(R)
GEAR, KB, KM, IGAP = (R.actuator(k) for k in ("gear_ratio", "kb", "km", "igap"))
TOL = 1e-6


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread() -> object:
    with single_threaded_blas():
        yield


def walk(seed: int, lo: int = 3, hi: int = 9) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return random_walk(R, int(rng.integers(lo, hi)), rng)


def pin_current(t: Trajectory, times: np.ndarray) -> np.ndarray:
    """The paper's current model written out, torques from Pinocchio on the exported URDF."""
    model = pin.buildModelFromXML(R.to_urdf())
    model.gravity.linear = R.gravity_vector
    data = model.createData()
    q, qd, qdd, _ = t.sample(times)
    tau = np.array([pin.rnea(model, data, q[k], qd[k], qdd[k]) for k in range(len(times))])
    return IGAP.sum() + (KB * GEAR * np.abs(qd)).sum(axis=1) + (KM / GEAR * np.abs(tau)).sum(axis=1)


def test_knots_class_passes_every_via_point_and_rests() -> None:
    via = walk(1)
    t = cubearm.plan(R, via, current_limit=None)
    assert t.inserted == [3] * (len(via) - 1) and t.stats["method"] == "knots"
    q, v, a, _ = t.sample(t.via_times)
    np.testing.assert_allclose(q, via, atol=1e-9)
    _, v, a, _ = t.sample(np.array([0.0, t.duration]))
    assert np.abs(v).max() < 1e-9 and np.abs(a).max() < 1e-9
    assert len(t.knot_times) == len(via) + 3 * (len(via) - 1)


@pytest.mark.parametrize("seed", [2, 3, 4, 5])
def test_objective_never_above_the_paper_class(seed: int) -> None:
    """kT=10, kJ=1: the refinement starts from the paper class's solution (the same curve), so
    its objective can only be lower."""
    via = walk(seed)
    paper = cubearm.plan(R, via, method="paper", current_limit=None)
    knots = cubearm.plan(R, via, current_limit=None)
    assert knots.objective <= paper.objective * (1 + 1e-9)
    assert knots.stats["paper_objective"] == pytest.approx(paper.objective, rel=1e-9)


@pytest.mark.filterwarnings("ignore:delta_grad == 0.0")
@pytest.mark.parametrize("limit", [None, 25.0])
def test_rust_sqp_against_slsqp_and_trust_constr(limit: float | None) -> None:
    """The three solvers on the paper class of the same problem reach the same optimum."""
    via = walk(6, 4, 7)
    f = {}
    for solver in ("sqp", "slsqp", "trust-constr"):
        t = cubearm.plan(R, via, method="paper", current_limit=limit, solver=solver)
        f[solver] = t.stats["objective_before_repair"]
        assert max(max(v) if isinstance(v, list) else v for k, v in t.check().items()
                   if k in ("velocity", "acceleration", "jerk", "position", "current")) <= 1 + TOL
    assert f["sqp"] == pytest.approx(f["slsqp"], rel=1e-4), f
    assert f["sqp"] <= f["trust-constr"] * (1 + 1e-4), f


def long_moves(seed: int, lo: int = 3, hi: int = 8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return uniform(R, int(rng.integers(lo, hi)), rng)


@pytest.mark.parametrize("kind,seed", [("walk", 7), ("walk", 8), ("walk", 9), ("walk", 10),
                                       ("uniform", 100), ("uniform", 101), ("uniform", 102),
                                       ("uniform", 103)])
def test_duration_against_direct_transcription_and_ruckig(kind: str, seed: int) -> None:
    """kJ near 0, no current limit: within 3% of the DT optimum (24 pieces per segment) and
    never longer than Ruckig stopping at every via-point; random walks (short moves, the
    acceleration and jerk limits bind) and uniform long moves (velocity cruises)."""
    via = walk(seed, 3, 8) if kind == "walk" else long_moves(seed)
    t = cubearm.plan(R, via, kJ=1e-6, current_limit=None)
    dt = peers.direct_transcription(via, LIM, pieces=24)
    rk = peers.ruckig_rest_to_rest(via, LIM)
    assert dt.success
    assert t.duration <= 1.03 * dt.duration, (t.duration, dt.duration)
    assert t.duration <= rk.duration, (t.duration, rk.duration)


@pytest.mark.parametrize("seed", [10, 11, 12])
def test_current_held_at_1khz_with_pinocchio_torques(seed: int) -> None:
    via = walk(seed)
    t = cubearm.plan(R, via)
    times = np.append(np.arange(0.0, t.duration, 1e-3), t.duration)
    peak = pin_current(t, times).max()
    assert peak <= 25.0 * (1 + 1e-6), peak
    assert t.stats["repair_scale"] == 1.0


def test_exact_current_rows_against_a_dense_reference() -> None:
    """The default current rows (refined maxima) against a dense-sampled reference solve (200
    samples per interval): objective within 0.2%."""
    via = walk(13, 4, 6)
    exact = cubearm.plan(R, via, method="paper")
    dense = cubearm.plan(R, via, method="paper", current_mode="dense", dense_samples=200)
    assert exact.objective <= dense.objective * 1.002, (exact.objective, dense.objective)


def test_json_round_trip_of_a_knots_trajectory() -> None:
    via = walk(14)
    t = cubearm.plan(R, via, current_limit=None)
    back = Trajectory.from_json(t.to_json())
    tt = np.linspace(-0.5, t.duration + 0.5, 2001)
    for a, b in zip(t.sample(tt), back.sample(tt)):
        np.testing.assert_array_equal(a, b)
    assert back.inserted == t.inserted == [3] * (len(via) - 1) and back.via_knots == t.via_knots
    assert not back.is_paper_class and back.stats["method"] == "knots" and back.settings["knots"] == 3
    np.testing.assert_array_equal(back.h, t.h)
    np.testing.assert_array_equal(back.via_times, t.via_times)


# -- failures that say why ---------------------------------------------------------------------

def test_infeasible_limit_override_names_the_limit() -> None:
    """A position override that a via-point's neighbourhood cannot meet is refused before any
    solve, naming the via-point and joint."""
    via = walk(15)
    pos = np.stack([R.q_min, R.q_max], axis=1)
    pos[2] = [via[:, 2].min() + 0.01, R.q_max[2]]
    with pytest.raises(PlanningError, match=r"via-point \d+: joint 3 at .* outside its position limits"):
        cubearm.plan(R, via, limits={"position": pos})


def test_hold_current_names_the_via_point() -> None:
    with pytest.raises(PlanningError, match=r"holding via-point \d at rest already needs \d+\.\d\d A > 5 A"):
        cubearm.plan(R, walk(16), current_limit=5.0)


# -- the property: feasible by construction -> plan() succeeds ------------------------------------

OUTCOMES: dict[str, int] = {}


@st.composite
def feasible_sets(draw: st.DrawFn) -> np.ndarray:
    """2..30 via-points (random walks of several step sizes, some points repeated, some near the
    limits) for which a uniformly slow timing of the paper class meets every limit, checked
    here at 1 kHz (the construction): such a set is feasible, so plan() must succeed."""
    n = draw(st.one_of(st.integers(2, 6), st.integers(2, 10), st.integers(11, 30)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    step = draw(st.sampled_from([0.05, 0.3, 0.8]))
    lo, hi = R.q_min, R.q_max
    via = np.zeros((n, 6))
    via[0] = rng.uniform(lo, hi)
    for k in range(1, n):
        kind = rng.choice(["step", "repeat", "near_limit"], p=[0.7, 0.15, 0.15])
        q = via[k - 1] + (0 if kind == "repeat" else rng.normal(0.0, step, 6))
        if kind == "near_limit":
            j = int(rng.integers(6))
            q[j] = hi[j] - 1e-3 if rng.random() < 0.5 else lo[j] + 1e-3
        via[k] = np.clip(q, lo + 1e-4, hi - 1e-4)
    # the construction: the start timing of plan(), slowed 3x, meets every limit
    from cubearm.plan import _initial_h

    slow = Trajectory(robot=R, via_points=via, h=3.0 * _initial_h(via, LIM), limits=LIM,
                      current_limit=25.0, kT=10.0, kJ=1.0)
    c = slow.check(1000.0)
    ok = all(max(c[k]) <= 1.0 for k in ("velocity", "acceleration", "jerk", "position")) and c["current"] <= 1.0
    assume(ok)
    return via


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(feasible_sets())
def _property(via: np.ndarray) -> None:
    t = cubearm.plan(R, via)  # a PlanningError here fails the test
    c = t.check(1000.0)
    for k in ("velocity", "acceleration", "jerk", "position"):
        assert max(c[k]) <= 1 + TOL, (k, c[k])
    assert c["current"] <= 1 + TOL
    np.testing.assert_allclose(t.sample(t.via_times)[0], via, atol=1e-9)
    size = "2-6" if len(via) <= 6 else "7-10" if len(via) <= 10 else "11-30"
    OUTCOMES[size] = OUTCOMES.get(size, 0) + 1
    OUTCOMES["repaired"] = OUTCOMES.get("repaired", 0) + int(t.stats["repair_scale"] > 1)


def test_plan_succeeds_on_every_set_feasible_by_construction() -> None:
    OUTCOMES.clear()
    _property()
    print(f"\nplanned: {OUTCOMES}")
    assert sum(v for k, v in OUTCOMES.items() if k != "repaired") >= 150, OUTCOMES
    assert all(OUTCOMES.get(s, 0) >= 5 for s in ("2-6", "7-10", "11-30")), OUTCOMES


# -- the default current limit depends on the arm ------------------------------------------------
def test_default_current_limit_is_25_a_with_a_motor_model_and_none_without() -> None:
    from pathlib import Path

    from cubearm.errors import ModelError

    assert cubearm.plan(R, walk(3), max_iter=60).current_limit == 25.0
    panda = cubearm.Robot.from_file(Path(__file__).parent.parent / "crates/cubearm/tests/robots/panda.toml")
    assert not panda.has_motor_model
    lo, hi = panda.q_min, panda.q_max
    via = np.array([lo + 0.3 * (hi - lo), lo + 0.6 * (hi - lo), lo + 0.4 * (hi - lo)])
    t = cubearm.plan(panda, via)  # no motor model: no current constraint by default
    assert t.current_limit is None and t.inserted == [3, 3] and t.check(1000.0)["ok"]
    np.testing.assert_allclose(t.via_points, via, rtol=0, atol=1e-12)
    for solver in ("sqp", "slsqp"):
        with pytest.raises(ModelError, match=r"joint 1 \(panda_joint1\)"):
            cubearm.plan(panda, via, current_limit=25.0, solver=solver, method="paper")

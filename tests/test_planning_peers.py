"""The planner's peer oracles (tests/_planning_peers.py) checked against known answers.

The direct-transcription (DT) solve is the oracle the planner's time-quality tests lean on, so it
is checked here against Ruckig's exact time-optimal rest-to-rest trajectories, against
constructions whose optimum Ruckig gives (via-points on a rest-to-rest path, a reversal), and
every DT result against every limit at 1 kHz by an independent sampler (itself checked against
Ruckig's own evaluation). TOPP-RA's wrapper is checked on a straight path, whose v/a-limited
time-optimal duration is known in closed form.

The discretisation bound used below. A DT trajectory is a feasible jerk-limited trajectory, so
it is never shorter than the true optimum T* (up to IPOPT's tolerances: ``LOWER``). It can be
longer: with N equal pieces per segment the optimum's jerk switching times are rounded to the
grid. A piece that straddles a switch takes the mean jerk, which keeps the acceleration at the
knots but misses the velocity by O(j h^2) and the position by O(j h^3); winning those back from
the slack of a slightly slower trajectory costs a relative O((h / T)^2) = O(1 / N^2) in time.
Measured over rest-to-rest moves of 0.01-5 rad (jerk-, acceleration- and velocity-limited
profiles) at N = 12, 24, 48: gap * N^2 between 0 (switches on the grid) and 2.45. ``GRID_C`` =
4 (0.69 % at N = 24) leaves room for that constant without accepting a wrong optimum (a missed
via-point stop or a lost phase costs far more).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import cubearm
from _planning_peers import (PwcjTrajectory, check_pwcj, direct_transcription, ruckig_rest_to_rest,
                             ruckig_segment, toppra_spline)
from _via_sets import random_walk, uniform
from cubearm.plan import Limits

R = cubearm.Robot.powercube6()
LIM = Limits.from_robot(R)
GRID_C = 4.0  # gap <= GRID_C / N^2 relative, see the module docstring
LOWER = 1e-7  # relative: DT may undercut T* by IPOPT's tolerance, no more
LIMIT_TOL = 1e-8  # relative excess of a limit in the 1 kHz check
VIA_TOL = 1e-8  # rad, m/s: via-point and end-state error


def one_joint(v: float = 2.6, a: float = 10.4, j: float = 52.0) -> Limits:
    return Limits(np.array([v]), np.array([a]), np.array([j]), np.array([[-10.0, 10.0]]))


def assert_meets_every_limit(dt: object, via: np.ndarray, limits: Limits) -> None:
    c = check_pwcj(dt.trajectory, limits, via, dt.via_times)  # type: ignore[attr-defined]
    for k in ("velocity", "acceleration", "jerk", "position"):
        assert c[k] <= 1 + LIMIT_TOL, (k, c[k])
    assert c["via_error"] <= VIA_TOL and c["end_state"] <= VIA_TOL, c


def assert_within_grid(t_dt: float, t_star: float, pieces: int) -> None:
    gap = t_dt / t_star - 1
    assert -LOWER <= gap <= GRID_C / pieces**2, (t_dt, t_star, gap, gap * pieces**2)


def test_pwcj_sampler_matches_ruckig() -> None:
    """The independent sampler integrates Ruckig's own jerk profile to Ruckig's states."""
    lim = one_joint()
    tr = ruckig_segment(np.array([0.0]), np.array([3.0]), lim, v0=np.array([0.5]), a1=np.array([-2.0]))
    prof = tr.profiles[0][0]
    keep = np.array(prof.t) > 0
    traj = PwcjTrajectory(np.array([0.0]), np.array(prof.t)[keep], np.array(prof.j)[keep][:, None])
    # PwcjTrajectory starts at rest: shift Ruckig's initial velocity into a constant-velocity term
    t = np.linspace(0.0, tr.duration, 997)
    p, v, a, _ = traj.sample(t)
    want = np.array([tr.at_time(float(x)) for x in t])  # (k, 3, 1)
    np.testing.assert_allclose(p[:, 0] + 0.5 * t, want[:, 0, 0], atol=1e-12)
    np.testing.assert_allclose(v[:, 0] + 0.5, want[:, 1, 0], atol=1e-12)
    np.testing.assert_allclose(a[:, 0], want[:, 2, 0], atol=1e-12)
    assert abs(traj.duration - tr.duration) < 1e-12


@pytest.mark.parametrize("distance", [0.1, 1.0, 5.0])  # jerk-, acceleration-, velocity-limited
@pytest.mark.parametrize("pieces", [12, 24, 48])
def test_single_joint_rest_to_rest_is_ruckigs_optimum(distance: float, pieces: int) -> None:
    lim = one_joint()
    via = np.array([[0.0], [distance]])
    dt = direct_transcription(via, lim, pieces=pieces)
    assert dt.success, dt.status
    assert_within_grid(dt.duration, ruckig_rest_to_rest(via, lim).duration, pieces)
    assert_meets_every_limit(dt, via, lim)


def test_switches_on_the_grid_give_ruckigs_optimum_exactly() -> None:
    """A short move is jerk-limited only: switches at T/4 and 3T/4, on the grid when 4 | N."""
    lim = one_joint()
    via = np.array([[0.0], [0.1]])
    t_star = ruckig_rest_to_rest(via, lim).duration
    assert abs(direct_transcription(via, lim, pieces=24).duration / t_star - 1) < LOWER


def test_six_joint_rest_to_rest_is_ruckigs_synchronised_optimum() -> None:
    rng = np.random.default_rng(3)
    for _ in range(2):
        via = random_walk(R, 2, rng)
        dt = direct_transcription(via, LIM)
        assert dt.success, dt.status
        assert_within_grid(dt.duration, ruckig_rest_to_rest(via, LIM).duration, dt.pieces)
        assert_meets_every_limit(dt, via, LIM)


def test_via_points_on_a_rest_to_rest_path_cost_no_time() -> None:
    """Via-points sampled from Ruckig's q0 -> q1 trajectory: every trajectory through them is a
    rest-to-rest q0 -> q1 trajectory (so none is shorter than Ruckig's) and Ruckig's passes them."""
    rng = np.random.default_rng(11)
    q0, q1 = random_walk(R, 2, rng)
    tr = ruckig_segment(q0, q1, LIM)
    mid = [np.array(tr.at_time(f * tr.duration)[0]) for f in (0.3, 0.7)]
    via = np.array([q0, *mid, q1])
    dt = direct_transcription(via, LIM)
    assert dt.success, dt.status
    assert_within_grid(dt.duration, tr.duration, dt.pieces)
    assert_meets_every_limit(dt, via, LIM)


def test_a_reversal_stops_at_the_via_point() -> None:
    """0 -> 1 -> 0: the optimum turns at the via-point (v = 0, a free); by time reversal both
    halves take the same time, so T* = 2 min over a of Ruckig's time from rest to (1, 0, a)."""
    lim = one_joint()
    amax = float(lim.acceleration[0])

    def half(a: float) -> float:
        return ruckig_segment(np.array([0.0]), np.array([1.0]), lim, a1=np.array([a])).duration

    best = minimize_scalar(half, bounds=(-amax, 0.0), method="bounded", options={"xatol": 1e-10})
    t_star = 2 * best.fun
    via = np.array([[0.0], [1.0], [0.0]])
    dt = direct_transcription(via, lim)
    assert dt.success, dt.status
    assert_within_grid(dt.duration, t_star, dt.pieces)
    assert t_star < ruckig_rest_to_rest(via, lim).duration  # a stop with a != 0 is faster
    assert_meets_every_limit(dt, via, lim)


@pytest.mark.parametrize("draw,n", [(random_walk, 4), (random_walk, 6), (uniform, 5)])
def test_random_sets_no_longer_than_ruckig_rest_to_rest_and_feasible(draw: Callable[..., np.ndarray], n: int) -> None:
    """Short moves (random walks) and long ones (uniform in the ranges: velocity-limited, near the
    position limits)."""
    via = draw(R, n, np.random.default_rng(20240611 + n))
    dt = direct_transcription(via, LIM)
    rr = ruckig_rest_to_rest(via, LIM)
    assert dt.success, dt.status
    assert dt.duration < rr.duration
    assert_meets_every_limit(dt, via, LIM)
    # every start that IPOPT solved found the same optimum (a lost start would show here)
    solved = [f for _, st, f in dt.starts if st == "Solve_Succeeded"]
    assert len(solved) >= 2 and max(solved) - min(solved) <= 1e-6 * dt.duration, dt.starts


def test_weighted_objective_is_its_own_optimum() -> None:
    """kT N T + kJ sum int jerk^2: the reported objective is recomputed from the trajectory, and
    it is no larger than the same objective at the minimum-time solution (both are feasible)."""
    via = random_walk(R, 4, np.random.default_rng(5))
    kT, kJ = 10.0, 1.0
    w = direct_transcription(via, LIM, kT=kT, kJ=kJ)
    fast = direct_transcription(via, LIM)
    assert w.success and fast.success
    sq = (w.trajectory.jerk**2 * w.trajectory.dt[:, None]).sum(axis=0)
    np.testing.assert_allclose(w.squared_jerk, sq, rtol=1e-12)
    assert abs(w.objective - (kT * 6 * w.duration + kJ * sq.sum())) <= 1e-9 * w.objective
    f_fast = kT * 6 * fast.duration + kJ * fast.squared_jerk.sum()
    assert w.objective <= f_fast and w.duration >= fast.duration * (1 - LOWER)
    assert_meets_every_limit(w, via, LIM)


def test_deterministic() -> None:
    via = random_walk(R, 3, np.random.default_rng(8))
    a, b = direct_transcription(via, LIM), direct_transcription(via, LIM)
    assert a.duration == b.duration and np.array_equal(a.trajectory.jerk, b.trajectory.jerk)


def test_toppra_on_a_straight_path_is_the_v_a_limited_optimum() -> None:
    """Two via-points: the path is the straight segment, q = q0 + d s(t); the limits on s are the
    tightest joint's v/|d|, a/|d|; the rest-to-rest time-optimal s(t) is bang-(coast-)bang."""
    q0, q1 = random_walk(R, 2, np.random.default_rng(2))
    d = np.abs(q1 - q0)
    vs, as_ = np.min(LIM.velocity / d), np.min(LIM.acceleration / d)
    t_star = 1 / vs + vs / as_ if vs**2 / as_ < 1 else 2 / np.sqrt(as_)
    tp = toppra_spline(np.array([q0, q1]), LIM, grid_points=1000)
    assert -1e-3 < tp.duration / t_star - 1 < 5e-3, (tp.duration, t_star)  # TOPP-RA's grid: 0.24 %
    assert tp.velocity_ratio <= 1 + 1e-2 and tp.acceleration_ratio <= 1 + 2e-2
    assert tp.jerk_ratio > 10  # it ignores jerk: the acceleration jumps

"""The rest-to-rest cubic spline behind cubearm.plan.Trajectory, against SciPy and against its
own defining conditions: it passes through every via-point at ``via_times``, starts and ends at
rest (velocity and acceleration 0), is C2 at every knot (left and right limits taken exactly
from the piecewise polynomials), equals SciPy's clamped ``CubicSpline`` through its knots, and
its virtual knots are the ones a separate linear solve on SciPy splines gives."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import cubearm
from cubearm.plan import Limits, Trajectory

R = cubearm.Robot.powercube6()
LIM = Limits.from_robot(R)


def traj(via: np.ndarray, h: np.ndarray) -> Trajectory:
    return Trajectory(robot=R, via_points=via, h=h, limits=LIM, current_limit=25.0, kT=10.0, kJ=1.0)


def random_case(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Via-points inside the joint ranges (2..14 points, some repeated) and log-uniform h in
    [0.01, 5] s (ratios up to 500 between neighbours)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 15))
    via = rng.uniform(R.q_min, R.q_max, size=(n, 6))
    if n > 2 and seed % 3 == 0:
        via[1] = via[0]  # a repeated via-point
    h = np.exp(rng.uniform(np.log(0.01), np.log(5.0), size=n + 1))
    return via, h


SEEDS = list(range(25))


def exact_sides(t: Trajectory, tk: float, side: float, d: float) -> np.ndarray:
    """(4, 6): q, qd, qdd, qddd at knot time ``tk`` as the limit from one side (``side`` = -1
    left, +1 right), by the exact Taylor expansion of the cubic piece sampled at ``tk + side d``
    (inside that piece for ``d`` below the piece's length)."""
    q, v, a, j = t.sample(np.array([tk + side * d]))
    q, v, a, j = q[0], v[0], a[0], j[0]
    e = -side * d  # step from the sample back to the knot
    return np.array([q + v * e + a * e**2 / 2 + j * e**3 / 6, v + a * e + j * e**2 / 2, a + j * e, j])


@pytest.mark.parametrize("seed", SEEDS)
def test_through_via_points_at_rest_and_c2(seed: int) -> None:
    via, h = random_case(seed)
    t = traj(via, h)
    kt = t.knot_times
    assert kt.shape == (len(h) + 1,)
    np.testing.assert_allclose(np.diff(kt), h, rtol=1e-12)
    assert kt[0] == 0.0 and t.duration == pytest.approx(h.sum(), rel=1e-12)
    # the via-times are the knots without the two virtual ones
    np.testing.assert_allclose(t.via_times, np.concatenate([[0.0], np.cumsum(h)[1:-2], [h.sum()]]), rtol=1e-12)
    q, _, _, _ = t.sample(t.via_times)
    np.testing.assert_allclose(q, via, rtol=0, atol=1e-12)
    # rest at both ends, and outside [0, T]
    _, v, a, _ = t.sample(np.array([0.0, t.duration]))
    np.testing.assert_allclose(v, 0.0, atol=1e-12 * np.abs(via).max() / h.min())
    np.testing.assert_allclose(a, 0.0, atol=1e-12 * np.abs(via).max() / h.min() ** 2)
    q_out, v_out, a_out, _ = t.sample(np.array([-1.0, t.duration + 1.0]))
    np.testing.assert_allclose(q_out, via[[0, -1]], atol=1e-12)
    np.testing.assert_allclose(v_out, 0.0, atol=1e-12)
    np.testing.assert_allclose(a_out, 0.0, atol=1e-12)
    # C2 at every interior knot: exact left and right limits of q, qd, qdd agree; the jerk jumps
    jumps = 0
    for k in range(1, len(kt) - 1):
        d = 1e-3 * min(h[k - 1], h[k])
        left, right = exact_sides(t, kt[k], -1, d), exact_sides(t, kt[k], +1, d)
        for order, scale in ((0, 1.0), (1, 1.0 / h.min()), (2, 1.0 / h.min() ** 2)):
            np.testing.assert_allclose(left[order], right[order], rtol=0,
                                       atol=1e-9 * np.abs(via).max() * scale, err_msg=f"knot {k} order {order}")
        jumps += int(np.any(np.abs(left[3] - right[3]) > 1e-6 * np.abs(left[3]).max()))
    assert jumps > 0  # a C3 spline would mean the check above is not looking at separate pieces


@pytest.mark.parametrize("seed", SEEDS)
def test_equals_scipy_clamped_spline(seed: int) -> None:
    via, h = random_case(seed)
    t = traj(via, h)
    cs = CubicSpline(t.knot_times, t.knot_positions, bc_type="clamped")
    rng = np.random.default_rng(1000 + seed)
    tt = np.concatenate([np.linspace(0, t.duration, 2001), rng.uniform(0, t.duration, 500), t.knot_times])
    q, v, a, j = t.sample(tt)
    np.testing.assert_allclose(q, cs(tt), rtol=0, atol=1e-9)
    # derivatives, relative to their size (h down to 0.01 s makes them large)
    for order, got in ((1, v), (2, a)):
        want = cs(tt, order)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(1.0, np.abs(want).max()))
    # the jerk is piecewise constant: compare inside the pieces
    mid = t.knot_times[:-1] + h / 2
    _, _, _, jm = t.sample(mid)
    want = cs(mid, 3)
    np.testing.assert_allclose(jm, want, rtol=0, atol=1e-9 * max(1.0, np.abs(want).max()))
    # SciPy's clamped spline has zero end velocity by construction; zero end acceleration is
    # what the virtual knots buy
    np.testing.assert_allclose(cs(np.array([0.0, t.duration]), 2), 0.0,
                               atol=1e-9 * max(1.0, np.abs(cs(tt, 2)).max()))


def virtual_knots_by_scipy(via: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(2, 6): the virtual knot positions (second, second-to-last) that make SciPy's clamped
    spline through [P0, va, P1, ..., P(m-1), vb, Pm] start and end with zero acceleration. The
    end accelerations are affine in (va, vb): three SciPy splines per joint and a 2x2 solve."""
    t = np.concatenate([[0.0], np.cumsum(h)])
    knots = np.concatenate([via[:1], via[:1], via[1:-1], via[-1:], via[-1:]])
    out = np.zeros((2, 6))
    for j in range(6):
        def end_acc(va: float, vb: float) -> np.ndarray:
            y = knots[:, j].copy()
            y[1], y[-2] = va, vb
            return CubicSpline(t, y, bc_type="clamped")(np.array([0.0, t[-1]]), 2)

        base = end_acc(0.0, 0.0)
        m = np.column_stack([end_acc(1.0, 0.0) - base, end_acc(0.0, 1.0) - base])
        out[:, j] = np.linalg.solve(m, -base)
    return out


@pytest.mark.parametrize("seed", SEEDS[:12])
def test_virtual_knots_match_independent_solve(seed: int) -> None:
    via, h = random_case(seed)
    t = traj(via, h)
    kp = t.knot_positions
    assert kp.shape == (len(via) + 2, 6)
    want = virtual_knots_by_scipy(via, h)
    np.testing.assert_allclose(kp[[1, -2]], want, rtol=1e-9, atol=1e-9)
    # every other knot is a real via-point, in order
    np.testing.assert_array_equal(kp[[0, *range(2, len(via)), -1]], via)


@pytest.mark.parametrize("seed", SEEDS[:12])
def test_integrated_squared_jerk_matches_scipy(seed: int) -> None:
    via, h = random_case(seed)
    t = traj(via, h)
    cs = CubicSpline(t.knot_times, t.knot_positions, bc_type="clamped")
    jerk = cs(t.knot_times[:-1] + h / 2, 3)  # constant on each piece
    want = (jerk**2 * h[:, None]).sum(axis=0)
    np.testing.assert_allclose(t.integrated_squared_jerk(), want, rtol=1e-9)


def test_two_via_points_at_rest_between_same_points() -> None:
    """m = 1 (P0, va, vb, P1) and a pair of identical points: the spline stays put."""
    via = np.array([R.q_min + 0.3, R.q_min + 0.3])
    t = traj(via, np.array([0.2, 0.7, 0.4]))
    q, v, a, j = t.sample(np.linspace(0, t.duration, 301))
    np.testing.assert_allclose(q, via[0] + 0 * q, atol=1e-12)
    for x in (v, a, j):
        np.testing.assert_allclose(x, 0.0, atol=1e-9)

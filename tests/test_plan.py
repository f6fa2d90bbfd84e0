"""cubearm.plan: the time-jerk optimal trajectory (paper, section III) checked against
independent sources: central finite differences for every analytic gradient, inverse dynamics
through ``Robot.rnea`` for the current model, trust-constr multi-starts for SLSQP's optimum,
the weighted-sum optimality argument for the kT/kJ/current-limit comparisons, a dense scan for
the paper's candidate method, and a hypothesis property over random via-point sets that every
returned trajectory passes every limit (or ``PlanningError`` is raised, nothing else).

The spline itself (via-points, rest, C2, SciPy's clamped spline) is in test_spline.py.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cubearm
from _blas import single_threaded_blas
from _via_sets import random_walk
from cubearm import InputError, PlanningError, _native
from cubearm.plan import Limits, Trajectory

R = cubearm.Robot.powercube6()
LIM = Limits.from_robot(R)
N_JOINTS = 6
#: The paper's kind of run: targets close to the joint limits (deg).
EXAMPLE = np.radians([[0, -60, -90, 0, -30, 0], [150, -110, -150, 120, 90, 150],
                      [-150, -200, -40, -150, -100, -160], [0, -60, -90, 0, -30, 0]])
GEAR, KB, KM, IGAP = (R.actuator(k) for k in ("gear_ratio", "kb", "km", "igap"))
TOL = 1e-6  # cubearm.plan.CHECK_TOL: a dense-check ratio up to 1 + TOL passes
#: The paper's class with its candidate current rows: what the tests of the paper's method use
#: (the default class with inserted knots is tested in test_plan_knots.py).
PAPER = {"method": "paper", "current_mode": "candidates"}


def problem(via: np.ndarray, current_limit: float | None = 25.0, mode: str = "candidates",
            kT: float = 10.0, kJ: float = 1.0, samples: int = 32) -> _native.PlanProblem:
    return _native.PlanProblem(R._r, np.ascontiguousarray(via, dtype=np.float64), LIM.native(), current_limit,
                               kT, kJ, mode, samples, True)


def traj_at(via: np.ndarray, h: np.ndarray, current_limit: float | None = 25.0) -> Trajectory:
    return Trajectory(robot=R, via_points=via, h=h, limits=LIM, current_limit=current_limit, kT=10.0, kJ=1.0)


def h_before_repair(t: Trajectory) -> np.ndarray:
    """The optimizer's answer: plan() may slow the result down uniformly afterwards."""
    return t.h / t.stats["repair_scale"]


def current_by_rnea(t: Trajectory, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's current model written out here (paper-notes: motor-side KB and KM, |tau|),
    torques from Robot.rnea in batch: (Igap + velocity part, total), A."""
    q, qd, qdd, _ = t.sample(times)
    tau = R.rnea(q, qd, qdd)
    vel = IGAP.sum() + (KB * GEAR * np.abs(qd)).sum(axis=1)
    return vel, vel + (KM / GEAR * np.abs(tau)).sum(axis=1)


def interval_grid(t: Trajectory, per_interval: int) -> np.ndarray:
    kt = t.knot_times
    return np.concatenate([np.linspace(kt[i], kt[i + 1], per_interval) for i in range(len(kt) - 1)])


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread() -> object:
    """Run time only (see _blas.py): SciPy's solvers on small matrices with OpenBLAS threads
    are 10-100x slower on a busy 2-core machine; the results are the same."""
    with single_threaded_blas():
        yield


@pytest.fixture(scope="module")
def example() -> Trajectory:
    return cubearm.plan(R, EXAMPLE, **PAPER)


@pytest.fixture(scope="module")
def example_free() -> Trajectory:
    return cubearm.plan(R, EXAMPLE, current_limit=None, **PAPER)


# -- gradients -----------------------------------------------------------------------------------

def central_differences(p: _native.PlanProblem, h: np.ndarray, rel: float) -> tuple[np.ndarray, np.ndarray]:
    n = len(h)
    g0 = np.asarray(p.evaluate(h.tolist())[2])
    grad, jac = np.zeros(n), np.zeros((len(g0), n))
    for col in range(n):
        e = rel * h[col]
        hp, hm = h.copy(), h.copy()
        hp[col] += e
        hm[col] -= e
        fp, _, gp, _ = p.evaluate(hp.tolist())
        fm, _, gm, _ = p.evaluate(hm.tolist())
        grad[col] = (fp - fm) / (2 * e)
        jac[:, col] = (np.asarray(gp) - np.asarray(gm)) / (2 * e)
    return grad, jac


def check_gradients(p: _native.PlanProblem, h: np.ndarray) -> dict[str, tuple[int, int]]:
    """Analytic objective gradient and Jacobian rows against central differences (steps 1e-6
    and 1e-7 of each h). A row whose two difference quotients disagree crosses a switching
    point (argmax, sign, candidate) within the step and is skipped; the rest must agree to
    1e-5 of the row's largest entry. Returns {family: (rows, rows compared)}."""
    fd1, jac1 = central_differences(p, h, 1e-6)
    fd2, jac2 = central_differences(p, h, 1e-7)
    f, grad, g, jac = p.evaluate(h.tolist())
    grad, jac = np.asarray(grad), np.asarray(jac)
    assert np.isfinite(f) and g.shape == (jac.shape[0],) and jac.shape[1] == len(h)
    np.testing.assert_allclose(grad, fd1, rtol=0, atol=1e-7 * np.abs(fd1).max())
    out = {}
    for fam, (a, b) in dict(p.layout()).items():
        compared = 0
        for r in range(a, b):
            scale = max(np.abs(jac1[r]).max(), 1e-8)
            if np.abs(jac1[r] - jac2[r]).max() > 1e-5 * scale:
                continue
            compared += 1
            err = np.abs(jac[r] - jac1[r]).max()
            assert err <= 1e-5 * scale, f"{fam} row {r - a}: analytic {jac[r]} vs FD {jac1[r]}"
        out[fam] = (b - a, compared)
    return out


def random_h_case(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    via = rng.uniform(R.q_min * 0.9, R.q_max * 0.9, size=(n, 6))
    h = np.exp(rng.uniform(np.log(0.2), np.log(5.0), size=n + 1))
    return via, h


@pytest.mark.parametrize("mode,limit", [("candidates", 25.0), ("dense", 25.0), ("candidates", None)])
@pytest.mark.parametrize("seed", range(6))
def test_gradients_match_finite_differences(seed: int, mode: str, limit: float | None) -> None:
    via, h = random_h_case(seed)
    p = problem(via, limit, mode)
    counts = check_gradients(p, h)
    assert set(counts) == {"velocity", "acceleration", "jerk", "position", "current"}
    m = len(via) - 1
    assert counts["velocity"][0] == counts["jerk"][0] == 6 * (m + 2)
    assert counts["acceleration"][0] == 6 * (m + 1) and counts["position"][0] == 12 * (m + 2)
    assert counts["current"][0] == (m + 2 if limit is not None else 0)
    total = sum(r for r, _ in counts.values())
    assert sum(c for _, c in counts.values()) >= 0.95 * total, counts
    if limit is not None:
        assert counts["current"][1] >= 0.75 * counts["current"][0], counts


@pytest.mark.parametrize("mode", ["candidates", "dense"])
def test_gradients_at_the_example_optimum(example: Trajectory, mode: str) -> None:
    """At the optimum: active current rows, t* at weighted-sum zeros (their implicit motion
    with h is part of the gradient)."""
    h = h_before_repair(example)
    p = problem(EXAMPLE, 25.0, mode)
    counts = check_gradients(p, h)
    assert counts["current"][1] >= counts["current"][0] - 1, counts
    if mode == "candidates":
        p.evaluate(h.tolist())
        kinds = {k for _, k, _ in p.t_star()}
        assert "weighted_zero" in kinds, kinds


# -- the current model ---------------------------------------------------------------------------

def test_current_model_matches_rnea(example: Trajectory) -> None:
    tt = np.linspace(0.0, example.duration, 3001)
    v, tot = example.current(tt)
    v_ref, tot_ref = current_by_rnea(example, tt)
    np.testing.assert_allclose(v, v_ref, rtol=1e-12)
    np.testing.assert_allclose(tot, tot_ref, rtol=1e-10)
    assert np.all(tot >= v) and tot.max() > v.max() + 1.0  # the torque term matters here
    # check() samples k / rate_hz and the end
    grid = np.append(np.arange(int(np.floor(example.duration * 1000.0)) + 1) / 1000.0, example.duration)
    peak = current_by_rnea(example, grid)[1]
    c = example.check(1000.0)
    assert c["samples"] in (len(grid), len(grid) - 1)
    assert c["max_current"] == pytest.approx(peak.max(), rel=1e-12)
    assert c["max_current_time"] == pytest.approx(grid[np.argmax(peak)], abs=1e-12)
    assert c["current"] == pytest.approx(peak.max() / 25.0, rel=1e-12)


def test_t_star_maximises_the_velocity_part(example: Trajectory) -> None:
    """t*_i (the paper's candidates) is where the velocity part peaks on each interval: no point
    of a dense scan beats it."""
    h = h_before_repair(example)
    t = traj_at(EXAMPLE, h)
    p = problem(EXAMPLE)
    p.evaluate(h.tolist())
    ts = p.t_star()
    kt = t.knot_times
    assert len(ts) == len(h)
    np.testing.assert_allclose([x for x, _, _ in ts], t.t_star, rtol=1e-12, atol=1e-12)
    for i, (tstar, kind, cur) in enumerate(ts):
        assert kt[i] - 1e-12 <= tstar <= kt[i + 1] + 1e-12, (i, tstar, kind)
        grid = np.linspace(kt[i], kt[i + 1], 2001)
        v_grid, _ = current_by_rnea(t, grid)
        v_star, tot_star = current_by_rnea(t, np.array([tstar]))
        assert v_grid.max() <= v_star[0] + 1e-9, (i, kind)
        assert cur == pytest.approx(tot_star[0], rel=1e-10)


# -- the hypothesis property -----------------------------------------------------------------------

OUTCOMES: Counter[str] = Counter()
REASONS: Counter[str] = Counter()
BY: Counter[tuple[str, str, str]] = Counter()
#: Per set a style, and the kinds of via-point it draws from (repeated for their weights).
STYLES = {
    "plain": ("uniform", "step", "step"),
    "repeats": ("uniform", "step", "step", "repeat", "near_repeat"),
    "near_limits": ("uniform", "step", "step", "step", "near_limit"),
    "at_limits": ("uniform", "step", "step", "step", "step", "at_limit"),
    "mixed": ("uniform", "step", "repeat", "near_repeat", "near_limit", "at_limit"),
}


@st.composite
def via_sets(draw: st.DrawFn) -> tuple[str, np.ndarray]:
    """A style and 2..30 via-points for powercube6 built point by point: uniform in the range,
    a random step from the previous point, an exact or a nearly exact (1e-9..1e-3 rad) repeat of
    it, one or two joints within 1e-4..0.1 rad of a limit, or one joint exactly at a limit.
    Mostly short sets (the solve and the dense check get slow towards 30)."""
    style = draw(st.sampled_from(sorted(STYLES)))
    n = draw(st.one_of(st.integers(2, 4), st.integers(2, 8), st.integers(2, 12), st.integers(13, 30)))
    kinds = draw(st.lists(st.sampled_from(STYLES[style]), min_size=n, max_size=n))
    step = draw(st.sampled_from([0.02, 0.2, 0.6, 1.5]))  # rad, typical step between points
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    lo, hi = R.q_min, R.q_max
    via = np.zeros((n, 6))
    for k, kind in enumerate(kinds):
        prev = via[k - 1] if k else rng.uniform(lo, hi)
        if kind == "uniform":
            q = rng.uniform(lo, hi)
        elif kind == "step":
            q = prev + rng.normal(0.0, step, 6)
        elif kind == "repeat":
            q = prev.copy()
        elif kind == "near_repeat":
            q = prev + rng.choice([-1, 1], 6) * 10 ** rng.uniform(-9, -3, 6)
        else:
            q = prev + rng.normal(0.0, step, 6)
            for j in rng.choice(6, size=1 if kind == "at_limit" else int(rng.integers(1, 3)), replace=False):
                gap = 0.0 if kind == "at_limit" else 10 ** rng.uniform(-4, -1)
                q[j] = hi[j] - gap if rng.random() < 0.5 else lo[j] + gap
        via[k] = np.clip(q, lo, hi)
    return style, via


def independent_check(t: Trajectory) -> list[float]:
    """Largest ratios to the limits on a grid that is not check()'s (1 kHz): 997 Hz plus the
    knots and the t* (paper class), in numpy from sample() and Robot.rnea."""
    star = t.t_star if t.is_paper_class else []
    tt = np.concatenate([np.arange(0.0, t.duration, 1 / 997.0), t.knot_times, star])
    q, v, a, j = t.sample(tt)
    c, half = (R.q_max + R.q_min) / 2, (R.q_max - R.q_min) / 2
    return [np.max(np.abs(v) / LIM.velocity), np.max(np.abs(a) / LIM.acceleration),
            np.max(np.abs(j) / LIM.jerk), np.max(np.abs(q - c) / half), current_by_rnea(t, tt)[1].max() / 25.0]


def run_property(style: str, via: np.ndarray) -> None:
    size = "2-4" if len(via) <= 4 else "5-12" if len(via) <= 12 else "13-30"
    try:
        t = cubearm.plan(R, via)
    except PlanningError as e:
        msg = str(e)
        reason = msg.split(" (")[0] if msg.startswith(("no feasible", "the solver")) else msg.split(":")[0]
        OUTCOMES["PlanningError"] += 1
        REASONS[reason + ("; most violated: " + msg.split("most violated: ")[1].split(",")[0]
                          if "most violated" in msg else "")] += 1
        BY[(style, size, "PlanningError")] += 1
        return
    c = t.check(1000.0)
    assert set(c) >= {"velocity", "acceleration", "jerk", "position", "current", "max_current"}
    for k in ("velocity", "acceleration", "jerk", "position"):
        assert len(c[k]) == N_JOINTS and max(c[k]) <= 1 + TOL, (k, c[k])
    assert c["current"] <= 1 + TOL and c["max_current"] <= 25.0 * (1 + TOL)
    assert np.all(t.h >= 1e-3 - 1e-12) and t.duration == pytest.approx(t.h.sum(), rel=1e-12)
    q, _, _, _ = t.sample(t.via_times)
    np.testing.assert_allclose(q, via, atol=1e-9)
    v, a, j, p, i = independent_check(t)
    assert max(v, a, j, p) <= 1 + TOL, (v, a, j, p)
    # between check()'s samples the current can rise a little further (a kink at a velocity
    # zero where Coulomb friction switches sign, a smooth maximum between samples)
    assert i <= 1 + 1e-3, i
    OUTCOMES["trajectory"] += 1
    OUTCOMES["of which slowed down by the repair"] += int(t.stats["repair_scale"] > 1)
    BY[(style, size, "trajectory")] += 1


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(via_sets())
def _property(case: tuple[str, np.ndarray]) -> None:
    run_property(*case)


def test_plan_meets_every_limit_or_raises_planning_error() -> None:
    for c in (OUTCOMES, REASONS, BY):
        c.clear()
    _property()
    total = OUTCOMES["trajectory"] + OUTCOMES["PlanningError"]
    print(f"\nplan() on {total} random via-point sets: {dict(OUTCOMES)}")
    for (style, size, what), k in sorted(BY.items()):
        print(f"  {style:12s} {size:6s} {what:14s} {k}")
    for reason, k in REASONS.most_common():
        print(f"  {k:4d} x {reason}")
    assert total >= 200
    # not vacuous: trajectories of every size came back and were checked
    for size in ("2-4", "5-12", "13-30"):
        assert sum(k for (_, s, w), k in BY.items() if s == size and w == "trajectory") >= 3, BY
    assert OUTCOMES["trajectory"] >= 0.3 * total, OUTCOMES


# -- optimality -----------------------------------------------------------------------------------

V3 = np.random.default_rng(5).uniform(R.q_min * 0.8, R.q_max * 0.8, size=(3, 6))
V5 = np.radians([[0, -90, -60, 0, 30, 0], [40, -120, -20, 60, 60, 90], [-30, -60, -100, -45, -20, 45],
                 [60, -100, -40, 90, 80, -90], [0, -90, -60, 0, 30, 0]])


@pytest.mark.filterwarnings("ignore:delta_grad == 0.0")
@pytest.mark.parametrize("name,via,limit", [("example 25 A", EXAMPLE, 25.0), ("3 points 25 A", V3, 25.0),
                                            ("5 points, no current limit", V5, None)])
def test_slsqp_matches_trust_constr_multistart(name: str, via: np.ndarray, limit: float | None) -> None:
    s = cubearm.plan(R, via, current_limit=limit, **PAPER)
    best = math.inf
    rng = np.random.default_rng(7)
    runs = 0
    for k in range(4):
        h0 = None if k == 0 else s.h * np.exp(rng.uniform(-1.0, 1.0, len(s.h)))
        try:
            c = cubearm.plan(R, via, current_limit=limit, solver="trust-constr", h0=h0, **PAPER)
        except PlanningError:
            continue
        runs += 1
        assert c.stats["solver"] == "trust-constr"
        best = min(best, c.stats["objective_before_repair"])
    assert runs >= 3
    f = s.stats["objective_before_repair"]
    assert abs(f - best) <= 1e-4 * best, (name, f, best)


def objective_by_hand(t: Trajectory, h: np.ndarray, kT: float, kJ: float) -> float:
    """J(h) = kT * N * sum(h) + kJ * sum_j integral(jerk_j^2) (paper eq. 3), jerk from SciPy."""
    from scipy.interpolate import CubicSpline

    s = traj_at(t.via_points, h)
    cs = CubicSpline(s.knot_times, s.knot_positions, bc_type="clamped")
    jerk = cs(s.knot_times[:-1] + h / 2, 3)
    return kT * N_JOINTS * h.sum() + kJ * float((jerk**2 * h[:, None]).sum())


def test_objective_is_the_papers(example: Trajectory) -> None:
    assert example.objective == pytest.approx(objective_by_hand(example, example.h, 10.0, 1.0), rel=1e-10)
    hb = h_before_repair(example)
    assert example.stats["objective_before_repair"] == pytest.approx(objective_by_hand(example, hb, 10.0, 1.0), rel=1e-10)
    assert example.stats["objective_before_repair"] <= example.objective


def test_removing_the_current_limit_gives_no_larger_objective(example: Trajectory, example_free: Trajectory) -> None:
    # the limited problem's feasible set is a subset of the free one's: a global optimum of the
    # free problem is no worse, before and after the repair (which stays feasible for the free one)
    assert example_free.stats["objective_before_repair"] <= example.stats["objective_before_repair"] * (1 + 1e-9)
    assert example_free.objective <= example.objective * (1 + 1e-9)
    assert example_free.objective < 0.5 * example.objective  # the limit costs here (paper: active)


@pytest.mark.parametrize("limit", [25.0, None])
def test_larger_kJ_gives_no_larger_jerk_and_larger_kT_no_longer_time(limit: float | None) -> None:
    """For global optima h1 (k1) and h2 (k2 > k1) of J = kT N T + kJ S on one feasible set,
    adding the two optimality inequalities gives (k2 - k1)(S2 - S1) <= 0: S2 <= S1; the same
    for kT and the duration."""
    jerk, duration = [], []
    for kJ in (1.0, 10.0, 100.0):
        t = cubearm.plan(R, EXAMPLE, kJ=kJ, current_limit=limit, **PAPER)
        jerk.append(float(traj_at(EXAMPLE, h_before_repair(t)).integrated_squared_jerk().sum()))
    for kT in (1.0, 10.0, 100.0):
        t = cubearm.plan(R, EXAMPLE, kT=kT, current_limit=limit, **PAPER)
        duration.append(float(h_before_repair(t).sum()))
    assert jerk[0] >= jerk[1] * (1 - 1e-6) and jerk[1] >= jerk[2] * (1 - 1e-6), jerk
    assert jerk[0] > 1.01 * jerk[2], jerk  # kJ does act
    assert duration[0] >= duration[1] * (1 - 1e-6) and duration[1] >= duration[2] * (1 - 1e-6), duration
    assert duration[0] > 1.001 * duration[2], duration  # (the current limit dominates the time at 25 A)


#: Found by the hypothesis property ("plain" style): three via-points and a start h0 that meets
#: every limit (min g = 0.0019 at h0; check(1000): current 24.88 A, position ratio 0.9961).
STUCK_VIA = np.array([
    [3.1293993209400304, -1.616159523666166, -3.8554825673503803, -1.7442005558319211, -1.8978604615443844, 0.9556913950889534],
    [1.2862613873262623, -2.1084316825599756, -2.025505405791966, 1.5066705942073764, 0.08841481407295815, -0.7679200889524203],
    [-1.0090297859215713, -2.8462714455418343, 0.1314389395789668, 0.8785195197659661, -0.3983364080846168, 0.1287468777388212]])
STUCK_H0 = np.array([5.2072203026314945, 5.2072203026314945, 3.6765796754640685, 3.6765796754640685])


def test_slowdown_current_matches_the_slowed_trajectory(example: Trajectory) -> None:
    """The repair's closed form tau(c) = D/c^2 + Fv v/c + Fc + G, restricted to the samples that
    can exceed the limit, against Robot.rnea on the trajectory actually slowed down by c: above
    the limit the two maxima agree; where the direct maximum is within the limit, so is the
    formula's (the pruned samples can only be below the limit)."""
    from cubearm.plan import _current_after_slowdown

    base = example.retimed(h_before_repair(example))
    for limit in (18.0, 21.0, 25.0):
        worst = _current_after_slowdown(base, 1.0, limit)
        for c in (1.0, 1.01, 1.2, 1.7, 3.0):
            slow = base.retimed(base.h * c)
            times = np.linspace(0.0, slow.duration, max(int(base.duration * 1000.0) + 1, 2))
            direct = float(current_by_rnea(slow, times)[1].max())
            got = worst(c)
            if direct > limit:
                assert got == pytest.approx(direct, rel=1e-9), (limit, c)
            else:
                assert got <= limit + 1e-9, (limit, c, got, direct)


def test_stuck_case_start_is_feasible_and_dense_mode_solves_it() -> None:
    """The premise of the xfail below, asserted: h0 is feasible, and the dense current mode
    finds a trajectory, cheaper than h0."""
    p = problem(STUCK_VIA)
    f0, _, g, _ = p.evaluate(STUCK_H0.tolist())
    assert np.min(g) > 1e-3
    c = traj_at(STUCK_VIA, STUCK_H0).check(1000.0)
    assert max(max(c[k]) for k in ("velocity", "acceleration", "jerk", "position")) <= 1 and c["current"] <= 1
    t = cubearm.plan(R, STUCK_VIA, current_mode="dense", method="paper")
    assert t.objective < f0 and t.check(1000.0)["current"] <= 1 + TOL


def test_plan_from_a_feasible_start_returns_a_trajectory() -> None:
    t = cubearm.plan(R, STUCK_VIA, h0=STUCK_H0, **PAPER)
    assert t.check(1000.0)["current"] <= 1 + TOL


# -- the current constraint ------------------------------------------------------------------------

def test_current_limit_is_active_on_the_example(example: Trajectory, example_free: Trajectory) -> None:
    # the optimizer's answer: some t*_i row at the limit
    h = h_before_repair(example)
    p = problem(EXAMPLE)
    g = np.asarray(p.evaluate(h.tolist())[2])
    a, b = dict(p.layout())["current"]
    assert np.min(np.abs(g[a:b])) <= 1e-6, g[a:b]
    cur = [c for _, _, c in p.t_star()]
    assert max(cur) == pytest.approx(25.0, rel=1e-6)
    # the returned trajectory: the dense maximum within 0.5 % of 25 A, not above it (a 5 kHz scan
    # and the knots; not the t*, where the current sits on the limit by construction)
    tt = np.concatenate([np.arange(0.0, example.duration, 2e-4), example.knot_times])
    peak = current_by_rnea(example, tt)[1].max()
    assert 25.0 * (1 - 0.005) <= peak <= 25.0 * (1 + 1e-5), peak
    c = example.check(1000.0)
    assert 25.0 * (1 - 0.005) <= c["max_current"] <= 25.0 * (1 + TOL)
    assert example.stats["current_mode"] == "candidates"
    np.testing.assert_allclose(example.stats["t_star"], example.t_star, rtol=1e-12)
    # without the limit the same task draws more than 25 A (and check() reports no current ratio)
    free_peak = current_by_rnea(example_free, np.arange(0.0, example_free.duration, 1e-3))[1].max()
    assert free_peak > 30.0
    cf = example_free.check(1000.0)
    assert cf["max_current"] == pytest.approx(free_peak, rel=1e-3) and cf["current"] == 0.0


GAPS: list[tuple[int, float, float]] = []


def gap_case(seed: int) -> np.ndarray:
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 7))
    return rng.uniform(R.q_min * 0.9, R.q_max * 0.9, size=(n, 6))


def test_candidate_method_against_the_dense_maximum() -> None:
    """At the optimizer's answer (before the repair), the true (dense) peak current over the
    paper's candidate prediction max_i I(t*_i): the candidates are points of the curve, so the
    dense peak (a scan of 1000 points per interval, the t* not among them) is not below them; how
    far above is recorded for the cases where the current limit binds (on 2 of the 24 the optimum
    is bound by other limits), and bounded: measured at most 4.8% on these 22 fixed cases, so a
    6% bound fails if the candidate method's underestimate grows by a quarter."""
    GAPS.clear()
    for seed in range(24):
        via = gap_case(seed)
        try:
            t = cubearm.plan(R, via, **PAPER)
        except PlanningError:
            continue
        if t.stats["current_mode"] != "candidates":
            continue  # solved by the dense fallback: not a candidate-method optimum
        h = h_before_repair(t)
        p = problem(via)
        p.evaluate(h.tolist())
        ts = p.t_star()
        cand = max(c for _, _, c in ts)
        t0 = traj_at(via, h)
        tt = interval_grid(t0, 1000)  # without the t*: the scan must find the peak on its own
        _, tot = t0.current(tt)
        _, tot_ref = current_by_rnea(t0, tt)
        np.testing.assert_allclose(tot, tot_ref, rtol=1e-10)
        _, at_star = t0.current(np.array([x for x, _, _ in ts]))
        np.testing.assert_allclose(at_star, [c for _, _, c in ts], rtol=1e-10)
        assert tot.max() >= cand * (1 - 1e-6)  # measured: >= cand (1 + 2.4e-5) on every case
        assert cand <= 25.0 * (1 + 1e-6)
        if cand < 25.0 * (1 - 1e-5):
            continue  # the optimum is bound by other limits: the gap does not matter there
        GAPS.append((len(via), cand, float(tot.max())))
    assert len(GAPS) >= 20
    rel = np.array([d / c - 1 for _, c, d in GAPS])
    print(f"\ncandidate vs dense peak current, {len(GAPS)} cases: (dense/candidate - 1) min {rel.min():.2e} "
          f"median {np.median(rel):.2e} p90 {np.quantile(rel, 0.9):.2e} max {rel.max():.2e}; "
          f"all: {', '.join(f'{x:.4f}' for x in sorted(rel))}")
    assert rel.max() < 0.06


# -- bad input -----------------------------------------------------------------------------------

def raises(cls: type, match: str, via: np.ndarray = EXAMPLE, **kw: object) -> str:
    with pytest.raises(cls, match=match) as e:
        cubearm.plan(R, via, **kw)
    assert type(e.value) is cls
    return str(e.value)


def with_value(i: int, j: int, v: float) -> np.ndarray:
    via = EXAMPLE.copy()
    via[i, j] = v
    return via


def test_bad_via_points() -> None:
    raises(InputError, r"via_points\[2, 3\] must be finite, got nan", with_value(2, 3, np.nan))
    raises(InputError, r"via_points\[1, 0\] must be finite, got inf", with_value(1, 0, np.inf))
    raises(InputError, r"expected shape \(m \+ 1, 6\), got \(4, 5\)", EXAMPLE[:, :5])
    raises(InputError, r"expected shape \(m \+ 1, 6\), got \(6,\)", EXAMPLE[0])
    raises(InputError, r"expected shape \(m \+ 1, 6\), got \(1, 4, 6\)", EXAMPLE[None])
    raises(InputError, r"at least 2 via-points, got 1", EXAMPLE[:1])
    raises(InputError, r"at least 2 via-points, got 0", np.zeros((0, 6)))


def test_via_points_outside_the_joint_limits() -> None:
    msg = raises(PlanningError, r"via-point 2: joint 2 at -241\.000 deg", with_value(2, 1, np.radians(-241.0)))
    assert "[-240.0, 60.0] deg" in msg
    msg = raises(PlanningError, r"via-point 3: joint 5 at 116\.000 deg", with_value(3, 4, np.radians(116.0)))
    assert "[-115.0, 115.0] deg" in msg
    # against overridden position limits
    narrow = np.tile(np.radians([-100.0, 100.0]), (6, 1))
    raises(PlanningError, r"via-point 1: joint 1 at 150\.000 deg .*\[-100\.0, 100\.0\] deg", limits={"position": narrow})


def test_bad_limits() -> None:
    for key, j, v in (("velocity", 3, 0.0), ("acceleration", 5, -1.0), ("jerk", 2, np.nan), ("velocity", 6, np.inf)):
        a = np.ones(6)
        a[j - 1] = v
        raises(InputError, rf"limits\['{key}'\]: joint {j} must be finite and > 0, got {v}", limits={key: a})
    raises(InputError, r"limits\['position'\]: joint 1 needs finite min < max, got \[1\.0, 0\.0\]",
           limits={"position": np.tile([1.0, 0.0], (6, 1))})
    raises(InputError, r"limits\['position'\]: expected shape \(6, 2\), got \(2,\)", limits={"position": [1.0, 2.0]})
    raises(InputError, r"limits\['jerk'\]: expected shape \(6,\), got \(5,\)", limits={"jerk": np.ones(5)})
    raises(InputError, r"limits: unknown key 'speed'; known keys: velocity, acceleration, jerk, position",
           limits={"speed": np.ones(6)})


def test_bad_settings() -> None:
    for v in (0.0, -3.0, np.nan, np.inf):
        raises(InputError, rf"current_limit must be finite and > 0 A \(or None\), got {v}", current_limit=v)
    raises(InputError, r"solver must be one of 'sqp', 'slsqp', 'trust-constr', got 'ipopt'", solver="ipopt")
    raises(InputError, r"current_mode must be one of 'exact', 'candidates', 'dense', got 'max'", current_mode="max")
    raises(InputError, r"method must be one of 'knots', 'paper', got 'rich'", method="rich")
    raises(InputError, r"kT: expected a number, got the string '10'", kT="10")
    raises(InputError, r"abs_torque: expected True or False, got str 'no'", abs_torque="no")
    raises(InputError, r"knots must be >= 1", knots=0)
    raises(InputError, r"kT must be finite and >= 0, got -1\.0", kT=-1.0)
    raises(InputError, r"kJ must be finite and >= 0, got nan", kJ=np.nan)
    raises(InputError, r"kT and kJ cannot both be 0", kT=0.0, kJ=0.0)
    raises(InputError, r"h0: expected 5 finite positive interval lengths", h0=[1.0, 2.0])
    raises(InputError, r"h0: expected 5 finite positive interval lengths", h0=[1.0, 1.0, -1.0, 1.0, 1.0])
    # a limit no timing can meet: holding a via-point against gravity already draws more
    raises(PlanningError, r"holding via-point \d at rest already needs \d+\.\d\d A > 5 A", current_limit=5.0)


def test_dense_samples_below_two_is_an_input_error() -> None:
    raises(InputError, r"dense_samples must be an integer in 2..1000 samples per interval, got 1",
           current_mode="dense", dense_samples=1)


def test_non_numeric_via_points_are_an_input_error() -> None:
    raises(InputError, r"via_points", [["a"] * 6, ["b"] * 6])  # type: ignore[arg-type]



"""Time-jerk optimal trajectories through joint via-points (the paper's section III, and beyond).

:func:`plan` minimises ``J = kT * N * T + kJ * sum_j integral(jerk_j^2) dt`` over rest-to-rest C2
cubic splines through the via-points, under velocity, acceleration, jerk, position and total
motor-current limits. The default class inserts free knots (times and positions) between the
via-points, which lets the spline approach a bang-bang jerk profile; ``method="paper"`` is the
paper's class (one cubic per gap plus two virtual knots, the variables are the interval lengths).

The default ``solver="sqp"`` runs the whole plan in Rust in one native call
(``cubearm::planner::plan``: the paper class from a uniformly slow feasible start, then the
refinement with inserted knots from its solution, then the dense check of every limit at 1 kHz).
``solver="slsqp"`` and ``"trust-constr"`` solve the same problems with SciPy, for comparison.

Every returned trajectory passes a dense check of every limit; only where it would not, the whole
trajectory is slowed down uniformly as a last resort, and the factor is recorded in
``Trajectory.stats["repair_scale"]``. A limit that cannot be met raises :class:`PlanningError`.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import NonlinearConstraint, minimize
from threadpoolctl import ThreadpoolController

from . import _bounds, _native
from .errors import InputError, PlanningError
from .limits import LIMIT_KEYS, Limits
from .robot import Robot
from .trajectory import CHECK_TOL, Trajectory

Array = NDArray[np.float64]

H_MIN, H_MAX = 0.001, 20.0  # s, the paper's bounds on every interval


def _via(robot: Robot, via_points: ArrayLike) -> Array:
    try:
        v = np.asarray(via_points, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(f"via_points: expected an (m + 1, {robot.dof}) array of numbers (rad), got {type(via_points).__name__} ({e})") from None
    if v.ndim != 2 or v.shape[1] != robot.dof:
        raise InputError(f"via_points: expected shape (m + 1, {robot.dof}), got {v.shape}")
    if v.shape[0] < 2:
        raise InputError(f"via_points: a trajectory needs at least 2 via-points, got {v.shape[0]}")
    bad = np.argwhere(~np.isfinite(v))
    if len(bad):
        i, j = bad[0]
        raise InputError(f"via_points[{i}, {j}] must be finite, got {v[i, j]}")
    return v


def _initial_h(via: Array, lim: Limits) -> Array:
    """Per segment, the time the slowest joint needs for a rest-to-rest cubic-like move (peak
    velocity 1.5 d/T, acceleration 6 d/T^2, jerk 32 d/T^3, with 50% margin); the first and last
    segments are split in two around their virtual knot."""
    d = np.abs(np.diff(via, axis=0))
    seg = np.max(np.maximum.reduce([1.5 * d / lim.velocity, np.sqrt(6 * d / lim.acceleration),
                                    np.cbrt(32 * d / lim.jerk)]), axis=1)
    seg = np.clip(1.5 * seg, 0.05, 3 * H_MAX / 4)
    if len(seg) == 1:
        return np.full(3, seg[0] / 3)
    return np.concatenate([[seg[0] / 2, seg[0] / 2], seg[1:-1], [seg[-1] / 2, seg[-1] / 2]])


def _balanced(objective: Callable[[Array], float], h: Array, kT: float) -> Array:
    """``h`` scaled uniformly by the c that minimises the objective along c h: the time term
    kT N sum(c h) grows as c and the integrated squared jerk as c^-5 (jerk ~ c^-3, squared,
    over a time ~ c), so c = (5 J_jerk / J_time)^(1/6). A start that balances the two terms as
    the optimum does saves SLSQP a few iterations (measured 5-10%, more on short sets)."""
    f = float(objective(h))
    time_part = kT * 6 * float(h.sum())
    jerk_part = f - time_part
    if time_part <= 0 or jerk_part <= 0:
        return h
    return np.clip(h * (5 * jerk_part / time_part) ** (1 / 6), H_MIN, H_MAX)


class _Cached:
    """Evaluates the native problem once per h; SciPy asks for f, grad, g, jac separately."""

    def __init__(self, problem: Any, scale: float, lo: Array | None = None, hi: Array | None = None) -> None:
        self.p, self.scale, self.evals = problem, scale, 0
        self.key: bytes | None = None
        self.value: tuple[float, Array, Array, Array] | None = None
        self.lo = H_MIN if lo is None else lo
        self.hi = H_MAX if hi is None else hi

    def __call__(self, h: Array) -> tuple[float, Array, Array, Array]:
        h = np.asarray(h, dtype=np.float64)
        key = h.tobytes()  # before clipping: SciPy asks 3-4 times per point, clip only once
        if key != self.key:
            self.key, self.value = key, self.p.evaluate(np.clip(h, self.lo, self.hi).tolist())
            self.evals += 1
        assert self.value is not None
        return self.value

    def f(self, h: Array) -> float:
        return self(h)[0] / self.scale

    def grad(self, h: Array) -> Array:
        return np.asarray(self(h)[1]) / self.scale

    def g(self, h: Array) -> Array:
        return np.asarray(self(h)[2])

    def jac(self, h: Array) -> Array:
        return np.asarray(self(h)[3])


_BLAS: ThreadpoolController | None = None


def _solve(c: _Cached, h0: Array, solver: str, max_iter: int, lo: Array, hi: Array) -> tuple[Array, int, str, bool]:
    # The QP subproblems are at most a few hundred rows by m + 2 columns: BLAS threads only add
    # synchronisation (measured 10-100x slower with OpenBLAS's default threads on 2 loaded cores).
    # The controller is found once: looking the libraries up costs about 2 ms a call.
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    with _BLAS.limit(limits=1, user_api="blas"):
        return _solve_threads(c, h0, solver, max_iter, lo, hi)


def _solve_threads(c: _Cached, h0: Array, solver: str, max_iter: int, lo: Array, hi: Array) -> tuple[Array, int, str, bool]:
    bounds = list(zip(lo.tolist(), hi.tolist()))
    if solver == "slsqp":
        r = minimize(c.f, h0, jac=c.grad, method="SLSQP", bounds=bounds,
                     constraints=[{"type": "ineq", "fun": c.g, "jac": c.jac}],
                     options={"maxiter": max_iter, "ftol": 1e-12})
        return np.asarray(r.x), int(r.nit), str(r.message), bool(r.success)
    if solver == "trust-constr":
        from scipy.optimize import Bounds

        r = minimize(c.f, h0, jac=c.grad, method="trust-constr", bounds=Bounds(lo, hi),
                     constraints=[NonlinearConstraint(c.g, 0.0, np.inf, jac=c.jac)],
                     options={"maxiter": max_iter * 20, "gtol": 1e-10, "xtol": 1e-12})
        ok = bool(r.success) or (r.constr_violation < 1e-9 and r.status in (1, 2))
        return np.asarray(r.x), int(r.nit), str(r.message), ok
    raise InputError(f"solver must be 'slsqp' or 'trust-constr', got {solver!r}")


METHODS = ("knots", "paper")
SOLVERS = ("sqp", "slsqp", "trust-constr")
CURRENT_MODES = ("exact", "candidates", "dense")
#: Default samples per interval of the dense mode and per window of the exact mode.
DEFAULT_SAMPLES = {"dense": 32, "exact": 4, "candidates": 4}
#: The paper's total current limit, A (30 A supply less its 5 A model error): plan()'s default
#: on an arm with a motor model.
DEFAULT_CURRENT_LIMIT = 25.0


class _ArmDefault:
    """plan()'s default ``current_limit``: 25 A on an arm with a motor model, else none."""

    def __repr__(self) -> str:
        return "ARM_DEFAULT"


#: plan()'s default ``current_limit``: :data:`DEFAULT_CURRENT_LIMIT` when
#: ``robot.has_motor_model``, else no current constraint (an imported URDF arm has no motor).
ARM_DEFAULT: Any = _ArmDefault()

#: Inserted knots per segment of ``method="knots"`` (how 3 was chosen: notes in the README).
DEFAULT_KNOTS = 3


def plan(
    robot: Robot,
    via_points: ArrayLike,
    *,
    kT: float = 10.0,
    kJ: float = 1.0,
    current_limit: float | None = ARM_DEFAULT,
    limits: Mapping[str, ArrayLike] | None = None,
    solver: str = "sqp",
    method: str = "knots",
    knots: int = DEFAULT_KNOTS,
    current_mode: str = "exact",
    dense_samples: int | None = None,
    abs_torque: bool = True,
    h0: ArrayLike | None = None,
    max_iter: int = 300,
) -> Trajectory:
    """Plans the time-jerk optimal trajectory through joint via-points.

    Args:
        robot: the arm (limits, motor model and dynamics come from it).
        via_points: (m + 1, dof) joint positions, rad, m >= 1; the trajectory starts and ends at
            rest and passes exactly through each.
        kT, kJ: weights of the total time (s) and of the integrated squared jerk (``kJ=0``:
            minimum time).
        current_limit: limit of the predicted total current, A (default: 25 A on an arm with a
            motor model, none on an arm without one, e.g. imported from a URDF; an explicit
            limit on such an arm is a ModelError) (the paper: 25 A = 30 A supply
            less the 5 A model error it observed); ``None`` turns the current constraint off.
        limits: overrides of the robot file's limits, SI: ``velocity``, ``acceleration``,
            ``jerk`` (dof,), ``position`` (dof, 2).
        solver: ``"sqp"`` (default: the whole plan in Rust, one native call), or SciPy's
            ``"slsqp"`` / ``"trust-constr"`` on the same problems (for comparison).
        method: ``"knots"`` (default: ``knots`` free knots inserted between every two
            via-points, solved from the paper class's solution) or ``"paper"`` (the paper's
            class: one cubic per via-point gap plus two virtual knots).
        knots: inserted knots per segment for ``method="knots"`` (>= 1).
        current_mode: ``"exact"`` (default: the maximum of the current over 3 windows of
            every interval, refined), ``"candidates"`` (the paper's t*_i) or ``"dense"`` (the
            maximum over ``dense_samples`` points per interval).
        dense_samples: samples per interval (dense) or per window (exact); default 32 / 4.
        abs_torque: torque term ``KM |tau|`` (default: the supply cannot take current back) or
            the paper's literal signed ``KM tau``.
        h0: initial interval lengths of the paper stage (m + 2,), s; default: a uniformly slow
            timing that meets every limit.
        max_iter: iteration limit of each solver stage.

    Returns:
        The :class:`Trajectory`, which passes :meth:`Trajectory.check` at 1 kHz.

    Raises:
        InputError: malformed arguments. PlanningError: a limit that cannot be met (naming the
            limit, joint and via-points), or a solver that did not converge.
    """
    t_start = time.perf_counter()
    via = _via(robot, via_points)
    lim = Limits.from_robot(robot, limits)
    kT = _bounds.number(kT, "kT")
    kJ = _bounds.number(kJ, "kJ")
    for name, v in (("kT", kT), ("kJ", kJ)):
        if not (np.isfinite(v) and v >= 0):
            raise InputError(f"{name} must be finite and >= 0, got {v}")
    if kT == 0 and kJ == 0:
        raise InputError("kT and kJ cannot both be 0")
    for name, value, allowed in (("solver", solver, SOLVERS), ("method", method, METHODS),
                                 ("current_mode", current_mode, CURRENT_MODES)):
        if not isinstance(value, str) or value not in allowed:
            raise InputError(f"{name} must be one of {', '.join(repr(a) for a in allowed)}, got {value!r}")
    if not isinstance(abs_torque, (bool, np.bool_)):
        raise InputError(f"abs_torque: expected True or False, got {type(abs_torque).__name__} {abs_torque!r}")
    knots = _bounds.integer(knots, "knots")
    if knots < 1:
        raise InputError(f"knots must be >= 1 (inserted knots per segment), got {knots}")
    max_iter = _bounds.MAX_ITER.check(max_iter, "max_iter")
    samples = DEFAULT_SAMPLES[current_mode] if dense_samples is None else dense_samples
    samples = _bounds.DENSE_SAMPLES.check(samples, "dense_samples")
    if current_mode == "exact" and samples < 3:
        raise InputError(f"dense_samples must be >= 3 samples per window in the exact current mode, got {samples}")
    if current_limit is ARM_DEFAULT:
        current_limit = DEFAULT_CURRENT_LIMIT if robot.has_motor_model else None
    if current_limit is not None:
        current_limit = _bounds.number(current_limit, "current_limit", "A")
        if not (np.isfinite(current_limit) and current_limit > 0):
            raise InputError(f"current_limit must be finite and > 0 A (or None), got {current_limit}")
    for k, q in enumerate(via):
        for j in range(robot.dof):
            lo, hi = lim.position[j]
            if not lo <= q[j] <= hi:
                raise PlanningError(
                    f"via-point {k}: joint {j + 1} at {np.degrees(q[j]):.3f} deg is outside its position "
                    f"limits [{np.degrees(lo):.1f}, {np.degrees(hi):.1f}] deg")
    h_start = None
    if h0 is not None:
        h_start = np.asarray(h0, dtype=np.float64)
        if h_start.shape != (len(via) + 1,) or not np.all(np.isfinite(h_start)) or np.any(h_start <= 0):
            raise InputError(f"h0: expected {len(via) + 1} finite positive interval lengths, got {h_start.tolist()}")
    settings: dict[str, Any] = dict(kT=float(kT), kJ=float(kJ), abs_torque=bool(abs_torque))
    extra = {"solver": solver, "method": method, "current_mode": current_mode,
             **({"knots": int(knots)} if method == "knots" else {})}
    if solver == "sqp":
        native, objective, stats = _native.plan(
            robot._r, np.ascontiguousarray(via), lim.native(), current_limit, float(kT), float(kJ),
            method, int(knots), current_mode, int(samples), bool(abs_torque),
            None if h_start is None else h_start.tolist(), int(max_iter), 1000.0)
        traj = Trajectory.from_native(native, robot, limits=lim, current_limit=current_limit,
                                      objective=float(objective), settings=extra, **settings)
        stats.update(solver="sqp", method=method, current_mode=current_mode,
                     wall_time_s=time.perf_counter() - t_start,
                     t_star=traj.t_star.tolist() if traj.is_paper_class and current_limit is not None else [])
        traj.stats = stats
        return traj
    return _plan_scipy(robot, via, lim, current_limit, settings, extra, solver, method, knots,
                       current_mode, int(samples), h_start, max_iter, t_start)


def _plan_scipy(robot: Robot, via: Array, lim: Limits, current_limit: float | None,
                settings: dict[str, Any], extra: dict[str, Any], solver: str, method: str, knots: int, current_mode: str,
                samples: int, h_start: Array | None, max_iter: int, t_start: float) -> Trajectory:
    """The same two stages as the Rust planner with SciPy's solvers: the paper class, then
    (method="knots") the refinement from its solution; the dense check and repair in Python."""
    kT, kJ, abs_torque = settings["kT"], settings["kJ"], settings["abs_torque"]
    if current_limit is not None:
        # at rest (any h long enough) the current is Igap + KM |G(q)| / gear: no timing helps
        g = robot.gravity(via)
        hold = robot.actuator("igap").sum() + (robot.actuator("km") * np.abs(g) / robot.actuator("gear_ratio")).sum(axis=1)
        k = int(np.argmax(hold))
        if hold[k] > current_limit:
            raise PlanningError(
                f"current limit: holding via-point {k} at rest already needs {hold[k]:.2f} A "
                f"> {current_limit:g} A; no timing can meet the limit")

    def setup(inserted: list[int] | None = None) -> Any:
        return _native.PlanProblem(robot._r, np.ascontiguousarray(via), lim.native(), current_limit,
                                   kT, kJ, current_mode, samples, abs_torque, inserted)

    problem = setup()
    nh = problem.n_vars
    if h_start is None:
        h = _balanced(lambda x: problem.evaluate(x.tolist())[0], _initial_h(via, lim), kT)
    else:
        h = h_start
    h = np.clip(h, H_MIN, H_MAX)
    lo, hi = np.full(nh, H_MIN), np.full(nh, H_MAX)

    def attempt(p: Any, start: Array, lo: Array, hi: Array) -> tuple[_Cached, Array, int, str, bool, Array]:
        cache = _Cached(p, max(abs(p.evaluate(start.tolist())[0]), 1e-9), lo, hi)
        x, nit, message, ok = _solve(cache, start, solver, max_iter, lo, hi)
        x = np.clip(x, lo, hi)
        return cache, x, nit, message, ok, cache.g(x)

    t_solve = time.perf_counter()
    cache, x, nit, message, ok, g = attempt(problem, h, lo, hi)
    iterations = nit
    worst = int(np.argmin(g))
    if not ok or g[worst] < -1e-6:
        problem.evaluate(x.tolist())
        what = problem.row_name(worst)
        raise PlanningError(
            f"no feasible trajectory found ({solver}: {message}); most violated: {what} "
            f"(by {-g[worst] * 100:.3g}% of the limit)" if g[worst] < -1e-6 else
            f"the solver did not converge ({solver}: {message}) after {nit} iterations")
    objective = float(cache(x)[0])
    inserted, free = None, None
    if method == "knots":
        paper = _native.Spline(np.ascontiguousarray(via), x.tolist())
        ins, x0_list = _native.spline_refine(paper, knots)
        rich = setup(ins)
        nv, ni = rich.n_vars, rich.n_intervals
        rlo, rhi = np.full(nv, H_MIN), np.full(nv, H_MAX)
        nf = (nv - ni) // robot.dof
        for j in range(robot.dof):
            rlo[ni + j * nf:ni + (j + 1) * nf] = lim.position[j, 0]
            rhi[ni + j * nf:ni + (j + 1) * nf] = lim.position[j, 1]
        x0 = np.asarray(x0_list, dtype=np.float64)
        c2, x2, nit2, message2, ok2, g2 = attempt(rich, x0, rlo, rhi)
        iterations += nit2
        f2 = float(c2(x2)[0])
        if g2.min() >= -1e-6 and f2 <= objective:
            x, objective, inserted, free = x2[:ni], f2, ins, x2[ni:]
            nit, message = nit + nit2, message2
    if inserted is None:
        native = _native.Trajectory.paper(np.ascontiguousarray(via), x.tolist())
    else:
        spline = _native.Spline(np.ascontiguousarray(via), x.tolist(), inserted, np.asarray(free).tolist())
        native = _native.Trajectory.from_spline(spline)
    traj = Trajectory.from_native(native, robot, limits=lim, current_limit=current_limit,
                                  objective=objective, settings=extra, **settings)
    t_solve = time.perf_counter() - t_solve
    t_check = time.perf_counter()
    scale = _repair(traj)
    t_check = time.perf_counter() - t_check
    if scale != 1.0:
        traj = traj.scaled(scale)
        traj.objective = float(kT * robot.dof * traj.duration + kJ * traj.integrated_squared_jerk().sum())
    traj.stats = {
        "solver": solver, "method": method, "iterations": iterations, "evaluations": cache.evals,
        "message": message, "wall_time_s": time.perf_counter() - t_start, "solve_time_s": t_solve,
        "check_time_s": t_check, "repair_scale": scale, "objective_before_repair": objective,
        "current_mode": current_mode,
        "t_star": [t for t, _, _ in problem.t_star()] if current_limit and inserted is None else [],
    }
    return traj


def _ratios(traj: Trajectory) -> tuple[float, float, float, float, float]:
    c = traj.check(1000.0)
    return (max(c["velocity"]), max(c["acceleration"]), max(c["jerk"]), max(c["position"]), float(c["current"]))


def _current_after_slowdown(traj: Trajectory, c_min: float, limit: float) -> "Callable[[float], float]":
    """The largest current (A) of ``traj`` slowed down by any factor c >= c_min (>= 1), from one
    sampling at 1 kHz: with qd -> v/c and qdd -> a/c^2, tau(c) = D/c^2 + Fv v/c + Fc sign(v) + G,
    where D = M(q) a + C(q, v) v (no gravity, no friction) and G the gravity torques.

    Only samples that can exceed ``limit`` for some c >= c_min are kept (with u = 1/c <= 1/c_min,
    |D u^2 + Fv v u + Fc + G| <= |D| u^2 + |Fv v| u + |Fc + G|), so whether the returned
    maximum exceeds ``limit`` is decided exactly as over all samples, at a fraction of the cost."""
    r = traj.robot
    u = np.linspace(0.0, traj.duration, max(int(traj.duration * 1000.0) + 1, 2))
    q, v, a, _ = traj.sample(u)
    g = r.gravity(q)
    fr = [j["friction"] for j in r.to_dict()["joints"]]
    fv = np.array([f["viscous"] for f in fr]) * v
    fc = np.array([f["coulomb"] for f in fr]) * np.sign(v)
    d = r.rnea(q, v, a) - g - fv - fc
    gear = r.actuator("gear_ratio")
    kb, km, igap = r.actuator("kb") * gear, r.actuator("km") / gear, r.actuator("igap").sum()
    hold = fc + g  # the torque that does not change with c
    s = 1.0 / c_min
    bound = igap + (kb * np.abs(v)).sum(axis=1) * s + (km * (np.abs(d) * s * s + np.abs(fv) * s + np.abs(hold))).sum(axis=1)
    keep = bound > limit
    keep[int(np.argmax(bound))] = True
    kv = (kb * np.abs(v[keep])).sum(axis=1)
    d, fv, hold = d[keep], fv[keep], hold[keep]

    def worst(c: float) -> float:
        tau = d / c**2 + fv / c + hold
        torque = np.abs(tau) if traj.abs_torque else tau
        return float(np.max(igap + kv / c + (km * torque).sum(axis=1)))

    return worst


def _repair(traj: Trajectory) -> float:
    """Uniform slow-down factor (>= 1) after which the dense check passes; raises when the
    position limits are broken (a uniform slow-down does not change the path)."""
    v, a, j, p, i = _ratios(traj)
    if p > 1 + CHECK_TOL:
        raise PlanningError(f"the trajectory leaves a position limit between via-points (ratio {p:.6f})")
    if max(v, a, j, i) <= 1 + CHECK_TOL:
        return 1.0
    # velocity scales as 1/c, acceleration as 1/c^2, jerk as 1/c^3
    scale = max(1.0, v, np.sqrt(a), np.cbrt(j))
    if traj.current_limit is not None and i > 1 + CHECK_TOL:
        limit = traj.current_limit
        worst = _current_after_slowdown(traj, scale, limit)
        hi = scale
        while worst(hi) > limit:
            hi *= 1.25
            if hi > H_MAX / max(float(np.min(traj.h)), 1e-9) and hi > 64:
                raise PlanningError("the trajectory cannot be slowed down enough to meet the current limit")
        lo = scale
        if worst(lo) <= limit:
            hi = lo
        while hi / lo - 1.0 > 1e-7:
            mid = np.sqrt(lo * hi)
            lo, hi = (lo, mid) if worst(mid) <= limit else (mid, hi)
        scale = hi
    # confirm on the slowed trajectory's own 1 kHz samples; nudge for sampling differences
    for _ in range(20):
        if max(_ratios(traj.scaled(scale))) <= 1 + CHECK_TOL:
            return float(scale)
        scale *= 1.0 + 1e-5
    raise PlanningError("the trajectory cannot be slowed down enough to meet the limits")


__all__ = ["plan", "Trajectory", "Limits", "LIMIT_KEYS", "H_MIN", "H_MAX", "CHECK_TOL"]

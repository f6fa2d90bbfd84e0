"""The planner's peers, as test oracles and bench columns: plain functions returning numbers.

* :func:`direct_transcription` -- the best jerk-limited trajectory through the via-points that a
  direct-transcription solve finds (CasADi + IPOPT): piecewise-constant jerk, ``pieces`` equal
  pieces per segment, free segment durations, exact through every via-point, at rest at both
  ends, free at the interior via-points. Minimum time, or ``kT * J * T + kJ * sum int jerk^2``.
* :func:`ruckig_rest_to_rest` -- Ruckig's time-optimal trajectory per segment, stopping at every
  via-point (all joints synchronised).
* :func:`toppra_spline` -- TOPP-RA along the cubic spline through the via-points, velocity and
  acceleration limits only (it ignores jerk: :attr:`ToppraResult.jerk_ratio`).
* :func:`check_pwcj` -- an independent 1 kHz check of a piecewise-constant-jerk trajectory.

Limits are any object with ``velocity``, ``acceleration``, ``jerk`` ((J,) rad/s, rad/s^2,
rad/s^3) and ``position`` ((J, 2) rad, min and max), e.g. ``cubearm.plan.Limits``. SI units.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import ruckig
import toppra
import toppra.algorithm
import toppra.constraint
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

Array = NDArray[np.float64]

#: The DT's time-optimal starts: Ruckig's rest-to-rest segment durations times these factors
#: (passing a via-point moving is faster than stopping there, so the optimum is usually shorter).
START_SCALES = (1.0, 0.8, 0.65)


def _lim(limits: Any, dof: int) -> tuple[Array, Array, Array, Array]:
    v, a, j = (np.asarray(getattr(limits, k), dtype=np.float64).reshape(-1) for k in ("velocity", "acceleration", "jerk"))
    p = np.asarray(limits.position, dtype=np.float64).reshape(-1, 2)
    for name, x in (("velocity", v), ("acceleration", a), ("jerk", j), ("position", p)):
        if len(x) != dof:
            raise ValueError(f"limits.{name}: expected {dof} joints, got {len(x)}")
    return v, a, j, p


def _via(via_points: Any) -> Array:
    via = np.asarray(via_points, dtype=np.float64)
    if via.ndim != 2 or len(via) < 2:
        raise ValueError(f"via_points: expected shape (m + 1, J) with m >= 1, got {via.shape}")
    return via


# -- Ruckig rest-to-rest -----------------------------------------------------------------------------

@dataclass
class RuckigResult:
    """Ruckig, one rest-to-rest call per segment.

    Attributes: duration (s); segment_durations (m,) s; compute_time_s (all calls);
    squared_jerk (J,) integral of jerk^2 per joint, rad^2/s^5 (exact, from the profiles);
    trajectories: the ``ruckig.Trajectory`` of every segment.
    """

    duration: float
    segment_durations: Array
    compute_time_s: float
    squared_jerk: Array
    trajectories: list[Any]


def ruckig_segment(q0: Array, q1: Array, limits: Any, v0: Array | None = None, a0: Array | None = None,
                   v1: Array | None = None, a1: Array | None = None) -> Any:
    """Ruckig's time-optimal, time-synchronised trajectory from state (q0, v0, a0) to (q1, v1, a1)
    (zeros where None). Returns the ``ruckig.Trajectory``; raises RuntimeError if Ruckig fails."""
    dof = len(q0)
    vl, al, jl, _ = _lim(limits, dof)
    z = np.zeros(dof)
    inp = ruckig.InputParameter(dof)
    inp.current_position, inp.target_position = list(q0), list(q1)
    inp.current_velocity = list(z if v0 is None else v0)
    inp.current_acceleration = list(z if a0 is None else a0)
    inp.target_velocity = list(z if v1 is None else v1)
    inp.target_acceleration = list(z if a1 is None else a1)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(vl), list(al), list(jl)
    traj = ruckig.Trajectory(dof)
    res = ruckig.Ruckig(dof).calculate(inp, traj)
    if res != ruckig.Result.Working:
        raise RuntimeError(f"ruckig: {res} from {list(q0)} to {list(q1)}")
    return traj


def _ruckig_squared_jerk(traj: Any) -> Array:
    out = np.zeros(traj.degrees_of_freedom)
    for sec in traj.profiles:
        for k, p in enumerate(sec):
            out[k] += sum(j * j * t for j, t in zip(p.j, p.t))
    return out


def ruckig_rest_to_rest(via_points: Any, limits: Any) -> RuckigResult:
    """Ruckig's time-optimal rest-to-rest trajectory through each segment, stopping at every
    via-point (rad). The ``compute_time_s`` is Ruckig's calls alone."""
    via = _via(via_points)
    trajs = []
    t0 = time.perf_counter()
    for k in range(len(via) - 1):
        trajs.append(ruckig_segment(via[k], via[k + 1], limits))
    dt = time.perf_counter() - t0
    durs = np.array([t.duration for t in trajs])
    sj = np.sum([_ruckig_squared_jerk(t) for t in trajs], axis=0)
    return RuckigResult(float(durs.sum()), durs, dt, sj, trajs)


def _ruckig_states(traj: Any, times: Array) -> tuple[Array, Array, Array]:
    ps, vs, as_ = zip(*(traj.at_time(float(t)) for t in times))
    return np.array(ps), np.array(vs), np.array(as_)


# -- TOPP-RA along a spline --------------------------------------------------------------------------

@dataclass
class ToppraResult:
    """TOPP-RA along the cubic spline through the via-points, v and a limits only.

    Attributes: duration (s); compute_time_s (path, constraints, solve and parametrisation);
    jerk_ratio: max over joints and the 1 kHz samples of |jerk| / jerk limit, the jerk by finite
    differences of the acceleration (TOPP-RA's acceleration jumps, so this grows with the rate);
    velocity_ratio, acceleration_ratio: the same for v and a (about 1: TOPP-RA meets them);
    trajectory: toppra's ``SplineInterpolator`` result (``traj(t, order)``).
    """

    duration: float
    compute_time_s: float
    jerk_ratio: float
    velocity_ratio: float
    acceleration_ratio: float
    trajectory: Any


def spline_path(via_points: Any) -> CubicSpline:
    """The geometric path: a C2 cubic spline through the via-points on the chord-length
    parameter s in [0, 1], zero path derivative at both ends (clamped: the path starts and ends
    at rest in every parametrisation)."""
    via = _via(via_points)
    d = np.linalg.norm(np.diff(via, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(np.maximum(d, 1e-9))])
    return CubicSpline(s / s[-1], via, bc_type="clamped")


def toppra_spline(via_points: Any, limits: Any, grid_points: int = 100, rate_hz: float = 1000.0) -> ToppraResult:
    """TOPP-RA (time-optimal path parametrisation by reachability analysis) along
    :func:`spline_path`, velocity and acceleration limits only, at rest at both ends.
    ``grid_points``: TOPP-RA's minimum number of grid points (its default, 100; the duration is
    about 2 % long there on a short straight move, 0.2 % at 1000); ``rate_hz``: sampling of the
    ratios."""
    via = _via(via_points)
    vl, al, jl, _ = _lim(limits, via.shape[1])
    t0 = time.perf_counter()
    sp = spline_path(via)
    path = toppra.SplineInterpolator(sp.x, via, bc_type="clamped")
    cons = [toppra.constraint.JointVelocityConstraint(np.stack([-vl, vl], axis=1)),
            toppra.constraint.JointAccelerationConstraint(np.stack([-al, al], axis=1))]
    inst = toppra.algorithm.TOPPRA(cons, path, parametrizer="ParametrizeConstAccel", gridpt_min_nb_points=grid_points)
    traj = inst.compute_trajectory(0.0, 0.0)
    dt = time.perf_counter() - t0
    if traj is None:
        raise RuntimeError("toppra: no parametrisation found")
    T = float(traj.duration)
    t = np.append(np.arange(0.0, T, 1.0 / rate_hz), T)
    v, a = traj(t, 1), traj(t, 2)
    jerk = np.diff(a, axis=0) / np.diff(t)[:, None]
    return ToppraResult(T, dt, float(np.max(np.abs(jerk) / jl)), float(np.max(np.abs(v) / vl)),
                        float(np.max(np.abs(a) / al)), traj)


# -- piecewise-constant jerk: sampling and the independent check --------------------------------------

@dataclass
class PwcjTrajectory:
    """A piecewise-constant-jerk trajectory from rest at ``p0``: piece durations ``dt`` (M,) s,
    jerk ``jerk`` (M, J) rad/s^3; knot states by exact integration from the start."""

    p0: Array
    dt: Array
    jerk: Array

    def knots(self) -> tuple[Array, Array, Array, Array]:
        """Knot times (M + 1,) and positions, velocities, accelerations (M + 1, J) at them."""
        M, J = self.jerk.shape
        t = np.concatenate([[0.0], np.cumsum(self.dt)])
        p, v, a = np.zeros((M + 1, J)), np.zeros((M + 1, J)), np.zeros((M + 1, J))
        p[0] = self.p0
        for i in range(M):
            h, u = self.dt[i], self.jerk[i]
            p[i + 1] = p[i] + h * (v[i] + h * (a[i] / 2 + h * u / 6))
            v[i + 1] = v[i] + h * (a[i] + h * u / 2)
            a[i + 1] = a[i] + h * u
        return t, p, v, a

    @property
    def duration(self) -> float:
        return float(self.dt.sum())

    def sample(self, times: Any) -> tuple[Array, Array, Array, Array]:
        """Position, velocity, acceleration, jerk at ``times`` (s), (k, J) each; the jerk of the
        piece that starts at or before the time."""
        tk, p, v, a = self.knots()
        ts = np.clip(np.asarray(times, dtype=np.float64), 0.0, tk[-1])
        i = np.clip(np.searchsorted(tk, ts, side="right") - 1, 0, len(self.dt) - 1)
        s = (ts - tk[i])[:, None]
        u = self.jerk[i]
        return (p[i] + s * (v[i] + s * (a[i] / 2 + s * u / 6)), v[i] + s * (a[i] + s * u / 2), a[i] + s * u, u)


def check_pwcj(traj: PwcjTrajectory, limits: Any, via_points: Any | None = None,
               via_times: Any | None = None, rate_hz: float = 1000.0) -> dict[str, float]:
    """The largest ratio to every limit over samples at ``rate_hz`` plus every knot (<= 1 meets
    it): ``velocity``, ``acceleration``, ``jerk`` (|x| / limit), ``position`` (distance from the
    range's centre over its half-width); with ``via_points`` and ``via_times`` also ``via_error``
    (rad, largest |q(t_k) - via_k|) and ``end_state`` (largest |v|, |a| at both ends, SI)."""
    J = traj.jerk.shape[1]
    vl, al, jl, pl = _lim(limits, J)
    T = traj.duration
    tk = traj.knots()[0]
    t = np.unique(np.concatenate([np.arange(0.0, T, 1.0 / rate_hz), tk]))
    p, v, a, _ = traj.sample(t)
    c, r = pl.mean(axis=1), (pl[:, 1] - pl[:, 0]) / 2
    out = {"velocity": float(np.max(np.abs(v) / vl)), "acceleration": float(np.max(np.abs(a) / al)),
           "jerk": float(np.max(np.abs(traj.jerk) / jl)), "position": float(np.max(np.abs(p - c) / r))}
    if via_points is not None and via_times is not None:
        q = traj.sample(np.asarray(via_times, dtype=np.float64))[0]
        out["via_error"] = float(np.max(np.abs(q - np.asarray(via_points))))
        e = traj.sample(np.array([0.0, T]))
        out["end_state"] = float(max(np.max(np.abs(e[1])), np.max(np.abs(e[2]))))
    return out


# -- the direct-transcription optimum ---------------------------------------------------------------

@dataclass
class DTResult:
    """The direct-transcription optimum.

    Attributes: duration (s); segment_durations (m,) s; via_times (m + 1,) s; objective
    (``sum T`` for minimum time, else ``kT * J * T + kJ * sum int jerk^2``); squared_jerk (J,)
    rad^2/s^5; trajectory (:class:`PwcjTrajectory`, re-integrated from the jerk); status
    (IPOPT's return status of the best start); success; starts: (scale, status, objective) of
    every start; solve_time_s (IPOPT, all starts); wall_time_s (with building the NLP and the
    Ruckig starts); pieces.
    """

    duration: float
    segment_durations: Array
    via_times: Array
    objective: float
    squared_jerk: Array
    trajectory: PwcjTrajectory
    status: str
    success: bool
    starts: list[tuple[float, str, float]]
    solve_time_s: float
    wall_time_s: float
    pieces: int


@functools.lru_cache(maxsize=16)
def _dt_nlp(m: int, J: int, N: int) -> tuple[Any, Any]:
    """The NLP for m segments, J joints, N pieces per segment, built once per shape (building
    the exact Hessian takes seconds; the via-points and the position limits enter as bounds,
    the other limits and the weights as parameters).

    Variables: per segment k its duration T_k; per piece the jerk u / jerk limit; per knot p,
    v / velocity limit, a / acceleration limit. Constant jerk is integrated exactly between
    knots. The velocity on a piece is quadratic and the position cubic, so each lies in the
    convex hull of its Bernstein control points: bounding those (v0 + a0 h / 2 for v; p0 + v0 h / 3
    and p0 + 2 v0 h / 3 + a0 h^2 / 6 for p) bounds the whole piece. The bound is conservative,
    exact where the extreme falls on a knot, otherwise off by at most |u| h^2 / 8 in velocity.
    Parameters: the J velocity, acceleration and jerk limits, then cT, cJ of the objective
    cT sum T + cJ sum_j int jerk_j^2. Returns the IPOPT solver and the function x -> int jerk^2
    per joint."""
    M = m * N
    T = ca.SX.sym("T", m)
    U = ca.SX.sym("U", J, M)
    P = ca.SX.sym("P", J, M + 1)
    V = ca.SX.sym("V", J, M + 1)
    A = ca.SX.sym("A", J, M + 1)
    par = ca.SX.sym("par", 3 * J + 2)
    vl, al, jl = (ca.repmat(par[k * J:(k + 1) * J], 1, M) for k in range(3))
    cT, cJ = par[3 * J], par[3 * J + 1]
    H = ca.repmat(ca.kron(T.T, ca.DM.ones(1, N)) / N, J, 1)  # (J, M) piece lengths
    p0, v0, a0, u = P[:, :-1], V[:, :-1] * vl, A[:, :-1] * al, U * jl
    g = ca.vertcat(
        ca.vec(P[:, 1:] - (p0 + H * (v0 + H * (a0 / 2 + H * u / 6)))),
        ca.vec(V[:, 1:] - (v0 + H * (a0 + H * u / 2)) / vl),
        ca.vec(A[:, 1:] - (a0 + H * u) / al),
        ca.vec((v0 + a0 * H / 2) / vl),
        ca.vec(p0 + v0 * H / 3),
        ca.vec(p0 + 2 * v0 * H / 3 + a0 * H * H / 6))
    x = ca.vertcat(T, ca.vec(U), ca.vec(P), ca.vec(V), ca.vec(A))
    sq = ca.sum2(H * u * u)  # (J, 1)
    f = cT * ca.sum1(T) + cJ * ca.sum1(sq)
    opts: dict[str, Any] = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-9,
            "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 3000, "ipopt.mu_strategy": "adaptive"}
    solver = ca.nlpsol("dt", "ipopt", {"x": x, "p": par, "f": f, "g": g}, opts)
    return solver, ca.Function("sq", [x, par], [sq])


def _col(X: Array) -> Array:
    return X.reshape(-1, order="F")  # ca.vec's order: column-major


class _DT:
    """One via set's bounds, parameters, starts and unpacking for :func:`_dt_nlp`."""

    def __init__(self, via: Array, limits: Any, pieces: int, cT: float, cJ: float, t_min: float, t_max: float) -> None:
        m, J, N = len(via) - 1, via.shape[1], pieces
        M = m * N
        self.via, self.limits, self.m, self.J, self.N, self.M = via, limits, m, J, N, M
        self.vl, self.al, self.jl, pl = _lim(limits, J)
        self.solver, self.sq = _dt_nlp(m, J, N)
        self.par = np.concatenate([self.vl, self.al, self.jl, [cT, cJ]])
        ne = 3 * J * M
        self.lbg = np.concatenate([np.zeros(ne), -np.ones(J * M), np.tile(pl[:, 0], 2 * M)])
        self.ubg = np.concatenate([np.zeros(ne), np.ones(J * M), np.tile(pl[:, 1], 2 * M)])
        lbP, ubP = np.tile(pl[:, :1], (1, M + 1)), np.tile(pl[:, 1:], (1, M + 1))
        for k in range(m + 1):  # knots at the via-points fixed
            lbP[:, k * N] = ubP[:, k * N] = via[k]
        lbV, ubV = -np.ones((J, M + 1)), np.ones((J, M + 1))
        lbV[:, [0, -1]] = ubV[:, [0, -1]] = 0.0  # at rest at both ends
        self.lbx = np.concatenate([np.full(m, t_min), -np.ones(J * M), _col(lbP), _col(lbV), _col(lbV)])
        self.ubx = np.concatenate([np.full(m, t_max), np.ones(J * M), _col(ubP), _col(ubV), _col(ubV)])

    def unpack(self, x: Array) -> tuple[Array, Array]:
        """Segment durations (m,) and jerk (M, J)."""
        m, J, M = self.m, self.J, self.M
        return x[:m], (x[m:m + J * M].reshape((J, M), order="F") * self.jl[:, None]).T

    def start(self, scale: float) -> Array:
        """Ruckig's rest-to-rest trajectory per segment, time-scaled by ``scale`` (states clipped
        to the limits) and sampled on the grid; the jerk from the acceleration differences."""
        N = self.N
        Ts: list[float] = []
        Ps: list[Array] = []
        Vs: list[Array] = []
        As: list[Array] = []
        for k in range(self.m):
            tr = ruckig_segment(self.via[k], self.via[k + 1], self.limits)
            p, v, a = _ruckig_states(tr, np.linspace(0.0, tr.duration, N + 1))
            n = N if k < self.m - 1 else N + 1
            Ts.append(scale * tr.duration)
            Ps.append(p[:n])
            Vs.append(v[:n] / scale)
            As.append(a[:n] / scale**2)
        P, V, A = (np.concatenate(x).T for x in (Ps, Vs, As))
        U = np.diff(A, axis=1) / np.repeat(np.array(Ts) / N, N)
        U, V, A = (np.clip(X / L[:, None], -1, 1) for X, L in ((U, self.jl), (V, self.vl), (A, self.al)))
        return np.concatenate([Ts, _col(U), _col(P), _col(V), _col(A)])

    def solve(self, x0: Array) -> tuple[Array, str, bool, float]:
        r = self.solver(x0=x0, p=self.par, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        st = self.solver.stats()
        return np.asarray(r["x"]).ravel(), str(st["return_status"]), bool(st["success"]), float(r["f"])


def direct_transcription(via_points: Any, limits: Any, pieces: int = 24, kT: float | None = None,
                         kJ: float = 0.0, start_scales: tuple[float, ...] = START_SCALES,
                         t_min: float = 1e-3, t_max: float = 100.0) -> DTResult:
    """The direct-transcription optimum through ``via_points`` ((m + 1, J) rad) under ``limits``.

    Arguments:
        pieces: equal pieces of constant jerk per segment (>= 1; the issue asks >= 24).
        kT, kJ: ``None`` (default) minimises the duration; a number minimises
            ``kT * J * T + kJ * sum_j int jerk_j^2 dt`` (cubearm's objective).
        start_scales: one IPOPT solve from Ruckig's rest-to-rest durations times each (for the
            weighted objective, times the uniform slow-down that balances it on Ruckig's
            trajectory, c = (5 kJ S / (kT J T))^(1/6), S its int jerk^2); the best solve that
            IPOPT calls a success is returned (else the best objective).
        t_min, t_max: bounds of each segment's duration, s.

    Returns:
        The :class:`DTResult`; its trajectory is the jerk integrated from the start, so every
        limit can be checked on it independently (:func:`check_pwcj`). Deterministic.
    """
    via = _via(via_points)
    if pieces < 1:
        raise ValueError(f"pieces: expected >= 1, got {pieces}")
    if not start_scales:
        raise ValueError("start_scales: expected at least one")
    w0 = time.perf_counter()
    J = via.shape[1]
    cT, cJ = (1.0, 0.0) if kT is None else (kT * J, kJ)
    prob = _DT(via, limits, pieces, cT, cJ, t_min, t_max)
    c = 1.0
    if kT is not None and kJ > 0:
        rr = ruckig_rest_to_rest(via, limits)
        c = (5 * kJ * rr.squared_jerk.sum() / (kT * J * rr.duration)) ** (1 / 6)
    best: tuple[Array, str, bool, float] | None = None
    starts, solve_time = [], 0.0
    for s in (c * x for x in start_scales):
        x0 = prob.start(s)
        t0 = time.perf_counter()
        x, status, ok, f = prob.solve(x0)
        solve_time += time.perf_counter() - t0
        starts.append((float(s), status, f))
        if best is None or (ok, -f) > (best[2], -best[3]):
            best = (x, status, ok, f)
    assert best is not None
    x, status, ok, f = best
    T, U = prob.unpack(x)
    traj = PwcjTrajectory(via[0].copy(), np.repeat(T / pieces, pieces), U)
    sq = np.asarray(prob.sq(x, prob.par)).ravel()
    return DTResult(float(T.sum()), T, np.concatenate([[0.0], np.cumsum(T)]), f, sq, traj, status, ok,
                    starts, solve_time, time.perf_counter() - w0, pieces)


# -- one bench row per via set ----------------------------------------------------------------------

def peer_row(via_points: Any, limits: Any, pieces: int = 24, weights: tuple[float, float] | None = (10.0, 1.0),
             start_scales: tuple[float, ...] = START_SCALES) -> dict[str, Any]:
    """Every peer on one via set (rad). Keys: ``ruckig_duration`` (s), ``ruckig_time_s``,
    ``ruckig_squared_jerk`` (sum over joints of int jerk^2, rad^2/s^5); ``toppra_duration``,
    ``toppra_time_s``, ``toppra_jerk_ratio``; ``dt_duration``, ``dt_time_s`` (wall: building,
    starts, IPOPT), ``dt_solve_time_s`` (IPOPT), ``dt_status``, ``dt_squared_jerk``; with
    ``weights`` = (kT, kJ) also the weighted DT optimum: ``dtw_objective``, ``dtw_duration``,
    ``dtw_time_s``, ``dtw_status``."""
    via = _via(via_points)
    rr = ruckig_rest_to_rest(via, limits)
    tp = toppra_spline(via, limits)
    dt = direct_transcription(via, limits, pieces=pieces, start_scales=start_scales)
    row: dict[str, Any] = {
        "via": len(via), "ruckig_duration": rr.duration, "ruckig_time_s": rr.compute_time_s,
        "ruckig_squared_jerk": float(rr.squared_jerk.sum()),
        "toppra_duration": tp.duration, "toppra_time_s": tp.compute_time_s, "toppra_jerk_ratio": tp.jerk_ratio,
        "dt_duration": dt.duration, "dt_time_s": dt.wall_time_s, "dt_solve_time_s": dt.solve_time_s,
        "dt_status": dt.status, "dt_squared_jerk": float(dt.squared_jerk.sum())}
    if weights is not None:
        w = direct_transcription(via, limits, pieces=pieces, kT=weights[0], kJ=weights[1], start_scales=start_scales)
        row.update(dtw_objective=w.objective, dtw_duration=w.duration, dtw_time_s=w.wall_time_s, dtw_status=w.status)
    return row

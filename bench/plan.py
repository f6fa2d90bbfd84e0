"""cubearm.plan timed against a plain NumPy/SciPy planner: ``python bench/plan.py``.

Not a test. For 6 joints x {3, 5, 8, 16, 32, 64} via-points (random feasible sets from a fixed
seed, every constraint on, current limit 25 A) it prints

  (a) cubearm.plan (SLSQP): median over repeats of the optimizer alone (``stats['solve_time_s']``)
      and of the whole call (wall time: set-up, solve, final 1 kHz dense check and repair),
      iterations (of every attempt: a stalled run restarted or retried in dense mode counts
      whole), time per iteration, one ``PlanProblem.evaluate`` (median), objective;
  (b) the baseline written here: the same spline (NumPy, virtual knots by one dense linear
      solve), the same constraint rows (velocity at knots and interior extremes, acceleration at
      knots, jerk per interval, position at interval ends and velocity zeros, current by the
      paper's candidate method with torques from ``Robot.rnea`` in one batch call), SciPy SLSQP
      with finite-difference gradients (SciPy's default ``2-point``), same start, bounds, scaling
      and tolerances; its solve time, iterations, objective, and the ratios to cubearm;
  (c) cubearm with trust-constr against SLSQP (objective before repair, time);
  (d) the planning peers on the same via sets (bench/plan_peers.py, no current limit): cubearm
      near time-optimal and at the paper's weights against Ruckig rest-to-rest, TOPP-RA along
      the spline and the direct-transcription optimum, with the issue's quality targets.

Before timing, the baseline's objective and constraints are checked against
``PlanProblem.evaluate`` at random h (they must agree to 1e-9), so both solve the same problem.

The project's targets, checked at the end (exit status 1 when one is missed, the tables are
printed either way): 6 joints x 8 via-points with every constraint solved in < 5 ms (median of
the optimizer time), >= 10x faster than the baseline, objective no worse (1e-6 relative); cost
per iteration about linear in the number of via-points (reported as the fitted exponent of the
evaluation time).

BLAS threads: SciPy's solvers call OpenBLAS on small matrices. By default the script leaves the
OpenBLAS thread count alone (the OPENBLAS_NUM_THREADS / OMP_NUM_THREADS values at start are
printed); ``--blas-threads 1`` sets every loaded OpenBLAS to one thread while timing (as
threadpoolctl would), which matters a lot on a busy machine. Options: ``--repeats N`` (default
5), ``--sizes 3,5,8`` (a subset), ``--no-trust-constr``, ``--trust-constr-max N`` (largest via count
for (c), default 16), ``--no-peers``, ``--peers-max N`` (largest via count for (d), default 16).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import warnings
from contextlib import nullcontext
from pathlib import Path

import numpy as np
import scipy
from scipy.optimize import minimize

import cubearm
from cubearm import PlanningError, _native
from cubearm.plan import H_MAX, H_MIN, Limits, _balanced, _initial_h

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _blas import single_threaded_blas  # noqa: E402
from plan_peers import report as peers_report  # noqa: E402
from _via_sets import random_walk  # noqa: E402

SIZES = (3, 5, 8, 16, 32, 64)
SEED = 20240611
CURRENT_LIMIT = 25.0
KT, KJ = 10.0, 1.0
TARGET_TIME_8 = 5e-3  # s, 6 x 8 solve
TARGET_SPEEDUP = 10.0
TC_MAX_ITER = 100  # plan(max_iter=...): trust-constr gets 20x that many iterations
#: Sections (a)-(c) time the paper's class with its candidate current rows: the baseline's problem.
PAPER = {"method": "paper", "current_mode": "candidates"}


# -- the baseline: NumPy spline + constraints, SciPy SLSQP with finite differences -----------------

class Baseline:
    """The planning NLP written plainly in NumPy for one via-point set (rad), powercube6 limits."""

    def __init__(self, robot: cubearm.Robot, via: np.ndarray, lim: Limits, current_limit: float,
                 kT: float, kJ: float) -> None:
        self.robot, self.via, self.lim, self.ilim, self.kT, self.kJ = robot, via, lim, current_limit, kT, kJ
        self.m = len(via) - 1
        self.n = self.m + 3  # knots
        gear = robot.actuator("gear_ratio")
        self.w = robot.actuator("kb") * gear  # A per rad/s, joint side
        self.wt = robot.actuator("km") / gear  # A per N m, joint side
        self.igap = robot.actuator("igap").sum()
        self.q = np.zeros((self.n, 6))
        self.q[0], self.q[-1] = via[0], via[-1]
        self.q[2:-2] = via[1:-1]

    def spline(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Knot positions (virtual ones solved) and accelerations, (n, 6) each. Unknowns per
        joint: a_1..a_{n-2} and the virtual positions q_1, q_{n-2}; equations: velocity
        continuity at knots 1..n-2 and zero velocity at both ends (a_0 = a_{n-1} = 0)."""
        n, q = self.n, self.q
        A = np.zeros((n, n))
        B = np.zeros((n, 6))
        ia = lambda k: k - 1  # column of a_k  # noqa: E731
        c1, c2 = n - 2, n - 1  # columns of q_1, q_{n-2}
        col_q = {1: c1, n - 2: c2}
        for k in range(1, n - 1):
            r = k - 1
            if k - 1 >= 1:
                A[r, ia(k - 1)] += h[k - 1]
            A[r, ia(k)] += 2 * (h[k - 1] + h[k])
            if k + 1 <= n - 2:
                A[r, ia(k + 1)] += h[k]
            # - 6 (q_{k+1} - q_k)/h_k + 6 (q_k - q_{k-1})/h_{k-1}
            for kk, coef in ((k + 1, -6 / h[k]), (k, 6 / h[k] + 6 / h[k - 1]), (k - 1, -6 / h[k - 1])):
                if kk in col_q:
                    A[r, col_q[kk]] += coef
                else:
                    B[r] -= coef * q[kk]
        # q_1 - h_0^2 a_1 / 6 = q_0 ; q_{n-2} - h_{n-2}^2 a_{n-2} / 6 = q_{n-1}
        A[n - 2, c1], A[n - 2, ia(1)], B[n - 2] = 1.0, -h[0] ** 2 / 6, q[0]
        A[n - 1, c2], A[n - 1, ia(n - 2)], B[n - 1] = 1.0, -h[n - 2] ** 2 / 6, q[n - 1]
        x = np.linalg.solve(A, B)
        a = np.zeros((n, 6))
        a[1:n - 1] = x[:n - 2]
        qq = q.copy()
        qq[1], qq[n - 2] = x[c1], x[c2]
        return qq, a

    @staticmethod
    def _poly(q: np.ndarray, a: np.ndarray, h: np.ndarray, s: np.ndarray, order: int) -> np.ndarray:
        """Derivative ``order`` at local offsets s, broadcast over (interval, ..., joint)."""
        a0, a1, q0, q1 = a[:-1], a[1:], q[:-1], q[1:]
        extra = s.ndim - 2
        hh = h.reshape((-1,) + (1,) * (extra + 1))
        a0, a1, q0, q1 = (x.reshape(x.shape[0], *([1] * extra), 6) for x in (a0, a1, q0, q1))
        c0, c1 = q0 / hh - a0 * hh / 6, q1 / hh - a1 * hh / 6
        u = hh - s
        if order == 0:
            return a0 * u**3 / (6 * hh) + a1 * s**3 / (6 * hh) + c0 * u + c1 * s
        if order == 1:
            return -a0 * u**2 / (2 * hh) + a1 * s**2 / (2 * hh) - c0 + c1
        return a0 * u / hh + a1 * s / hh

    def evaluate(self, h: np.ndarray) -> tuple[float, np.ndarray]:
        """Objective and all constraint rows (g >= 0), in PlanProblem's row order."""
        lim, nh = self.lim, len(h)
        q, a = self.spline(h)
        jerk = np.diff(a, axis=0) / h[:, None]  # (nh, 6)
        f = self.kT * 6 * h.sum() + self.kJ * float((jerk**2 * h[:, None]).sum())
        H = np.broadcast_to(h[:, None], (nh, 6))
        # velocity: ends and the interior zero of the (linear) acceleration
        with np.errstate(divide="ignore", invalid="ignore"):
            s_acc = np.where(a[:-1] != a[1:], a[:-1] * H / (a[:-1] - a[1:]), np.nan)
        s_acc = np.where((s_acc > 0) & (s_acc < H), s_acc, np.nan)
        sv = np.stack([np.zeros((nh, 6)), H, s_acc], axis=1)  # (nh, 3, 6)
        v = np.abs(self._poly(q, a, h, sv, 1))
        g_vel = 1 - np.nanmax(v, axis=1) / lim.velocity  # (nh, 6)
        g_acc = 1 - np.abs(a[1:-1]) / lim.acceleration  # (nh - 1, 6)
        g_jerk = 1 - np.abs(jerk) / lim.jerk
        # velocity roots (position extremes): qd(s) = A s^2 + B s + C
        a0, a1, q0, q1 = a[:-1], a[1:], q[:-1], q[1:]
        qa = (a1 - a0) / (2 * H)
        qb = a0
        qc = -a0 * H / 2 + (q1 - q0) / H - (a1 - a0) * H / 6
        roots = self._quadratic_roots(qa, qb, qc, H)  # (nh, 2, 6)
        sp = np.concatenate([np.zeros((nh, 1, 6)), H[:, None], roots], axis=1)
        p = self._poly(q, a, h, sp, 0)
        rng = lim.position[:, 1] - lim.position[:, 0]
        g_pmax = (lim.position[:, 1] - np.nanmax(p, axis=1)) / rng
        g_pmin = (np.nanmin(p, axis=1) - lim.position[:, 0]) / rng
        g_pos = np.stack([g_pmax, g_pmin], axis=2)  # (nh, 6, 2) -> rows (joint, interval, max/min)
        g_cur = self._current_rows(q, a, h, roots)
        g = np.concatenate([g_vel.T.ravel(), g_acc.T.ravel(), g_jerk.T.ravel(),
                            g_pos.transpose(1, 0, 2).ravel(), g_cur])
        return f, g

    @staticmethod
    def _quadratic_roots(A: np.ndarray, B: np.ndarray, C: np.ndarray, H: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = B * B - 4 * A * C
            sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
            lin = np.abs(A) < 1e-300
            r1 = np.where(lin, -C / B, (-B - sq) / (2 * A))
            r2 = np.where(lin, np.nan, (-B + sq) / (2 * A))
        r = np.stack([r1, r2], axis=1)
        return np.where((r > 0) & (r < H[:, None]), r, np.nan)

    def _current_rows(self, q: np.ndarray, a: np.ndarray, h: np.ndarray, roots: np.ndarray) -> np.ndarray:
        """The paper's t*_i: the largest S = sum_j w_j |qd_j| among interval ends, velocity zeros
        and the zeros of dS/dt between them; the full current there (rnea in one batch)."""
        nh = len(h)
        w = self.w
        br = np.sort(np.concatenate([np.zeros((nh, 1)), roots.reshape(nh, -1), h[:, None]], axis=1), axis=1)
        lo, hi = br[:, :-1], br[:, 1:]  # NaNs sort last: pieces with a NaN end are dropped
        mid = (lo + hi) / 2
        sgn = np.sign(self._poly(q, a, h, np.repeat(mid[:, :, None], 6, axis=2), 1))  # (nh, P, 6)
        jerk = np.diff(a, axis=0) / h[:, None]
        c0 = (w * sgn * a[:-1][:, None, :]).sum(axis=2)
        c1 = (w * sgn * jerk[:, None, :]).sum(axis=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            sw = np.where(c1 != 0, -c0 / c1, np.nan)
        sw = np.where((sw > lo) & (sw < hi), sw, np.nan)
        cand = np.concatenate([np.zeros((nh, 1)), h[:, None], roots.reshape(nh, -1), sw], axis=1)  # (nh, K)
        S = (w * np.abs(self._poly(q, a, h, np.repeat(np.nan_to_num(cand)[:, :, None], 6, axis=2), 1))).sum(axis=2)
        S = np.where(np.isnan(cand), -np.inf, S)
        # the first best in the order ends, velocity zeros, weighted zeros (as the candidates are listed)
        best = np.argmax(S, axis=1)
        s = cand[np.arange(nh), best][:, None, None] * np.ones((1, 1, 6))
        qs, vs, acs = (self._poly(q, a, h, s, o)[:, 0] for o in (0, 1, 2))
        tau = self.robot.rnea(qs, vs, acs)
        cur = self.igap + (w * np.abs(vs)).sum(axis=1) + (self.wt * np.abs(tau)).sum(axis=1)
        return 1 - cur / self.ilim

    def solve(self, h0: np.ndarray, max_iter: int = 300) -> tuple[np.ndarray, float, int, bool, float]:
        """SciPy SLSQP, finite-difference gradients; objective scaled by its start value, as
        cubearm.plan does. Returns h, objective, iterations, success, seconds."""
        cache: dict[bytes, tuple[float, np.ndarray]] = {}

        def ev(x: np.ndarray) -> tuple[float, np.ndarray]:
            xx = np.clip(x, H_MIN, H_MAX)
            k = xx.tobytes()
            if k not in cache:
                if len(cache) > 4 * (len(x) + 2):
                    cache.clear()
                cache[k] = self.evaluate(xx)
            return cache[k]

        f0 = max(abs(self.evaluate(h0)[0]), 1e-9)
        t = time.perf_counter()
        r = minimize(lambda x: ev(x)[0] / f0, h0, method="SLSQP", bounds=[(H_MIN, H_MAX)] * len(h0),
                     constraints=[{"type": "ineq", "fun": lambda x: ev(x)[1]}],
                     options={"maxiter": max_iter, "ftol": 1e-12})
        dt = time.perf_counter() - t
        x = np.clip(r.x, H_MIN, H_MAX)
        f, g = self.evaluate(x)
        return x, f, int(r.nit), bool(r.success) and g.min() >= -1e-6, dt


# -- via-point sets --------------------------------------------------------------------------------

def feasible_set(robot: cubearm.Robot, n: int, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """The first set from ``rng`` that cubearm.plan solves (and how many draws were skipped)."""
    for skipped in range(50):
        via = random_walk(robot, n, rng)
        try:
            cubearm.plan(robot, via, current_limit=CURRENT_LIMIT)
            return via, skipped
        except PlanningError:
            continue
    raise SystemExit(f"no feasible via set of {n} points in 50 draws")


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def ms(t: float) -> str:
    return f"{t * 1e3:9.2f} ms" if t < 10 else f"{t:9.2f} s "


# -- main ------------------------------------------------------------------------------------------

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", default=",".join(map(str, SIZES)))
    ap.add_argument("--blas-threads", type=int, choices=[1], default=None)
    ap.add_argument("--no-trust-constr", action="store_true")
    ap.add_argument("--trust-constr-max", type=int, default=16,
                    help="largest via count for the trust-constr comparison (it is slow: minutes at 16)")
    ap.add_argument("--quick", action="store_true",
                    help="CI mode: sizes 3,5,8, one repeat, no trust-constr, no peers")
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--peers-max", type=int, default=16,
                    help="largest via count for the peers (the direct-transcription solve takes seconds)")
    args = ap.parse_args()
    if args.quick:
        args.sizes, args.repeats, args.no_trust_constr, args.no_peers = "3,5,8", 1, True, True
    sizes = [int(x) for x in args.sizes.split(",")]
    env = ", ".join(f"{k}={os.environ.get(k, '(unset)')}" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"))
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"cubearm {cubearm.__version__}, {os.cpu_count()} CPUs, load average "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"BLAS threads: {'set to 1 while timing (--blas-threads 1)' if args.blas_threads else 'left alone'}; "
          f"environment at start: {env}")
    robot = cubearm.Robot.powercube6()
    lim = Limits.from_robot(robot)
    ctx = single_threaded_blas() if args.blas_threads == 1 else nullcontext()
    failed: list[str] = []
    with ctx:
        rng = np.random.default_rng(SEED)
        sets = {}
        for n in sizes:
            sets[n] = feasible_set(robot, n, rng)
        # the baseline solves the same problem
        worst = 0.0
        for n in sizes:
            via = sets[n][0]
            base = Baseline(robot, via, lim, CURRENT_LIMIT, KT, KJ)
            p = _native.PlanProblem(robot._r, via, lim.native(), CURRENT_LIMIT, KT, KJ, "candidates", 32, True)
            for k in range(3):
                h = np.exp(np.random.default_rng(k).uniform(np.log(0.2), np.log(5.0), n + 1))
                f, _, g, _ = p.evaluate(h.tolist())
                fb, gb = base.evaluate(h)
                worst = max(worst, abs(f - fb) / abs(f), float(np.max(np.abs(np.asarray(g) - gb))))
        print(f"baseline vs PlanProblem.evaluate at random h: largest difference {worst:.1e} "
              f"(objective relative, constraint rows absolute)")
        if worst > 1e-9:
            failed.append(f"the baseline does not reproduce PlanProblem ({worst:.1e})")

        print(f"\n(a) cubearm.plan, SLSQP, analytic gradients; median of {args.repeats} solves; current limit "
              f"{CURRENT_LIMIT:g} A")
        print(f"{'via':>4} {'vars':>4} {'rows':>5} {'skip':>4} {'solve':>12} {'wall':>12} {'iter':>5} "
              f"{'per iter':>12} {'evaluate':>12} {'check':>12} {'repair':>8} {'objective':>12}")
        res: dict[int, dict[str, float]] = {}
        for n in sizes:
            via, skipped = sets[n]
            solve, wall, check = [], [], []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                t = cubearm.plan(robot, via, current_limit=CURRENT_LIMIT, **PAPER)
                wall.append(time.perf_counter() - t0)
                solve.append(t.stats["solve_time_s"])
                check.append(t.stats["check_time_s"])
            p = _native.PlanProblem(robot._r, via, lim.native(), CURRENT_LIMIT, KT, KJ, "candidates", 32, True)
            hb = (t.h / t.stats["repair_scale"]).tolist()
            reps = max(20, 2000 // n)
            ev = []
            for _ in range(5):
                t0 = time.perf_counter()
                for _ in range(reps):
                    p.evaluate(hb)
                ev.append((time.perf_counter() - t0) / reps)
            rows = dict(p.layout())["current"][1]
            r = {"solve": median(solve), "wall": median(wall), "iter": t.stats["iterations"],
                 "eval": median(ev), "obj": t.stats["objective_before_repair"], "check": median(check),
                 "scale": t.stats["repair_scale"], "final": t.objective}
            res[n] = r
            print(f"{n:4d} {n + 1:4d} {rows:5d} {skipped:4d} {ms(r['solve'])} {ms(r['wall'])} {r['iter']:5d} "
                  f"{ms(r['solve'] / r['iter'])} {ms(r['eval'])} {ms(r['check'])} {r['scale']:8.5f} {r['obj']:12.4f}")

        print("\n(b) baseline: NumPy spline and constraints, SciPy SLSQP with finite-difference gradients "
              "(same start, bounds, scaling, tolerances)")
        print(f"{'via':>4} {'solve':>12} {'iter':>5} {'per iter':>12} {'evaluate':>12} {'objective':>12} "
              f"{'feasible':>8} {'time ratio':>11} {'obj ratio':>14}")
        base_res: dict[int, dict[str, float]] = {}
        for n in sizes:
            via = sets[n][0]
            base = Baseline(robot, via, lim, CURRENT_LIMIT, KT, KJ)
            h0 = _balanced(lambda x: base.evaluate(x)[0], _initial_h(via, lim), KT)  # cubearm's start
            reps = args.repeats if n <= 16 else 1
            times = []
            for _ in range(reps):
                x, f, nit, ok, dt = base.solve(h0)
                times.append(dt)
            t0 = time.perf_counter()
            k = max(3, 200 // n)
            for _ in range(k):
                base.evaluate(x)
            ev = (time.perf_counter() - t0) / k
            b = {"solve": median(times), "iter": nit, "obj": f, "ok": ok, "eval": ev}
            base_res[n] = b
            ratio = b["solve"] / res[n]["solve"]
            print(f"{n:4d} {ms(b['solve'])} {nit:5d} {ms(b['solve'] / max(nit, 1))} {ms(ev)} {f:12.4f} "
                  f"{str(ok):>8} {ratio:10.1f}x {res[n]['obj'] / f:14.10f}")

        if not args.no_trust_constr:
            print(f"\n(c) cubearm.plan: trust-constr against SLSQP (objective before repair; one solve each, "
                  f"max_iter={TC_MAX_ITER}, i.e. {20 * TC_MAX_ITER} trust-constr iterations)")
            print(f"{'via':>4} {'slsqp':>12} {'trust-constr':>12} {'iter':>5} {'objective':>12} "
                  f"{'tc / slsqp - 1':>15}")
            warnings.filterwarnings("ignore", message="delta_grad == 0.0")
            for n in [n for n in sizes if n <= args.trust_constr_max]:
                via = sets[n][0]
                t0 = time.perf_counter()
                try:
                    c = cubearm.plan(robot, via, current_limit=CURRENT_LIMIT, solver="trust-constr", max_iter=TC_MAX_ITER, **PAPER)
                except PlanningError as e:
                    print(f"{n:4d} {ms(res[n]['solve'])} PlanningError after {time.perf_counter() - t0:.2f} s: {e}")
                    continue
                fo = c.stats["objective_before_repair"]
                print(f"{n:4d} {ms(res[n]['solve'])} {ms(c.stats['solve_time_s'])} {c.stats['iterations']:5d} "
                      f"{fo:12.4f} {fo / res[n]['obj'] - 1:15.2e}")

        print("\n(e) the whole plan() call: Rust SQP (default, one native call) against the SciPy path of the "
              "same problem (solver='slsqp'), same run, medians; default class (knots) and paper class")
        print(f"{'via':>4} {'limit':>6} {'method':>7} {'sqp wall':>12} {'iter':>5} {'slsqp wall':>12} {'iter':>5} "
              f"{'ratio':>7} {'obj sqp/slsqp':>14} {'duration':>9}")
        for n in sizes:
            via = sets[n][0]
            for limit in (None, CURRENT_LIMIT):
                for method in ("knots", "paper"):
                    row = {}
                    for solver in ("sqp", "slsqp"):
                        walls, t = [], None
                        for _ in range(args.repeats if solver == "sqp" else max(1, args.repeats // 5)):
                            t0 = time.perf_counter()
                            try:
                                t = cubearm.plan(robot, via, current_limit=limit, method=method, solver=solver)
                            except PlanningError as e:
                                t = None
                                print(f"{n:4d} {str(limit):>6} {method:>7} {solver}: PlanningError {e}")
                                break
                            walls.append(time.perf_counter() - t0)
                        row[solver] = (median(walls), t) if t is not None else None
                    if row.get("sqp") and row.get("slsqp"):
                        (ws, ts), (wq, tq) = row["sqp"], row["slsqp"]
                        print(f"{n:4d} {str(limit):>6} {method:>7} {ms(ws)} {ts.stats['iterations']:5d} {ms(wq)} "
                              f"{tq.stats['iterations']:5d} {wq / ws:6.1f}x {ts.objective / tq.objective:14.6f} "
                              f"{ts.duration:9.3f}")

        if not args.no_peers:
            print("\n(d) the planning peers on the same via sets (bench/plan_peers.py)", end="")
            failed += peers_report(robot, [sets[n][0] for n in sizes if n <= args.peers_max])

    # -- targets ---------------------------------------------------------------------------------
    print("\ntargets:")
    if 8 in res:
        r, b = res[8], base_res[8]
        speed = b["solve"] / r["solve"]
        checks = [(f"6x8 solve median {r['solve'] * 1e3:.2f} ms < {TARGET_TIME_8 * 1e3:g} ms", r["solve"] < TARGET_TIME_8),
                  (f"6x8 {speed:.1f}x faster than the baseline (>= {TARGET_SPEEDUP:g}x)", speed >= TARGET_SPEEDUP),
                  (f"6x8 objective {r['obj']:.6f} no worse than the baseline's {b['obj']:.6f}",
                   r["obj"] <= b["obj"] * (1 + 1e-6) or not b["ok"])]
        for what, ok in checks:
            print(f"  {'ok  ' if ok else 'MISS'} {what}")
            if not ok:
                failed.append(what)
    worse = [n for n in sizes if base_res[n]["ok"] and res[n]["obj"] > base_res[n]["obj"] * (1 + 1e-6)]
    print(f"  {'ok  ' if not worse else 'MISS'} objective no worse than the baseline at every size"
          + (f" (worse at {worse})" if worse else ""))
    if len(sizes) >= 3:
        m = np.log(np.array(sizes, dtype=float))
        slope_eval = np.polyfit(m, np.log([res[n]["eval"] for n in sizes]), 1)[0]
        slope_iter = np.polyfit(m, np.log([res[n]["solve"] / res[n]["iter"] for n in sizes]), 1)[0]
        print(f"  info per-iteration cost ~ via^{slope_iter:.2f} (optimizer, SciPy's QP included); one "
              f"evaluation ~ via^{slope_eval:.2f} (linear is 1)")
    if failed:
        print("missed: " + "; ".join(failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""The paper's tracking control over the CAN bus (section IV): :func:`run_on_bus`.

Each cycle every module gets an extended ramp motion command whose acceleration is ``|u|`` and
whose target is its position ``+/- (pi - 0.1)`` in the direction of ``u`` (clamped to the joint
limits), with ``u = -kd1 e1 - kd2 e2 + qdd_ref`` per joint, ``e1`` from the measured position
(the reply of the previous extended move) and ``e2`` from a velocity estimate (finite
difference of the time-stamped measured positions). The ramp velocity is the module's maximum.

Schemes (``scheme=``), all with the watchdog refreshed by one broadcast per cycle:

``"paper"``
    moveRampExtended as the M5 library does it: FRAMPVEL, FRAMPACC, FRAMP_EXT, one module after
    the other: 3 round trips per module, 18 per cycle, about 16.4 ms with six modules.
``"acc"``
    The ramp velocity never changes (always the module's maximum), so it is set once at the
    start; per cycle FRAMPACC + FRAMP_EXT: 2 round trips per module, 12 per cycle (~11 ms).
``"pipelined"``
    As ``"acc"``, but each of the two requests goes to all six modules back to back and the
    replies are collected in any order (each carries its module's id): two waves per cycle.
    The cycle is bounded by the wire time of 24 frames plus two module latencies (~3 ms on
    the simulated bus) instead of twelve. This needs an adapter that queues a few frames and
    is unverified on hardware; requests to different modules are independent in the protocol.

The gains are a discrete design for one sampling period: with a faster scheme recompute them
(:func:`discrete_gains`) for its measured cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..robot import Robot
from .driver import PowerCubeBus
from .errors import SafetyError
from .protocol import ShortState
from .safety import SafetyGuard

Array = NDArray[np.float64]
Reference = Callable[[float], Sequence[ArrayLike]]

SCHEMES = {"paper": 3, "acc": 2, "pipelined": 2}
"""Round trips per module and cycle of each scheme."""


def discrete_gains(T: float, poles: Sequence[float] = (-8.0, -10.0)) -> tuple[float, float]:
    """The paper's discrete pole placement for the double integrator (ZOH, sampling ``T`` s):
    continuous poles mapped by ``z = exp(s T)``; returns ``(kd1, kd2)``.
    ``discrete_gains(0.0164)`` gives the paper's ``(69.149, 16.153)``."""
    p1, p2 = (math.exp(s * T) for s in poles)
    kd1 = (1.0 - p1) * (1.0 - p2) / (T * T)
    kd2 = (3.0 - p1 - p2 - p1 * p2) / (2.0 * T)
    return kd1, kd2


@dataclass
class ModuleCycleStats:
    """Per-module timing of a run: the period between two extended moves to the module (mean,
    standard deviation = jitter, min, max) and the reply latency of every request to it."""

    module: int
    cycles: int
    period_mean: float
    period_std: float
    period_min: float
    period_max: float
    latency_p50: float
    latency_p99: float
    latency_max: float
    requests: int

    def line(self) -> str:
        return (
            f"module {self.module}: period {self.period_mean * 1e3:.3f} ms (jitter {self.period_std * 1e3:.3f} ms, "
            f"{self.period_min * 1e3:.3f}..{self.period_max * 1e3:.3f}), reply latency p50 "
            f"{self.latency_p50 * 1e3:.3f} ms p99 {self.latency_p99 * 1e3:.3f} ms ({self.requests} requests)"
        )


@dataclass
class RunResult:
    """What a run recorded; arrays are (cycles, 6), times in s since the loop started.

    ``t_cmd``: when the module's extended move was sent; ``t_meas``: when its reply (the
    measured position) arrived; ``q``: measured positions; ``qd``: velocity estimates;
    ``q_ref``/``qd_ref``: the reference at ``t_meas``; ``u``: controller output (rad/s^2);
    ``acc``/``target``: what was commanded; ``state``: short state bytes.
    """

    scheme: str
    module_ids: list[int]
    gains: tuple[Array, Array]
    t_cycle: Array
    t_cmd: Array
    t_meas: Array
    q: Array
    qd: Array
    q_ref: Array
    qd_ref: Array
    u: Array
    acc: Array
    target: Array
    state: NDArray[np.int64]
    stats: dict[int, ModuleCycleStats]
    completed: bool
    stop_reason: str
    frames_tx: int = 0
    frames_rx: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def cycles(self) -> int:
        return int(self.t_cycle.shape[0])

    @property
    def round_trips_per_cycle(self) -> int:
        return SCHEMES[self.scheme] * len(self.module_ids)

    @property
    def error(self) -> Array:
        """Position tracking error q - q_ref at the measurement times, rad."""
        return self.q - self.q_ref

    @property
    def velocity_error(self) -> Array:
        return self.qd - self.qd_ref

    def max_error(self, after: float = 0.2) -> Array:
        """Largest |position error| of each joint after ``after`` s, rad."""
        sel = self.t_meas[:, 0] >= after
        if not sel.any():
            return np.full(len(self.module_ids), np.nan)
        return np.abs(self.error[sel]).max(axis=0)

    def max_velocity_error(self, after: float = 0.2) -> Array:
        sel = self.t_meas[:, 0] >= after
        if not sel.any():
            return np.full(len(self.module_ids), np.nan)
        return np.abs(self.velocity_error[sel]).max(axis=0)

    @property
    def cycle_mean(self) -> float:
        """Mean cycle time, s."""
        d = np.diff(self.t_cycle)
        return float(d.mean()) if d.size else float("nan")

    def summary(self) -> str:
        lines = [
            f"scheme {self.scheme!r}: {self.cycles} cycles, {self.round_trips_per_cycle} round trips per cycle, "
            f"mean cycle {self.cycle_mean * 1e3:.3f} ms, {'completed' if self.completed else 'stopped: ' + self.stop_reason}",
            "max |position error| after 0.2 s (rad): " + np.array2string(self.max_error(0.2), precision=4),
        ]
        lines += [s.line() for s in self.stats.values()]
        return "\n".join(lines)


def _gains(gains: Any) -> tuple[Array, Array]:
    g = np.asarray(gains, dtype=float)
    if g.shape == (2,):
        return np.full(6, g[0]), np.full(6, g[1])
    if g.shape == (6, 2):
        return g[:, 0].copy(), g[:, 1].copy()
    if g.shape == (2, 6):
        return g[0].copy(), g[1].copy()
    raise ValueError(f"gains: expected (kd1, kd2), (6, 2) or (2, 6), got shape {g.shape}")


def _ref(reference: Reference, t: float) -> tuple[Array, Array, Array]:
    r = reference(t)
    return np.asarray(r[0], dtype=float), np.asarray(r[1], dtype=float), np.asarray(r[2], dtype=float)


def run_on_bus(
    driver: PowerCubeBus,
    robot: Robot,
    reference: Reference,
    gains: Any,
    t_end: float,
    *,
    module_ids: Sequence[int] | None = None,
    scheme: str = "paper",
    guard: SafetyGuard | None = None,
    predict: bool = True,
    velocity_filter: float = 1.0,
    state_poll_every: int = 0,
    period: float | None = None,
    request_timeout: float | None = 0.02,
    watchdog: bool = True,
    finish: str = "hold",
    finish_timeout: float = 3.0,
    on_cycle: Callable[[int, float], None] | None = None,
) -> RunResult:
    """Tracks ``reference`` with the paper's scheme until ``t_end`` s.

    Args:
        driver: the bus driver (modules reset and homed as needed).
        robot: joint limits and module maxima.
        reference: ``t -> (q, qd, qdd)`` arrays (6,) (more items are ignored, so
            ``Trajectory.sample`` fits); ``t`` in s since the loop started.
        gains: ``(kd1, kd2)`` (paper: ``(69.149, 16.153)`` for 16.4 ms), or per joint (6, 2).
        module_ids: module id of each joint (default ``driver.modules`` or 1..6).
        scheme: ``"paper"`` (3 round trips per module), ``"acc"`` (2) or ``"pipelined"`` (2,
            all modules at once); see the module docstring.
        guard: the :class:`SafetyGuard` (default one for the robot).
        predict: extrapolate the last measurement (position, velocity, commanded
            acceleration) to the time the command is computed, and evaluate the reference
            there; False uses the measurement as it is and the reference at its time stamp.
        velocity_filter: weight of the new finite difference in the velocity estimate
            (1: none; 0.5: first-order low pass).
        state_poll_every: read one module's ACT_STATE every this many cycles, round robin, to
            catch HALTED / POWERFAULT (the short state byte has no such bits); 0: never (the
            paper's 18 round trips).
        period: pace the loop to this period, s (None: as fast as the bus goes; a dry run
            defaults to 16.4 ms).
        request_timeout: reply timeout of every request during the loop, s (default 20 ms,
            about one cycle of the paper, twenty round trips: a module that does not answer
            stops the run within about a cycle; the other modules keep their last command that
            long). None: the driver's timeout (100 ms as M5).
        watchdog: enable every module's watchdog at the start, refresh it every cycle, disable
            it after the finish.
        finish: ``"hold"`` (ramp every module to the reference's final position with its
            maximum acceleration, wait until it stands, up to ``finish_timeout``, then disable
            the watchdog), ``"halt"`` (HALT all) or ``"none"`` (leave the modules moving with
            the watchdog on: the caller takes over and must keep refreshing it).
        on_cycle: called after every cycle with (cycle index, time).

    Returns:
        :class:`RunResult`. On a fault every module is halted and :class:`SafetyError` raised;
        its ``result`` attribute holds the run up to the fault. Ctrl-C halts every module and
        re-raises KeyboardInterrupt.
    """
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    if finish not in ("hold", "halt", "none"):
        raise ValueError(f"finish must be 'hold', 'halt' or 'none', got {finish!r}")
    n = robot.dof
    ids = list(module_ids) if module_ids is not None else (list(driver.modules) or list(range(1, n + 1)))
    guard = guard if guard is not None else SafetyGuard(driver, robot, ids)
    kd1, kd2 = _gains(gains)
    clock = driver.clock
    vmax = robot.actuator("max_velocity")
    amax = robot.actuator("max_acceleration")
    dry = driver.dry_run
    if dry and period is None:
        period = 0.0164
    alpha = float(velocity_filter)

    rec: dict[str, list[Any]] = {k: [] for k in ("t_cycle", "t_cmd", "t_meas", "q", "qd", "q_ref", "qd_ref", "u", "acc", "target", "state")}
    q_m = np.zeros(n)  # last measured positions
    t_m = np.zeros(n, dtype=np.int64)  # their time stamps (ns)
    qd_e = np.zeros(n)  # velocity estimates at t_m
    u_prev = np.zeros(n)
    t0 = clock.now_ns()
    stop_reason = "completed"
    completed = False

    def secs(t_ns: int | float) -> float:
        return (t_ns - t0) * 1e-9

    def command(j: int, t_c: int) -> tuple[float, float, float]:
        """(u, target, acc) of joint j for a command computed at time t_c (ns)."""
        if predict:
            dt = (t_c - t_m[j]) * 1e-9
            a = a_eff(j)
            qh = q_m[j] + qd_e[j] * dt + 0.5 * a * dt * dt
            qdh = max(-vmax[j], min(vmax[j], qd_e[j] + a * dt))
            qr, qdr, qddr = _ref(reference, secs(t_c))
        else:
            qh, qdh = q_m[j], qd_e[j]
            qr, qdr, _ = _ref(reference, secs(t_m[j]))
            qddr = _ref(reference, secs(t_c))[2]
        u = -kd1[j] * (qh - qr[j]) - kd2[j] * (qdh - qdr[j]) + qddr[j]
        if not math.isfinite(u):
            raise guard.trip(f"joint {j + 1}: controller output {float(u)} is not finite", module=ids[j])
        target = guard.far_target(j, q_m[j], u)
        acc = guard.clamp_acceleration(j, abs(u))
        if dry:
            driver.dry_positions[ids[j]] = float(qr[j])
        return u, target, acc

    def a_eff(j: int) -> float:
        """The acceleration the module is doing: the last command, but none at its velocity
        limit (the ramp does not go faster)."""
        if abs(qd_e[j]) >= vmax[j] * (1.0 - 1e-3) and u_prev[j] * qd_e[j] > 0:
            return 0.0
        return float(u_prev[j])

    def measured(j: int, pos: float, t_r: int, u: float) -> None:
        dt = (t_r - t_m[j]) * 1e-9
        if dt > 0:
            raw = (pos - q_m[j]) / dt
            a = a_eff(j)
            if predict:
                raw += 0.5 * a * dt  # the mean over the interval -> the value at its end
            est = alpha * raw + (1.0 - alpha) * (qd_e[j] + a * dt)
            qd_e[j] = max(-vmax[j], min(vmax[j], est))
        q_m[j] = pos
        t_m[j] = t_r
        u_prev[j] = u

    k = 0
    saved_timeout = driver.timeout
    try:
        with guard.guarded():
            # start: positions, watchdog, fixed ramp velocity
            for j, m in enumerate(ids):
                if dry:
                    driver.dry_positions[m] = float(_ref(reference, 0.0)[0][j])
                q_m[j] = driver.read_position(m)
                t_m[j] = driver.last_reply.t_recv_ns if driver.last_reply is not None else clock.now_ns()
                guard.check_position(j, q_m[j])
            if watchdog:
                for m in ids:
                    driver.enable_watchdog(m)
            if scheme != "paper":
                for j in range(n):
                    guard.set_ramp_velocity(j, vmax[j])
            driver.latencies.clear()
            if request_timeout is not None:
                driver.timeout = float(request_timeout)
            t0 = clock.now_ns()
            guard.t0_ns = t0
            # measurements taken before t0 keep their (negative) times
            while True:
                t_c0 = clock.now_ns()
                if secs(t_c0) >= t_end:
                    break
                if watchdog:
                    driver.refresh_watchdog()
                row_cmd = np.zeros(n)
                row_u, row_acc, row_tgt = np.zeros(n), np.zeros(n), np.zeros(n)
                row_state = np.zeros(n, dtype=np.int64)
                if scheme == "pipelined":
                    t_c = clock.now_ns()
                    cmds = [command(j, t_c) for j in range(n)]
                    guard.set_ramp_accelerations([c[2] for c in cmds])
                    out = guard.move_ramp_extended_targets([c[1] for c in cmds], positions=list(q_m))
                    for j, ((pos, st), r) in enumerate(zip(out, driver.last_replies)):
                        row_cmd[j] = secs(r.t_sent_ns)
                        row_u[j], row_tgt[j], row_acc[j] = cmds[j]
                        row_state[j] = int(st)
                        measured(j, pos, r.t_recv_ns, cmds[j][0])
                else:
                    for j in range(n):
                        u, target, acc = command(j, clock.now_ns())
                        if scheme == "paper":
                            pos, st = guard.move_ramp_extended(j, target, vmax[j], acc, position=q_m[j])
                        else:
                            guard.set_ramp_acceleration(j, acc)
                            pos, st = guard.move_ramp_extended_target(j, target, position=q_m[j])
                        r = driver.last_reply
                        assert r is not None
                        row_cmd[j] = secs(r.t_sent_ns)
                        row_u[j], row_tgt[j], row_acc[j] = u, target, acc
                        row_state[j] = int(st)
                        measured(j, pos, r.t_recv_ns, u)
                if state_poll_every and k % state_poll_every == 0:
                    j = (k // state_poll_every) % n
                    guard.check_state(j, driver.read_state(ids[j]))
                rec["t_cycle"].append(secs(t_c0))
                rec["t_cmd"].append(row_cmd)
                tm = np.array([secs(x) for x in t_m])
                rec["t_meas"].append(tm)
                rec["q"].append(q_m.copy())
                rec["qd"].append(qd_e.copy())
                qr_rows, qdr_rows = np.zeros(n), np.zeros(n)
                for j, t in enumerate(tm):
                    r = _ref(reference, float(t))
                    qr_rows[j], qdr_rows[j] = r[0][j], r[1][j]
                rec["q_ref"].append(qr_rows)
                rec["qd_ref"].append(qdr_rows)
                rec["u"].append(row_u)
                rec["acc"].append(row_acc)
                rec["target"].append(row_tgt)
                rec["state"].append(row_state)
                driver.log.end_cycle()
                k += 1
                if on_cycle is not None:
                    on_cycle(k - 1, secs(t_c0))
                if period is not None:
                    wait = secs(t0 + int(round(k * period * 1e9))) - secs(clock.now_ns())
                    if wait > 0:
                        clock.sleep(wait)
            completed = True
            driver.timeout = saved_timeout
            _finish(driver, guard, robot, reference, t_end, finish, finish_timeout, watchdog, ids, amax)
    except SafetyError as e:
        stop_reason = e.message
        e.result = _result(rec, scheme, ids, (kd1, kd2), driver, False, stop_reason)  # type: ignore[attr-defined]
        raise
    except KeyboardInterrupt:
        driver.log.flush()
        raise
    finally:
        driver.timeout = saved_timeout
    return _result(rec, scheme, ids, (kd1, kd2), driver, completed, stop_reason)


def _finish(
    driver: PowerCubeBus,
    guard: SafetyGuard,
    robot: Robot,
    reference: Reference,
    t_end: float,
    finish: str,
    timeout: float,
    watchdog: bool,
    ids: list[int],
    amax: Array,
) -> None:
    if finish == "none":
        return
    if finish == "halt":
        guard.halt_all()
    else:
        qf = _ref(reference, t_end)[0]
        vmax = robot.actuator("max_velocity")
        moving = set(range(len(ids)))
        for j in range(len(ids)):
            if watchdog:
                driver.refresh_watchdog()
            guard.move_ramp_extended(j, qf[j], vmax[j], amax[j])
        t_stop = driver.clock.now_ns() + int(timeout * 1e9)
        while moving and driver.clock.now_ns() < t_stop and not driver.dry_run:
            if watchdog:
                driver.refresh_watchdog()
            for j in list(moving):
                e = driver.read_pos_state(ids[j])
                guard.check_reply(j, e.position, e.state)
                if not e.state & ShortState.MOTION:
                    moving.discard(j)
            if moving:
                driver.clock.sleep(0.01)
        if moving:
            guard.halt_all()
    if watchdog:
        for m in ids:
            driver.enable_watchdog(m, False)


def _result(
    rec: dict[str, list[Any]],
    scheme: str,
    ids: list[int],
    gains: tuple[Array, Array],
    driver: PowerCubeBus,
    completed: bool,
    reason: str,
) -> RunResult:
    n = len(ids)

    def arr(key: str, dtype: Any = float) -> Any:
        v = rec[key]
        return np.array(v, dtype=dtype) if v else np.zeros((0, n), dtype=dtype)

    t_cmd = arr("t_cmd")
    stats = {}
    for j, m in enumerate(ids):
        per = np.diff(t_cmd[:, j]) if t_cmd.shape[0] > 1 else np.zeros(0)
        lat = np.asarray(driver.latencies.get(m, []), dtype=float)
        stats[m] = ModuleCycleStats(
            module=m,
            cycles=int(t_cmd.shape[0]),
            period_mean=float(per.mean()) if per.size else float("nan"),
            period_std=float(per.std()) if per.size else float("nan"),
            period_min=float(per.min()) if per.size else float("nan"),
            period_max=float(per.max()) if per.size else float("nan"),
            latency_p50=float(np.percentile(lat, 50)) if lat.size else float("nan"),
            latency_p99=float(np.percentile(lat, 99)) if lat.size else float("nan"),
            latency_max=float(lat.max()) if lat.size else float("nan"),
            requests=int(lat.size),
        )
    return RunResult(
        scheme=scheme,
        module_ids=ids,
        gains=gains,
        t_cycle=np.array(rec["t_cycle"], dtype=float),
        t_cmd=t_cmd,
        t_meas=arr("t_meas"),
        q=arr("q"),
        qd=arr("qd"),
        q_ref=arr("q_ref"),
        qd_ref=arr("qd_ref"),
        u=arr("u"),
        acc=arr("acc"),
        target=arr("target"),
        state=arr("state", np.int64),
        stats=stats,
        completed=completed,
        stop_reason=reason,
        frames_tx=driver.log.count.get("tx", 0),
        frames_rx=driver.log.count.get("rx", 0),
    )


__all__ = ["run_on_bus", "RunResult", "ModuleCycleStats", "discrete_gains", "SCHEMES"]

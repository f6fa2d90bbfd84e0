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

Supervision (``state_poll``, ``tolerances``): by default every module's state word is read every
cycle (one more round trip per module: the short state byte of the extended replies has no HALTED
bit, so a module halted by an emergency-stop input is seen within one cycle only this way), every
reading is checked against the path and jump tolerances, the start position against the start
tolerance before the first motion command, and the final position against the goal tolerance
(:mod:`cubearm.can.supervision`). With ``scheme="acc"`` that is 18 round trips per cycle, the
paper's 16.4 ms, with every module's full state each cycle; ``state_poll="off"`` gives the schemes'
own counts above.

A :class:`cubearm.Trajectory` as the reference is checked against the robot before anything
moves (:func:`cubearm.can.validate.validate_for_motion`: every limit at 1 kHz, intervals,
via-points, collisions with ``env``); a plain callable reference is checked sample by sample
(positions, velocities and accelerations within the robot's limits) as the run goes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _bounds
from ..control import design_gains
from ..errors import InputError
from ..trajectory import Trajectory
from ..robot import Robot
from .driver import PowerCubeBus
from .errors import SafetyError, TrajectoryRefused
from .protocol import ShortState
from .safety import SafetyGuard, require_motor_model
from .signals import halting_signals
from .supervision import Tolerances
from .validate import SUPPLY_LIMIT, MotionCheck, validate_for_motion

Array = NDArray[np.float64]
Reference = Callable[[float], Sequence[ArrayLike]]

SCHEMES = {"paper": 3, "acc": 2, "pipelined": 2}
"""Round trips per module and cycle of each scheme (without state polls)."""

STATE_POLLS = ("all", "round-robin", "off")
"""``state_poll`` values: every module every cycle, one module per cycle, never."""

#: Slack of the per-sample reference check of a callable reference, relative.
_REF_TOL = 1e-6


def discrete_gains(T: float, poles: Sequence[float] = (-8.0, -10.0)) -> tuple[float, float]:
    """The paper's discrete pole placement for the double integrator (ZOH, sampling ``T`` s),
    the core's design (:func:`cubearm.control.design_gains`); returns ``(kd1, kd2)``.
    ``discrete_gains(0.0164)`` gives the paper's ``(69.149, 16.153)``."""
    return design_gains(T, poles).kd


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
    """What a run recorded; arrays are (cycles, dof), times in s since the loop started.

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
    state_poll: str = "off"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def cycles(self) -> int:
        return int(self.t_cycle.shape[0])

    @property
    def round_trips_per_cycle(self) -> int:
        n = len(self.module_ids)
        return SCHEMES[self.scheme] * n + {"all": n, "round-robin": 1, "off": 0}[self.state_poll]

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


def _gains(gains: Any, dof: int) -> tuple[Array, Array]:
    """Per-joint (kd1, kd2), each (dof,), from one pair or one pair per joint."""
    try:
        g = np.asarray(gains, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputError(f"gains: expected numbers (kd1, kd2), got {gains!r} ({e})") from None
    if not np.all(np.isfinite(g)):
        raise InputError(f"gains must be finite, got {g.tolist()}")
    if g.shape == (2,):
        return np.full(dof, g[0]), np.full(dof, g[1])
    if g.shape == (dof, 2):
        return g[:, 0].copy(), g[:, 1].copy()
    if g.shape == (2, dof):
        return g[0].copy(), g[1].copy()
    raise InputError(f"gains: expected (kd1, kd2), ({dof}, 2) or (2, {dof}) (one pair per joint), got shape {g.shape}")


def _ref(reference: Reference, t: float) -> tuple[Array, Array, Array]:
    r = reference(t)
    return np.asarray(r[0], dtype=float), np.asarray(r[1], dtype=float), np.asarray(r[2], dtype=float)


def _checked(check: MotionCheck | None, traj: Trajectory, robot: Robot) -> bool:
    """Whether ``check`` is a pre-motion check of this trajectory on this robot."""
    return (check is not None and check.robot is robot
            and np.array_equal(check.trajectory.h, traj.h) and np.array_equal(check.trajectory.via_points, traj.via_points))


def run_on_bus(
    driver: PowerCubeBus,
    robot: Robot,
    reference: "Trajectory | Reference",
    gains: Any,
    t_end: float | None = None,
    *,
    module_ids: Sequence[int] | None = None,
    scheme: str = "paper",
    guard: SafetyGuard | None = None,
    predict: bool = True,
    velocity_filter: float = 1.0,
    state_poll: str = "all",
    tolerances: Tolerances | None = None,
    env: Any = None,
    margin: float = 0.005,
    current_limit: float | None = SUPPLY_LIMIT,
    validated: MotionCheck | None = None,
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
        robot: the robot that moves: joint limits, module maxima, collision boxes.
        reference: a :class:`cubearm.Trajectory` (checked against ``robot`` before any motion,
            see :func:`~cubearm.can.validate.validate_for_motion`), or ``t -> (q, qd, qdd)``
            arrays (dof,) (more items are ignored), checked sample by sample against the robot's
            position, velocity and acceleration limits; ``t`` in s since the loop started.
        gains: ``(kd1, kd2)`` (paper: ``(69.149, 16.153)`` for 16.4 ms), or per joint (dof, 2).
        t_end: s; default (a trajectory only) its duration plus 0.5 s.
        module_ids: module id of each joint (default ``driver.modules`` or 1..dof).
        scheme: ``"paper"`` (3 round trips per module), ``"acc"`` (2) or ``"pipelined"`` (2,
            all modules at once); see the module docstring.
        guard: the :class:`SafetyGuard` (default one for the robot).
        predict: extrapolate the last measurement (position, velocity, commanded
            acceleration) to the time the command is computed, and evaluate the reference
            there; False uses the measurement as it is and the reference at its time stamp.
        velocity_filter: weight of the new finite difference in the velocity estimate
            (1: none; 0.5: first-order low pass), in (0, 1].
        state_poll: ``"all"`` (default: every module's ACT_STATE every cycle, so a module that
            HALTED by itself is seen within one cycle), ``"round-robin"`` (one module per cycle)
            or ``"off"`` (the schemes' own round trips only).
        tolerances: start, path, goal and jump tolerances (default
            :meth:`Tolerances.for_robot`; see :mod:`cubearm.can.supervision`).
        env, margin: environment boxes and the collision margin (m) of the trajectory check.
        current_limit: total current limit of the trajectory check, A (None: per module only).
        validated: the :class:`~cubearm.can.validate.MotionCheck` of this trajectory on this
            robot, if the caller ran the check already (it is not repeated).
        period: pace the loop to this period, s (None: as fast as the bus goes; a dry run
            defaults to 16.4 ms).
        request_timeout: reply timeout of every request during the loop, s (default 20 ms,
            about one cycle of the paper, twenty round trips: a module that does not answer
            stops the run within about a cycle; the other modules keep their last command that
            long). None: the driver's timeout (100 ms as M5).
        watchdog: enable every module's watchdog at the start, refresh it every cycle, disable
            it after the finish.
        finish: ``"hold"`` (ramp every module to the reference's final position with its
            maximum acceleration, wait until it stands, up to ``finish_timeout``, check the goal
            tolerance, then disable the watchdog), ``"halt"`` (HALT all) or ``"none"`` (leave the
            modules moving with the watchdog on: the caller takes over and must keep refreshing
            it).
        on_cycle: called after every cycle with (cycle index, time).

    Returns:
        :class:`RunResult`. On a fault every module is halted and :class:`SafetyError` raised;
        its ``result`` attribute holds the run up to the fault. A trajectory or start position
        that must not move the arm raises :class:`~cubearm.can.errors.TrajectoryRefused` (after a
        HALT to every module) before any motion command. Ctrl-C, SIGTERM and SIGHUP halt every
        module and raise KeyboardInterrupt (:class:`~cubearm.can.signals.Terminated` for the
        signals).

    Raises:
        InputError: bad arguments (before anything is sent).
    """
    if scheme not in SCHEMES:
        raise InputError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    if finish not in ("hold", "halt", "none"):
        raise InputError(f"finish must be 'hold', 'halt' or 'none', got {finish!r}")
    if state_poll not in STATE_POLLS:
        raise InputError(f"state_poll must be one of {', '.join(STATE_POLLS)}, got {state_poll!r}")
    require_motor_model(robot)
    n = robot.dof
    traj = reference if isinstance(reference, Trajectory) else None
    if t_end is None:
        if traj is None:
            raise InputError("t_end: give the run's length (s) for a callable reference")
        t_end = traj.duration + 0.5
    t_end = _bounds.DURATION_S.check(t_end, "t_end")
    finish_timeout = _bounds.TIMEOUT_S.check(finish_timeout, "finish_timeout")
    if request_timeout is not None:
        request_timeout = _bounds.TIMEOUT_S.check(request_timeout, "request_timeout")
    if period is not None:
        period = _bounds.PERIOD_S.check(period, "period")
    alpha = _bounds.FRACTION.check(velocity_filter, "velocity_filter")
    tol = tolerances if tolerances is not None else Tolerances.for_robot(robot)
    if tol.path.shape != (n,):
        raise InputError(f"tolerances: expected {n} joints, got {tol.path.shape[0]}")
    kd1, kd2 = _gains(gains, n)
    ids = list(module_ids) if module_ids is not None else (list(driver.modules) or list(range(1, n + 1)))
    guard = guard if guard is not None else SafetyGuard(driver, robot, ids)
    clock = driver.clock
    vmax = robot.actuator("max_velocity")
    amax = robot.actuator("max_acceleration")
    q_lo, q_hi = robot.q_min, robot.q_max
    dry = driver.dry_run
    if dry and period is None:
        period = 0.0164
    ref_fn: Reference
    if traj is not None:
        ref_fn, check_ref = (lambda t: traj.sample(t)[:3]), False
    else:
        assert not isinstance(reference, Trajectory)
        ref_fn, check_ref = reference, True

    rec: dict[str, list[Any]] = {k: [] for k in ("t_cycle", "t_cmd", "t_meas", "q", "qd", "q_ref", "qd_ref", "u", "acc", "target", "state")}
    q_m = np.zeros(n)  # last measured positions
    t_m = np.zeros(n, dtype=np.int64)  # their time stamps (ns)
    qd_e = np.zeros(n)  # velocity estimates at t_m
    u_prev = np.zeros(n)
    t0 = clock.now_ns()
    stop_reason = "completed"
    completed = False

    def secs(t_ns: Any) -> float:
        return (t_ns - t0) * 1e-9

    def reference_at(j: int, t: float) -> tuple[Array, Array, Array]:
        r = _ref(ref_fn, t)
        if check_ref:
            qr, qdr, qddr = float(r[0][j]), float(r[1][j]), float(r[2][j])
            if not (q_lo[j] <= qr <= q_hi[j]) or abs(qdr) > vmax[j] * (1 + _REF_TOL) or abs(qddr) > amax[j] * (1 + _REF_TOL):
                raise guard.trip(
                    f"joint {j + 1}: the reference at t = {t:.4f} s (q {math.degrees(qr):.3f} deg, qd {qdr:.4g} rad/s, "
                    f"qdd {qddr:.4g} rad/s^2) leaves the robot's limits (q in [{math.degrees(q_lo[j]):.1f}, "
                    f"{math.degrees(q_hi[j]):.1f}] deg, |qd| <= {vmax[j]:.4g}, |qdd| <= {amax[j]:.4g})", module=ids[j])
        return r

    def command(j: int, t_c: int) -> tuple[float, float, float]:
        """(u, target, acc) of joint j for a command computed at time t_c (ns)."""
        if predict:
            dt = (t_c - t_m[j]) * 1e-9
            a = a_eff(j)
            qh = q_m[j] + qd_e[j] * dt + 0.5 * a * dt * dt
            qdh = max(-vmax[j], min(vmax[j], qd_e[j] + a * dt))
            qr, qdr, qddr = reference_at(j, secs(t_c))
        else:
            qh, qdh = q_m[j], qd_e[j]
            qr, qdr, _ = reference_at(j, secs(t_m[j]))
            qddr = reference_at(j, secs(t_c))[2]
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
        reach = vmax[j] * max(dt, 0.0) + tol.jump[j]
        if abs(pos - q_m[j]) > reach:
            raise guard.trip(
                f"module {ids[j]} (joint {j + 1}): its reported position jumped by {pos - q_m[j]:+.4f} rad in "
                f"{1e3 * dt:.1f} ms (at most {reach:.4f} rad at its maximum velocity {vmax[j]:.3g} rad/s)", module=ids[j])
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

    def poll_state(j: int) -> None:
        guard.check_state(j, driver.read_state(ids[j]))

    k = 0
    saved_timeout = driver.timeout
    try:
        with halting_signals(), guard.guarded():
            # a refusal here (or at the start) raises inside guarded(): HALT to every module first
            if traj is not None and not _checked(validated, traj, robot):
                validate_for_motion(traj, robot, env, margin=margin, current_limit=current_limit)
            # start: state, positions, the start tolerance, watchdog, fixed ramp velocity
            q_start = _ref(ref_fn, 0.0)[0]
            for j, m in enumerate(ids):
                if dry:
                    driver.dry_positions[m] = float(q_start[j])
                q_m[j] = driver.read_position(m)
                t_m[j] = driver.last_reply.t_recv_ns if driver.last_reply is not None else clock.now_ns()
                guard.check_position(j, q_m[j])
                if state_poll != "off":
                    poll_state(j)
            off = q_m - q_start
            far = np.flatnonzero(np.abs(off) > tol.start)
            if len(far):
                j = int(far[np.argmax(np.abs(off[far]) / tol.start[far])])
                raise TrajectoryRefused(
                    f"refused before any motion: joint {j + 1} (module {ids[j]}) is at {math.degrees(q_m[j]):.3f} deg, "
                    f"{math.degrees(off[j]):+.3f} deg from the trajectory's start (start tolerance "
                    f"{math.degrees(tol.start[j]):.3f} deg); move it there first (cubearm run --go-to-start)",
                    limit="start", joint=j + 1, t=0.0, value=float(q_m[j]), bound=float(q_start[j]))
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
                    if state_poll == "all":
                        for j, s_ in enumerate(driver.read_states(ids)):
                            guard.check_state(j, s_)
                else:
                    for j in range(n):
                        u, target, acc = command(j, clock.now_ns())
                        if scheme == "paper":
                            pos, st = guard.move_ramp_extended(j, target, vmax[j], acc, position=q_m[j])
                        else:
                            guard.set_ramp_acceleration(j, acc)
                            pos, st = guard.move_ramp_extended_target(j, target, position=q_m[j])
                        last = driver.last_reply
                        assert last is not None
                        row_cmd[j] = secs(last.t_sent_ns)
                        row_u[j], row_tgt[j], row_acc[j] = u, target, acc
                        row_state[j] = int(st)
                        measured(j, pos, last.t_recv_ns, u)
                        if state_poll == "all":
                            poll_state(j)
                if state_poll == "round-robin":
                    poll_state(k % n)
                rec["t_cycle"].append(secs(t_c0))
                rec["t_cmd"].append(row_cmd)
                tm = np.array([secs(x) for x in t_m])
                rec["t_meas"].append(tm)
                rec["q"].append(q_m.copy())
                rec["qd"].append(qd_e.copy())
                qr_rows, qdr_rows = np.zeros(n), np.zeros(n)
                for j, t in enumerate(tm):
                    rj = _ref(ref_fn, float(t))
                    qr_rows[j], qdr_rows[j] = rj[0][j], rj[1][j]
                rec["q_ref"].append(qr_rows)
                rec["qd_ref"].append(qdr_rows)
                rec["u"].append(row_u)
                rec["acc"].append(row_acc)
                rec["target"].append(row_tgt)
                rec["state"].append(row_state)
                err = q_m - qr_rows
                bad = np.flatnonzero(np.abs(err) > tol.path)
                if len(bad):
                    j = int(bad[np.argmax(np.abs(err[bad]) / tol.path[bad])])
                    raise guard.trip(
                        f"joint {j + 1} (module {ids[j]}): tracking error {err[j]:+.4f} rad ({math.degrees(err[j]):+.2f} deg) "
                        f"at t = {tm[j]:.4f} s exceeds the path tolerance {tol.path[j]:.4f} rad", module=ids[j])
                if driver.log.error is not None:
                    raise guard.trip(f"the frame log failed: {driver.log.error}")
                driver.log.end_cycle()
                k += 1
                if on_cycle is not None:
                    on_cycle(k - 1, secs(t_c0))
                if period is not None:
                    wait = secs(t0 + int(round(k * period * 1e9))) - secs(clock.now_ns())
                    if wait > 0:
                        clock.sleep(wait)
            driver.timeout = saved_timeout
            _finish(driver, guard, robot, ref_fn, t_end, finish, finish_timeout, watchdog, ids, amax, tol)
            if driver.log.error is not None:
                raise guard.trip(f"the frame log failed: {driver.log.error}")
            completed = True
    except SafetyError as e:
        stop_reason = e.message
        e.result = _result(rec, scheme, ids, (kd1, kd2), driver, False, stop_reason, state_poll)  # type: ignore[attr-defined]
        raise
    except KeyboardInterrupt:
        driver.log.flush()
        raise
    finally:
        driver.timeout = saved_timeout
    return _result(rec, scheme, ids, (kd1, kd2), driver, completed, stop_reason, state_poll)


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
    tol: Tolerances,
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
        final = np.array(qf, dtype=float)
        while moving and driver.clock.now_ns() < t_stop and not driver.dry_run:
            if watchdog:
                driver.refresh_watchdog()
            for j in list(moving):
                e = driver.read_pos_state(ids[j])
                guard.check_reply(j, e.position, e.state)
                final[j] = e.position
                if not e.state & ShortState.MOTION:
                    moving.discard(j)
            if moving:
                driver.clock.sleep(0.01)
        if moving and not driver.dry_run:
            raise guard.trip(f"joint(s) {', '.join(str(j + 1) for j in sorted(moving))} did not come to rest within "
                             f"the finish timeout {timeout:g} s")
        if not driver.dry_run:
            for j, m in enumerate(ids):
                guard.check_state(j, driver.read_state(m))
            miss = final - qf
            bad = np.flatnonzero(np.abs(miss) > tol.goal)
            if len(bad):
                j = int(bad[np.argmax(np.abs(miss[bad]) / tol.goal[bad])])
                raise guard.trip(f"joint {j + 1} (module {ids[j]}) stopped {miss[j]:+.4f} rad ({math.degrees(miss[j]):+.3f} deg) "
                                 f"from the final position, beyond the goal tolerance {tol.goal[j]:.4f} rad", module=ids[j])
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
    state_poll: str = "off",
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
        state_poll=state_poll,
    )


__all__ = ["run_on_bus", "RunResult", "ModuleCycleStats", "discrete_gains", "SCHEMES", "STATE_POLLS"]

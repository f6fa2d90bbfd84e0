"""``PowerCubeBus``: the PowerCube (M5) protocol over any python-can bus.

One request at a time (as the M5 library), or several to different modules at once
(:meth:`PowerCubeBus.transact_many`, used by the pipelined control scheme and by HALT-all).
Every reply is matched on identifier, byte 0 and byte 1; other frames are skipped and logged; a
missing reply raises :class:`ModuleError` after the per-request timeout (100 ms by default, as
M5 on SocketCAN and PCAN). Every frame sent and received goes to the :class:`FrameLog` with the
clock's time stamp (tx: just before ``bus.send``; rx: when ``recv`` returned it).

The driver is not thread-safe: use it from one thread. It does not enforce joint or actuator
limits; :class:`cubearm.can.safety.SafetyGuard` does, and the control runner and the
identification go through it.
"""

from __future__ import annotations

import logging
import math
import queue
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import can

from ..errors import InputError
from . import protocol as P
from .clock import Clock, RealClock
from .errors import CanError, ModuleError
from .log import FrameLog
from .protocol import Config, ExtReply, Frame, Param, ReplyMatch, ShortState, State

_log = logging.getLogger("cubearm.can")


@dataclass(frozen=True)
class Reply:
    """A matched reply and the times of its request and its arrival (clock ns)."""

    module: int
    frame: Frame
    t_sent_ns: int
    t_recv_ns: int

    @property
    def data(self) -> bytes:
        return self.frame.data

    @property
    def latency(self) -> float:
        """Seconds from sending the request to receiving the reply."""
        return (self.t_recv_ns - self.t_sent_ns) * 1e-9


@dataclass(frozen=True)
class ModuleInfo:
    """A module found by :meth:`PowerCubeBus.discover`."""

    module: int
    version: int
    serial: int


def open_bus(spec: str, *, bitrate: int = 1_000_000, **kwargs: Any) -> can.BusABC:
    """A python-can bus from ``"interface:channel"``, e.g. ``socketcan:can0``,
    ``pcan:PCAN_USBBUS1``, ``ixxat:0``, ``kvaser:0``, ``virtual:arm``,
    ``udp_multicast:239.74.163.2``. The bit rate is passed where the interface takes one."""
    if ":" not in spec:
        raise CanError(f"bus {spec!r}: expected INTERFACE:CHANNEL, e.g. socketcan:can0 or virtual:arm")
    interface, channel = spec.split(":", 1)
    extra = dict(kwargs)
    if interface in ("pcan", "ixxat", "kvaser", "vector", "nican", "serial", "slcan", "usb2can", "gs_usb"):
        extra.setdefault("bitrate", bitrate)
    try:
        return can.Bus(interface=interface, channel=channel, **extra)
    except Exception as e:  # python-can raises many kinds here
        raise CanError(f"bus {spec!r}: cannot open: {e}", cause=e) from None


class PowerCubeBus:
    """The PowerCube protocol over a python-can bus.

    Args:
        bus: an open python-can bus (None only with ``dry_run``).
        clock: :class:`RealClock` (default) or a :class:`SimClock` for simulated modules.
        timeout: per-request reply timeout, s (default 0.1 as M5).
        log: the :class:`FrameLog` (default: an in-memory one).
        dry_run: send nothing; log every frame that would be sent (note ``dry-run: not sent``)
            and answer requests from a stand-in (zeros; positions from :attr:`dry_positions`).
        reset_tries, reset_wait: RESET attempts per module and the wait between them (3 and
            1.5 s, as established drivers; lower the wait in tests).
        discover_timeout: how long discovery waits for answers, s.
        home_timeout, poll_period: limits of :meth:`home` (wait for HOME_OK).
        own_bus: :meth:`close` shuts the bus down too.
        watchdog_interval: while a module's watchdog is enabled, the driver also refreshes it
            on its own whenever this long (s) passed since the last refresh, before a request
            and while waiting for a reply, so that one slow reply does not let every watchdog
            expire (the control loop refreshes once per cycle besides).
    """

    def __init__(
        self,
        bus: can.BusABC | None,
        *,
        clock: Clock | None = None,
        timeout: float = 0.1,
        log: FrameLog | None = None,
        dry_run: bool = False,
        reset_tries: int = 3,
        reset_wait: float = 1.5,
        discover_timeout: float = 0.02,
        home_timeout: float = 60.0,
        poll_period: float = 0.05,
        own_bus: bool = False,
        watchdog_interval: float = 0.02,
    ) -> None:
        if bus is None and not dry_run:
            raise CanError("no bus given (pass a python-can bus, or dry_run=True)")
        self.bus = bus
        self.own_bus = bool(own_bus)
        self.clock: Clock = clock if clock is not None else RealClock()
        self.timeout = float(timeout)
        self.log = log if log is not None else FrameLog()
        self.dry_run = bool(dry_run)
        self.reset_tries = int(reset_tries)
        self.reset_wait = float(reset_wait)
        self.discover_timeout = float(discover_timeout)
        self.home_timeout = float(home_timeout)
        self.poll_period = float(poll_period)
        self.modules: list[int] = []
        self.info: dict[int, ModuleInfo] = {}
        self.watchdog_modules: set[int] = set()
        self.last_watchdog_ns: int | None = None
        self.watchdog_interval = float(watchdog_interval)
        self.last_reply: Reply | None = None
        self.last_replies: list[Reply] = []
        self.dry_positions: dict[int, float] = {}
        self.skipped = 0
        self.latencies: dict[int, list[float]] = {}
        """Reply latencies (s) per module of every matched reply; clear it to start anew."""

    # -- frames ---------------------------------------------------------------------------------
    def _send(self, frame: Frame) -> int:
        t = self.clock.now_ns()
        if self.dry_run:
            self.log.tx(t, frame, "dry-run: not sent")
            return t
        assert self.bus is not None
        msg = can.Message(arbitration_id=frame.can_id, data=frame.data, is_extended_id=False)
        try:
            self.bus.send(msg)
        except can.CanError as e:
            self.log.tx(t, frame, f"send failed: {e}")
            self.log.flush()
            raise CanError(f"bus error: sending {P.describe(frame)} failed: {e}", cause=e) from None
        self.log.tx(t, frame)
        return t

    def _frame_of(self, msg: can.Message, t: int) -> Frame:
        """The frame of a received message (received at ``t``, ns); an error frame is logged
        and raises CanError."""
        frame = Frame(msg.arbitration_id & 0x7FF, bytes(msg.data[: msg.dlc]))
        if msg.is_error_frame:
            self.log.rx(t, frame, "error frame")
            self.log.flush()
            raise CanError(f"bus error: error frame received ({frame})")
        return frame

    def _recv(self, timeout: float) -> tuple[Frame, int, bool] | None:
        """The next frame from the bus: (frame, time, is ours). Error frames raise CanError."""
        assert self.bus is not None
        try:
            msg = self.clock.recv(self.bus, timeout)
        except can.CanError as e:
            self.log.flush()
            raise CanError(f"bus error: receiving failed: {e}", cause=e) from None
        if msg is None:
            return None
        t = self.clock.now_ns()
        frame = self._frame_of(msg, t)
        if msg.is_extended_id or msg.is_remote_frame:
            self.log.rx(t, frame, "skipped: not a PowerCube frame")
            self.skipped += 1
            return frame, t, False
        return frame, t, True

    def _drain(self) -> None:
        """Logs and drops frames already waiting (late replies of earlier requests)."""
        if self.dry_run or self.bus is None:
            return
        q = getattr(self.bus, "queue", None)
        if isinstance(q, queue.Queue) and q.empty():  # python-can virtual bus: nothing waiting
            return
        while True:
            try:
                msg = self.bus.recv(0)
            except can.CanError as e:
                raise CanError(f"bus error: receiving failed: {e}", cause=e) from None
            if msg is None:
                return
            t = self.clock.now_ns()
            frame = self._frame_of(msg, t)
            self.log.rx(t, frame, "stale: skipped")
            self.skipped += 1
            _log.debug("stale frame skipped: %s", P.describe(frame))

    def _watchdog_due_in(self) -> float | None:
        """Seconds until the automatic watchdog refresh is due (None: no watchdog on)."""
        if not self.watchdog_modules or self.last_watchdog_ns is None:
            return None
        return self.watchdog_interval - (self.clock.now_ns() - self.last_watchdog_ns) * 1e-9

    def _keep_watchdog(self) -> float | None:
        """Refreshes the watchdog if due; returns the seconds until the next refresh is due."""
        due = self._watchdog_due_in()
        if due is not None and due <= 0:
            self.refresh_watchdog()
            return self.watchdog_interval
        return due

    def _wait_recv(self, remaining: float) -> tuple[Frame, int, bool] | None:
        """:meth:`_recv` that wakes up to refresh the watchdog on time."""
        due = self._keep_watchdog()
        if due is not None and due < remaining:
            got = self._recv(max(0.0, due))
            if got is None:
                self._keep_watchdog()
            return got
        return self._recv(remaining)

    def send_broadcast(self, frame: Frame) -> int:
        """Sends a frame that is never answered (watchdog refresh); returns its time stamp."""
        return self._send(frame)

    def _dry_reply(self, frame: Frame, match: ReplyMatch) -> Frame:
        d, m = frame.data, match.module
        if d[0] == P.Cmd.GETPARAM:
            p = Param(d[1])
            if p == Param.ACT_FPOS:
                return P.param_reply(m, p, self.dry_positions.get(m, 0.0))
            if p == Param.ACT_STATE:
                return P.param_reply(m, p, int(State.HOME_OK))
            if p == Param.ACT_FPOSSTATEDIO:
                return P.param_reply(m, p, (self.dry_positions.get(m, 0.0), 0, 0))
            return P.param_reply(m, p, 0)
        if d[0] == P.Cmd.SETMOVE and match.min_dlc >= 8:
            return P.ext_reply(m, P.Motion(d[1]), self.dry_positions.get(m, 0.0), 0)
        return P.ack(m, frame)

    def transact(self, frame: Frame, *, timeout: float | None = None) -> Reply:
        """Sends ``frame`` and returns its matched reply; skips (and logs) other frames.

        Raises:
            ModuleError: no matching reply within ``timeout`` (default :attr:`timeout`).
            CanError: the bus failed.
        """
        match = P.expect_reply(frame)
        if match is None:
            raise InputError(f"{P.describe(frame)} is never answered; use send_broadcast")
        self._drain()
        self._keep_watchdog()
        t0 = self._send(frame)
        if self.dry_run:
            r = Reply(match.module, self._dry_reply(frame, match), t0, t0)
            self.last_reply = r
            return r
        tmo = self.timeout if timeout is None else float(timeout)
        deadline = t0 + int(round(tmo * 1e9))
        while True:
            remaining = (deadline - self.clock.now_ns()) * 1e-9
            got = self._wait_recv(remaining) if remaining > 0 else None
            if got is None:
                if self.clock.now_ns() < deadline:
                    continue
                self.log.flush()
                raise ModuleError(
                    match.module,
                    f"no reply to {P.describe(frame)} within {tmo * 1e3:.0f} ms",
                    request=P.describe(frame),
                )
            fr, t, ours = got
            if not ours:
                continue
            if match.matches(fr):
                self.log.rx(t, fr)
                r = Reply(match.module, fr, t0, t)
                self.last_reply = r
                self.latencies.setdefault(match.module, []).append((t - t0) * 1e-9)
                return r
            self.log.rx(t, fr, f"skipped: {match.mismatch(fr)}")
            self.skipped += 1
            _log.debug("skipped %s while waiting for %s", P.describe(fr), P.describe(frame))

    def transact_many(
        self, frames: Sequence[Frame], *, timeout: float | None = None, strict: bool = True
    ) -> list[Reply | None]:
        """Sends every frame back to back, then collects their replies in any order (requests
        to different modules; at most one outstanding request per (module, byte 0, byte 1)).

        Returns the replies in the order of ``frames``; with ``strict`` a missing one raises
        :class:`ModuleError` (after all others were collected), else it is None.
        """
        matches = []
        for f in frames:
            m = P.expect_reply(f)
            if m is None:
                raise InputError(f"{P.describe(f)} is never answered; use send_broadcast")
            matches.append(m)
        try:
            self._drain()
            self._keep_watchdog()
        except CanError:
            if strict:
                raise
        out: list[Reply | None] = [None] * len(frames)
        sent: list[int] = []
        for f in frames:
            try:
                sent.append(self._send(f))
            except CanError:
                if strict:
                    raise
                sent.append(-1)
        if self.dry_run:
            for i, (f, m) in enumerate(zip(frames, matches)):
                out[i] = Reply(m.module, self._dry_reply(f, m), sent[i], sent[i])
            return out
        tmo = self.timeout if timeout is None else float(timeout)
        pending = [i for i in range(len(frames)) if sent[i] >= 0]
        deadline = max([self.clock.now_ns(), *sent]) + int(round(tmo * 1e9))
        while pending:
            remaining = (deadline - self.clock.now_ns()) * 1e-9
            if remaining <= 0:
                break
            try:
                got = self._wait_recv(remaining)
            except CanError:
                if strict:
                    raise
                break
            if got is None:
                continue
            fr, t, ours = got
            if not ours:
                continue
            for i in pending:
                if matches[i].matches(fr):
                    self.log.rx(t, fr)
                    out[i] = Reply(matches[i].module, fr, sent[i], t)
                    self.latencies.setdefault(matches[i].module, []).append((t - sent[i]) * 1e-9)
                    pending.remove(i)
                    break
            else:
                self.log.rx(t, fr, "skipped: matches no pending request")
                self.skipped += 1
        if pending and strict:
            self.log.flush()
            i = pending[0]
            raise ModuleError(
                matches[i].module,
                f"no reply to {P.describe(frames[i])} within {tmo * 1e3:.0f} ms",
                request=P.describe(frames[i]),
                missing=[matches[j].module for j in pending],
            )
        return out

    # -- parameters -----------------------------------------------------------------------------
    def get_param(self, module: int, param: Param, *, timeout: float | None = None) -> Any:
        """Reads a parameter, decoded in its type (:data:`protocol.PARAM_TYPE`)."""
        r = self.transact(P.get_param(module, param), timeout=timeout)
        try:
            return P.decode_param(Param(param), r.data)
        except ValueError as e:
            raise ModuleError(module, f"bad reply to GET {Param(param).name}: {e}") from None

    def set_param(self, module: int, param: Param, value: float) -> Reply:
        """Writes a parameter (float32 or uint32 by its type)."""
        return self.transact(P.set_param(module, param, value))

    def read_position(self, module: int) -> float:
        """ACT_FPOS, rad."""
        return float(self.get_param(module, Param.ACT_FPOS))

    def read_velocity(self, module: int) -> float:
        """ACT_FVEL, rad/s."""
        return float(self.get_param(module, Param.ACT_FVEL))

    def read_current(self, module: int) -> float:
        """ACT_FCUR, A."""
        return float(self.get_param(module, Param.ACT_FCUR))

    def read_state(self, module: int) -> State:
        """ACT_STATE as :class:`State` flags."""
        return State(int(self.get_param(module, Param.ACT_STATE)))

    def read_states(self, modules: Sequence[int]) -> list[State]:
        """ACT_STATE of several modules at once (pipelined, :meth:`transact_many`)."""
        rs = self.transact_many([P.get_param(m, Param.ACT_STATE) for m in modules])
        out = []
        for m, r in zip(modules, rs):
            assert r is not None  # strict: a missing reply raised
            try:
                out.append(State(P.decode_u32(r.data)))
            except ValueError as e:
                raise ModuleError(m, f"bad reply to GET ACT_STATE: {e}") from None
        return out

    def read_pos_state(self, module: int) -> ExtReply:
        """ACT_FPOSSTATEDIO: position, short state and dio in one round trip."""
        v = self.get_param(module, Param.ACT_FPOSSTATEDIO)
        assert isinstance(v, ExtReply)
        return v

    def read_limits(self, module: int) -> tuple[float, float, float, float]:
        """The module's own (soft) limits: min pos, max pos (rad), max vel, max acc."""
        return tuple(  # type: ignore[return-value]
            float(self.get_param(module, p))
            for p in (Param.ACT_FMINPOS, Param.ACT_FMAXPOS, Param.ACT_FMAXVEL, Param.ACT_FMAXACC)
        )

    def set_ramp_velocity(self, module: int, velocity: float) -> None:
        """ACT_FRAMPVEL, rad/s (the module clamps it to its own maximum)."""
        self.set_param(module, Param.ACT_FRAMPVEL, velocity)

    def set_ramp_acceleration(self, module: int, acceleration: float) -> None:
        """ACT_FRAMPACC, rad/s^2."""
        self.set_param(module, Param.ACT_FRAMPACC, acceleration)

    # -- modules --------------------------------------------------------------------------------
    def discover(self, ids: Iterable[int] = P.MODULE_IDS, *, timeout: float | None = None) -> list[ModuleInfo]:
        """Modules that answer DEF_VERSION and DEF_SERIALNO (all ids asked at once, short
        timeout); sets :attr:`modules` (sorted ids) and :attr:`info`."""
        tmo = self.discover_timeout if timeout is None else float(timeout)
        ids = list(ids)
        versions = self.transact_many([P.get_param(m, Param.DEF_VERSION) for m in ids], timeout=tmo, strict=False)
        found = [(m, r) for m, r in zip(ids, versions) if r is not None]
        serials = self.transact_many(
            [P.get_param(m, Param.DEF_SERIALNO) for m, _ in found], timeout=tmo, strict=False
        )
        out = []
        for (m, rv), rs in zip(found, serials):
            out.append(ModuleInfo(m, P.decode_u16(rv.data), P.decode_u32(rs.data) if rs is not None else 0))
        self.modules = sorted(i.module for i in out)
        self.info = {i.module: i for i in out}
        return out

    def reset(self, module: int) -> State:
        """RESET until the module reports neither ERROR nor HALTED (:attr:`reset_tries`
        attempts, :attr:`reset_wait` apart); returns the state.

        Raises:
            ModuleError: still in error (the message names the flags; a POWERFAULT needs a
                power cycle), or no answer.
        """
        last: str = "no answer"
        state: State | None = None
        for attempt in range(self.reset_tries):
            try:
                self.transact(P.reset(module))
                state = self.read_state(module)
                if not state & (State.ERROR | State.HALTED):
                    return state
                last = f"state {P.flag_names(state)}"
            except ModuleError as e:
                last = e.message.split(": ", 1)[-1]
            if attempt + 1 < self.reset_tries:
                self.clock.sleep(self.reset_wait)
        hint = "; a power fault needs a power cycle" if state is not None and state & State.POWERFAULT else ""
        raise ModuleError(
            module, f"RESET failed {self.reset_tries} times ({self.reset_wait:g} s apart): {last}{hint}", state=state
        )

    def reset_all(self, modules: Sequence[int] | None = None) -> dict[int, State]:
        return {m: self.reset(m) for m in (modules if modules is not None else self.modules)}

    def home(self, module: int, *, wait: bool = True) -> State:
        """HOME; with ``wait``, polls until HOME_OK is set and the motion ended (refreshing the
        watchdog meanwhile if it is on)."""
        self.transact(P.home(module))
        if not wait:
            return self.read_state(module)
        t_end = self.clock.now_ns() + int(self.home_timeout * 1e9)
        while True:
            s = self.read_state(module)
            if s & State.ERROR:
                raise ModuleError(module, f"homing failed: state {P.flag_names(s)}", state=s)
            if s & State.HOME_OK and not s & State.MOTION:
                return s
            if self.clock.now_ns() > t_end:
                raise ModuleError(module, f"homing did not finish within {self.home_timeout:g} s", state=s)
            if self.watchdog_modules:
                self.refresh_watchdog()
            self.clock.sleep(self.poll_period)

    def halt(self, module: int) -> None:
        """HALT one module (only RESET resumes motion)."""
        self.transact(P.halt(module))

    def halt_all(self, modules: Sequence[int] | None = None, *, timeout: float | None = None) -> dict[int, bool]:
        """HALT to every module at once (back to back), then collects the acks; never raises
        for a module that does not answer. Returns {module: acknowledged}."""
        mods = list(modules if modules is not None else self.modules)
        tmo = min(self.timeout, 0.02) if timeout is None else timeout
        try:
            replies = self.transact_many([P.halt(m) for m in mods], timeout=tmo, strict=False)
        except CanError:
            replies = [None] * len(mods)
        self.log.flush()
        return {m: r is not None for m, r in zip(mods, replies)}

    # -- watchdog -------------------------------------------------------------------------------
    def enable_watchdog(self, module: int, enable: bool = True) -> None:
        """Sets (or clears) WATCHDOG_ENABLE in ACT_CONFIG (read, modify, write) and refreshes
        the watchdog at once. Once enabled, :meth:`refresh_watchdog` must be called more often
        than the module's watchdog timeout."""
        cfg = int(self.get_param(module, Param.ACT_CONFIG))
        new = cfg | Config.WATCHDOG_ENABLE if enable else cfg & ~Config.WATCHDOG_ENABLE
        if enable:
            self.refresh_watchdog()
        self.set_param(module, Param.ACT_CONFIG, int(new))
        if enable:
            self.watchdog_modules.add(module)
            self.refresh_watchdog()
        else:
            self.watchdog_modules.discard(module)

    def refresh_watchdog(self) -> int:
        """Broadcast ``0x100 [0x07, 0x00]`` (no reply); returns the time stamp."""
        t = self.send_broadcast(P.watchdog_refresh())
        self.last_watchdog_ns = t
        return t

    # -- motion ---------------------------------------------------------------------------------
    @staticmethod
    def _ext(module: int, r: Reply) -> tuple[float, ShortState]:
        e = P.decode_ext(r.data)
        return e.position, e.state

    def move_ramp(self, module: int, position: float) -> None:
        """FRAMP to ``position`` with the module's current ramp velocity and acceleration."""
        self.transact(P.move_ramp(module, position))

    def move_ramp_extended(self, module: int, position: float, velocity: float, acceleration: float) -> tuple[float, ShortState]:
        """The protocol's moveRampExtended: three round trips (FRAMPVEL, FRAMPACC, FRAMP_EXT).
        Returns (actual position, short state) from the FRAMP_EXT reply; :attr:`last_reply`
        holds that reply with its time stamps."""
        self.set_ramp_velocity(module, velocity)
        self.set_ramp_acceleration(module, acceleration)
        return self.move_ramp_extended_target(module, position)

    def move_ramp_extended_target(self, module: int, position: float) -> tuple[float, ShortState]:
        """FRAMP_EXT alone (one round trip), with the ramp velocity / acceleration set before."""
        return self._ext(module, self.transact(P.move_ramp_ext(module, position)))

    def set_param_many(self, modules: Sequence[int], param: Param, values: Sequence[float]) -> list[Reply]:
        """Writes ``param`` on several modules at once (pipelined, :meth:`transact_many`)."""
        out = self.transact_many([P.set_param(m, param, v) for m, v in zip(modules, values)])
        return [r for r in out if r is not None]

    def move_ramp_extended_targets(self, modules: Sequence[int], positions: Sequence[float]) -> list[tuple[float, ShortState]]:
        """FRAMP_EXT to several modules at once (pipelined); :attr:`last_replies` holds the
        replies in the order of ``modules``."""
        rs = self.transact_many([P.move_ramp_ext(m, x) for m, x in zip(modules, positions)])
        self.last_replies = [r for r in rs if r is not None]
        return [self._ext(m, r) for m, r in zip(modules, self.last_replies)]

    def move_step(self, module: int, position: float, time: float) -> None:
        """FSTEP: reach ``position`` in ``time`` s (sent as whole ms, 0..65.535 s)."""
        self.transact(P.move_step(module, position, _ms(time)))

    def move_step_extended(self, module: int, position: float, time: float) -> tuple[float, ShortState]:
        return self._ext(module, self.transact(P.move_step_ext(module, position, _ms(time))))

    def move_velocity(self, module: int, velocity: float) -> None:
        """FVEL: velocity mode, rad/s."""
        self.transact(P.move_vel(module, velocity))

    def set_current(self, module: int, current: float) -> None:
        """FCUR: current mode, A (for motor identification)."""
        self.transact(P.move_cur(module, current))

    def set_current_extended(self, module: int, current: float) -> tuple[float, ShortState]:
        """FCUR_EXT: current mode; returns (position, short state)."""
        return self._ext(module, self.transact(P.move_cur_ext(module, current)))

    # -- end ------------------------------------------------------------------------------------
    def close(self) -> None:
        """Logs frames still waiting and closes the log; shuts the bus down if the driver owns
        it (``own_bus``), else the bus stays open for its owner."""
        try:
            self._drain()
        except CanError:
            pass
        self.log.close()
        if self.own_bus and self.bus is not None:
            self.bus.shutdown()
            self.bus = None

    def __enter__(self) -> "PowerCubeBus":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _ms(time: float) -> int:
    t = float(time)
    if not math.isfinite(t) or not 0 <= t <= 65.535:
        raise InputError(f"step time {time!r} s is not in 0..65.535 s")
    return int(round(t * 1000))

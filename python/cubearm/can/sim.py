"""Simulated PowerCube modules answering on a python-can bus with the protocol's exact bytes.

:class:`SimulatedArm` is a discrete-event simulation of six (or any number of) modules and the
bus wire between them and the host:

* **Timing.** A host frame is ready for the wire ``host_latency`` after ``send()`` (adapter
  and driver), occupies the wire for its bit time at ``bit_rate`` (47 + 8 DLC bits plus a
  stuffing estimate; arbitration by identifier when several frames are ready), is processed by
  its module on arrival, and the reply is ready ``module_latency`` (+ ``latency_jitter``) later,
  goes over the wire and reaches the host ``host_latency`` after that. With the defaults one
  round trip of the paper's scheme takes about 0.91 ms, so 18 round trips (six modules, three
  each) give the paper's 16.4 ms cycle.
* **Clock.** With a :class:`~cubearm.can.clock.SimClock` (``virtual`` interface, same process)
  the arm runs inside the driver's waits in virtual time: fast and deterministic for a seed.
  Without one, :meth:`SimulatedArm.start` runs it in a thread in real time, which also serves
  ``udp_multicast`` or ``vcan`` buses (``python -m cubearm.can --interface socketcan
  --channel vcan0`` makes another process the arm).
* **Modules.** Joint (soft) limits from the robot; a motion target beyond them sets
  ``ERROR | BEYOND_SOFT | HALTED``; HALT sets HALTED; a halted or faulted module acknowledges
  motion commands but does not move until RESET (RESET does not clear a POWERFAULT:
  :meth:`power_cycle`). Current mode (FCUR / FCUR_EXT). The watchdog: once WATCHDOG_ENABLE is
  set in ACT_CONFIG, a module that sees no refresh broadcast for ``watchdog_timeout`` (default
  50 ms, three of the paper's cycles; no public source gives the real value) sets
  ``ERROR | COMM_ERROR | HALTED`` and brakes to rest.
* **Physics.** A pluggable backend (:mod:`cubearm.can.physics`); by default the Rust PowerCube
  plant (:class:`~cubearm.can.plant_backend.PowerCubeBackend`), the same physics as
  :func:`cubearm.simulate.simulate`.
* **Faults** for tests (:meth:`inject`): dropped, delayed or corrupted replies (wrong byte 1,
  wrong id), a module that goes silent, ERROR, POWERFAULT, a bus error frame.

Every frame the arm receives and sends is kept in :attr:`SimulatedArm.frames`.
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any, Sequence

import can
import numpy as np
from numpy.typing import ArrayLike

from ..robot import Robot
from . import protocol as P
from .clock import SimClock, poll
from ..errors import InputError
from .physics import ModuleCommand, PhysicsBackend
from .protocol import Cmd, Config, Frame, Motion, Param, State
from .safety import require_motor_model

if TYPE_CHECKING:
    from .driver import PowerCubeBus

PAPER_CYCLE = 0.0164
"""The paper's cycle time with six modules and three round trips each, s."""

S = SimpleNamespace(**{str(f.name): int(f.value) for f in State})
"""State bits as plain ints (IntFlag arithmetic is slow in the event loop)."""
_MOTION_FLAGS = S.MOTION | S.RAMP_ACC | S.RAMP_STEADY | S.RAMP_DEC | S.RAMP_END
_FAULT_FLAGS = S.ERROR | S.HALTED | S.POWERFAULT
HW_VERSION = {"PR-090": 4614, "PR-070": 4614, "PW-0701": 3519, "PW-0702": 3519}
"""The paper's module hardware versions (II-A), reported as DEF_VERSION."""


def frame_bits(dlc: int) -> int:
    """Bits of a standard (11-bit id) data frame with ``dlc`` data bytes, with a bit-stuffing
    estimate of one stuff bit per ten stuffable bits, and 3 bits of interframe space."""
    stuffable = 34 + 8 * dlc
    return 47 + 8 * dlc + stuffable // 10


@dataclass
class SensorNoise:
    """Measurement noise on GET ACT_FVEL and ACT_FCUR replies.

    ``velocity_std`` (rad/s) and ``velocity_rel`` (relative) Gaussian noise on velocities,
    ``current_std`` (A) on currents; a fraction ``outlier_fraction`` of the reads is a gross
    error: velocity times a factor uniform in ``outlier_velocity`` (lost counts), current times a
    factor uniform in ``outlier_current`` (spikes). Both are one-sided, so they bias least
    squares.
    """

    velocity_std: float = 0.0
    velocity_rel: float = 0.0
    current_std: float = 0.0
    outlier_fraction: float = 0.0
    outlier_velocity: tuple[float, float] = (0.3, 0.8)
    outlier_current: tuple[float, float] = (1.3, 2.0)


@dataclass
class Fault:
    """An injected fault (see :meth:`SimulatedArm.inject`)."""

    kind: str
    module: int | None = None
    at: float = 0.0
    count: int | None = None
    probability: float = 1.0
    delay: float = 0.0
    also_correct: bool = False
    flags: int = 0
    offset: float = 0.0
    hits: int = 0

    def active(self, t: float) -> bool:
        return t >= self.at and (self.count is None or self.hits < self.count)


FAULT_KINDS = (
    "drop",  # replies of the module are not sent
    "delay",  # replies are sent `delay` s late
    "corrupt_byte1",  # reply with a wrong byte 1 (instead of, or with also_correct before, the right one)
    "corrupt_id",  # reply under the id of another module
    "silent",  # from `at` on the module neither receives nor answers
    "error",  # the module sets ERROR (| flags) and halts
    "powerfault",  # ERROR | POWERFAULT | HALTED, cleared only by power_cycle()
    "halt",  # the module halts by itself (HALTED without ERROR, e.g. an emergency-stop input)
    "bus_error",  # an error frame appears on the bus at `at`
    "bias",  # from `at` the module reports its position `offset` rad off (an encoder slip or jump)
    "stall",  # from `at` the module acknowledges motion commands but stands still (a seized joint)
)


@dataclass
class SimModule:
    """One simulated module's registers and state."""

    module: int
    joint: int
    kind: str
    serial: int
    version: int
    min_pos: float
    max_pos: float
    max_vel: float
    max_acc: float
    max_cur: float
    ramp_vel: float
    ramp_acc: float
    state: int = S.HOME_OK
    """The state word as an int (:class:`State` bits; :meth:`SimulatedArm.state` gives flags)."""
    config: int = 0
    setup: int = 0
    command: ModuleCommand = field(default_factory=ModuleCommand)
    homing: bool = False
    silent: bool = False
    watchdog_ns: int | None = None  # time of the last refresh while enabled

    @property
    def watchdog_enabled(self) -> bool:
        return bool(self.config & Config.WATCHDOG_ENABLE)

    @property
    def halted(self) -> bool:
        return bool(self.state & S.HALTED)


@dataclass(frozen=True)
class SimFrame:
    """A frame the arm received (``rx``) or sent (``tx``), with its virtual time and a note."""

    t_ns: int
    direction: str
    can_id: int
    data: bytes
    note: str = ""


class SimulatedArm:
    """Simulated PowerCube modules of ``robot`` on a python-can bus.

    Args:
        robot: the arm (joint limits, actuator limits and, by default, motor parameters).
        bus: an open python-can bus for the arm's side; default: ``can.Bus(interface, channel)``.
        channel, interface: used when ``bus`` is None (``interface`` default ``"virtual"``).
        clock: a :class:`SimClock` to run in virtual time; None to run in real time
            (:meth:`start`).
        module_ids: the module id of each joint (default 1..6).
        backend: the physics (default :class:`~cubearm.can.plant_backend.PowerCubeBackend` of
            ``robot``: the rigid-body arm with the modules' ramp generators, servos and
            thresholds, and current mode).
        q0: initial joint positions, rad (default zeros).
        module_latency, latency_jitter: module processing time of a request and its standard
            deviation (Gaussian, clipped at zero), s.
        host_latency: host adapter delay of each frame, each way, s.
        bit_rate: bits per second on the wire.
        watchdog_timeout: s without a refresh before a module with the watchdog enabled halts.
        position_resolution: position quantisation of replies, rad (the paper: about 0.02 deg).
        noise: :class:`SensorNoise` of velocity and current reads.
        start_halted: modules start HALTED (as after power-up; the driver must RESET them).
        seed: seed of every random draw (jitter, noise, fault probabilities).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        bus: can.BusABC | None = None,
        channel: Any = None,
        interface: str = "virtual",
        clock: SimClock | None = None,
        module_ids: Sequence[int] | None = None,
        backend: PhysicsBackend | None = None,
        q0: ArrayLike | None = None,
        module_latency: float = 518e-6,
        latency_jitter: float = 10e-6,
        host_latency: float = 100e-6,
        bit_rate: float = 1e6,
        watchdog_timeout: float = 0.05,
        position_resolution: float = math.radians(0.02),
        noise: SensorNoise | None = None,
        start_halted: bool = False,
        seed: int = 0,
    ) -> None:
        require_motor_model(robot)
        self.robot = robot
        if bus is None:
            if channel is None:
                raise InputError("give the arm a bus or a channel")
            bus = can.Bus(interface=interface, channel=channel)
            self._own_bus = True
        else:
            self._own_bus = False
        self.bus = bus
        ids = list(module_ids) if module_ids is not None else list(range(1, robot.dof + 1))
        if len(ids) != robot.dof or len(set(ids)) != len(ids) or not all(i in P.MODULE_IDS for i in ids):
            raise InputError(f"module_ids: expected {robot.dof} distinct ids in 1..31 (one per joint), got {ids}")
        self.module_ids = ids
        if backend is None:
            from .plant_backend import PowerCubeBackend

            backend = PowerCubeBackend(robot, seed=seed)
        self.backend: PhysicsBackend = backend
        self.module_latency = float(module_latency)
        self.latency_jitter = float(latency_jitter)
        self.host_latency = float(host_latency)
        self.bit_rate = float(bit_rate)
        self.watchdog_timeout = float(watchdog_timeout)
        self.position_resolution = float(position_resolution)
        self.noise = noise if noise is not None else SensorNoise()
        self.rng = np.random.default_rng(seed)
        self.frames: list[SimFrame] = []
        self.faults: list[Fault] = []
        self.clock = clock
        self._lock = threading.RLock()
        self._heap: list[tuple[int, int, str, Any]] = []
        self._seq = itertools.count()
        self._wire: list[tuple[int, int, int, Frame, str]] = []  # (ready, id, seq, frame, dest)
        self._wire_busy = 0
        self._wire_token = 0
        self._wire_at: int | None = None
        self._t = clock.now_ns() if clock is not None else 0
        self._t0_wall: int | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

        vmax, amax, imax = robot.actuator("max_velocity"), robot.actuator("max_acceleration"), robot.actuator("max_current")
        kinds = robot.modules
        self.modules: dict[int, SimModule] = {}
        for j, m in enumerate(ids):
            self.modules[m] = SimModule(
                module=m,
                joint=j,
                kind=kinds[j],
                serial=10000 + 100 * j + m,
                version=HW_VERSION.get(kinds[j], 4614),
                min_pos=P.to_f32(robot.q_min[j]),
                max_pos=P.to_f32(robot.q_max[j]),
                max_vel=P.to_f32(vmax[j]),
                max_acc=P.to_f32(amax[j]),
                max_cur=P.to_f32(imax[j]),
                ramp_vel=P.to_f32(0.5 * vmax[j]),
                ramp_acc=P.to_f32(0.5 * amax[j]),
                state=S.HOME_OK | (S.HALTED if start_halted else 0),
            )
        q_init = np.zeros(robot.dof) if q0 is None else np.asarray(q0, dtype=float).reshape(robot.dof)
        self.backend.reset(self._t * 1e-9, q_init)
        self.q = q_init.copy()
        self.qd = np.zeros(robot.dof)
        self.current = np.zeros(robot.dof)
        self._phys_t = self._t
        if clock is not None:
            clock.attach(self)

    # -- public state ---------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The arm's time, s (virtual with a SimClock)."""
        return self._t * 1e-9

    def module(self, module_id: int) -> SimModule:
        return self.modules[module_id]

    def state(self, module_id: int) -> State:
        """The module's state word as :class:`State` flags."""
        return State(self.modules[module_id].state)

    def all_halted(self) -> bool:
        return all(m.halted for m in self.modules.values())

    def positions(self) -> np.ndarray:
        return self.q.copy()

    def frames_of(self, direction: str) -> list[SimFrame]:
        return [f for f in self.frames if f.direction == direction]

    # -- faults ---------------------------------------------------------------------------------
    def inject(self, kind: str, module: int | None = None, *, at: float = 0.0, **kw: Any) -> Fault:
        """Injects a fault from time ``at`` (s, arm time); see :data:`FAULT_KINDS`. Keyword
        arguments: ``count`` (replies affected; None for all), ``probability`` (per reply),
        ``delay`` (s, for ``delay``), ``also_correct`` (corrupt: send the right reply after the
        corrupted one), ``flags`` (extra State bits for ``error``), ``offset`` (rad, for
        ``bias``)."""
        if kind not in FAULT_KINDS:
            raise InputError(f"fault kind {kind!r} unknown; known: {', '.join(FAULT_KINDS)}")
        if kind != "bus_error" and module not in self.modules:
            raise InputError(f"fault {kind!r} needs one of the module ids {self.module_ids}, got {module!r}")
        f = Fault(kind, module, at, **kw)
        with self._lock:
            self.faults.append(f)
            if kind in ("silent", "error", "powerfault", "halt", "bus_error", "stall"):
                self._push(max(self._t, int(round(at * 1e9))), "fault", f)
        return f

    def power_cycle(self, module_id: int) -> None:
        """Clears every flag (as switching the module off and on): HALTED, not homed."""
        with self._lock:
            m = self.modules[module_id]
            m.state = S.HALTED
            m.config = 0
            m.watchdog_ns = None
            m.silent = False
            m.command = ModuleCommand("hold")

    # -- event machinery ------------------------------------------------------------------------
    def _push(self, t_ns: int, kind: str, payload: Any) -> None:
        heapq.heappush(self._heap, (t_ns, next(self._seq), kind, payload))

    def next_event_ns(self) -> int | None:
        with self._lock:
            return self._heap[0][0] if self._heap else None

    def pump(self, t_ns: int, first: can.Message | None = None) -> None:
        """Handles every frame on the bus and every event up to time ``t_ns``."""
        with self._lock:
            if t_ns > self._t:
                self._t = t_ns
            if first is not None:
                self._host_frame(first)
            while True:
                msg = poll(self.bus)
                if msg is None:
                    break
                self._host_frame(msg)
            while self._heap and self._heap[0][0] <= self._t:
                t, _, kind, payload = heapq.heappop(self._heap)
                getattr(self, f"_ev_{kind}")(t, payload)

    def _host_frame(self, msg: can.Message) -> None:
        frame = Frame(msg.arbitration_id & 0x7FF, bytes(msg.data[: msg.dlc]))
        if msg.is_error_frame or msg.is_extended_id or msg.is_remote_frame:
            self.frames.append(SimFrame(self._t, "rx", frame.can_id, frame.data, "ignored"))
            return
        self.frames.append(SimFrame(self._t, "rx", frame.can_id, frame.data))
        self._enqueue_wire(self._t + _ns(self.host_latency), frame, "modules")

    def _enqueue_wire(self, ready_ns: int, frame: Frame, dest: str) -> None:
        self._wire.append((ready_ns, frame.can_id, next(self._seq), frame, dest))
        self._kick_wire(max(ready_ns, self._wire_busy))

    def _kick_wire(self, t_ns: int) -> None:
        if self._wire_at is not None and self._wire_at <= t_ns:
            return
        self._wire_token += 1
        self._wire_at = t_ns
        self._push(t_ns, "wire", self._wire_token)

    def _ev_wire(self, t: int, token: int) -> None:
        if token != self._wire_token:
            return
        self._wire_at = None
        if not self._wire:
            return
        if self._wire_busy > t:
            self._kick_wire(self._wire_busy)
            return
        ready = [w for w in self._wire if w[0] <= t]
        if not ready:
            self._kick_wire(min(w[0] for w in self._wire))
            return
        w = min(ready, key=lambda x: (x[1], x[2]))  # arbitration: lowest identifier first
        self._wire.remove(w)
        _, _, _, frame, dest = w
        end = t + _ns(frame_bits(frame.dlc) / self.bit_rate)
        self._wire_busy = end
        self._push(end, "transmitted", (frame, dest))
        if self._wire:
            self._kick_wire(end)

    def _ev_transmitted(self, t: int, payload: tuple[Frame, str]) -> None:
        frame, dest = payload
        if dest == "host":
            self._push(t + _ns(self.host_latency), "to_host", frame)
        else:
            self._module_frame(t, frame)

    def _ev_to_host(self, t: int, frame: Frame | can.Message) -> None:
        if isinstance(frame, can.Message):  # an error frame
            self.frames.append(SimFrame(t, "tx", frame.arbitration_id, bytes(frame.data), "error frame"))
            self._send(frame)
            return
        self.frames.append(SimFrame(t, "tx", frame.can_id, frame.data))
        self._send(can.Message(arbitration_id=frame.can_id, data=frame.data, is_extended_id=False))

    def _send(self, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
        except can.CanError:
            pass

    def _ev_reply(self, t: int, frame: Frame) -> None:
        self._enqueue_wire(t, frame, "host")

    def _ev_watchdog(self, t: int, payload: tuple[int, int]) -> None:
        mid, stamp = payload
        m = self.modules[mid]
        if m.watchdog_enabled and m.watchdog_ns == stamp and not m.state & S.COMM_ERROR:
            self._advance(t)
            m.state |= S.ERROR | S.COMM_ERROR | S.HALTED
            m.command = ModuleCommand("halt", acceleration=m.max_acc)
            self.frames.append(SimFrame(t, "event", 0, b"", f"module {mid}: watchdog timeout, halted"))

    def _ev_fault(self, t: int, f: Fault) -> None:
        self._advance(t)
        if f.kind == "bus_error":
            err = can.Message(arbitration_id=0, is_error_frame=True, data=bytes(8), is_extended_id=False)
            self._ev_to_host(t, err)
            return
        m = self.modules[f.module]  # type: ignore[index]
        if f.kind == "silent":
            m.silent = True
        elif f.kind == "error":
            m.state |= S.ERROR | S.HALTED | int(f.flags)
            m.command = ModuleCommand("halt", acceleration=m.max_acc)
        elif f.kind == "powerfault":
            m.state |= S.ERROR | S.POWERFAULT | S.HALTED
            m.command = ModuleCommand("halt", acceleration=m.max_acc)
        elif f.kind == "halt":
            m.state |= S.HALTED
            m.command = ModuleCommand("halt", acceleration=m.max_acc)
        elif f.kind == "stall":
            m.command = ModuleCommand("brake", acceleration=m.max_acc)
        self.frames.append(SimFrame(t, "event", 0, b"", f"module {f.module}: fault {f.kind}"))

    # -- physics --------------------------------------------------------------------------------
    def _advance(self, t: int) -> None:
        if t <= self._phys_t:
            return
        cmds = [self.modules[m].command for m in self.module_ids]
        q, qd, cur = self.backend.step(t * 1e-9, cmds)
        self._phys_t = t
        self.q, self.qd, self.current = np.asarray(q), np.asarray(qd), np.asarray(cur)
        for mid in self.module_ids:
            m = self.modules[mid]
            j = m.joint
            p = float(self.q[j])
            if (p < m.min_pos - 1e-6 or p > m.max_pos + 1e-6) and not m.state & S.BEYOND_SOFT:
                m.state |= S.ERROR | S.BEYOND_SOFT | S.HALTED
                m.command = ModuleCommand("halt", acceleration=m.max_acc)
            c = m.command
            if m.homing and c.mode == "ramp" and self._ramp_ended(j, c):
                m.homing = False
                m.state |= S.HOME_OK

    def _set_point(self, j: int) -> tuple[float, float]:
        """Module ``j``'s profile set-point (position, velocity): its ramp generator's where the
        physics has one (a servo never stands exactly still), else the joint's own state."""
        sp = getattr(self.backend, "setpoint", None)
        if sp is not None:
            return float(sp[j]), float(self.backend.setpoint_velocity[j])  # type: ignore[attr-defined]
        return float(self.q[j]), float(self.qd[j])

    def _ramp_ended(self, j: int, c: ModuleCommand) -> bool:
        p, v = self._set_point(j)
        return abs(p - c.target) <= 1e-9 and v == 0.0

    def _state_word(self, m: SimModule) -> int:
        s = m.state & ~_MOTION_FLAGS
        j = m.joint
        _, v = self._set_point(j)
        if abs(v) > 1e-9:
            s |= S.MOTION
        c = m.command
        if c.mode == "ramp":
            if self._ramp_ended(j, c):
                s |= S.RAMP_END
            else:
                a = float(getattr(self.backend, "qdd", np.zeros(self.robot.dof))[j])
                if abs(a) < 1e-9:
                    s |= S.RAMP_STEADY
                elif a * v > 0:
                    s |= S.RAMP_ACC
                else:
                    s |= S.RAMP_DEC
        return s

    def _active(self, kind: str, module: int) -> list[Fault]:
        ts = self._t * 1e-9
        return [f for f in self.faults if f.kind == kind and f.module == module and f.active(ts)]

    def _position(self, j: int) -> float:
        p = float(self.q[j]) + sum(f.offset for f in self._active("bias", self.module_ids[j]))
        r = self.position_resolution
        return round(p / r) * r if r > 0 else p

    def _noisy_velocity(self, j: int) -> float:
        v = float(self.qd[j])
        n = self.noise
        if n.velocity_std or n.velocity_rel:
            v += self.rng.normal(0.0, n.velocity_std + n.velocity_rel * abs(v))
        if n.outlier_fraction and self.rng.random() < n.outlier_fraction:
            v *= self.rng.uniform(*n.outlier_velocity)
        return v

    def _noisy_current(self, j: int) -> float:
        i = float(self.current[j])
        n = self.noise
        if n.current_std:
            i += self.rng.normal(0.0, n.current_std)
        if n.outlier_fraction and self.rng.random() < n.outlier_fraction:
            i *= self.rng.uniform(*n.outlier_current)
        return i

    # -- the modules ----------------------------------------------------------------------------
    def _module_frame(self, t: int, frame: Frame) -> None:
        cid, d = frame.can_id, frame.data
        if cid == P.BROADCAST_ID:
            if d[:1] == bytes([Cmd.WATCHDOG]):
                for m in self.modules.values():
                    if not m.silent and m.watchdog_enabled:
                        self._refresh(t, m)
            return
        mid = P.module_of(cid)
        if mid is None or mid not in self.modules or not d:
            return
        m = self.modules[mid]
        if m.silent or cid - mid not in (P.GET_BASE, P.SET_BASE):
            return
        self._advance(t)
        replies = self._handle(t, m, cid - mid == P.GET_BASE, d)
        for r in replies:
            self._schedule_reply(t, m, r)

    def _refresh(self, t: int, m: SimModule) -> None:
        m.watchdog_ns = t
        self._push(t + _ns(self.watchdog_timeout), "watchdog", (m.module, t))

    def _schedule_reply(self, t: int, m: SimModule, frame: Frame) -> None:
        delay = self.module_latency
        if self.latency_jitter > 0:
            delay = max(0.0, delay + float(self.rng.normal(0.0, self.latency_jitter)))
        out: list[tuple[float, Frame]] = [(delay, frame)]
        ts = t * 1e-9
        for f in self.faults:
            if f.module != m.module or not f.active(ts):
                continue
            if f.kind not in ("drop", "delay", "corrupt_byte1", "corrupt_id"):
                continue
            if f.probability < 1.0 and self.rng.random() >= f.probability:
                continue
            f.hits += 1
            if f.kind == "drop":
                self.frames.append(SimFrame(t, "event", frame.can_id, frame.data, f"module {m.module}: reply dropped"))
                return
            if f.kind == "delay":
                out = [(dl + f.delay, fr) for dl, fr in out]
            elif f.kind == "corrupt_byte1":
                d = bytearray(frame.data)
                if len(d) > 1:
                    d[1] ^= 0x01
                else:
                    d.append(0xFF)
                    d[0] ^= 0x40
                bad = Frame(frame.can_id, bytes(d))
                out = [(delay, bad)] + ([(delay + 1e-6, frame)] if f.also_correct else [])
            elif f.kind == "corrupt_id":
                other = P.ACK_BASE + (m.module % 31) + 1
                bad = Frame(other, frame.data)
                out = [(delay, bad)] + ([(delay + 1e-6, frame)] if f.also_correct else [])
            break
        for dl, fr in out:
            self._push(t + _ns(dl), "reply", fr)

    def _handle(self, t: int, m: SimModule, is_get: bool, d: bytes) -> list[Frame]:
        mid, j = m.module, m.joint
        if is_get:
            if d[0] != Cmd.GETPARAM or len(d) < 2:
                return []
            try:
                p = Param(d[1])
            except ValueError:
                return []  # unknown parameter: no answer
            return [P.param_reply(mid, p, self._get(m, p))]
        cmd = d[0]
        if cmd == Cmd.RESET:
            if m.state & S.POWERFAULT:
                m.state |= S.ERROR | S.HALTED
            else:
                m.state &= ~(S.ERROR | S.HALTED | S.BEYOND_SOFT | S.COMM_ERROR | S.BEYOND_HARD)
                if m.watchdog_enabled:
                    self._refresh(t, m)
            m.command = ModuleCommand("brake", acceleration=m.max_acc)
            m.homing = False
            return [P.ack(mid, d)]
        if cmd == Cmd.HALT:
            m.state |= S.HALTED
            m.command = ModuleCommand("halt", acceleration=m.max_acc)
            m.homing = False
            return [P.ack(mid, d)]
        if cmd == Cmd.HOME:
            if not m.state & _FAULT_FLAGS:
                m.state &= ~S.HOME_OK
                m.homing = True
                m.command = ModuleCommand("ramp", target=0.0, velocity=0.2 * m.max_vel, acceleration=0.5 * m.max_acc)
            return [P.ack(mid, d)]
        if cmd == Cmd.SETPARAM and len(d) >= 6:
            try:
                p = Param(d[1])
            except ValueError:
                return []
            self._set(t, m, p, d)
            return [P.ack(mid, d)]
        if cmd == Cmd.SETMOVE and len(d) >= 6:
            try:
                mo = Motion(d[1])
            except ValueError:
                return []
            value = P.decode_f32(d)
            ms = P.decode_u16(d, 6) if mo in P.STEP_MOTIONS and len(d) >= 8 else 0
            self._motion(t, m, mo, value, ms)
            if mo in P.EXTENDED_MOTIONS:
                return [P.ext_reply(mid, mo, self._position(j), P.short_state(self._state_word(m)), 0)]
            return [P.ack(mid, d)]
        if cmd in (Cmd.RECALCPID, Cmd.SAVEPOS, Cmd.STARTMOVE, Cmd.SAVEPARAMS, Cmd.WATCHDOG):
            return [P.ack(mid, d)]
        return []

    def _get(self, m: SimModule, p: Param) -> Any:
        j = m.joint
        if p == Param.ACT_STATE:
            return int(self._state_word(m))
        if p == Param.ACT_CONFIG:
            return m.config
        if p == Param.ACT_FPOS:
            return self._position(j)
        if p == Param.ACT_FDELTAPOS:
            return 0.0
        if p == Param.ACT_FVEL:
            return self._noisy_velocity(j)
        if p == Param.ACT_FCUR:
            return self._noisy_current(j)
        if p == Param.ACT_FPOSSTATEDIO:
            return (self._position(j), int(P.short_state(self._state_word(m))), 0)
        return {
            Param.ACT_FMINPOS: m.min_pos,
            Param.ACT_FMAXPOS: m.max_pos,
            Param.ACT_FMAXVEL: m.max_vel,
            Param.ACT_FMAXACC: m.max_acc,
            Param.ACT_FRAMPVEL: m.ramp_vel,
            Param.ACT_FRAMPACC: m.ramp_acc,
            Param.DEF_SERIALNO: m.serial,
            Param.DEF_VERSION: m.version,
            Param.DEF_SETUP: m.setup,
        }[p]

    def _set(self, t: int, m: SimModule, p: Param, d: bytes) -> None:
        kind = P.PARAM_TYPE[p]
        if kind == "u32":
            v = P.decode_u32(d)
            if p == Param.ACT_CONFIG:
                was = m.watchdog_enabled
                m.config = v
                if m.watchdog_enabled and not was:
                    self._refresh(t, m)
                elif not m.watchdog_enabled:
                    m.watchdog_ns = None
            elif p == Param.DEF_SETUP:
                m.setup = v
            return
        if kind != "f32":
            return
        x = P.decode_f32(d)
        if p == Param.ACT_FRAMPVEL:
            m.ramp_vel = min(abs(x), m.max_vel)
        elif p == Param.ACT_FRAMPACC:
            m.ramp_acc = min(abs(x), m.max_acc)
        elif p == Param.ACT_FMINPOS:
            m.min_pos = x
        elif p == Param.ACT_FMAXPOS:
            m.max_pos = x
        elif p == Param.ACT_FMAXVEL:
            m.max_vel = min(abs(x), P.to_f32(self.robot.actuator("max_velocity")[m.joint]))
        elif p == Param.ACT_FMAXACC:
            m.max_acc = min(abs(x), P.to_f32(self.robot.actuator("max_acceleration")[m.joint]))

    def _motion(self, t: int, m: SimModule, mo: Motion, value: float, ms: int) -> None:
        if m.state & _FAULT_FLAGS:
            return  # acknowledged, not executed: only RESET resumes motion
        if self._active("stall", m.module):
            return  # acknowledged, and the joint does not move (no fault bit: only the position tells)
        m.homing = False
        if mo in (Motion.FRAMP, Motion.FRAMP_EXT, Motion.FSTEP, Motion.FSTEP_EXT):
            if value < m.min_pos or value > m.max_pos:
                m.state |= S.ERROR | S.BEYOND_SOFT | S.HALTED
                m.command = ModuleCommand("halt", acceleration=m.max_acc)
                return
            if mo in (Motion.FRAMP, Motion.FRAMP_EXT):
                m.command = ModuleCommand("ramp", target=value, velocity=m.ramp_vel, acceleration=m.ramp_acc)
            else:
                m.command = ModuleCommand("step", target=value, step_end=t * 1e-9 + ms * 1e-3)
        elif mo in (Motion.FVEL, Motion.FVEL_EXT):
            v = max(-m.max_vel, min(m.max_vel, value))
            m.command = ModuleCommand("velocity", velocity=v, acceleration=m.ramp_acc)
        elif mo in (Motion.FCUR, Motion.FCUR_EXT):
            i = max(-m.max_cur, min(m.max_cur, value))
            m.command = ModuleCommand("current", current=i)

    # -- running in real time -------------------------------------------------------------------
    def start(self) -> "SimulatedArm":
        """Runs the arm in a thread in real time (no SimClock)."""
        if self.clock is not None:
            raise RuntimeError("this arm runs on a SimClock; it needs no thread")
        if self._thread is not None:
            return self
        self._stop.clear()
        self._t0_wall = time.perf_counter_ns() - self._t
        self._thread = threading.Thread(target=self._run, name="SimulatedArm", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        assert self._t0_wall is not None
        while not self._stop.is_set():
            now = time.perf_counter_ns() - self._t0_wall
            nxt = self.next_event_ns()
            wait = 0.002 if nxt is None else min(0.002, max(0.0, (nxt - now) * 1e-9))
            try:
                msg = self.bus.recv(wait)
            except can.CanError:
                msg = None
            self.pump(time.perf_counter_ns() - self._t0_wall, msg)

    def stop(self) -> None:
        """Stops the real-time thread (if any)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def close(self) -> None:
        self.stop()
        if self.clock is not None:
            self.clock.detach(self)
        if self._own_bus:
            self.bus.shutdown()

    def __enter__(self) -> "SimulatedArm":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _ns(seconds: float) -> int:
    return int(round(seconds * 1e9))


_channel_counter = itertools.count()


def simulated_bus(
    robot: Robot,
    *,
    simulated_clock: bool = True,
    channel: str | None = None,
    driver_kwargs: dict[str, Any] | None = None,
    **arm_kwargs: Any,
) -> tuple["PowerCubeBus", SimulatedArm]:
    """A :class:`~cubearm.can.driver.PowerCubeBus` connected to a new :class:`SimulatedArm`
    over a fresh python-can ``virtual`` channel: virtual time (:class:`SimClock`) by default,
    else real time (the arm runs in a thread; call ``arm.close()`` when done)."""
    from .driver import PowerCubeBus

    ch = channel if channel is not None else f"cubearm-sim-{next(_channel_counter)}-{id(robot):x}"
    clock = SimClock() if simulated_clock else None
    arm = SimulatedArm(robot, channel=ch, clock=clock, **arm_kwargs)
    host = can.Bus(interface="virtual", channel=ch)
    kw = dict(driver_kwargs or {})
    kw.setdefault("own_bus", True)
    if clock is not None:
        kw.setdefault("clock", clock)
    driver = PowerCubeBus(host, **kw)
    if clock is None:
        arm.start()
    return driver, arm


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cubearm.can``: be the arm on a bus in real time until Ctrl-C / SIGTERM."""
    ap = argparse.ArgumentParser(prog="python -m cubearm.can", description=__doc__.split("\n")[0])
    ap.add_argument("--interface", default="udp_multicast", help="python-can interface (udp_multicast, socketcan, ...)")
    ap.add_argument("--channel", default="239.74.163.2", help="channel (multicast group, vcan0, ...)")
    ap.add_argument("--robot", default="powercube6", help="built-in robot name or robot file")
    ap.add_argument("--ids", default=None, help="module id of each joint, comma separated (default 1..dof)")
    ap.add_argument("--latency", type=float, default=518e-6, help="module reply latency, s")
    ap.add_argument("--watchdog-timeout", type=float, default=0.05, help="watchdog timeout, s")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    from ..errors import CubearmError
    from ..identify import parse_ids

    try:  # a user's mistake is one line, no traceback
        robot = Robot.load(args.robot)
        require_motor_model(robot)
        ids = parse_ids(args.ids, robot.dof) if args.ids else None  # one per joint
    except CubearmError as e:
        print(f"python -m cubearm.can: error: {e}", file=sys.stderr)
        return 2
    bus = can.Bus(interface=args.interface, channel=args.channel)
    arm = SimulatedArm(
        robot, bus=bus, module_ids=ids, module_latency=args.latency, watchdog_timeout=args.watchdog_timeout, seed=args.seed
    )
    arm.start()
    print(f"simulated {robot.name} on {args.interface}:{args.channel}, modules {arm.module_ids}; Ctrl-C stops", flush=True)

    def _term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        arm.close()
        bus.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

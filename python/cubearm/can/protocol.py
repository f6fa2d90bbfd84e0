"""PowerCube (M5) CAN frames: pure encode / decode functions, no I/O.

Byte layouts follow ``powercube-protocol.md`` (the project's protocol facts):

==================  ==============  =============================================  ===
frame               identifier      payload                                        DLC
==================  ==============  =============================================  ===
read (GET)          0x0C0 + id      ``[0x0A, par]``                                2
write float / u32   0x0E0 + id      ``[0x08, par, 4 data bytes]``                  6
plain command       0x0E0 + id      ``[cmd]`` (RESET 0x00, HOME 0x01, HALT 0x02)   1
watchdog refresh    0x100           ``[0x07, 0x00]`` (broadcast, no reply)         2
FRAMP / FRAMP_EXT   0x0E0 + id      ``[0x0B, 0x04 / 0x0E, f32 pos]``               6
FSTEP / FSTEP_EXT   0x0E0 + id      ``[0x0B, 0x06 / 0x10, f32 pos, u16 ms]``       8
FVEL / FVEL_EXT     0x0E0 + id      ``[0x0B, 0x07 / 0x11, f32 vel]``               6
FCUR / FCUR_EXT     0x0E0 + id      ``[0x0B, 0x08 / 0x12, f32 current]``           6
reply (ACK)         0x0A0 + id      echoes bytes 0-1 of the request, then data     *
extended reply      0x0A0 + id      ``[0x0B, motion, f32 pos, state byte, dio]``   8
==================  ==============  =============================================  ===

All data are little-endian (IEEE float32, int32, uint16, uint32). A reply is matched on its
identifier, byte 0 and byte 1 (:class:`ReplyMatch`); plain-command replies only on byte 0.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import IntEnum, IntFlag
from typing import Any

from ..errors import InputError

# -- identifiers --------------------------------------------------------------------------------
GET_BASE = 0x0C0
"""Read requests: 0x0C0 + module id."""
SET_BASE = 0x0E0
"""Writes and motion commands: 0x0E0 + module id."""
ACK_BASE = 0x0A0
"""Every reply: 0x0A0 + module id."""
STATE_BASE = 0x060
"""Unsolicited state messages: 0x060 + module id."""
BROADCAST_ID = 0x100
"""Broadcast to all modules, ``[cmd, param]``, never answered."""

MODULE_IDS = range(1, 32)
"""Valid module ids."""

ACK_FILLER = 0x64
"""Third byte of set-param / plain-command / simple-motion acks (RobWork shows 0x64; *unsure*
on hardware, so no reader depends on it)."""


class Cmd(IntEnum):
    """Command ids (byte 0)."""

    RESET = 0x00
    HOME = 0x01
    HALT = 0x02
    WATCHDOG = 0x07
    SETPARAM = 0x08
    RECALCPID = 0x09
    GETPARAM = 0x0A
    SETMOVE = 0x0B
    SAVEPOS = 0x0E
    STARTMOVE = 0x0F
    SAVEPARAMS = 0x10


class Motion(IntEnum):
    """Motion ids (byte 1 after SETMOVE). The ``_EXT`` forms reply with position and state."""

    FRAMP = 0x04
    FSTEP = 0x06
    FVEL = 0x07
    FCUR = 0x08
    FRAMP_EXT = 0x0E
    FSTEP_EXT = 0x10
    FVEL_EXT = 0x11
    FCUR_EXT = 0x12


EXTENDED_MOTIONS = frozenset({Motion.FRAMP_EXT, Motion.FSTEP_EXT, Motion.FVEL_EXT, Motion.FCUR_EXT})
STEP_MOTIONS = frozenset({Motion.FSTEP, Motion.FSTEP_EXT})


class Param(IntEnum):
    """Parameter ids (byte 1 after SETPARAM / GETPARAM)."""

    DEF_SERIALNO = 0x1A
    DEF_VERSION = 0x1D
    ACT_STATE = 0x27
    ACT_CONFIG = 0x39
    ACT_FPOS = 0x3C
    ACT_FDELTAPOS = 0x3F
    ACT_FVEL = 0x41
    ACT_FMINPOS = 0x45
    ACT_FMAXPOS = 0x46
    ACT_FMAXVEL = 0x48
    ACT_FMAXACC = 0x4A
    ACT_FCUR = 0x4D
    ACT_FRAMPVEL = 0x4F
    ACT_FRAMPACC = 0x50
    DEF_SETUP = 0x58
    ACT_FPOSSTATEDIO = 0x62


PARAM_TYPE: dict[Param, str] = {
    Param.DEF_SERIALNO: "u32",
    Param.DEF_VERSION: "u16",
    Param.ACT_STATE: "u32",
    Param.ACT_CONFIG: "u32",
    Param.ACT_FPOS: "f32",
    Param.ACT_FDELTAPOS: "f32",
    Param.ACT_FVEL: "f32",
    Param.ACT_FMINPOS: "f32",
    Param.ACT_FMAXPOS: "f32",
    Param.ACT_FMAXVEL: "f32",
    Param.ACT_FMAXACC: "f32",
    Param.ACT_FCUR: "f32",
    Param.ACT_FRAMPVEL: "f32",
    Param.ACT_FRAMPACC: "f32",
    Param.DEF_SETUP: "u32",
    Param.ACT_FPOSSTATEDIO: "posstatedio",
}
"""Data type of each parameter: ``f32``, ``u32``, ``u16`` or ``posstatedio`` (f32 position +
state byte + dio byte)."""


class State(IntFlag):
    """The module state word (ACT_STATE, u32)."""

    ERROR = 0x1
    HOME_OK = 0x2
    HALTED = 0x4
    POWERFAULT = 0x8
    TOW_ERROR = 0x10
    COMM_ERROR = 0x20
    SWR = 0x40
    SW1 = 0x80
    SW2 = 0x100
    BRAKEACTIVE = 0x200
    CURLIMIT = 0x400
    MOTION = 0x800
    RAMP_ACC = 0x1000
    RAMP_STEADY = 0x2000
    RAMP_DEC = 0x4000
    RAMP_END = 0x8000
    INPROGRESS = 0x10000
    FULLBUFFER = 0x20000
    POW_VOLT_ERR = 0x40000
    POW_FET_TEMP = 0x80000
    POW_WDG_TEMP = 0x100000
    POW_SHORTCUR = 0x200000
    POW_HALLERR = 0x400000
    POW_INTEGRALERR = 0x800000
    CPU_OVERLOAD = 0x1000000
    BEYOND_HARD = 0x2000000
    BEYOND_SOFT = 0x4000000
    LOGIC_VOLT = 0x8000000


FAULT_STATES = State.ERROR | State.HALTED | State.POWERFAULT
"""State bits that stop a control run."""


class ShortState(IntFlag):
    """The short state byte of extended replies (bits 0..7)."""

    ERROR = 0x01
    SWR = 0x02
    SW1 = 0x04
    SW2 = 0x08
    MOTION = 0x10
    RAMP_END = 0x20
    INPROGRESS = 0x40
    FULLBUFFER = 0x80


_SHORT_FROM_STATE = (
    (State.ERROR, ShortState.ERROR),
    (State.SWR, ShortState.SWR),
    (State.SW1, ShortState.SW1),
    (State.SW2, ShortState.SW2),
    (State.MOTION, ShortState.MOTION),
    (State.RAMP_END, ShortState.RAMP_END),
    (State.INPROGRESS, ShortState.INPROGRESS),
    (State.FULLBUFFER, ShortState.FULLBUFFER),
)


def short_state(state: int) -> ShortState:
    """The short state byte a module reports for its state word."""
    s = ShortState(0)
    for full, short in _SHORT_FROM_STATE:
        if state & full:
            s |= short
    return s


class Config(IntFlag):
    """ACT_CONFIG bits this project uses."""

    WATCHDOG_ENABLE = 0x01000000
    DISABLE_ACK = 0x04000000
    SYNC_MOTION = 0x08000000


def flag_names(flags: int, cls: type[IntFlag] = State) -> str:
    """``"ERROR|HALTED"`` for the set bits (``"none"`` when none is set)."""
    names = [m.name for m in cls if m.value & int(flags) and m.name]
    return "|".join(names) if names else "none"


# -- frames -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Frame:
    """One CAN frame: 11-bit identifier and up to 8 data bytes."""

    can_id: int
    data: bytes

    def __post_init__(self) -> None:
        if not 0 <= self.can_id <= 0x7FF:
            raise InputError(f"CAN id 0x{self.can_id:X} is not an 11-bit identifier")
        if len(self.data) > 8:
            raise InputError(f"a CAN frame holds at most 8 data bytes, got {len(self.data)}")

    @property
    def dlc(self) -> int:
        return len(self.data)

    def hex(self) -> str:
        return self.data.hex(" ")

    def __str__(self) -> str:
        return f"0x{self.can_id:03X} [{self.dlc}] {self.hex()}"


def _module(module: int) -> int:
    if isinstance(module, bool) or not isinstance(module, int) or module not in MODULE_IDS:
        raise InputError(f"module id {module!r} is not in 1..31")
    return module


def _f32(name: str, value: float) -> bytes:
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name} = {value!r} is not a finite number")
    if abs(v) > 3.4e38:
        raise InputError(f"{name} = {value!r} does not fit a float32")
    return struct.pack("<f", v)


def to_f32(value: float) -> float:
    """The float32 value nearest to ``value`` (what a module receives)."""
    return struct.unpack("<f", struct.pack("<f", float(value)))[0]


def _u32(name: str, value: int) -> bytes:
    v = int(value)
    if not 0 <= v <= 0xFFFFFFFF:
        raise InputError(f"{name} = {value!r} is not a uint32")
    return struct.pack("<I", v)


# -- encoders (host -> module) ------------------------------------------------------------------
def get_param(module: int, param: int) -> Frame:
    """Read request: GET+id ``[0x0A, par]``."""
    return Frame(GET_BASE + _module(module), bytes([Cmd.GETPARAM, int(param) & 0xFF]))


def set_param_f32(module: int, param: int, value: float) -> Frame:
    """Write a float parameter: SET+id ``[0x08, par, f32]``."""
    return Frame(
        SET_BASE + _module(module),
        bytes([Cmd.SETPARAM, int(param) & 0xFF]) + _f32(_pname(param), value),
    )


def set_param_u32(module: int, param: int, value: int) -> Frame:
    """Write a u32 parameter: SET+id ``[0x08, par, u32]``."""
    return Frame(
        SET_BASE + _module(module),
        bytes([Cmd.SETPARAM, int(param) & 0xFF]) + _u32(_pname(param), value),
    )


def set_param(module: int, param: Param, value: float) -> Frame:
    """Write a parameter with the type of :data:`PARAM_TYPE`."""
    kind = PARAM_TYPE.get(Param(param), "f32")
    if kind == "f32":
        return set_param_f32(module, param, value)
    if kind == "u32":
        return set_param_u32(module, param, int(value))
    raise InputError(f"parameter {_pname(param)} is read-only here ({kind})")


def command(module: int, cmd: Cmd) -> Frame:
    """A plain command, DLC 1: SET+id ``[cmd]``."""
    return Frame(SET_BASE + _module(module), bytes([int(cmd)]))


def reset(module: int) -> Frame:
    return command(module, Cmd.RESET)


def home(module: int) -> Frame:
    return command(module, Cmd.HOME)


def halt(module: int) -> Frame:
    return command(module, Cmd.HALT)


def watchdog_refresh() -> Frame:
    """Watchdog refresh broadcast: 0x100 ``[0x07, 0x00]``, no reply."""
    return Frame(BROADCAST_ID, bytes([Cmd.WATCHDOG, 0x00]))


def move(module: int, motion: Motion, value: float, time_ms: int | None = None) -> Frame:
    """SETMOVE+motion with a float32 value (position, velocity or current) and, for the step
    motions, a u16 time in milliseconds."""
    m = Motion(motion)
    data = bytes([Cmd.SETMOVE, m]) + _f32(m.name, value)
    if m in STEP_MOTIONS:
        if time_ms is None:
            raise InputError(f"{m.name} needs a time in ms")
        t = int(time_ms)
        if not 0 <= t <= 0xFFFF:
            raise InputError(f"{m.name} time {time_ms!r} ms is not in 0..65535")
        data += struct.pack("<H", t)
    elif time_ms is not None:
        raise InputError(f"{m.name} takes no time")
    return Frame(SET_BASE + _module(module), data)


def move_ramp(module: int, position: float) -> Frame:
    """FRAMP ``[0x0B, 0x04, f32 pos]``: ramp to ``position`` with the set ramp vel / acc."""
    return move(module, Motion.FRAMP, position)


def move_ramp_ext(module: int, position: float) -> Frame:
    """FRAMP_EXT ``[0x0B, 0x0E, f32 pos]``; the reply carries position and state."""
    return move(module, Motion.FRAMP_EXT, position)


def move_step(module: int, position: float, time_ms: int) -> Frame:
    """FSTEP ``[0x0B, 0x06, f32 pos, u16 ms]``: reach ``position`` in ``time_ms``."""
    return move(module, Motion.FSTEP, position, time_ms)


def move_step_ext(module: int, position: float, time_ms: int) -> Frame:
    return move(module, Motion.FSTEP_EXT, position, time_ms)


def move_vel(module: int, velocity: float) -> Frame:
    return move(module, Motion.FVEL, velocity)


def move_vel_ext(module: int, velocity: float) -> Frame:
    return move(module, Motion.FVEL_EXT, velocity)


def move_cur(module: int, current: float) -> Frame:
    """FCUR ``[0x0B, 0x08, f32 current]``: current mode."""
    return move(module, Motion.FCUR, current)


def move_cur_ext(module: int, current: float) -> Frame:
    """FCUR_EXT ``[0x0B, 0x12, f32 current]``; the reply carries position and state."""
    return move(module, Motion.FCUR_EXT, current)


# -- replies (module -> host), as the simulated modules build them ------------------------------
def ack(module: int, request: bytes | Frame) -> Frame:
    """The acknowledgement of a set-param, plain command or simple motion: echoes bytes 0-1
    of the request, then :data:`ACK_FILLER` (DLC 2 for a plain command, else 3)."""
    data = request.data if isinstance(request, Frame) else bytes(request)
    if len(data) == 1:
        return Frame(ACK_BASE + _module(module), bytes([data[0], ACK_FILLER]))
    return Frame(ACK_BASE + _module(module), bytes([data[0], data[1], ACK_FILLER]))


def param_reply(module: int, param: Param, value: Any) -> Frame:
    """The reply to GET ``param``: ``[0x0A, par, data]`` in the parameter's type (DLC 6; DLC 4
    for a u16; DLC 8 for ACT_FPOSSTATEDIO, where ``value`` is a (pos, state, dio) tuple)."""
    p = Param(param)
    kind = PARAM_TYPE[p]
    head = bytes([Cmd.GETPARAM, p])
    if kind == "f32":
        body = _f32(p.name, value)
    elif kind == "u32":
        body = _u32(p.name, int(value))
    elif kind == "u16":
        body = struct.pack("<H", int(value) & 0xFFFF)
    else:
        assert isinstance(value, tuple), f"{p.name}: expected (pos, state, dio)"
        pos, state, dio = value
        body = _f32(p.name, pos) + bytes([int(state) & 0xFF, int(dio) & 0xFF])
    return Frame(ACK_BASE + _module(module), head + body)


def ext_reply(module: int, motion: Motion, position: float, state: int, dio: int = 0) -> Frame:
    """The extended-motion reply ``[0x0B, motion, f32 pos, state byte, dio byte]`` (DLC 8)."""
    return Frame(
        ACK_BASE + _module(module),
        bytes([Cmd.SETMOVE, Motion(motion)])
        + _f32("position", position)
        + bytes([int(state) & 0xFF, int(dio) & 0xFF]),
    )


# -- decoders -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ExtReply:
    """Decoded extended reply (also ACT_FPOSSTATEDIO): position (rad), short state, dio byte."""

    position: float
    state: ShortState
    dio: int


def _need(data: bytes, n: int, what: str) -> None:
    if len(data) < n:
        raise InputError(f"{what}: expected at least {n} data bytes, got {len(data)} ({data.hex(' ')})")


def decode_f32(data: bytes, offset: int = 2) -> float:
    _need(data, offset + 4, "float32 reply")
    return struct.unpack_from("<f", data, offset)[0]


def decode_u32(data: bytes, offset: int = 2) -> int:
    _need(data, offset + 4, "uint32 reply")
    return struct.unpack_from("<I", data, offset)[0]


def decode_i32(data: bytes, offset: int = 2) -> int:
    _need(data, offset + 4, "int32 reply")
    return struct.unpack_from("<i", data, offset)[0]


def decode_u16(data: bytes, offset: int = 2) -> int:
    _need(data, offset + 2, "uint16 reply")
    return struct.unpack_from("<H", data, offset)[0]


def decode_ext(data: bytes) -> ExtReply:
    """Position, short state byte and dio byte of an extended reply (DLC 8)."""
    _need(data, 8, "extended reply")
    return ExtReply(struct.unpack_from("<f", data, 2)[0], ShortState(data[6]), data[7])


def decode_param(param: Param, data: bytes) -> float | int | ExtReply | State:
    """The value of a GET reply in the parameter's type; ACT_STATE as :class:`State`."""
    p = Param(param)
    kind = PARAM_TYPE[p]
    if kind == "f32":
        return decode_f32(data)
    if kind == "u16":
        return decode_u16(data)
    if kind == "posstatedio":
        return decode_ext(data)
    v = decode_u32(data)
    return State(v) if p == Param.ACT_STATE else v


def param_dlc(param: Param) -> int:
    """DLC of a GET reply for ``param``."""
    kind = PARAM_TYPE.get(Param(param), "f32")
    return {"u16": 4, "posstatedio": 8}.get(kind, 6)


@dataclass(frozen=True)
class ReplyMatch:
    """What the reply to a request looks like: identifier 0x0A0 + module, byte 0, byte 1
    (None: not checked, for plain commands) and the least DLC."""

    module: int
    byte0: int
    byte1: int | None
    min_dlc: int = 1

    @property
    def can_id(self) -> int:
        return ACK_BASE + self.module

    def matches(self, frame: Frame) -> bool:
        d = frame.data
        if frame.can_id != self.can_id or len(d) < max(self.min_dlc, 1) or d[0] != self.byte0:
            return False
        return self.byte1 is None or (len(d) > 1 and d[1] == self.byte1)

    def mismatch(self, frame: Frame) -> str:
        """Why ``frame`` is not this reply (for the log)."""
        d = frame.data
        if frame.can_id != self.can_id:
            return f"id 0x{frame.can_id:03X}, expected 0x{self.can_id:03X}"
        if not d or d[0] != self.byte0:
            return f"byte 0 {d[:1].hex() or '-'}, expected {self.byte0:02x}"
        if self.byte1 is not None and (len(d) < 2 or d[1] != self.byte1):
            return f"byte 1 {d[1:2].hex() or '-'}, expected {self.byte1:02x}"
        return f"DLC {len(d)}, expected >= {self.min_dlc}"


def expect_reply(request: Frame) -> ReplyMatch | None:
    """The :class:`ReplyMatch` of a request frame; None for broadcasts (never answered)."""
    cid, d = request.can_id, request.data
    if cid == BROADCAST_ID or not d:
        return None
    if GET_BASE < cid < GET_BASE + 0x20:
        mod = cid - GET_BASE
        return ReplyMatch(mod, d[0], d[1], param_dlc(Param(d[1])) if d[1] in _PARAM_VALUES else 2)
    if SET_BASE < cid < SET_BASE + 0x20:
        mod = cid - SET_BASE
        if len(d) == 1:
            return ReplyMatch(mod, d[0], None, 1)
        if d[0] == Cmd.SETMOVE and d[1] in _EXT_VALUES:
            return ReplyMatch(mod, d[0], d[1], 8)
        return ReplyMatch(mod, d[0], d[1], 2)
    return None


_PARAM_VALUES = frozenset(int(p) for p in Param)
_EXT_VALUES = frozenset(int(m) for m in EXTENDED_MOTIONS)


def _pname(param: int) -> str:
    try:
        return Param(param).name
    except ValueError:
        return f"param 0x{int(param):02X}"


def describe(frame: Frame) -> str:
    """A one-line human reading of a frame, e.g. ``SET m3 SETMOVE FRAMP_EXT pos=0.1234``."""
    cid, d = frame.can_id, frame.data
    if cid == BROADCAST_ID:
        if d[:1] == bytes([Cmd.WATCHDOG]):
            return "BROADCAST WATCHDOG refresh"
        return f"BROADCAST {d.hex(' ')}"
    for base, kind in ((GET_BASE, "GET"), (SET_BASE, "SET"), (ACK_BASE, "ACK"), (STATE_BASE, "STATE")):
        if base < cid < base + 0x20:
            mod = cid - base
            break
    else:
        return f"0x{cid:03X} {d.hex(' ')}"
    if not d:
        return f"{kind} m{mod} (empty)"
    try:
        c = Cmd(d[0]).name
    except ValueError:
        c = f"cmd 0x{d[0]:02X}"
    if len(d) == 1 or (kind == "ACK" and d[0] in (Cmd.RESET, Cmd.HOME, Cmd.HALT)):
        return f"{kind} m{mod} {c}"
    if d[0] in (Cmd.SETPARAM, Cmd.GETPARAM):
        p = _pname(d[1])
        if len(d) >= 6 and d[1] in _PARAM_VALUES:
            ptype = PARAM_TYPE[Param(d[1])]
            if ptype == "f32":
                return f"{kind} m{mod} {c} {p}={decode_f32(d):.6g}"
            if ptype == "posstatedio" and len(d) >= 8:
                e = decode_ext(d)
                return f"{kind} m{mod} {c} {p} pos={e.position:.6g} state={flag_names(e.state, ShortState)}"
            if ptype == "u32":
                v = decode_u32(d)
                if Param(d[1]) == Param.ACT_STATE:
                    return f"{kind} m{mod} {c} {p}=0x{v:08X} ({flag_names(v)})"
                return f"{kind} m{mod} {c} {p}=0x{v:08X}"
        if len(d) >= 4 and d[1] == Param.DEF_VERSION:
            return f"{kind} m{mod} {c} {p}={decode_u16(d)}"
        return f"{kind} m{mod} {c} {p}"
    if d[0] == Cmd.SETMOVE:
        try:
            mname = Motion(d[1]).name
        except ValueError:
            mname = f"motion 0x{d[1]:02X}"
        if kind == "ACK" and len(d) >= 8:
            e = decode_ext(d)
            return f"ACK m{mod} SETMOVE {mname} pos={e.position:.6g} state={flag_names(e.state, ShortState)}"
        if kind == "SET" and len(d) >= 6:
            s = f"SET m{mod} SETMOVE {mname} value={decode_f32(d):.6g}"
            if len(d) >= 8:
                s += f" time={decode_u16(d, 6)}ms"
            return s
        return f"{kind} m{mod} SETMOVE {mname}"
    return f"{kind} m{mod} {c} {d[1:].hex(' ')}"


def module_of(can_id: int) -> int | None:
    """The module id of a GET / SET / ACK / STATE identifier, None for others."""
    for base in (GET_BASE, SET_BASE, ACK_BASE, STATE_BASE):
        if base < can_id < base + 0x20:
            return can_id - base
    return None

"""PowerCube frames against the byte layouts of powercube-protocol.md (literal bytes)."""

from __future__ import annotations

import math
import struct

import pytest

from cubearm.can import protocol as P
from cubearm.can.protocol import Cmd, Config, Frame, Motion, Param, ReplyMatch, ShortState, State
from cubearm.errors import CubearmError, InputError


# -- identifiers and ids ------------------------------------------------------------------------
def test_id_bases_and_enums():
    assert (P.GET_BASE, P.SET_BASE, P.ACK_BASE, P.STATE_BASE, P.BROADCAST_ID) == (0x0C0, 0x0E0, 0x0A0, 0x060, 0x100)
    assert [int(c) for c in (Cmd.RESET, Cmd.HOME, Cmd.HALT, Cmd.WATCHDOG, Cmd.SETPARAM, Cmd.RECALCPID, Cmd.GETPARAM,
                             Cmd.SETMOVE, Cmd.SAVEPOS, Cmd.STARTMOVE, Cmd.SAVEPARAMS)] == [
        0x00, 0x01, 0x02, 0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0E, 0x0F, 0x10]
    assert [int(m) for m in (Motion.FRAMP, Motion.FSTEP, Motion.FVEL, Motion.FCUR, Motion.FRAMP_EXT,
                             Motion.FSTEP_EXT, Motion.FVEL_EXT, Motion.FCUR_EXT)] == [
        0x04, 0x06, 0x07, 0x08, 0x0E, 0x10, 0x11, 0x12]
    expected = {
        "ACT_STATE": 0x27, "ACT_CONFIG": 0x39, "ACT_FPOS": 0x3C, "ACT_FDELTAPOS": 0x3F, "ACT_FVEL": 0x41,
        "ACT_FMINPOS": 0x45, "ACT_FMAXPOS": 0x46, "ACT_FMAXVEL": 0x48, "ACT_FMAXACC": 0x4A, "ACT_FCUR": 0x4D,
        "ACT_FRAMPVEL": 0x4F, "ACT_FRAMPACC": 0x50, "DEF_SERIALNO": 0x1A, "DEF_VERSION": 0x1D, "DEF_SETUP": 0x58,
        "ACT_FPOSSTATEDIO": 0x62,
    }
    assert {p.name: int(p) for p in Param} == expected
    assert set(P.PARAM_TYPE) == set(Param)
    assert (Config.WATCHDOG_ENABLE, Config.DISABLE_ACK, Config.SYNC_MOTION) == (0x01000000, 0x04000000, 0x08000000)


def test_state_word_bits():
    bits = ["ERROR", "HOME_OK", "HALTED", "POWERFAULT", "TOW_ERROR", "COMM_ERROR", "SWR", "SW1", "SW2", "BRAKEACTIVE",
            "CURLIMIT", "MOTION", "RAMP_ACC", "RAMP_STEADY", "RAMP_DEC", "RAMP_END", "INPROGRESS", "FULLBUFFER",
            "POW_VOLT_ERR", "POW_FET_TEMP", "POW_WDG_TEMP", "POW_SHORTCUR", "POW_HALLERR", "POW_INTEGRALERR",
            "CPU_OVERLOAD", "BEYOND_HARD", "BEYOND_SOFT", "LOGIC_VOLT"]
    for k, name in enumerate(bits):
        assert State[name] == 1 << k, name
    assert [s.name for s in ShortState] == ["ERROR", "SWR", "SW1", "SW2", "MOTION", "RAMP_END", "INPROGRESS", "FULLBUFFER"]
    assert [int(s) for s in ShortState] == [1 << k for k in range(8)]
    assert P.flag_names(0x4000005) == "ERROR|HALTED|BEYOND_SOFT"
    assert P.flag_names(0) == "none"
    assert P.short_state(State.ERROR | State.MOTION | State.HALTED | State.RAMP_END) == ShortState.ERROR | ShortState.MOTION | ShortState.RAMP_END
    assert P.short_state(State.SWR | State.SW1 | State.SW2 | State.INPROGRESS | State.FULLBUFFER) == 0b11001110


# -- host -> module -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "frame, can_id, data",
    [
        (P.get_param(3, Param.ACT_FPOS), 0x0C3, b"\x0a\x3c"),
        (P.get_param(1, Param.ACT_STATE), 0x0C1, b"\x0a\x27"),
        (P.get_param(31, Param.DEF_VERSION), 0x0DF, b"\x0a\x1d"),
        (P.set_param_f32(3, Param.ACT_FRAMPACC, 1.0), 0x0E3, b"\x08\x50\x00\x00\x80\x3f"),
        (P.set_param_f32(2, Param.ACT_FRAMPVEL, -2.5), 0x0E2, b"\x08\x4f\x00\x00\x20\xc0"),
        (P.set_param_u32(1, Param.ACT_CONFIG, 0x01000000), 0x0E1, b"\x08\x39\x00\x00\x00\x01"),
        (P.set_param(6, Param.ACT_FRAMPACC, 0.5), 0x0E6, b"\x08\x50\x00\x00\x00\x3f"),
        (P.set_param(6, Param.ACT_CONFIG, 0x05000000), 0x0E6, b"\x08\x39\x00\x00\x00\x05"),
        (P.reset(5), 0x0E5, b"\x00"),
        (P.home(5), 0x0E5, b"\x01"),
        (P.halt(5), 0x0E5, b"\x02"),
        (P.watchdog_refresh(), 0x100, b"\x07\x00"),
        (P.move_ramp(2, 1.5), 0x0E2, b"\x0b\x04\x00\x00\xc0\x3f"),
        (P.move_ramp_ext(2, 1.5), 0x0E2, b"\x0b\x0e\x00\x00\xc0\x3f"),
        (P.move_step(4, -0.5, 250), 0x0E4, b"\x0b\x06\x00\x00\x00\xbf\xfa\x00"),
        (P.move_step_ext(4, 2.0, 0x1234), 0x0E4, b"\x0b\x10\x00\x00\x00\x40\x34\x12"),
        (P.move_vel(1, 0.25), 0x0E1, b"\x0b\x07\x00\x00\x80\x3e"),
        (P.move_vel_ext(1, 0.25), 0x0E1, b"\x0b\x11\x00\x00\x80\x3e"),
        (P.move_cur(6, 2.0), 0x0E6, b"\x0b\x08\x00\x00\x00\x40"),
        (P.move_cur_ext(6, -3.0), 0x0E6, b"\x0b\x12\x00\x00\x40\xc0"),
    ],
)
def test_request_bytes(frame, can_id, data):
    assert frame == Frame(can_id, data)
    assert frame.dlc == len(data)


def test_request_dlcs_match_the_notes():
    assert P.get_param(1, Param.ACT_FPOS).dlc == 2
    assert P.set_param_f32(1, Param.ACT_FRAMPVEL, 1).dlc == 6
    assert P.halt(1).dlc == 1
    assert P.move_ramp_ext(1, 0.0).dlc == 6
    assert P.move_step(1, 0.0, 10).dlc == 8


def test_float_encoding_is_little_endian_float32():
    f = P.move_ramp_ext(1, math.pi - 0.1)
    assert struct.unpack("<f", f.data[2:6])[0] == pytest.approx(math.pi - 0.1, abs=1e-6)
    assert P.to_f32(0.1) == struct.unpack("<f", struct.pack("<f", 0.1))[0]


@pytest.mark.parametrize(
    "call",
    [
        lambda: P.get_param(0, Param.ACT_FPOS),
        lambda: P.get_param(32, Param.ACT_FPOS),
        lambda: P.halt(True),
        lambda: P.move_ramp_ext(1, float("nan")),
        lambda: P.set_param_f32(1, Param.ACT_FRAMPACC, float("inf")),
        lambda: P.set_param_f32(1, Param.ACT_FRAMPACC, 1e39),
        lambda: P.set_param_u32(1, Param.ACT_CONFIG, -1),
        lambda: P.move_step(1, 0.0, 70000),
        lambda: P.move(1, Motion.FSTEP, 0.0),
        lambda: P.move(1, Motion.FRAMP, 0.0, 5),
        lambda: P.set_param(1, Param.DEF_VERSION, 3),
        lambda: Frame(0x800, b""),
        lambda: Frame(0x100, bytes(9)),
    ],
)
def test_bad_values_raise_input_error(call):
    with pytest.raises(InputError) as ei:
        call()
    assert isinstance(ei.value, CubearmError)


# -- module -> host -----------------------------------------------------------------------------
def test_extended_reply_layout_and_decoding():
    r = P.ext_reply(2, Motion.FRAMP_EXT, 1.5, ShortState.ERROR | ShortState.MOTION, 0x80)
    assert r == Frame(0x0A2, b"\x0b\x0e\x00\x00\xc0\x3f\x11\x80")
    e = P.decode_ext(r.data)
    assert e.position == 1.5 and e.state == ShortState.ERROR | ShortState.MOTION and e.dio == 0x80
    with pytest.raises(InputError):
        P.decode_ext(b"\x0b\x0e\x00\x00")


def test_param_replies():
    assert P.param_reply(4, Param.ACT_STATE, int(State.ERROR | State.HALTED)) == Frame(0x0A4, b"\x0a\x27\x05\x00\x00\x00")
    assert P.decode_param(Param.ACT_STATE, b"\x0a\x27\x05\x00\x00\x00") == State.ERROR | State.HALTED
    assert isinstance(P.decode_param(Param.ACT_STATE, b"\x0a\x27\x05\x00\x00\x00"), State)
    assert P.param_reply(1, Param.DEF_VERSION, 4614) == Frame(0x0A1, b"\x0a\x1d\x06\x12")
    assert P.decode_param(Param.DEF_VERSION, b"\x0a\x1d\x06\x12") == 4614
    assert P.param_reply(1, Param.DEF_SERIALNO, 0x01020304) == Frame(0x0A1, b"\x0a\x1a\x04\x03\x02\x01")
    assert P.param_reply(3, Param.ACT_FPOS, -1.0) == Frame(0x0A3, b"\x0a\x3c\x00\x00\x80\xbf")
    assert P.decode_param(Param.ACT_FPOS, b"\x0a\x3c\x00\x00\x80\xbf") == -1.0
    psd = P.param_reply(3, Param.ACT_FPOSSTATEDIO, (0.5, 0x21, 0x03))
    assert psd == Frame(0x0A3, b"\x0a\x62\x00\x00\x00\x3f\x21\x03")
    e = P.decode_param(Param.ACT_FPOSSTATEDIO, psd.data)
    assert (e.position, int(e.state), e.dio) == (0.5, 0x21, 3)
    assert P.decode_i32(b"\x0a\x3c\xff\xff\xff\xff") == -1
    assert P.decode_u16(b"\x0b\x06\x00\x00\x00\x00\xfa\x00", 6) == 250


def test_acks_echo_bytes_0_and_1():
    assert P.ack(3, P.set_param_f32(3, Param.ACT_FRAMPACC, 1.0)) == Frame(0x0A3, b"\x08\x50\x64")
    assert P.ack(3, P.halt(3)) == Frame(0x0A3, b"\x02\x64")
    assert P.ack(3, P.move_step(3, 0.0, 1)) == Frame(0x0A3, b"\x0b\x06\x64")


# -- matching -----------------------------------------------------------------------------------
def test_reply_matcher_checks_id_byte0_byte1():
    m = P.expect_reply(P.set_param_f32(3, Param.ACT_FRAMPACC, 1.0))
    assert m == ReplyMatch(3, 0x08, 0x50, 2)
    assert m.matches(Frame(0x0A3, b"\x08\x50\x64"))
    assert not m.matches(Frame(0x0A4, b"\x08\x50\x64"))  # wrong id
    assert not m.matches(Frame(0x0C3, b"\x08\x50\x64"))  # a request, not a reply
    assert not m.matches(Frame(0x0A3, b"\x0a\x50\x64"))  # wrong byte 0
    assert not m.matches(Frame(0x0A3, b"\x08\x4f\x64"))  # wrong byte 1
    assert not m.matches(Frame(0x0A3, b"\x08"))  # too short
    assert "byte 1" in m.mismatch(Frame(0x0A3, b"\x08\x4f\x64"))
    assert "id 0x0A4" in m.mismatch(Frame(0x0A4, b"\x08\x50\x64"))


def test_reply_matcher_kinds():
    ext = P.expect_reply(P.move_ramp_ext(2, 0.0))
    assert (ext.module, ext.byte0, ext.byte1, ext.min_dlc) == (2, 0x0B, 0x0E, 8)
    assert not ext.matches(Frame(0x0A2, b"\x0b\x0e\x64"))  # an ext reply must carry position and state
    get = P.expect_reply(P.get_param(5, Param.ACT_FPOS))
    assert (get.module, get.byte0, get.byte1, get.min_dlc) == (5, 0x0A, 0x3C, 6)
    assert P.expect_reply(P.get_param(5, Param.DEF_VERSION)).min_dlc == 4
    plain = P.expect_reply(P.halt(7))
    assert plain.byte1 is None
    assert plain.matches(Frame(0x0A7, b"\x02")) and plain.matches(Frame(0x0A7, b"\x02\x64"))
    assert not plain.matches(Frame(0x0A7, b"\x00\x64"))
    assert P.expect_reply(P.watchdog_refresh()) is None


def test_describe_names_module_and_content():
    assert P.describe(P.move_ramp_ext(3, 0.5)) == "SET m3 SETMOVE FRAMP_EXT value=0.5"
    assert P.describe(P.watchdog_refresh()) == "BROADCAST WATCHDOG refresh"
    assert P.describe(P.get_param(2, Param.ACT_FPOS)) == "GET m2 GETPARAM ACT_FPOS"
    assert P.describe(P.param_reply(2, Param.ACT_STATE, 5)) == "ACK m2 GETPARAM ACT_STATE=0x00000005 (ERROR|HALTED)"
    assert P.describe(P.ext_reply(1, Motion.FRAMP_EXT, 0.25, ShortState.MOTION)) == "ACK m1 SETMOVE FRAMP_EXT pos=0.25 state=MOTION"
    assert P.describe(P.halt(4)) == "SET m4 HALT"
    assert P.module_of(0x0A5) == 5 and P.module_of(0x100) is None

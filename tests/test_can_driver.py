"""PowerCubeBus against simulated modules on a python-can virtual bus (simulated clock), the
frame log, and the control loop over the bus (tracking, cycle times of the schemes)."""

from __future__ import annotations

import math
import struct

import can
import numpy as np
import pytest

import cubearm
from cubearm.can import (
    FrameLog,
    PowerCubeBackend,
    ModuleError,
    Param,
    PowerCubeBus,
    SimClock,
    SimulatedArm,
    State,
    Tolerances,
    discrete_gains,
    read_csv,
    run_on_bus,
    simulated_bus,
)
from cubearm.can import protocol as P
from cubearm.can.protocol import Frame, ShortState

ROBOT = cubearm.Robot.powercube6()
Q0 = np.radians([0.0, -90.0, 0.0, 0.0, 30.0, 0.0])


@pytest.fixture
def make():
    made = []

    def _make(**kw):
        dkw = kw.pop("driver_kwargs", {})
        dkw.setdefault("reset_wait", 0.01)
        driver, arm = simulated_bus(ROBOT, driver_kwargs=dkw, **kw)
        made.append((driver, arm))
        return driver, arm

    yield _make
    for d, a in made:
        d.close()
        a.close()


def quintic(q0, q1, duration):
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)

    def ref(t):
        s = min(max(t / duration, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
        if not 0.0 <= t <= duration:
            dp = ddp = 0.0
        d = q1 - q0
        return q0 + d * p, d * dp, d * ddp

    return ref


def sent(log, direction):
    return [(r.can_id, r.data) for r in log.frames(direction)]


# -- single requests ----------------------------------------------------------------------------
def test_discovery_finds_the_modules_versions_and_serials(make):
    driver, arm = make(module_ids=[3, 5, 7, 9, 11, 13])
    found = driver.discover()
    assert [i.module for i in found] == [3, 5, 7, 9, 11, 13]
    assert [i.version for i in found] == [4614, 4614, 4614, 4614, 3519, 3519]
    assert all(i.serial == arm.module(i.module).serial for i in found)
    assert driver.modules == [3, 5, 7, 9, 11, 13]
    # all 31 ids asked at once, with a short timeout
    gets = [r for r in driver.log.frames("tx") if r.data == bytes([0x0A, 0x1D])]
    assert len(gets) == 31
    assert driver.clock.now() < 0.1


def test_read_write_parameters_and_exact_frames(make):
    driver, arm = make(q0=Q0)
    assert driver.read_position(2) == pytest.approx(Q0[1], abs=4e-4)
    driver.set_ramp_velocity(2, 1.0)
    driver.set_ramp_acceleration(2, 2.0)
    assert driver.get_param(2, Param.ACT_FRAMPVEL) == 1.0
    assert driver.get_param(2, Param.ACT_FRAMPACC) == 2.0
    lo, hi, vmax, amax = driver.read_limits(2)
    assert lo == pytest.approx(ROBOT.q_min[1], abs=1e-6) and hi == pytest.approx(ROBOT.q_max[1], abs=1e-6)
    assert vmax == pytest.approx(ROBOT.actuator("max_velocity")[1], rel=1e-6)
    assert amax == pytest.approx(ROBOT.actuator("max_acceleration")[1], rel=1e-6)
    tx = sent(driver.log, "tx")
    assert tx[:3] == [
        (0x0C2, b"\x0a\x3c"),
        (0x0E2, b"\x08\x4f\x00\x00\x80\x3f"),
        (0x0E2, b"\x08\x50\x00\x00\x00\x40"),
    ]
    rx = sent(driver.log, "rx")
    assert rx[1] == (0x0A2, b"\x08\x4f\x64") and rx[2] == (0x0A2, b"\x08\x50\x64")
    assert isinstance(driver.read_state(2), State)


def test_move_ramp_extended_is_three_round_trips_and_returns_position_and_state(make):
    driver, arm = make(q0=Q0)
    n0 = len(driver.log.frames("tx"))
    pos, st = driver.move_ramp_extended(1, 0.5, 1.0, 2.0)
    tx = sent(driver.log, "tx")[n0:]
    assert tx == [
        (0x0E1, b"\x08\x4f" + struct.pack("<f", 1.0)),
        (0x0E1, b"\x08\x50" + struct.pack("<f", 2.0)),
        (0x0E1, b"\x0b\x0e" + struct.pack("<f", 0.5)),
    ]
    assert pos == pytest.approx(0.0, abs=1e-3) and isinstance(st, ShortState)
    r = driver.last_reply
    assert r.frame.dlc == 8 and r.frame.data[:2] == b"\x0b\x0e"
    assert 0.5e-3 < r.latency < 1.5e-3
    driver.clock.sleep(1.5)  # 1 rad/s, 2 rad/s^2: 0.5 s ramp up ... there after 1 s
    e = driver.read_pos_state(1)
    assert e.position == pytest.approx(0.5, abs=4e-4)
    assert not e.state & ShortState.MOTION and e.state & ShortState.RAMP_END


def test_move_step_reaches_the_target_in_the_time(make):
    driver, arm = make()  # the plant's servo follows the step's ramp
    driver.move_step(4, 0.3, 0.5)
    assert sent(driver.log, "tx")[-1] == (0x0E4, b"\x0b\x06" + struct.pack("<f", 0.3) + b"\xf4\x01")
    driver.clock.sleep(0.25)
    assert 0.1 < driver.read_position(4) < 0.2
    driver.clock.sleep(0.45)  # the step ends at 0.5 s; its servo settles within 0.2 s
    assert driver.read_position(4) == pytest.approx(0.3, abs=4e-4)


def test_current_mode_drives_an_unloaded_module_at_the_model_velocity(make):
    driver, arm = make()
    arm.backend.loaded = False  # current mode: a module on a bench
    pos, st = driver.set_current_extended(6, 2.0)
    assert sent(driver.log, "tx")[-1] == (0x0E6, b"\x0b\x12\x00\x00\x00\x40")
    driver.clock.sleep(0.4)
    expect = (2.0 - ROBOT.actuator("igap")[5]) / ROBOT.actuator("kb")[5] / 161.0
    assert driver.read_velocity(6) == pytest.approx(expect, rel=1e-3)
    assert driver.read_current(6) == pytest.approx(2.0)
    driver.set_current(6, 0.0)


def test_reset_clears_halted_home_and_halt(make):
    driver, arm = make(start_halted=True)
    assert driver.read_state(1) & State.HALTED
    st = driver.reset(1)
    assert not st & (State.HALTED | State.ERROR)
    driver.move_ramp_extended(1, 0.4, 1.0, 4.0)
    driver.clock.sleep(0.1)
    driver.halt(1)
    assert driver.read_state(1) & State.HALTED
    driver.clock.sleep(1.0)
    p = driver.read_position(1)
    driver.move_ramp_extended(1, 0.4, 1.0, 4.0)  # acknowledged, not executed
    driver.clock.sleep(0.5)
    assert driver.read_position(1) == pytest.approx(p, abs=1e-6)
    driver.reset(1)
    driver.home(1)
    assert driver.read_state(1) & State.HOME_OK
    assert driver.read_position(1) == pytest.approx(0.0, abs=4e-4)


def test_reset_retries_three_times_then_names_the_power_fault(make):
    driver, arm = make(driver_kwargs={"reset_wait": 0.2})
    arm.inject("powerfault", 3)
    t0 = driver.clock.now()
    with pytest.raises(ModuleError) as ei:
        driver.reset(3)
    msg = str(ei.value)
    assert msg.startswith("module 3: RESET failed 3 times")
    assert "POWERFAULT" in msg and "power cycle" in msg
    assert ei.value.module == 3
    resets = [r for r in driver.log.frames("tx") if (r.can_id, r.data) == (0x0E3, b"\x00")]
    assert len(resets) == 3
    assert driver.clock.now() - t0 == pytest.approx(0.4, abs=0.02)  # two waits of 0.2 s
    arm.power_cycle(3)
    assert not driver.reset(3) & State.ERROR


def test_missing_reply_raises_module_error_after_the_timeout(make):
    driver, arm = make(driver_kwargs={"timeout": 0.03})
    arm.inject("drop", 2, count=1)
    t0 = driver.clock.now_ns()
    with pytest.raises(ModuleError) as ei:
        driver.read_position(2)
    assert str(ei.value) == "module 2: no reply to GET m2 GETPARAM ACT_FPOS within 30 ms"
    assert (driver.clock.now_ns() - t0) * 1e-9 == pytest.approx(0.03, abs=1e-4)
    assert driver.read_position(2) == pytest.approx(0.0, abs=1e-3)  # the next one is answered


def test_unmatched_frames_are_skipped_and_logged(make):
    driver, arm = make()
    arm.inject("corrupt_byte1", 4, count=1, also_correct=True)
    arm.inject("corrupt_id", 5, count=1, also_correct=True)
    assert driver.read_position(4) == pytest.approx(0.0, abs=1e-3)
    assert driver.read_position(5) == pytest.approx(0.0, abs=1e-3)
    skipped = [r for r in driver.log.frames("rx") if r.note.startswith("skipped")]
    assert [(r.can_id, r.data[:2]) for r in skipped] == [(0x0A4, b"\x0a\x3d"), (0x0A6, b"\x0a\x3c")]
    assert "byte 1" in skipped[0].note and "id 0x0A6" in skipped[1].note
    assert driver.skipped == 2


def test_corrupted_reply_alone_is_a_timeout(make):
    driver, arm = make(driver_kwargs={"timeout": 0.02})
    arm.inject("corrupt_id", 1, count=1)
    with pytest.raises(ModuleError, match="module 1: no reply"):
        driver.read_velocity(1)


def test_late_reply_is_logged_as_stale(make):
    driver, arm = make(driver_kwargs={"timeout": 0.02})
    arm.inject("delay", 2, count=1, delay=0.05)
    with pytest.raises(ModuleError):
        driver.read_position(2)
    driver.clock.sleep(0.05)
    driver.read_position(3)
    stale = [r for r in driver.log.frames("rx") if r.note.startswith("stale")]
    assert len(stale) == 1 and stale[0].can_id == 0x0A2


def test_halt_all_sends_all_halts_back_to_back(make):
    driver, arm = make()
    arm.inject("silent", 6)
    t0 = driver.clock.now()
    acks = driver.halt_all([1, 2, 3, 4, 5, 6])
    assert acks == {1: True, 2: True, 3: True, 4: True, 5: True, 6: False}
    halts = [r for r in driver.log.frames("tx") if len(r.data) == 1 and r.data[0] == 0x02]
    assert len(halts) == 6 and len({r.t_ns for r in halts}) == 1
    assert driver.clock.now() - t0 <= 0.021
    assert all(arm.state(m) & State.HALTED for m in range(1, 6))


def test_watchdog_halts_a_module_that_is_not_refreshed(make):
    driver, arm = make()
    driver.enable_watchdog(2)
    assert driver.get_param(2, Param.ACT_CONFIG) & P.Config.WATCHDOG_ENABLE
    for _ in range(10):  # refreshed every 30 ms: keeps running
        driver.clock.sleep(0.03)
        driver.refresh_watchdog()
    assert not arm.state(2) & State.HALTED
    assert sent(driver.log, "tx")[-1] == (0x100, b"\x07\x00")
    driver.clock.sleep(0.045)
    assert not arm.state(2) & State.HALTED
    driver.clock.sleep(0.01)
    assert arm.state(2) & State.HALTED and arm.state(2) & State.COMM_ERROR
    assert not arm.state(1) & State.HALTED  # watchdog not enabled there


def test_beyond_soft_limit_target_halts_the_module(make):
    driver, arm = make()
    pos, st = driver.move_ramp_extended(5, ROBOT.q_max[4] + 0.01, 1.0, 1.0)
    assert st & ShortState.ERROR
    s = driver.read_state(5)
    assert s & State.BEYOND_SOFT and s & State.HALTED and s & State.ERROR
    driver.reset(5)
    assert not driver.read_state(5) & State.BEYOND_SOFT


def test_dry_run_sends_nothing(make):
    log = FrameLog()
    driver = PowerCubeBus(None, dry_run=True, log=log, clock=SimClock())
    driver.dry_positions[2] = 0.25
    assert driver.read_position(2) == 0.25
    pos, _ = driver.move_ramp_extended(2, 1.0, 1.0, 1.0)
    assert pos == 0.25
    assert len(log.frames("tx")) == 4 and not log.frames("rx")
    assert all(r.note == "dry-run: not sent" for r in log.frames("tx"))


def test_frame_log_csv_is_flushed_per_frame(make, tmp_path):
    path = tmp_path / "frames.csv"
    log = FrameLog(path)
    driver, arm = make(driver_kwargs={"log": log})
    driver.read_position(1)
    driver.refresh_watchdog()
    rows = read_csv(path)  # read while the log is open
    assert [(r.direction, r.can_id, r.data) for r in rows] == [
        ("tx", 0x0C1, b"\x0a\x3c"),
        ("rx", 0x0A1, rows[1].data),
        ("tx", 0x100, b"\x07\x00"),
    ]
    assert rows[0].t_ns < rows[1].t_ns
    head = path.read_text().splitlines()[0]
    assert head == "t_ns,t_s,dir,id,dlc,data,what,note"
    cyc = FrameLog(tmp_path / "cycle.csv", flush="cycle")
    cyc.tx(1, Frame(0x100, b"\x07\x00"))
    assert len(read_csv(tmp_path / "cycle.csv")) == 0
    cyc.end_cycle()
    assert len(read_csv(tmp_path / "cycle.csv")) == 1
    cyc.close()


def test_frames_of_driver_and_arm_agree(make):
    driver, arm = make()
    driver.discover(range(1, 9))
    driver.move_ramp_extended(3, 0.2, 1.0, 1.0)
    driver.refresh_watchdog()
    driver.clock.sleep(0.01)
    driver.close()
    assert sent(driver.log, "tx") == [(f.can_id, f.data) for f in arm.frames_of("rx")]
    assert sent(driver.log, "rx") == [(f.can_id, f.data) for f in arm.frames_of("tx")]


def test_open_bus_spec():
    from cubearm.can import CanError, open_bus

    b = open_bus("virtual:test-open-bus")
    assert isinstance(b, can.BusABC)
    b.shutdown()
    with pytest.raises(CanError, match="INTERFACE:CHANNEL"):
        open_bus("can0")
    with pytest.raises(CanError, match="cannot open"):
        open_bus("no_such_interface:0")


# -- the control loop over the bus --------------------------------------------------------------
Q1 = Q0 + np.radians([40.0, 30.0, -40.0, 60.0, -40.0, 90.0])


def test_discrete_gains_are_the_papers():
    kd1, kd2 = discrete_gains(0.0164)
    assert kd1 == pytest.approx(69.149, abs=0.05) and kd2 == pytest.approx(16.153, abs=0.01)
    assert math.exp(-8 * 0.0164) == pytest.approx(0.877, abs=5e-4)


@pytest.mark.parametrize(
    "scheme, cycle, T",
    [("paper", 0.0164, 0.0164), ("acc", 0.0110, 0.0110), ("pipelined", 0.0030, 0.0030)],
)
def test_tracking_over_the_bus(make, scheme, cycle, T):
    driver, arm = make(q0=Q0)
    # the pipelined scheme sends 5x the frames per second: a shorter, smaller (feasible) motion
    t_end, q1 = (1.6, Q1) if scheme != "pipelined" else (1.0, Q0 + 0.4 * (Q1 - Q0))
    ref = quintic(Q0, q1, t_end - 0.3)
    r = run_on_bus(driver, ROBOT, ref, discrete_gains(T), t_end, scheme=scheme, state_poll="off")
    assert r.completed and r.stop_reason == "completed"
    assert r.max_error(0.2).max() < 0.02
    assert r.max_velocity_error(0.2).max() < 0.2
    assert r.cycle_mean == pytest.approx(cycle, rel=0.05)
    assert r.round_trips_per_cycle == {"paper": 18, "acc": 12, "pipelined": 12}[scheme]
    for st in r.stats.values():
        assert st.period_mean == pytest.approx(r.cycle_mean, rel=0.01)
        assert 0 < st.period_std < 0.2e-3
        assert 0.5e-3 < st.latency_p50 < 1.5e-3 and st.latency_p99 < 2e-3
    assert np.abs(arm.positions() - q1).max() < 1e-3  # the finish ramps to the final position
    assert not any(arm.module(m).watchdog_enabled for m in arm.module_ids)
    # every command within the limits; velocity and acceleration within the module's maxima
    vmax, amax = ROBOT.actuator("max_velocity"), ROBOT.actuator("max_acceleration")
    for rec in driver.log.frames("tx"):
        m = P.module_of(rec.can_id)
        if m is None or rec.data[:1] not in (b"\x08", b"\x0b") or len(rec.data) < 6:
            continue
        v = P.decode_f32(rec.data)
        if rec.data[:2] == b"\x0b\x0e":
            assert ROBOT.q_min[m - 1] <= v <= ROBOT.q_max[m - 1]
        elif rec.data[:2] == b"\x08\x4f":
            assert 0 <= v <= vmax[m - 1]
        elif rec.data[:2] == b"\x08\x50":
            assert 0 <= v <= amax[m - 1]


def test_paper_scheme_cycle_is_18_round_trips_of_about_0_9_ms(make):
    driver, arm = make(q0=Q0)
    ref = quintic(Q0, Q0, 1.0)
    r = run_on_bus(driver, ROBOT, ref, discrete_gains(0.0164), 0.5, finish="none", state_poll="off")
    per_frame = [f for f in driver.log.frames("tx") if P.module_of(f.can_id) == 1]
    assert r.cycle_mean == pytest.approx(0.0164, rel=0.01)
    assert r.cycle_mean / 18 == pytest.approx(0.91e-3, rel=0.02)
    assert len(per_frame) >= 3 * r.cycles


def test_initial_error_is_removed_without_position_overshoot(make):
    q_start = Q0.copy()
    q_start[1] -= math.radians(20.0)
    driver, arm = make(q0=q_start)
    ref = quintic(Q0, Q0, 1.0)
    wide = Tolerances.for_robot(ROBOT, start=0.4, path=0.4)  # a start 20 deg off, on purpose
    r = run_on_bus(driver, ROBOT, ref, discrete_gains(0.0164), 2.5, finish="none", tolerances=wide)
    e = r.error[:, 1]
    assert e[0] == pytest.approx(-math.radians(20.0), abs=1e-3)
    assert e.max() < 2e-3  # approaches from below, no overshoot past the reference
    assert abs(e[-1]) < 2e-3


def test_dry_run_loop_sends_nothing_and_paces_itself():
    log = FrameLog()
    driver = PowerCubeBus(None, dry_run=True, log=log, clock=SimClock())
    ref = quintic(Q0, Q1, 1.0)
    r = run_on_bus(driver, ROBOT, ref, discrete_gains(0.0164), 0.2)
    assert r.completed and r.cycle_mean == pytest.approx(0.0164, rel=1e-6)
    assert log.count["rx"] == 0 and log.count["tx"] > 18 * r.cycles
    assert all(rec.note == "dry-run: not sent" for rec in log.frames("tx"))


def test_real_time_run_against_a_threaded_arm(make):
    """The arm in a thread in real time (as over vcan or udp_multicast); short and tolerant."""
    driver, arm = make(q0=Q0, simulated_clock=False, watchdog_timeout=0.5)
    ref = quintic(Q0, Q0 + 0.1, 0.3)
    r = run_on_bus(driver, ROBOT, ref, discrete_gains(0.0164), 0.4)
    assert r.completed and r.cycles >= 5
    assert r.max_error(0.2).max() < 0.05
    assert all(st.latency_p50 > 0.5e-3 for st in r.stats.values())


def test_simulated_arm_needs_a_bus_or_channel():
    with pytest.raises(cubearm.InputError):
        SimulatedArm(ROBOT)
    with pytest.raises(cubearm.InputError, match="module_ids"):
        SimulatedArm(ROBOT, channel="x-ids", module_ids=[1, 1, 2, 3, 4, 5])


def test_simulated_runs_are_deterministic_for_a_seed(make):
    logs = []
    for _ in range(2):
        driver, arm = make(q0=Q0, seed=5)
        run_on_bus(driver, ROBOT, quintic(Q0, Q1, 1.0), discrete_gains(0.0164), 0.3, finish="halt")
        logs.append([(r.t_ns, r.direction, r.can_id, r.data) for r in driver.log.records])
    assert logs[0] == logs[1] and len(logs[0]) > 300
    driver, arm = make(q0=Q0, seed=6)
    run_on_bus(driver, ROBOT, quintic(Q0, Q1, 1.0), discrete_gains(0.0164), 0.3, finish="halt")
    assert [(r.t_ns, r.direction, r.can_id, r.data) for r in driver.log.records] != logs[0]  # jitter draws differ

"""Every safety rule with an injected fault: the run stops with a SafetyError that names the
module and what happened, every module ends halted, and the frame log holds every frame sent
and received (checked against the simulated arm's own record)."""

from __future__ import annotations

import math

import can
import numpy as np
import pytest

import cubearm
from cubearm.can import (
    FrameLog,
    PowerCubeBackend,
    PowerCubeBus,
    SafetyError,
    SafetyGuard,
    SimClock,
    State,
    discrete_gains,
    read_csv,
    run_on_bus,
    simulated_bus,
)
from cubearm.can import protocol as P
from cubearm.errors import CubearmError

ROBOT = cubearm.Robot.powercube6()
Q0 = np.radians([0.0, -90.0, 0.0, 0.0, 30.0, 0.0])
Q1 = Q0 + np.radians([20.0, 15.0, -20.0, 30.0, -20.0, 45.0])
GAINS = discrete_gains(0.0164)


def ref_quintic(t, q0=Q0, q1=Q1, duration=1.0):
    s = min(max(t / duration, 0.0), 1.0)
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration if 0 <= t <= duration else 0.0
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / duration**2 if 0 <= t <= duration else 0.0
    return q0 + (q1 - q0) * p, (q1 - q0) * dp, (q1 - q0) * ddp


@pytest.fixture
def rig():
    made = []

    def _rig(**kw):
        dkw = kw.pop("driver_kwargs", {})
        dkw.setdefault("reset_wait", 0.01)
        kw.setdefault("q0", Q0)
        driver, arm = simulated_bus(ROBOT, driver_kwargs=dkw, **kw)
        made.append((driver, arm))
        return driver, arm

    yield _rig
    for d, a in made:
        d.close()
        a.close()


def finish_and_check_log(driver, arm, settle=0.06):
    """Lets watchdogs expire, drains late frames into the log, and checks that the log holds
    exactly the frames the arm received and sent, in order."""
    driver.clock.sleep(settle)
    driver.close()
    tx = [(r.can_id, r.data) for r in driver.log.frames("tx") if not r.note.startswith("send failed")]
    rx = [(r.can_id, r.data) for r in driver.log.frames("rx")]
    assert tx == [(f.can_id, f.data) for f in arm.frames_of("rx")]
    assert rx == [(f.can_id, f.data) for f in arm.frames_of("tx")]


def run_until_fault(driver, **kw):
    kw.setdefault("t_end", 1.0)
    with pytest.raises(SafetyError) as ei:
        run_on_bus(driver, ROBOT, ref_quintic, GAINS, **kw)
    e = ei.value
    assert isinstance(e, CubearmError)
    assert e.result.cycles > 5 and not e.result.completed  # the run up to the fault
    return e


def test_silent_module_halts_all_and_its_watchdog_stops_it(rig):
    driver, arm = rig()
    arm.inject("silent", 3, at=0.3)
    e = run_until_fault(driver)
    assert e.module == 3 and e.reason.startswith("module 3: no reply to ")
    assert "within 20 ms" in str(e)  # the loop's request timeout: about one cycle
    assert e.not_halted == [3] and e.halted == [1, 2, 4, 5, 6]
    assert 0.3 < e.t < 0.3 + 0.0164 + 0.02 + 0.002
    assert "not acknowledged by module(s) 3" in str(e)
    assert all(arm.state(m) & State.HALTED for m in (1, 2, 4, 5, 6))
    finish_and_check_log(driver, arm)
    assert arm.all_halted()  # module 3 by its watchdog (no refresh reached it)
    assert arm.state(3) & State.COMM_ERROR


def test_dropped_reply(rig):
    driver, arm = rig()
    arm.inject("drop", 2, at=0.4, count=1)
    e = run_until_fault(driver, request_timeout=None)  # the driver's 100 ms, as M5
    assert e.module == 2 and "no reply" in e.reason and "within 100 ms" in e.reason
    assert driver.timeout == 0.1
    assert e.halted == [1, 2, 3, 4, 5, 6] and e.not_halted == []
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_reply_delayed_beyond_the_timeout(rig):
    driver, arm = rig()
    arm.inject("delay", 5, at=0.3, count=1, delay=0.15)
    e = run_until_fault(driver)
    assert e.module == 5 and "no reply" in e.reason
    finish_and_check_log(driver, arm, settle=0.2)
    assert any(r.note.startswith("stale") and r.can_id == 0x0A5 for r in driver.log.frames("rx"))
    assert arm.all_halted()


def test_reply_delayed_within_the_timeout_only_shows_in_the_statistics(rig):
    driver, arm = rig()
    arm.inject("delay", 4, at=0.3, count=3, delay=0.012)
    r = run_on_bus(driver, ROBOT, ref_quintic, GAINS, 1.2)
    assert r.completed
    assert r.stats[4].latency_max > 0.012
    assert r.stats[4].period_max > 0.0164 + 0.02
    assert r.max_error(0.2).max() < 0.02


def test_module_error(rig):
    driver, arm = rig()
    arm.inject("error", 4, at=0.3)
    e = run_until_fault(driver)
    assert e.module == 4 and e.reason.startswith("module 4 reports ERROR")
    assert "HALTED" in e.reason
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_power_fault(rig):
    driver, arm = rig()
    arm.inject("powerfault", 5, at=0.3)
    e = run_until_fault(driver)
    assert e.module == 5 and "POWERFAULT" in e.reason
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_halted_module_is_caught_by_the_round_robin_state_poll(rig):
    driver, arm = rig()
    arm.inject("halt", 6, at=0.3)
    e = run_until_fault(driver, state_poll="round-robin")
    assert e.module == 6 and e.reason.startswith("module 6 reports") and "HALTED" in e.reason
    assert 0.3 < e.t < 0.3 + 7 * 0.0174  # each module's state is read every 6 cycles
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_halted_module_is_caught_within_one_cycle_by_default(rig):
    driver, arm = rig()
    arm.inject("halt", 6, at=0.3)
    e = run_until_fault(driver)
    assert e.module == 6 and e.reason.startswith("module 6 reports") and "HALTED" in e.reason
    cycle = e.result.cycle_mean
    assert e.result.round_trips_per_cycle == 24 and cycle == pytest.approx(24 * 0.91e-3, rel=0.03)
    # every module's state is read every cycle: the first HALT within one cycle of the fault
    fault = next(f.t_ns for f in arm.frames if f.note == "module 6: fault halt")
    halt = next(r.t_ns for r in driver.log.frames("tx") if r.data == b"\x02")
    assert 0 < (halt - fault) * 1e-9 < cycle + 0.002
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_corrupted_frames_are_skipped_and_the_run_goes_on(rig):
    driver, arm = rig()
    arm.inject("corrupt_byte1", 2, probability=0.05, also_correct=True)
    arm.inject("corrupt_id", 3, probability=0.05, also_correct=True)
    r = run_on_bus(driver, ROBOT, ref_quintic, GAINS, 1.2)
    assert r.completed and r.max_error(0.2).max() < 0.02
    skipped = [x for x in driver.log.frames("rx") if x.note.startswith("skipped")]
    assert len(skipped) == driver.skipped > 5
    finish_and_check_log(driver, arm)


def test_corrupted_reply_without_the_right_one(rig):
    driver, arm = rig()
    arm.inject("corrupt_id", 1, at=0.3, count=1)
    e = run_until_fault(driver)
    assert e.module == 1 and "no reply" in e.reason
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_bus_error_frame(rig):
    driver, arm = rig()
    arm.inject("bus_error", at=0.3)
    e = run_until_fault(driver)
    assert e.module is None and e.reason.startswith("bus error: error frame received")
    assert e.halted == [1, 2, 3, 4, 5, 6]
    assert any(r.note == "error frame" for r in driver.log.frames("rx"))
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


class BusOff(can.BusABC):
    """Wraps a bus; from ``fail_after`` sent frames on every send fails (bus off)."""

    def __init__(self, inner, fail_after):
        self.inner, self.fail_after, self.sent = inner, fail_after, 0
        self.queue = inner.queue
        super().__init__(channel=None)

    def send(self, msg, timeout=None):
        if self.sent >= self.fail_after:
            raise can.CanOperationError("bus off")
        self.sent += 1
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout):
        return self.inner._recv_internal(timeout)

    def shutdown(self):
        self.inner.shutdown()
        super().shutdown()


def test_bus_off_cannot_halt_so_the_watchdogs_do(rig):
    driver, arm = rig()
    driver.bus = BusOff(driver.bus, fail_after=400)
    e = run_until_fault(driver)
    assert e.module is None and "bus error: sending" in e.reason and "bus off" in e.reason
    assert e.halted == [] and e.not_halted == [1, 2, 3, 4, 5, 6]
    assert not arm.all_halted()
    failed = [r for r in driver.log.frames("tx") if r.note.startswith("send failed")]
    assert len(failed) == 7  # the command that failed and six HALTs
    finish_and_check_log(driver, arm)
    assert arm.all_halted()  # every watchdog expired within 50 ms


def test_ctrl_c_halts_all(rig):
    driver, arm = rig()

    def ref(t):
        if t > 0.3:
            raise KeyboardInterrupt
        return ref_quintic(t)

    with pytest.raises(KeyboardInterrupt):
        run_on_bus(driver, ROBOT, ref, GAINS, 1.0)
    assert arm.all_halted()
    finish_and_check_log(driver, arm)


def test_targets_are_clamped_into_the_limits(rig):
    q0 = Q0.copy()
    q0[4] = ROBOT.q_max[4] - 0.3
    driver, arm = rig(q0=q0)
    edge = q0.copy()
    edge[4] = ROBOT.q_max[4]

    def ref(t):  # a reference that ends on the joint limit: every far ramp target is beyond it
        return ref_quintic(t, q0, edge, 0.8)

    r = run_on_bus(driver, ROBOT, ref, GAINS, 1.2, finish="halt")
    assert r.completed
    assert not any(arm.state(m) & State.BEYOND_SOFT for m in arm.module_ids)
    assert ROBOT.q_max[4] - 0.01 < arm.positions()[4] <= ROBOT.q_max[4]
    targets = [P.decode_f32(x.data) for x in driver.log.frames("tx") if x.can_id == 0x0E5 and x.data[:2] == b"\x0b\x0e"]
    assert max(targets) <= ROBOT.q_max[4] - 1e-3 + 1e-6
    assert max(targets) == pytest.approx(ROBOT.q_max[4] - 1e-3, abs=1e-6)


def test_velocity_acceleration_and_current_are_clamped(rig):
    driver, arm = rig(backend=PowerCubeBackend(ROBOT, loaded=False))  # current mode: modules on a bench
    g = SafetyGuard(driver, ROBOT)
    driver.enable_watchdog(1)
    g.move_ramp_extended(0, 0.5, 100.0, 1e4, position=0.0)
    vals = [P.decode_f32(x.data) for x in driver.log.frames("tx")[-3:-1]]
    assert vals[0] <= ROBOT.actuator("max_velocity")[0] and vals[0] == pytest.approx(ROBOT.actuator("max_velocity")[0], rel=1e-6)
    assert vals[1] <= ROBOT.actuator("max_acceleration")[0] and vals[1] == pytest.approx(ROBOT.actuator("max_acceleration")[0], rel=1e-6)
    g.set_current(3, -99.0)
    assert P.decode_f32(driver.log.frames("tx")[-1].data) == -ROBOT.actuator("max_current")[3]
    with pytest.raises(SafetyError, match="joint 2 .*not a finite number"):
        g.set_ramp_acceleration(1, float("nan"))
    assert arm.all_halted()


def test_far_targets_need_the_watchdog(rig):
    driver, arm = rig()
    with pytest.raises(SafetyError) as ei:
        run_on_bus(driver, ROBOT, ref_quintic, GAINS, 0.5, watchdog=False)
    assert ei.value.module == 1 and "needs the watchdog" in str(ei.value)
    assert not [x for x in driver.log.frames("tx") if x.data[:2] == b"\x0b\x0e"]  # no move was sent
    assert arm.all_halted()


def test_watchdog_is_refreshed_every_cycle(rig):
    driver, arm = rig()
    r = run_on_bus(driver, ROBOT, ref_quintic, GAINS, 0.5, finish="halt")
    refresh = [x.t_ns for x in driver.log.frames("tx") if x.can_id == 0x100]
    gaps = np.diff(refresh) * 1e-9
    assert len(refresh) >= r.cycles and gaps.max() <= 0.0201  # per cycle, else the driver's own 20 ms refresh


def test_a_reference_that_raises_halts_all(rig):
    driver, arm = rig()

    def ref(t):
        if t > 0.3:
            raise ZeroDivisionError("a bug in the reference")
        return ref_quintic(t)

    with pytest.raises(ZeroDivisionError):
        run_on_bus(driver, ROBOT, ref, GAINS, 1.0)
    assert arm.all_halted()
    finish_and_check_log(driver, arm)


def test_non_finite_reference(rig):
    driver, arm = rig()

    def ref(t):
        q, qd, qdd = ref_quintic(t)
        if t > 0.3:
            qdd = qdd.copy()
            qdd[2] = math.nan
        return q, qd, qdd

    with pytest.raises(SafetyError, match="joint 3: controller output nan is not finite") as ei:
        run_on_bus(driver, ROBOT, ref, GAINS, 1.0)
    assert ei.value.module == 3
    finish_and_check_log(driver, arm)
    assert arm.all_halted()


def test_position_outside_the_limits_stops_before_any_motion(rig):
    q0 = Q0.copy()
    q0[4] = ROBOT.q_max[4] + 0.05
    driver, arm = rig(q0=q0)
    with pytest.raises(SafetyError, match="module 5 .* is outside its limits"):
        run_on_bus(driver, ROBOT, ref_quintic, GAINS, 0.5)
    assert arm.all_halted()
    finish_and_check_log(driver, arm)


def test_csv_log_is_complete_after_a_fault(rig, tmp_path):
    path = tmp_path / "frames.csv"
    log = FrameLog(path, flush="cycle")
    driver, arm = rig(driver_kwargs={"log": log})
    arm.inject("error", 2, at=0.3)
    run_until_fault(driver)
    rows = read_csv(path)  # the run stopped; the log was not closed
    assert len(rows) == len(log) and [(r.can_id, r.data) for r in rows] == [(r.can_id, r.data) for r in log.records]
    halts = [r for r in rows if r.direction == "tx" and r.data == b"\x02"]
    assert len(halts) == 6


def test_dry_run_goes_through_the_guard_and_sends_nothing():
    log = FrameLog()
    driver = PowerCubeBus(None, dry_run=True, clock=SimClock(), log=log)
    g = SafetyGuard(driver, ROBOT)
    driver.enable_watchdog(1)
    g.move_ramp_extended(0, 99.0, 99.0, 99.0, position=0.0)
    tgt = P.decode_f32(log.frames("tx")[-1].data)
    assert tgt == pytest.approx(ROBOT.q_max[0] - 1e-3, abs=1e-6)
    assert log.count["rx"] == 0 and all(r.note == "dry-run: not sent" for r in log.frames("tx"))

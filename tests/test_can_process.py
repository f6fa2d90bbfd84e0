"""The simulated arm in a second process (`python -m cubearm.can`), reached over python-can's
udp_multicast interface on loopback: discovery, a ramp move and the halt, with the protocol's
exact frames crossing a real socket."""

from __future__ import annotations

import subprocess
import sys
import time

import can
import msgpack  # noqa: F401  (python-can's udp_multicast needs it: a missing peer fails, never skips)
import pytest

import cubearm

GROUP = "239.74.163.77"


def wait_for_line(p: subprocess.Popen, text: str, timeout: float = 60.0) -> str:
    """The child's first stdout line containing ``text`` (its ready line), read as it comes; fails
    if the child exits or says nothing of the kind within ``timeout`` s."""
    import selectors

    sel = selectors.DefaultSelector()
    assert p.stdout is not None
    sel.register(p.stdout, selectors.EVENT_READ)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not sel.select(timeout=max(0.0, deadline - time.monotonic())):
            break
        line = p.stdout.readline()
        if not line:
            break
        if text in line:
            return line
    err = p.stderr.read() if p.poll() is not None and p.stderr else ""
    raise AssertionError(f"no {text!r} line from the child within {timeout} s (exit {p.poll()}): {err}")


@pytest.fixture()
def arm_process():
    p = subprocess.Popen([sys.executable, "-m", "cubearm.can", "--interface", "udp_multicast", "--channel", GROUP],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_line(p, "Ctrl-C stops")  # its socket is open and its modules answer
    yield p
    p.terminate()
    try:
        p.wait(5)
    except subprocess.TimeoutExpired:
        p.kill()


def test_driver_talks_to_the_arm_in_another_process(arm_process) -> None:
    from cubearm.can import PowerCubeBus

    bus = can.Bus(interface="udp_multicast", channel=GROUP, receive_own_messages=False)
    driver = PowerCubeBus(bus, timeout=0.5, own_bus=True, reset_wait=0.1)
    try:
        found = driver.discover()
        ids = sorted(m.module for m in found)
        assert ids == [1, 2, 3, 4, 5, 6], found
        q0 = driver.read_position(2)
        r = cubearm.Robot.powercube6()
        assert r.q_min[1] <= q0 <= r.q_max[1]
        pos, _state = driver.move_ramp_extended(2, q0 + 0.05, 0.5, 2.0)
        deadline = time.monotonic() + 5.0
        q = driver.read_position(2)
        while abs(q - (q0 + 0.05)) > 1e-3 and time.monotonic() < deadline:
            time.sleep(0.05)
            q = driver.read_position(2)
        assert abs(q - (q0 + 0.05)) < 1e-3  # the other process moved its module 2
        driver.halt_all()
    finally:
        driver.close()
    assert arm_process.poll() is None, arm_process.stderr.read() if arm_process.stderr else ""

"""Example 5: the paper's tracking control over a CAN bus, against simulated PowerCube modules.

The arm is simulated on a python-can ``virtual`` bus in simulated time (fast, deterministic);
the same calls work over socketcan, pcan, ixxat or kvaser with ``PowerCubeBus(open_bus(...))``.

Run: python examples/05_can_bus.py
"""

import tempfile

import numpy as np

import cubearm
from cubearm.can import FrameLog, SafetyError, State, discrete_gains, read_csv, run_on_bus, simulated_bus
from cubearm.can.protocol import flag_names

robot = cubearm.Robot.powercube6()
q0 = np.radians([0.0, -90.0, 0.0, 0.0, 30.0, 0.0])
q1 = q0 + np.radians([30.0, 20.0, -30.0, 45.0, -30.0, 60.0])
D = 1.2  # s


def reference(t):
    """A rest-to-rest quintic; a planned trajectory's ``Trajectory.sample`` fits here too."""
    s = min(max(t / D, 0.0), 1.0)
    moving = 0.0 <= t <= D
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / D if moving else 0.0
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / D**2 if moving else 0.0
    return q0 + (q1 - q0) * p, (q1 - q0) * dp, (q1 - q0) * ddp


# the paper's scheme (3 round trips per module), then two with fewer round trips; the gains are
# the paper's discrete pole placement for each scheme's cycle. state_poll="off" shows the schemes'
# own round trips; the default also reads every module's state word every cycle (one more round
# trip per module: "acc" is then the paper's 18 round trips and 16.4 ms, with full supervision)
for scheme, cycle in (("paper", 0.0164), ("acc", 0.0110), ("pipelined", 0.0030)):
    driver, arm = simulated_bus(robot, q0=q0)
    r = run_on_bus(driver, robot, reference, discrete_gains(cycle), D + 0.3, scheme=scheme, state_poll="off")
    st = r.stats[2]
    print(
        f"{scheme:>9}: {r.round_trips_per_cycle} round trips, cycle {r.cycle_mean * 1e3:6.3f} ms "
        f"(jitter {st.period_std * 1e3:.3f} ms, reply p50 {st.latency_p50 * 1e3:.3f} / p99 {st.latency_p99 * 1e3:.3f} ms), "
        f"max |error| after 0.2 s {r.max_error(0.2).max():.4f} rad, {r.frames_tx} frames sent"
    )
    assert r.max_error(0.2).max() < 0.02
    driver.close()
    arm.close()

# a fault: module 3 goes silent at t = 0.5 s; every module is halted, the log is complete
with tempfile.TemporaryDirectory() as tmp:
    log = FrameLog(f"{tmp}/frames.csv")
    driver, arm = simulated_bus(robot, q0=q0, driver_kwargs={"log": log})
    arm.inject("silent", 3, at=0.5)
    try:
        run_on_bus(driver, robot, reference, discrete_gains(0.0164), D + 0.3)
    except SafetyError as e:
        print("stopped:", e)
    driver.clock.sleep(0.1)  # module 3's watchdog expires: it stops too
    print("all halted:", arm.all_halted(), "| module 3:", flag_names(arm.state(3)))
    assert arm.all_halted() and arm.state(3) & State.COMM_ERROR
    driver.close()
    arm.close()
    print(f"{len(read_csv(f'{tmp}/frames.csv'))} frames in the CSV log")

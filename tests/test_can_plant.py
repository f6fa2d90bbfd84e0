"""Hardware in the loop, simulated: the tracking loop over the virtual CAN bus against simulated
modules whose physics is the rigid-body PowerCube arm tracks as well as the direct simulation."""

from __future__ import annotations

import numpy as np
import pytest

import cubearm
from cubearm.can import CanError, ModuleCommand, run_on_bus, simulated_bus
from cubearm.can.plant_backend import PowerCubeBackend
from cubearm.control import design_gains
from cubearm.simulate import simulate


@pytest.fixture(scope="module")
def traj() -> cubearm.Trajectory:
    """The demo's trajectory: the packaged pick-and-place task, planned as `cubearm demo` does."""
    from importlib.resources import files

    from cubearm.task import parse_task
    from cubearm.task_plan import plan_task

    text = files("cubearm").joinpath("tasks/pick_place.toml").read_text(encoding="utf-8")
    return plan_task(cubearm.Robot.powercube6(), parse_task(text, "pick_place.toml")).trajectory


def test_bus_run_on_the_rigid_body_arm_tracks_like_the_direct_simulation(traj: cubearm.Trajectory) -> None:
    r = traj.robot
    driver, arm = simulated_bus(r, q0=traj.sample(0.0)[0], backend=PowerCubeBackend(r))
    try:
        # 2 round trips per module plus the state read: the paper's 18 round trips a cycle
        res = run_on_bus(driver, r, traj, design_gains().kd, traj.duration + 0.5, scheme="acc")
    finally:
        driver.close()
        arm.close()
    assert res.completed
    assert abs(res.cycle_mean - 0.0164) < 2e-4  # the paper's cycle with six modules
    bus = res.max_error(0.2)
    direct = simulate(traj, "powercube").max_errors_after(0.2)[0]
    assert np.all(bus < 0.02) and np.all(direct < 0.02)  # the paper's Fig. 4 bound
    # one physics (the same Rust plant); the loops differ in their measurements (the bus loop
    # differentiates time-stamped positions, the direct one reads quantised velocities) and bus
    # timing: measured 1.36x the direct run's largest error for this seed (1.09-1.43 on seeds 0-2)
    assert bus.max() < 1.5 * direct.max()


def test_backend_follows_a_ramp_against_gravity() -> None:
    r = cubearm.Robot.powercube6()
    be = PowerCubeBackend(r)
    q0 = np.radians([0, -60, -90, 0, -30, 0])
    be.reset(0.0, q0)
    cmds = [ModuleCommand("hold") for _ in range(6)]
    cmds[1] = ModuleCommand("ramp", target=q0[1] + 0.3, velocity=0.5, acceleration=2.0)
    for k in range(1, 2001):
        q, qd, cur = be.step(k * 1e-3, cmds)
    assert abs(q[1] - (q0[1] + 0.3)) < 2e-3  # reached the target within the servo's error
    assert np.all(np.abs(q[[0, 2, 3, 4, 5]] - q0[[0, 2, 3, 4, 5]]) < 2e-3)  # the others held
    assert cur.shape == (6,) and np.all(cur >= r.actuator("igap") - 1e-12)
    with pytest.raises(CanError, match="not modelled"):
        be.step(2.1, [ModuleCommand("spin")] * 6)


def test_backend_in_current_mode_in_the_arm_runs_at_the_motor_model_velocity() -> None:
    """Joint 1 turns about the vertical axis: no gravity load, so in current mode it settles at
    the motor model's unloaded velocity (I - igap) / (kb G) while the other servos hold."""
    r = cubearm.Robot.powercube6()
    be = PowerCubeBackend(r)
    q0 = np.radians([0, -60, -90, 0, -30, 0])
    be.reset(0.0, q0)
    cmds = [ModuleCommand("hold") for _ in range(6)]
    cmds[0] = ModuleCommand("current", current=-5.0)
    for k in range(1, 601):
        q, qd, cur = be.step(k * 1e-3, cmds)
    igap, kb, g = (r.actuator(k)[0] for k in ("igap", "kb", "gear_ratio"))
    assert qd[0] == pytest.approx(-(5.0 - igap) / (kb * g), rel=1e-3)
    assert cur[0] == -5.0  # the module regulates the commanded current
    assert np.all(np.abs(q[1:] - q0[1:]) < 2e-3)  # the others held
    # a ramp command returns it to position mode: it stops and holds
    cmds[0] = ModuleCommand("ramp", target=float(q[0]) - 0.2, velocity=1.0, acceleration=5.0)
    for k in range(601, 2001):
        q, qd, cur = be.step(k * 1e-3, cmds)
    assert abs(qd[0]) < 1e-3 and cur[0] == pytest.approx(r.actuator("igap")[0], abs=0.05)


def test_the_simulated_modules_are_the_plant_with_its_thresholds() -> None:
    """The default physics behind the simulated bus is the Rust plant of simulate(): an
    acceleration below the modules' smallest (0.04 rad/s^2, paper V-D) is not taken, just above it
    the joint moves by u t^2 / 2, as in the plant's own test."""
    r = cubearm.Robot.powercube6()
    q0 = np.array([0.2, -1.2, -1.0, 0.3, -0.3, -0.5])
    driver, arm = simulated_bus(r, q0=q0, driver_kwargs={"reset_wait": 0.01})
    try:
        assert isinstance(arm.backend, PowerCubeBackend)
        driver.move_ramp_extended(1, q0[0] + 2.0, 1.0, 0.039)
        driver.clock.sleep(2.0)
        assert abs(driver.read_position(1) - q0[0]) < 1e-9 + arm.position_resolution
        driver.move_ramp_extended(1, q0[0] + 2.0, 1.0, 0.041)
        driver.clock.sleep(2.0)
        moved = driver.read_position(1) - q0[0]
        assert 0.07 < moved < 0.09  # 0.041 * 2^2 / 2 = 0.082 rad, less the servo's lag
    finally:
        driver.close()
        arm.close()

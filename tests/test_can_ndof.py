"""A 7-joint arm of PowerCube modules (tests/robots/powercube7.toml) over the simulated bus, end to
end: validation, tracking with supervision and the goal tolerance (API and `cubearm run`), a module
that stops answering, identification (API and `cubearm identify`), and arms that cannot run on
PowerCube modules refused before any frame."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cubearm
from cubearm import identify as ident
from cubearm._io import write_atomic
from cubearm.can import (
    PowerCubeBackend,
    SafetyError,
    SensorNoise,
    Tolerances,
    TrajectoryRefused,
    run_on_bus,
    simulated_bus,
    validate_for_motion,
)
from cubearm.control import design_gains
from cubearm.errors import ModelError
from cubearm.limits import Limits

HERE = Path(__file__).parent
ARM7 = HERE / "robots" / "powercube7.toml"
R7 = cubearm.Robot.from_file(str(ARM7))
NO_MOTOR = HERE.parent / "crates" / "cubearm" / "tests" / "robots" / "panda.toml"
VIA = np.radians([[0, 30, 0, 60, 0, 30, 0], [40, 10, 20, 80, -30, -20, 45], [-20, 35, -10, 50, 20, 40, -30]])


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cubearm.cli", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def traj() -> cubearm.Trajectory:
    return cubearm.plan(R7, VIA)


def test_the_test_arm_has_seven_powercube_modules() -> None:
    assert R7.dof == 7 and R7.has_motor_model
    assert R7.modules == ["PR-090"] * 3 + ["PR-070"] * 2 + ["PW-0701", "PW-0702"]
    # straight up at q = 0: 0.27 + 0.35 + 0.30 + 0.15 m
    np.testing.assert_allclose(R7.fk(np.zeros(7))[:3, 3], [0.0, 0.0, 1.07], atol=1e-12)


def test_run_on_bus_tracks_seven_modules_within_the_tolerances(traj: cubearm.Trajectory) -> None:
    check = validate_for_motion(traj, R7)
    driver, arm = simulated_bus(R7, q0=traj.sample(0.0)[0], driver_kwargs={"reset_wait": 0.01})
    try:
        for m in arm.module_ids:
            driver.reset(m)
        res = run_on_bus(driver, R7, traj, design_gains().kd, traj.duration + 0.5, validated=check)
    finally:
        driver.close()
        arm.close()
    assert res.completed, res.stop_reason
    assert res.module_ids == [1, 2, 3, 4, 5, 6, 7] and res.q.shape[1] == 7
    # 3 round trips per module plus every module's state: 28 a cycle
    assert res.round_trips_per_cycle == 28
    # the paper's bound on its arm (Fig. 4), and the goal tolerance that "completed" implies
    assert np.all(res.max_error(0.2) < 0.02), res.max_error(0.2)
    tol = Tolerances.for_robot(R7)
    assert tol.path.shape == (7,)
    assert np.all(np.abs(arm.positions() - traj.sample(traj.duration)[0]) <= tol.goal)


def test_a_seventh_module_that_stops_answering_is_named(traj: cubearm.Trajectory) -> None:
    driver, arm = simulated_bus(R7, q0=traj.sample(0.0)[0], driver_kwargs={"reset_wait": 0.01})
    try:
        for m in arm.module_ids:
            driver.reset(m)
        arm.inject("silent", 7, at=arm.time + 0.5)
        with pytest.raises(SafetyError) as ei:
            run_on_bus(driver, R7, traj, design_gains().kd, traj.duration + 0.5)
        assert ei.value.module == 7 and "module 7" in str(ei.value)
        assert all(arm.module(m).halted for m in range(1, 7))  # HALT reached the six that answer
    finally:
        driver.close()
        arm.close()


def test_a_start_far_from_the_trajectory_is_refused_naming_the_joint(traj: cubearm.Trajectory) -> None:
    q0 = traj.sample(0.0)[0].copy()
    q0[6] += 0.5
    driver, arm = simulated_bus(R7, q0=q0, driver_kwargs={"reset_wait": 0.01})
    try:
        with pytest.raises(TrajectoryRefused, match="joint 7"):
            run_on_bus(driver, R7, traj, design_gains().kd, traj.duration + 0.5)
        assert not [f for f in driver.log.frames("tx") if f.data[:2] == b"\x0b\x0e"]  # no motion command
    finally:
        driver.close()
        arm.close()


def test_per_joint_lists_have_the_robots_length(traj: cubearm.Trajectory) -> None:
    with pytest.raises(cubearm.InputError, match=r"expected 7 values \(one per joint\), got 6"):
        ident.parse_ids("1,2,3,4,5,6", 7)
    with pytest.raises(cubearm.InputError, match=r"\(7, 2\)"):
        run_on_bus(None, R7, traj, np.ones((6, 2)))  # type: ignore[arg-type]
    with pytest.raises(cubearm.InputError, match="expected one tolerance or 7"):
        Tolerances.for_robot(R7, path=[0.1] * 6)
    # the simulated arm as its own process: one line, no traceback
    p = subprocess.run([sys.executable, "-m", "cubearm.can", "--robot", str(ARM7), "--ids", "1,2,3,4,5,6"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--ids: expected 7 values (one per joint), got 6" in p.stderr
    assert "Traceback" not in p.stderr


def test_cubearm_run_over_seven_simulated_modules(traj: cubearm.Trajectory, tmp_path: Path) -> None:
    f = write_atomic(tmp_path / "traj.json", traj.to_json())
    log = tmp_path / "frames.csv"
    p = cli("run", str(f), "--robot", str(ARM7), "--bus", "sim", "--log", str(log))
    assert p.returncode == 0, p.stderr
    # the CLI's scheme "acc": 2 round trips per module plus every module's state, 21 a cycle
    m = re.search(r"(\d+) cycles, 21 round trips per cycle, mean cycle ([0-9.]+) ms, completed", p.stdout)
    assert m, p.stdout
    err = re.search(r"max \|position error\| after 0.2 s \(rad\): \[([^\]]*)\]", p.stdout)
    assert err and len(err.group(1).split()) == 7 and max(float(v) for v in err.group(1).split()) < 0.02
    with open(log, newline="") as fh:
        ids = {int(r["id"], 16) for r in csv.DictReader(fh)}
    assert 0x0E7 in ids and 0x0A7 in ids  # module 7 was commanded and answered
    p = cli("fk", *["0"] * 6, "--robot", str(ARM7))
    assert p.returncode == 2 and "fk: expected 7 joint values (one per joint of powercube7), got 6" in p.stderr
    p = cli("fk", *["0"] * 7, "--robot", str(ARM7), "--json")
    assert p.returncode == 0 and np.allclose(json.loads(p.stdout)["position_m"], [0.0, 0.0, 1.07]), p.stdout
    p = cli("run", str(f), "--robot", str(ARM7), "--bus", "sim", "--sim-start", *["0"] * 6)
    assert p.returncode == 2 and "--sim-start: expected 7 values (one per joint, deg), got 6" in p.stderr
    p = cli("run", str(f), "--robot", str(ARM7), "--bus", "sim", "--path-tolerance", *["1"] * 6)
    assert p.returncode == 2 and "--path-tolerance: expected 1 value or 7 values (one per joint), got 6" in p.stderr


def test_identification_of_seven_modules_recovers_their_parameters() -> None:
    rng = np.random.default_rng(5)
    f = rng.uniform(0.85, 1.15, (3, 7))
    f[:, 1:3] = f[:, :1]  # joints 1-3 are one module type (PR-090), 4-5 another (PR-070)
    f[:, 4] = f[:, 3]
    true = {k: R7.actuator(k) * f[i] for i, k in enumerate(("igap", "kb", "km"))}
    # a known test mass off the wrist's roll axis, so that every joint but the first is loaded
    payload = R7.with_payload(4.0, [0.15, 0.1, 0.05], np.eye(3) * 0.01)
    backend = PowerCubeBackend(payload, igap=true["igap"], kb=true["kb"], km=true["km"], loaded=False)
    noise = SensorNoise(velocity_std=0.002, velocity_rel=0.005, current_std=0.01, outlier_fraction=0.10)
    driver, arm = simulated_bus(R7, backend=backend, noise=noise, seed=3, driver_kwargs={"reset_wait": 0.01})

    def mount() -> None:
        backend.loaded = True

    try:
        res = ident.identify(driver, R7, load_robot=payload, between_phases=mount, levels=6, samples=8,
                             poses=ident.default_poses(R7, 16, seed=4))
    finally:
        driver.close()
        arm.close()
    for k in ("igap", "kb"):
        rel = np.abs(np.array(res[k]) / true[k] - 1)
        assert rel.max() < 0.02, (k, rel)
    srcs = [j["km_source"] for j in res["joints"]]
    assert srcs[0] == "shared from joint(s) 2, 3"  # joint 1 turns about the vertical: no load
    assert all(s == "fit" for s in srcs[1:]), srcs
    rel = np.abs(np.array(res["km"]) / true["km"] - 1)
    assert rel.max() < 0.02, rel
    assert len(res["joints"]) == 7 and [j["module"] for j in res["joints"]] == list(range(1, 8))


def test_cubearm_identify_over_seven_simulated_modules(tmp_path: Path) -> None:
    frag = tmp_path / "motors.toml"
    p = cli("identify", "--bus", "sim", "--robot", str(ARM7), "--phase", "velocity", "--yes",
            "--json", "--quiet", "--fragment", str(frag))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout[p.stdout.index("{"):])
    # the simulated modules carry the robot file's Table V values
    assert len(d["igap"]) == 7
    np.testing.assert_allclose(d["igap"], R7.actuator("igap"), rtol=0.02)
    np.testing.assert_allclose(d["kb"], R7.actuator("kb"), rtol=0.02)
    assert frag.read_text().count("[[joint]]") == 7
    p = cli("identify", "--bus", "sim", "--robot", str(ARM7), "--ids", "1,2,3,4,5,6")
    assert p.returncode == 2 and "--ids: expected 7 values (one per joint), got 6" in p.stderr


def test_an_arm_without_a_motor_model_is_refused_before_any_frame(tmp_path: Path) -> None:
    panda = cubearm.Robot.from_file(str(NO_MOTOR))
    assert not panda.has_motor_model
    with pytest.raises(ModelError, match=r"joint 1 \(\w+\) motor: missing"):
        simulated_bus(panda)
    with pytest.raises(ModelError, match=r"joint 1 \(\w+\) motor: missing"):
        run_on_bus(None, panda, lambda t: (np.zeros(7),) * 3, (1.0, 1.0), 1.0)  # type: ignore[arg-type]
    with pytest.raises(ModelError, match=r"joint 1 \(\w+\) motor: missing"):
        ident.identify(None, panda)  # type: ignore[arg-type]
    log = tmp_path / "frames.csv"
    p = cli("identify", "--bus", "sim", "--robot", str(NO_MOTOR), "--log", str(log))
    assert p.returncode == 2 and "joint 1" in p.stderr and "motor: missing" in p.stderr and "Traceback" not in p.stderr
    assert not log.exists() or len(log.read_text().splitlines()) <= 1  # no frame
    p = subprocess.run([sys.executable, "-m", "cubearm.can", "--robot", str(NO_MOTOR)], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2 and "joint 1" in p.stderr and "motor: missing" in p.stderr and "Traceback" not in p.stderr
    mid = 0.5 * (panda.q_min + panda.q_max)  # a slow move, built directly (plan needs no more)
    traj = cubearm.Trajectory(panda, np.array([mid, mid + 0.3]), np.full(3, 1.0), Limits.from_robot(panda), None, 1.0, 1.0)
    f = write_atomic(tmp_path / "traj.json", traj.to_json())
    p = cli("run", str(f), "--robot", str(NO_MOTOR), "--bus", "sim", "--log", str(log))
    assert p.returncode == 2 and "joint 1" in p.stderr and "motor: missing" in p.stderr and "Traceback" not in p.stderr
    assert not log.exists() or len(log.read_text().splitlines()) <= 1

"""The fault-injection matrix of the hardware path (issue 11): each way a run must refuse, stop or
fail cleanly, as a test, against simulated modules on a virtual bus (virtual time) and through the
command line. Items:

1. validate before motion   2. start state   3. supervision while moving   4. halting first
5. bounded inputs           6. no traceback  7. outputs                    8. one physics
9. tests that cannot pass by accident (the native boundary: test_native_boundary.py)

Every refusal or stop asserts what was said (limit, joint, time), that no motion command went out
before a refusal, and that every module ends halted after a stop.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cubearm
from cubearm import cli
from cubearm.can import (
    FrameLog,
    PowerCubeBackend,
    SafetyError,
    Tolerances,
    TrajectoryRefused,
    discrete_gains,
    go_to_start,
    read_csv,
    run_on_bus,
    simulated_bus,
    validate_for_motion,
)
from cubearm.collision import Box, default_model
from cubearm.control import design_gains
from cubearm.errors import CubearmError, InputError
from cubearm.simulate import simulate

from test_can_process import wait_for_line

R = cubearm.Robot.powercube6()
START = np.radians([0.0, -60.0, -90.0, 0.0, -30.0, 0.0])
END = np.radians([40.0, -75.0, -70.0, 30.0, 10.0, 40.0])
GAINS = design_gains().kd
TASK = """
[task]
name = "small move"
robot = "powercube6"

[planner]
method = "paper"  # hand edits of via-points and interval lengths below use the paper-class format

[collision]
margin = 0.005

[[via]]
q_deg = [0, -60, -90, 0, -30, 0]

[[via]]
q_deg = [40, -75, -70, 30, 10, 40]

[[environment.box]]
name = "table"
center = [0.0, 0.0, -0.3]
size = [1.0, 1.0, 0.04]
"""


def run_cli(*args: str) -> tuple[int, str, str]:
    """``cubearm ARGS`` in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = cli.main(list(args))
        except SystemExit as e:  # argparse
            rc = int(e.code or 0)
    return rc, out.getvalue(), err.getvalue()


def one_line(err: str) -> None:
    """The error is one line of ours (argparse adds its usage line above its own), no traceback."""
    assert "Traceback" not in err, err
    lines = [x for x in err.strip().splitlines() if not x.startswith("usage:") and not x.startswith("  ")]
    assert len(lines) == 1, err


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`cubearm plan` of a 2.3 s move over a cell with a table: its trajectory.json."""
    d = tmp_path_factory.mktemp("planned")
    (d / "task.toml").write_text(TASK, encoding="utf-8")
    rc, out, err = run_cli("plan", str(d / "task.toml"), "--out", str(d / "out"))
    assert rc == 0, err
    return d / "out" / "trajectory.json"


@pytest.fixture(scope="module")
def traj(planned: Path) -> cubearm.Trajectory:
    return cli.load_trajectory(str(planned), None)[0]


def paper_fields(planned: Path) -> dict[str, Any]:
    """The planned file in the older paper-class format (``cubearm-trajectory-1``, still read by
    ``run``), whose via-points and interval lengths a hand edit can change one by one."""
    d = json.loads(planned.read_text(encoding="utf-8"))
    k, lim = d["knots"], d["limits"]
    t = k["times"]
    assert len(t) == len(k["via"]) + 2, "the fixture plans the paper's class"
    return {
        "format": "cubearm-trajectory-1", "robot": d["robot"], "via_points": [k["positions"][i] for i in k["via"]],
        "h": [b - a for a, b in zip(t, t[1:])], "objective": d["objective"],
        "settings": {**d["settings"], "current_limit": lim["current"]},
        "limits": {key: lim[key] for key in ("velocity", "acceleration", "jerk", "position")}, "stats": d["stats"],
        "environment": d["environment"],
    }


def edited(planned: Path, tmp: Path, **changes: Any) -> Path:
    """The planned file with top-level fields changed; via-points or interval lengths are edited
    in the paper-class format (:func:`paper_fields`)."""
    paper = "h" in changes or "via_points" in changes
    d = paper_fields(planned) if paper else json.loads(planned.read_text(encoding="utf-8"))
    d.update(changes)
    f = tmp / "edited.json"
    f.write_text(json.dumps(d), encoding="utf-8")
    return f


@pytest.fixture
def rig():
    made = []

    def _rig(q0: Any = START, **kw: Any):
        dkw = kw.pop("driver_kwargs", {})
        dkw.setdefault("reset_wait", 0.01)
        driver, arm = simulated_bus(R, q0=q0, driver_kwargs=dkw, **kw)
        made.append((driver, arm))
        return driver, arm

    yield _rig
    for d, a in made:
        d.close()
        a.close()


def motion_frames(log: FrameLog) -> list[Any]:
    """Motion commands sent (SETMOVE, or a ramp set-point parameter)."""
    return [r for r in log.frames("tx") if r.data[:1] == b"\x0b" or r.data[:2] in (b"\x08\x4f", b"\x08\x50")]


def halts(log: FrameLog) -> set[int]:
    return {r.can_id - 0x0E0 for r in log.frames("tx") if r.data == b"\x02"}


# -- 1. validate before motion ------------------------------------------------------------------
def test_1_intervals_cut_to_a_tenth_are_refused_before_the_bus_opens(planned: Path, tmp_path: Path) -> None:
    d = paper_fields(planned)
    f = edited(planned, tmp_path, h=[h / 10 for h in d["h"]])
    log = tmp_path / "frames.csv"
    rc, out, err = run_cli("run", str(f), "--log", str(log))
    assert rc == 2 and "refused before any motion" in err
    assert "limit of joint" in err and "exceeded by" in err and "at t = " in err
    one_line(err)
    assert not log.exists()  # nothing was sent: the bus was never opened


def test_1_a_via_point_outside_its_limits_is_refused(planned: Path, tmp_path: Path) -> None:
    d = paper_fields(planned)
    via = d["via_points"]
    via[1][0] = math.radians(250.0)
    rc, _, err = run_cli("run", str(edited(planned, tmp_path, via_points=via)))
    assert rc == 2 and "via-point 1: joint 1 at 250.000 deg is outside its limits [-180.0, 180.0] deg" in err


def test_1_the_robots_limits_are_checked_not_the_files(tmp_path: Path) -> None:
    fast = {k: 3 * R.actuator(f"max_{k}") for k in ("velocity", "acceleration", "jerk")}
    t = cubearm.plan(R, np.array([START, END]), limits=fast, current_limit=None, kJ=1e-6)  # fast: at the 3x limits
    f = tmp_path / "fast.json"
    f.write_text(t.to_json(), encoding="utf-8")
    with pytest.raises(TrajectoryRefused) as e:
        validate_for_motion(t, R, current_limit=None)
    assert e.value.limit in ("velocity", "acceleration", "jerk") and e.value.joint is not None and e.value.t is not None
    assert e.value.value > e.value.bound
    rc, _, err = run_cli("run", str(f), "--current-limit", "none")
    assert rc == 2 and f"{e.value.limit} limit of joint {e.value.joint}" in err


def test_1_an_interval_outside_the_planner_range_is_refused(planned: Path, tmp_path: Path) -> None:
    d = paper_fields(planned)
    rc, _, err = run_cli("run", str(edited(planned, tmp_path, h=[1e9] + d["h"][1:])))
    assert rc == 2 and "interval 1 lasts 1e+09 s, outside the planner's range [0.001, 20] s" in err


def test_1_collisions_with_the_recorded_cell_are_refused(planned: Path, traj: cubearm.Trajectory, tmp_path: Path) -> None:
    # a box where the hand passes half way
    q_mid = traj.sample(traj.duration / 2)[0]
    b = default_model(R).boxes(q_mid)
    k = b.body.index("link6")
    d = json.loads(planned.read_text(encoding="utf-8"))
    env = d["environment"]
    assert env["margin"] == 0.005 and [x["name"] for x in env["boxes"]] == ["table"]  # what plan recorded
    env["boxes"].append({"name": "post", "center": b.center[k].tolist(), "size": [0.05, 0.05, 0.05],
                         "rotation": np.eye(3).tolist()})
    rc, _, err = run_cli("run", str(edited(planned, tmp_path, environment=env)))
    assert rc == 2 and "refused before any motion: collision at t = " in err and "env" in err
    # the same cell from a task file given with --task
    task = tmp_path / "cell.toml"
    task.write_text(TASK + f"""
[[environment.box]]
name = "post"
center = {b.center[k].tolist()}
size = [0.05, 0.05, 0.05]
""", encoding="utf-8")
    rc, _, err = run_cli("run", str(planned), "--task", str(task))
    assert rc == 2 and "collision at t = " in err


def test_1_the_api_refuses_and_halts_before_any_motion(rig, traj: cubearm.Trajectory) -> None:
    driver, arm = rig()
    bad = traj.retimed(traj.h / 10)
    with pytest.raises(TrajectoryRefused, match="refused before any motion: .* limit of joint") as e:
        run_on_bus(driver, R, bad, GAINS)
    assert e.value.limit in ("velocity", "acceleration", "jerk", "torque", "module current")
    assert not motion_frames(driver.log)
    assert halts(driver.log) == {1, 2, 3, 4, 5, 6} and arm.all_halted()


def test_1_plan_exits_non_zero_on_a_collision_and_run_refuses_it(tmp_path: Path) -> None:
    task = tmp_path / "folds.toml"  # the README example before its fix: link 2 folds into the base
    task.write_text("""
[task]
name = "folds into the base"
[planner]
kT = 10.0
kJ = 1.0
[[via]]
q_deg = [0.0, -60.0, -90.0, 0.0, -30.0, 0.0]
[[via]]
q_deg = [150.0, -110.0, -150.0, 120.0, 90.0, 150.0]
[[via]]
q_deg = [-150.0, -200.0, -40.0, -150.0, -100.0, -160.0]
[[via]]
q_deg = [0.0, -60.0, -90.0, 0.0, -30.0, 0.0]
""", encoding="utf-8")
    rc, _, err = run_cli("plan", str(task), "--out", str(tmp_path / "a"))
    assert rc == 2 and "the trajectory collides at t = " in err and "--allow-collisions" in err
    one_line(err)
    assert not (tmp_path / "a" / "trajectory.json").exists()
    rc, _, err = run_cli("plan", str(task), "--out", str(tmp_path / "b"), "--allow-collisions")
    assert rc == 0 and "warning: collision at t = " in err
    rc, _, err = run_cli("run", str(tmp_path / "b" / "trajectory.json"))
    assert rc == 2 and "refused before any motion: collision at t = " in err


@pytest.mark.parametrize("example", ["near_limits.toml", "pick_place.toml"])
def test_1_the_readme_examples_are_collision_free(example: str, tmp_path: Path) -> None:
    f = Path(__file__).resolve().parents[1] / "examples" / example
    rc, out, err = run_cli("plan", str(f), "--out", str(tmp_path))
    assert rc == 0, err
    assert "collision check: collision-free within 5 mm" in out
    validate_for_motion(cli.load_trajectory(str(tmp_path / "trajectory.json"), None)[0], R)


# -- 2. start state -----------------------------------------------------------------------------
def test_2_a_start_1_rad_away_is_refused_before_any_motion(rig, traj: cubearm.Trajectory) -> None:
    q0 = START.copy()
    q0[0] += 1.0
    driver, arm = rig(q0=q0)
    with pytest.raises(TrajectoryRefused) as e:
        run_on_bus(driver, R, traj, GAINS)
    assert e.value.limit == "start" and e.value.joint == 1
    assert re.search(r"joint 1 \(module 1\) is at 57\.3.. deg, \+57\.3.. deg from the trajectory's start", str(e.value))
    assert not motion_frames(driver.log)
    assert arm.all_halted() and np.allclose(arm.positions(), q0)


def test_2_go_to_start_is_a_slow_checked_move(rig, traj: cubearm.Trajectory) -> None:
    q0 = START + np.radians([20.0, 10.0, -10.0, 15.0, 20.0, -25.0])
    driver, arm = rig(q0=q0)
    tol = Tolerances.for_robot(R)
    move = go_to_start(driver, R, START, gains=GAINS, fraction=0.2, tolerances=tol, scheme="acc")
    assert move is not None and move.completed
    # at most 20% of the velocity limits on the way (the reference; the joints within the path tolerance)
    assert np.all(np.abs(move.qd_ref).max(axis=0) <= 0.2 * R.actuator("max_velocity") * (1 + 1e-6))
    assert np.all(np.abs(arm.positions() - START) <= tol.goal)
    r = run_on_bus(driver, R, traj, GAINS, scheme="acc")  # and now the run starts
    assert r.completed
    assert go_to_start(driver, R, END, gains=GAINS, tolerances=tol) is None  # already there


def test_2_go_to_start_refuses_a_move_that_collides(rig) -> None:
    q0 = START + np.radians([60.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    driver, arm = rig(q0=q0)
    mid = (q0 + START) / 2
    b = default_model(R).boxes(mid)
    k = b.body.index("link6")
    post = Box(b.center[k], [0.05, 0.05, 0.05])
    with pytest.raises(TrajectoryRefused, match="refused before any motion: collision at t = "):
        go_to_start(driver, R, START, gains=GAINS, env=[post])
    assert not motion_frames(driver.log) and arm.all_halted() and np.allclose(arm.positions(), q0)


def test_2_the_cli_refuses_a_far_start_and_goes_there_on_request(planned: Path) -> None:
    far = ["30", "-60", "-90", "0", "-30", "0"]
    rc, _, err = run_cli("run", str(planned), "--sim-start", *far)
    assert rc == 2 and "joint 1 (module 1) is at 30.000 deg, +30.000 deg from the trajectory's start" in err
    assert "--go-to-start" in err
    rc, out, err = run_cli("run", str(planned), "--sim-start", *far, "--go-to-start")
    assert rc == 0, err
    assert "moved to the start: scheme 'acc'" in out and out.rstrip().count("completed") == 2


# -- 3. supervision while moving ----------------------------------------------------------------
def test_3_a_module_halted_by_itself_is_seen_within_one_cycle(rig, traj: cubearm.Trajectory) -> None:
    driver, arm = rig()
    arm.inject("halt", 4, at=0.8)  # e.g. an emergency-stop input: HALTED without ERROR
    with pytest.raises(SafetyError) as e:
        run_on_bus(driver, R, traj, GAINS, scheme="acc")
    assert e.value.module == 4 and "module 4 reports" in e.value.reason and "HALTED" in e.value.reason
    fault = next(f.t_ns for f in arm.frames if f.note == "module 4: fault halt")
    first_halt = next(r.t_ns for r in driver.log.frames("tx") if r.data == b"\x02")
    assert 0 < (first_halt - fault) * 1e-9 < e.value.result.cycle_mean + 0.002
    assert arm.all_halted()


def test_3_a_position_jump_stops_the_run(rig, traj: cubearm.Trajectory) -> None:
    driver, arm = rig()
    arm.inject("bias", 3, at=0.8, offset=0.8)
    with pytest.raises(SafetyError, match=r"module 3 \(joint 3\): its reported position jumped by \+0\.8") as e:
        run_on_bus(driver, R, traj, GAINS, scheme="acc")
    assert e.value.module == 3 and arm.all_halted()


def test_3_the_path_tolerance_stops_a_stalled_joint(rig, traj: cubearm.Trajectory) -> None:
    driver, arm = rig()
    arm.inject("stall", 2, at=0.5)  # acknowledges, does not move, reports no fault
    with pytest.raises(SafetyError, match=r"joint 2 \(module 2\): tracking error .* exceeds the path tolerance 0.0500 rad") as e:
        run_on_bus(driver, R, traj, GAINS, scheme="acc")
    assert e.value.module == 2 and arm.all_halted()
    err = np.abs(e.value.result.error).max(axis=0)
    assert err[1] < 0.05 + 0.02  # stopped within about a cycle of crossing the tolerance


def test_3_the_goal_tolerance_is_checked_at_the_end(rig, traj: cubearm.Trajectory) -> None:
    driver, arm = rig()
    arm.inject("bias", 5, at=traj.duration - 0.3, offset=0.03)  # within the jump and path tolerances
    with pytest.raises(SafetyError, match=r"joint 5 \(module 5\) stopped \+0\.03.. rad .* beyond the goal tolerance 0.0100 rad"):
        run_on_bus(driver, R, traj, GAINS, scheme="acc")
    assert arm.all_halted()


def test_3_tolerances_come_from_the_command_line(planned: Path) -> None:
    rc, _, err = run_cli("run", str(planned), "--path-tolerance", "0.01")  # deg: tighter than the tracking
    assert rc == 2 and "exceeds the path tolerance 0.0002 rad" in err and "HALT acknowledged by module(s) 1, 2, 3, 4, 5, 6" in err
    rc, _, err = run_cli("run", str(planned), "--path-tolerance", "0")
    assert rc == 2 and "must be a finite angle in (0, 180] deg" in err
    rc, _, err = run_cli("run", str(planned), "--goal-tolerance", "1", "2")
    assert rc == 2 and "--goal-tolerance: expected 1 value or 6 values (one per joint), got 2" in err


def test_3_a_callable_reference_is_checked_sample_by_sample(rig) -> None:
    driver, arm = rig()

    def ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # a jump of joint 6 at 0.3 s
        q = START.copy()
        if t > 0.3:
            q[5] = R.q_max[5] + 0.1
        return q, np.zeros(6), np.zeros(6)

    with pytest.raises(SafetyError, match=r"joint 6: the reference at t = 0\.3.* leaves the robot's limits"):
        run_on_bus(driver, R, ref, GAINS, 1.0)
    assert arm.all_halted()


# -- 4. halting first ---------------------------------------------------------------------------
class FullDisk:
    """A file that fails every write after ``after`` of them (ENOSPC), as a full disk does."""

    def __init__(self, f: Any, after: int) -> None:
        self.f, self.after, self.writes = f, after, 0

    def write(self, s: str) -> int:
        self.writes += 1
        if self.writes > self.after:
            raise OSError(28, "No space left on device")
        return self.f.write(s)

    def flush(self) -> None:
        if self.writes > self.after:
            raise OSError(28, "No space left on device")
        self.f.flush()

    def close(self) -> None:
        self.f.close()

    @property
    def closed(self) -> bool:
        return self.f.closed


def full_disk_log(path: Path, after: int) -> FrameLog:
    log = FrameLog(path)
    log._file = FullDisk(log._file, after)  # type: ignore[assignment]
    log._csv = csv.writer(log._file)
    return log


def test_4_a_log_failure_during_the_halt_does_not_stop_it(rig, traj: cubearm.Trajectory, tmp_path: Path) -> None:
    log = full_disk_log(tmp_path / "frames.csv", after=10**9)
    driver, arm = rig(driver_kwargs={"log": log})
    arm.inject("error", 2, at=0.5)
    n = {"rows": 0}

    def fill_disk(k: int, t: float) -> None:  # the disk fills just before the fault
        if t > 0.45 and n["rows"] == 0:
            n["rows"] = log._file.writes  # type: ignore[attr-defined]
            log._file.after = n["rows"]  # type: ignore[attr-defined]

    with pytest.raises(SafetyError) as e:
        run_on_bus(driver, R, traj, GAINS, scheme="acc", on_cycle=fill_disk)
    assert "the frame log failed: [Errno 28] No space left on device" in str(e.value)
    assert arm.all_halted() and halts(driver.log) == {1, 2, 3, 4, 5, 6}  # the halt went on
    assert e.value.halted == [1, 2, 3, 4, 5, 6]


def test_4_a_log_failure_while_moving_stops_the_run_after_the_halt(rig, traj: cubearm.Trajectory, tmp_path: Path) -> None:
    log = full_disk_log(tmp_path / "frames.csv", after=2000)
    driver, arm = rig(driver_kwargs={"log": log})
    with pytest.raises(SafetyError, match=r"the frame log failed: \[Errno 28\] No space left on device"):
        run_on_bus(driver, R, traj, GAINS, scheme="acc")
    assert arm.all_halted() and log.error is not None
    assert len(read_csv(tmp_path / "frames.csv")) > 1000  # what was written before stays readable


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_4_sigterm_and_sighup_halt_like_ctrl_c(planned: Path, tmp_path: Path, sig: int, status: int) -> None:
    log = tmp_path / "frames.csv"
    p = subprocess.Popen([sys.executable, "-m", "cubearm.cli", "run", str(planned), "--log", str(log)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_line(p, "tracking ")  # the modules were reset; the loop starts
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == status, err
    assert f"terminated by {signal.Signals(sig).name} (every module was sent HALT; acknowledged by 1, 2, 3, 4, 5, 6)" in err
    assert "Traceback" not in err and "not properly shut down" not in err
    rows = read_csv(log)
    assert {r.can_id - 0x0E0 for r in rows if r.direction == "tx" and r.data == b"\x02"} == {1, 2, 3, 4, 5, 6}


def test_4_a_completed_cli_run_shuts_the_bus_down_cleanly(planned: Path) -> None:
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "run", str(planned)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "completed" in p.stdout and p.stderr == ""


# -- 5. bounded inputs --------------------------------------------------------------------------
def test_5_rates_durations_counts_and_settle_times_are_bounded(traj: cubearm.Trajectory, planned: Path) -> None:
    with pytest.raises(InputError, match=r"rate_hz must be a finite number in \[1, 100000\] Hz, got 1e\+09"):
        traj.check(rate_hz=1e9)
    with pytest.raises(InputError, match=r"dense_samples must be an integer in 2..1000"):
        cubearm.plan(R, np.array([START, END]), current_mode="dense", dense_samples=10**7)
    with pytest.raises(InputError, match="settle"):
        simulate(traj, settle=math.nan)
    with pytest.raises(InputError, match="t_end"):
        run_on_bus(None, R, traj, GAINS, math.inf)  # type: ignore[arg-type]
    for args, needle in [
        (("plan", "x.toml", "--rate", "1e9"), "argument --rate: must be a finite number in [1, 100000] Hz"),
        (("plan", "x.toml", "--rate", "-5"), "argument --rate: must be a finite number"),
        (("plan", "x.toml", "--rate", "nan"), "argument --rate: must be a finite number"),
        (("run", str(planned), "--settle", "nan"), "argument --settle: must be a finite number in [0, 60] s"),
        (("run", str(planned), "--settle", "-10"), "argument --settle: must be a finite number in [0, 60] s"),
        (("run", str(planned), "--period", "0"), "argument --period: must be a finite number"),
        (("run", str(planned), "--approach-speed", "2"), "argument --approach-speed: must be a finite number in (0, 1]"),
        (("identify", "--bus", "sim", "--samples", "0"), "argument --samples: must be an integer in 2..10000"),
    ]:
        rc, _, err = run_cli(*args)
        assert rc == 2 and needle in err, (args, err)
        one_line(err)


# -- 6. no traceback for a user's mistake ---------------------------------------------------------
@pytest.mark.parametrize("what", ["task-latin1", "robot-binary", "traj-list", "traj-null", "traj-limits-list",
                                  "traj-settings-number", "traj-not-json", "traj-binary", "ids", "sim-start"])
def test_6_user_mistakes_end_with_one_line(what: str, planned: Path, tmp_path: Path) -> None:
    f = tmp_path / "f"
    d = json.loads(planned.read_text(encoding="utf-8"))
    if what == "task-latin1":
        f.write_bytes(TASK.replace("small move", "gro\xdfe Bewegung").encode("latin-1"))
        args, needle = ("plan", str(f)), "the task file is not UTF-8 text"
    elif what == "robot-binary":
        f.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
        args, needle = ("robot", "show", "--toml", "--robot", str(f)), "the robot file is not UTF-8 text"
    elif what == "traj-binary":
        f.write_bytes(b"\xff\xfe\x00")
        args, needle = ("run", str(f)), "the trajectory is not UTF-8 text"
    elif what == "ids":
        args, needle = ("identify", "--bus", "sim", "--ids", "a,b"), "--ids: expected 6 comma-separated module ids"
    elif what == "sim-start":
        args, needle = ("run", str(planned), "--sim-start", "1", "2"), "--sim-start: expected 6 values (one per joint, deg), got 2"
    else:
        text = {"traj-list": "[1]", "traj-null": "null", "traj-not-json": "{'a': 1",
                "traj-limits-list": json.dumps({**d, "limits": [1, 2]}),
                "traj-settings-number": json.dumps({**d, "settings": 5})}[what]
        f.write_text(text, encoding="utf-8")
        args = ("run", str(f))
        needle = {"traj-list": "expected a trajectory object from `cubearm plan`, got a JSON list",
                  "traj-null": "got a JSON NoneType", "traj-not-json": "not JSON",
                  "traj-limits-list": "trajectory JSON: limits: expected an object, got an array",
                  "traj-settings-number": "trajectory JSON: settings: expected an object, got a number"}[what]
    rc, _, err = run_cli(*args)
    assert rc == 2 and needle in err, err
    one_line(err)


def test_6_the_can_package_raises_cubearms_errors() -> None:
    from cubearm.can import SimulatedArm

    for call in (lambda: SimulatedArm(R, channel="x-bad", module_ids=[1, 1, 2, 3, 4, 5]),
                 lambda: SimulatedArm(R),
                 lambda: FrameLog(flush="never"),
                 lambda: run_on_bus(None, R, lambda t: (START, 0 * START, 0 * START), GAINS, 1.0, scheme="fast"),  # type: ignore[arg-type]
                 lambda: run_on_bus(None, R, lambda t: (START, 0 * START, 0 * START), "x", 1.0),  # type: ignore[arg-type]
                 lambda: Tolerances.for_robot(R, path=-1.0),
                 lambda: PowerCubeBackend(R, igap=[-1.0] * 6)):
        with pytest.raises(CubearmError):
            call()


# -- 7. outputs -----------------------------------------------------------------------------------
@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_7_outputs_get_the_mode_the_umask_gives(umask: int, mode: int, tmp_path: Path) -> None:
    task = tmp_path / "task.toml"
    task.write_text(TASK, encoding="utf-8")
    old = os.umask(umask)
    try:
        rc, _, err = run_cli("plan", str(task), "--out", str(tmp_path / "out"))
        rc2, _, _ = run_cli("export-urdf", "-o", str(tmp_path / "arm.urdf"))
    finally:
        os.umask(old)
    assert rc == 0 and rc2 == 0, err
    for f in ("trajectory.json", "trajectory.csv", "fig1.png", "fig2.png"):
        assert (tmp_path / "out" / f).stat().st_mode & 0o777 == mode, f
    assert (tmp_path / "arm.urdf").stat().st_mode & 0o777 == mode


def test_7_the_frame_log_refuses_to_overwrite_an_input(planned: Path) -> None:
    before = planned.read_bytes()
    rc, _, err = run_cli("run", str(planned), "--log", str(planned))
    assert rc == 2 and "that is an input file" in err
    assert planned.read_bytes() == before


# -- 8. one physics -------------------------------------------------------------------------------
def test_8_one_gain_design_one_current_formula_and_no_physics_switch(planned: Path) -> None:
    assert discrete_gains(0.0164) == design_gains(0.0164).kd
    rng = np.random.default_rng(3)
    qd, tau = rng.normal(0, 1, (50, 6)), rng.normal(0, 20, (50, 6))
    g = R.actuator("gear_ratio")
    want = R.actuator("igap") + R.actuator("kb") * g * np.abs(qd) + R.actuator("km") * np.abs(tau) / g  # written out
    got = cubearm._native.motor_currents(R._r, qd, tau)
    np.testing.assert_allclose(got, want, rtol=1e-14)
    # the simulated modules' physics is the Rust plant, and their currents are that formula: an
    # arm holding still at START carries its gravity load
    arm = cubearm._native.PowerCubeArm(R._r, START.tolist(), 0, True)
    q, qd0, cur = arm.advance(0.3)
    np.testing.assert_allclose(q, START, atol=1e-9)
    np.testing.assert_allclose(cur, cubearm._native.motor_currents(R._r, np.zeros(6), R.gravity(START)), rtol=1e-9)
    assert not hasattr(cubearm.can, "KinematicBackend")  # no second physics
    rc, _, err = run_cli("run", str(planned), "--physics", "kinematic")
    assert rc == 2 and "unrecognized arguments: --physics" in err


def test_9_the_simulated_current_error_is_a_named_parameter(traj: cubearm.Trajectory) -> None:
    from cubearm.simulate import PAPER_CURRENT_ERROR

    assert PAPER_CURRENT_ERROR == (2.0, 3.0)
    run = simulate(traj, "powercube", current_error=(5.0, 0.0))
    diff = run.current_measured - run.current_predicted
    assert run.settings["current_error"] == (5.0, 0.0)
    assert np.median(diff) == pytest.approx(5.0, abs=0.5)
    none = simulate(traj, "powercube", current_error=(0.0, 0.0))
    assert abs(np.median(none.current_measured - none.current_predicted)) < 0.5

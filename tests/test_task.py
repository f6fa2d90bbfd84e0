"""Task files (every key checked, degrees converted) and the `cubearm plan` command."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cubearm
from cubearm.plan import Trajectory
from cubearm.task import TaskError, parse_task

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "near_limits.toml"

GOOD = """
[task]
name = "t"
[planner]
kT = 5
current_limit = false
jerk_deg_s3 = [1000, 1000, 1000, 2000, 2000, 2000]
[[via]]
q_deg = [0, -60, -90, 0, -30, 0]
[[via]]
q_deg = [10, -50, -80, 5, -20, 5]
"""


def test_parse_converts_degrees_and_settings() -> None:
    t = parse_task(GOOD, "g.toml")
    assert t.name == "t" and t.robot.name == "powercube6"
    assert np.allclose(t.via_points[1], np.radians([10, -50, -80, 5, -20, 5]), atol=0)
    assert t.planner["kT"] == 5.0 and t.planner["current_limit"] is None
    assert np.allclose(t.planner["limits"]["jerk"], np.radians([1000, 1000, 1000, 2000, 2000, 2000]))


@pytest.mark.parametrize(
    "edit, needle",
    [
        (("kT = 5", "kT = 5\nspeed = 3"), "g.toml: planner.speed: unknown key"),
        (("q_deg = [10, -50, -80, 5, -20, 5]", "q_deg = [10, -50, -80, 5, -20]"), "g.toml: via 2.q_deg: expected 6 numbers, got 5"),
        (("q_deg = [10, -50, -80, 5, -20, 5]", "qdeg = [1, 2, 3, 4, 5, 6]"), "g.toml: via 2.qdeg: unknown key"),
        (("current_limit = false", "current_limit = \"lots\""), "planner.current_limit: expected a number of A, or false"),
        (("name = \"t\"", "name = \"t\"\nrobot = \"nothere.toml\""), "nothere.toml: cannot read the robot file"),
        (("[task]", "[task\n"), "g.toml: (syntax)"),
        (("q_deg = [0, -60, -90, 0, -30, 0]", "q_deg = [0, -60, -90, 0, -30, nan]"), "via 1.q_deg: must be finite"),
    ],
)
def test_task_errors_name_file_and_key(edit: tuple[str, str], needle: str) -> None:
    with pytest.raises(cubearm.CubearmError) as e:
        parse_task(GOOD.replace(*edit, 1), "g.toml")
    assert needle in str(e.value)


def test_task_without_via_points() -> None:
    with pytest.raises(TaskError, match="via: give the motion"):
        parse_task("[task]\nname = 'x'\n", "x.toml")


def test_cli_plan_writes_files_within_limits(tmp_path: Path) -> None:
    out = tmp_path / "plan"
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "plan", str(EXAMPLE), "--out", str(out), "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    for k, v in s["max_ratio"].items():
        assert v <= 1 + 1e-6, (k, v)
    # the paper's run: the current limit binds (the default class's refinement returns its best
    # feasible iterate, measured 0.99891 of the limit at 1 kHz and at 20 kHz)
    assert s["max_ratio"]["current"] > 0.998
    for name in ("trajectory.csv", "trajectory.json", "fig2.png"):
        assert (out / name).stat().st_size > 0
    traj = Trajectory.from_json((out / "trajectory.json").read_text())
    task = cubearm.task.load_task(EXAMPLE)
    assert np.allclose(traj.sample(traj.via_times)[0], task.via_points, atol=1e-12)
    data = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    q = traj.sample(data[:, 0])[0]
    assert np.allclose(data[:, 1:7], q, rtol=1e-9, atol=1e-9)


def test_cli_plan_infeasible_task_is_one_line(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(GOOD.replace("q_deg = [10, -50, -80, 5, -20, 5]", "q_deg = [10, -50, -80, 5, -130, 5]"))
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "plan", str(f), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert "via-point 1: joint 5 at -130.000 deg is outside its position limits [-115.0, 115.0] deg" in p.stderr
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "o").exists()

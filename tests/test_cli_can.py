"""`cubearm run` over simulated PowerCube modules (virtual bus, simulated clock) and
`cubearm identify --bus sim`: the paper's cycle time and tracking figures, a complete frame log."""

from __future__ import annotations

import csv
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

import cubearm
from cubearm._io import write_atomic


def _trajectory(tmp: Path) -> Path:
    r = cubearm.Robot.powercube6()
    via = np.radians([[0, -60, -90, 0, -30, 0], [60, -90, -70, 60, 40, 60]])
    traj = cubearm.plan(r, via)
    assert traj.inserted == [3] and not traj.is_paper_class  # run takes the default class's files
    return write_atomic(tmp / "traj.json", traj.to_json())


def test_run_over_simulated_modules(tmp_path: Path) -> None:
    f = _trajectory(tmp_path)
    log = tmp_path / "frames.csv"
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "run", str(f), "--bus", "sim", "--log", str(log)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    m = re.search(r"(\d+) cycles, 18 round trips per cycle, mean cycle ([0-9.]+) ms, completed", p.stdout)
    assert m, p.stdout
    cycles, period = int(m.group(1)), float(m.group(2))
    assert abs(period - 16.4) < 0.2  # the paper's 16.4 ms with six modules
    err = re.search(r"max \|position error\| after 0.2 s \(rad\): \[([^\]]*)\]", p.stdout)
    assert err and max(float(v) for v in err.group(1).split()) < 0.02
    with open(log, newline="") as fh:
        rows = list(csv.reader(fh))
    # every cycle: 18 requests and 18 replies (plus watchdog broadcasts and the start/finish frames)
    assert len(rows) - 1 >= 36 * cycles


def test_run_missing_trajectory_is_one_line(tmp_path: Path) -> None:
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "run", str(tmp_path / "none.json")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "cannot read the trajectory" in p.stderr and "Traceback" not in p.stderr


def test_identify_against_simulated_modules() -> None:
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "identify", "--bus", "sim", "--yes", "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    import json

    d = json.loads(p.stdout[p.stdout.index("{"):])
    r = cubearm.Robot.powercube6()
    # the simulated modules carry the robot file's Table V values
    assert np.allclose(d["igap"], r.actuator("igap"), rtol=0.02)
    assert np.allclose(d["kb"], r.actuator("kb"), rtol=0.02)

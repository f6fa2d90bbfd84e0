"""The ``cubearm`` command: outputs checked against the library and the paper-notes' check pose;
user errors end with one line and status 2, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin  # the oracle of the URDF test: a missing peer fails, never skips
import pytest

import cubearm
from cubearm.task import load_task


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cubearm.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_fk_json_matches_the_check_pose() -> None:
    p = run("fk", "0", "0", "0", "0", "0", "0", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert np.allclose(d["position_m"], [0.29, 0.0, 0.987], atol=1e-12)
    assert np.allclose(np.array(d["matrix"])[:3, :3], np.eye(3), atol=1e-12)


def test_ik_json_solutions_reproduce_the_pose() -> None:
    r = cubearm.Robot.powercube6()
    p = run("ik", "--xyz", "0.4", "0.2", "0.6", "--rpy", "0", "90", "0", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    sols = np.radians(np.array(d["solutions"]))
    assert len(sols) == 8
    target = r.fk(sols[0])
    assert np.allclose(target[:3, 3], [0.4, 0.2, 0.6], atol=1e-9)
    assert np.allclose(r.fk(sols), target, atol=1e-9)


def test_ik_near_gives_one_solution() -> None:
    p = run("ik", "--xyz", "0.4", "0.2", "0.6", "--rpy", "0", "90", "0", "--near", "47", "35", "31", "-47", "87", "3", "--json")
    assert p.returncode == 0, p.stderr
    sols = json.loads(p.stdout)["solutions"]
    assert len(sols) == 1
    assert np.allclose(sols[0], [47.5415, 35.5855, 31.5432, -47.6126, 87.2724, 2.9845], atol=1e-3)


def test_unreachable_ik_exits_2_with_reason() -> None:
    p = run("ik", "--xyz", "3", "0", "0")
    assert p.returncode == 2
    assert "out of reach" in p.stdout


@pytest.mark.parametrize(
    "args, needle",
    [
        (("fk", "0", "0", "0", "0", "0", "0", "--robot", "missing.toml"), "missing.toml: cannot read the robot file"),
        (("ik", "--matrix", *["1"] * 16), "pose's last row must be [0, 0, 0, 1]"),
        (("ik",), "give the target as --xyz"),
    ],
)
def test_user_errors_are_one_line(args: tuple[str, ...], needle: str) -> None:
    p = run(*args)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert needle in p.stderr
    assert p.stderr.count("\n") == 1


def test_bad_robot_file_names_key(tmp_path: Path) -> None:
    f = tmp_path / "arm.toml"
    f.write_text(cubearm.builtin_toml("powercube6").replace("mass = 2.55", "mass = -2.55"))
    p = run("robot", "show", "--robot", str(f))
    assert p.returncode == 2
    assert f"{f}: joint 3 (joint3) link.mass: must be in [0, 1e5] kg, got -2.55 kg" in p.stderr


def test_robot_show_json_is_si() -> None:
    p = run("robot", "show", "--json", "--robot", "puma560")
    d = json.loads(p.stdout)
    assert d["name"] == "puma560"
    assert d["joints"][2]["a"] == 0.4318
    assert d["joints"][0]["q_max"] == pytest.approx(np.radians(160))


def test_robot_show_toml_round_trips() -> None:
    p = run("robot", "show", "--toml")
    r = cubearm.Robot.from_toml(p.stdout)
    assert np.allclose(r.fk(np.zeros(6)), cubearm.Robot.powercube6().fk(np.zeros(6)))


def test_export_urdf_writes_a_file_pinocchio_loads(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "arm.urdf"
    p = run("export-urdf", "-o", str(out))
    assert p.returncode == 0, p.stderr
    model = pin.buildModelFromUrdf(str(out))
    assert model.nq == 6
    assert not list(out.parent.glob(".arm.urdf.*"))  # no temporary file left behind


def test_demo_writes_the_report(tmp_path: Path) -> None:
    p = run("demo", "--out", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    report = (out / "report.md").read_text()
    assert "powercube6" in report
    # the paper's controller numbers, from the design the demo ran
    assert "Kd = [69.149, 16.153]" in report
    for f in ("fig1.png", "fig2.png", "fig3.png", "fig4.png", "fig5.png", "report.html", "trajectory.json",
              "run_powercube.csv"):
        assert (out / f).stat().st_size > 0, f
    html = (out / "report.html").read_text()
    import re
    assert len(re.findall(r"<img alt='[^']*' src='data:image/png;base64,", html)) == 6  # Figure 2 of both classes
    # the interactive 3D view, with plotly's bundle inline (tests/test_view3d.py runs it in Chromium)
    assert html.count('id="cubearm-view3d"') == 1 and not re.search(r"<script[^>]+src=", html)
    assert "Collision check along the trajectory" in report and "Passed:" in report
    # the tracking figures the report states are the paper's bounds
    pos = re.search(r"\| max abs position error \(rad\) \| (.*) \| < 0.02 \|", report)
    assert pos is not None
    assert max(float(v) for v in pos.group(1).split(" | ")) < 0.02


def test_packaged_demo_task_is_the_example() -> None:
    from importlib.resources import files

    packaged = files("cubearm").joinpath("tasks/pick_place.toml").read_text(encoding="utf-8")
    example = (Path(__file__).resolve().parents[1] / "examples" / "pick_place.toml").read_text(encoding="utf-8")
    assert packaged == example


def test_demo_runs_another_arm_from_its_task(tmp_path: Path) -> None:
    """``cubearm demo --task`` with another arm's robot file (6 joints of another geometry): the
    report's trajectory is the one plan_task gives for the same task, every limit is met."""
    robots = Path(__file__).resolve().parents[1] / "crates" / "cubearm" / "tests" / "robots"
    task = tmp_path / "puma.toml"
    task.write_text(f'[task]\nname = "puma moves"\nrobot = "{robots / "puma_ceiling.toml"}"\n'
                    "[[via]]\nq_deg = [0, -30, 20, 0, 30, 0]\n[[via]]\nq_deg = [30, -10, 10, 20, 10, 40]\n")
    p = run("demo", "--task", str(task), "--out", str(tmp_path / "out"), "--quiet")
    assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    report = (out / "report.md").read_text()
    assert "**puma_ceiling**" in report
    robot = cubearm.Robot.from_file(robots / "puma_ceiling.toml")
    traj = cubearm.Trajectory.from_json((out / "trajectory.json").read_text(), robot)
    direct = cubearm.plan_task(robot, load_task(task)).trajectory
    assert abs(traj.duration - direct.duration) <= 1e-9 * direct.duration
    assert np.allclose(traj.via_points, np.radians([[0, -30, 20, 0, 30, 0], [30, -10, 10, 20, 10, 40]]), atol=1e-12)
    assert max(float(np.max(traj.check(1000.0)[k])) for k in ("velocity", "acceleration", "jerk", "position")) <= 1 + 1e-6
    for f in ("fig1.png", "fig2.png", "fig3.png", "fig4.png", "fig5.png", "report.html"):
        assert (out / f).stat().st_size > 0, f


def test_demo_with_another_arm_and_no_task_says_what_to_give(tmp_path: Path) -> None:
    robots = Path(__file__).resolve().parents[1] / "crates" / "cubearm" / "tests" / "robots"
    p = run("demo", "--robot", str(robots / "puma_ceiling.toml"), "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    assert "give --task TASK.toml for puma_ceiling" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_fk_of_arms_with_other_joint_counts_and_a_slide() -> None:
    """fk takes one value per joint of the arm (deg, m for a prismatic joint) and prints the
    library's pose; a wrong count names both numbers."""
    robots = Path(__file__).resolve().parents[1] / "crates" / "cubearm" / "tests" / "robots"
    for name, q in (("panda.toml", [10, -20, 5, -100, 3, 90, 40]), ("snake10.toml", [0.2, 10, -10, 20, 0, 5, 5, -30, 0, 15])):
        r = cubearm.Robot.from_file(robots / name)
        p = run("fk", "--robot", str(robots / name), *map(str, q), "--json")
        assert p.returncode == 0, p.stderr
        d = json.loads(p.stdout)
        qs = np.array([v if k == "prismatic" else np.radians(v) for v, k in zip(q, r.joint_kinds)])
        assert np.allclose(d["matrix"], r.fk(qs), atol=1e-12)
        assert d["joint_units"] == ["m" if k == "prismatic" else "deg" for k in r.joint_kinds]
    p = run("fk", "--robot", str(robots / "panda.toml"), "0", "0", "0")
    assert p.returncode == 2 and "expected 7 joint values (one per joint of panda), got 3" in p.stderr


def test_demo_runs_an_imported_urdf_arm_with_its_cartesian_task(tmp_path: Path) -> None:
    """``cubearm demo --robot UR5.urdf --tip tool0 --task examples/ur5_pick_place.toml`` (issue 12
    item 9): the report's trajectory is the one plan_task gives on Robot.from_urdf of the same
    file; its via-points reach the task's targets (FK); the arm has no motor model, so the report
    says there is no current limit and tracks on the ideal plant only."""
    from _robot_data import ROBOTS, urdf

    path = urdf("ur_description/urdf/ur5_robot.urdf")
    srdf = urdf("ur_description/srdf/ur5.srdf")
    example = Path(__file__).resolve().parents[1] / "examples" / "ur5_pick_place.toml"
    p = run("demo", "--robot", str(path), "--tip", "tool0", "--srdf", str(srdf), "--task", str(example),
            "--out", str(tmp_path / "out"), "--quiet")
    assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    report = (out / "report.md").read_text()
    assert "inverse kinematics: three_parallel" in report and "No current limit" in report
    robot = cubearm.Robot.from_urdf(path, tip_link="tool0", srdf=srdf, package_paths=[ROBOTS.parent])
    assert len(robot.skip_pairs) > 0
    task = load_task(example)
    direct = cubearm.plan_task(robot, task)
    traj = cubearm.Trajectory.from_json((out / "trajectory.json").read_text(), robot)
    assert abs(traj.duration - direct.trajectory.duration) <= 1e-9 * direct.trajectory.duration
    for c in direct.choices:
        assert np.allclose(robot.fk(c.q), c.target.T, atol=1e-9)
    assert (out / "fig4.png").stat().st_size > 0 and not (out / "fig5.png").exists()
    q = run("demo", "--robot", str(path), "--task", str(example), "--out", str(tmp_path / "out2"))
    assert q.returncode == 2 and "choose the tip link" in q.stderr and "--tip LINK" in q.stderr
    # without the SRDF the coarse boxes collide at every solution: one readable line, not 256 solutions
    r = run("demo", "--robot", str(path), "--tip", "tool0", "--task", str(example), "--out", str(tmp_path / "out3"))
    assert r.returncode == 2 and "every one of its" in r.stderr and "more solutions" in r.stderr
    assert len(r.stderr) < 1000 and not (tmp_path / "out3").exists()

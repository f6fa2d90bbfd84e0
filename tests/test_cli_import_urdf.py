"""``cubearm robot import-urdf``: the robot file it writes loads back to the robot that
``Robot.from_urdf`` builds from the same URDF (every field), and user mistakes end in one line and
exit status 2 with nothing written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cubearm

from _robot_data import urdf

PANDA = urdf("panda_description/urdf/panda.urdf")
UR5 = urdf("ur_description/urdf/ur5_robot.urdf")


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cubearm.cli", *args], capture_output=True, text=True)


def same(a: Any, b: Any, path: str = "") -> None:
    """Two to_dict() trees equal: strings, bools and structure exactly, numbers to 1e-12."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), path
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)) and not (a and isinstance(a[0], (int, float)) and not isinstance(a[0], bool)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, (int, float, list)) and not isinstance(a, bool):
        x, y = np.asarray(a, float), np.asarray(b, float)
        assert x.shape == y.shape, path
        assert np.array_equal(np.isinf(x), np.isinf(y)), path
        fin = np.isfinite(x)
        assert np.abs(x[fin] - y[fin]).max(initial=0.0) <= 1e-12, f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def test_written_file_loads_back_to_the_imported_robot(tmp_path: Path) -> None:
    out = tmp_path / "panda.toml"
    p = run("robot", "import-urdf", str(PANDA), "-o", str(out), "--tip", "panda_hand_tcp",
            "--hold", "panda_finger_joint1=0.02")
    assert p.returncode == 0, p.stderr
    assert "wrote" in p.stderr and "7 joints" in p.stderr
    text = out.read_text()
    assert f"# Source URDF: {PANDA}" in text
    assert "panda_finger_joint1 = 0.02" in text  # the held joint is named with its value
    assert text.count("# DEFAULT: ") == 14  # acceleration and jerk of 7 joints
    assert text.count("# [joint.motor]") == 7
    from_file = cubearm.Robot.from_file(out)
    direct = cubearm.Robot.from_urdf(PANDA, tip_link="panda_hand_tcp", held={"panda_finger_joint1": 0.02})
    same(from_file.to_dict(), direct.to_dict())
    assert not from_file.has_motor_model
    # the held fingers (the second mimics the first) move apart symmetrically: same centre of
    # mass, larger inertia about the axis across them (parallel axis theorem, m d^2 > 0)
    closed = cubearm.Robot.from_urdf(PANDA, tip_link="panda_hand_tcp")
    links = [r.to_dict()["joints"][6]["link"] for r in (direct, closed)]
    assert np.allclose(links[0]["com"], links[1]["com"], atol=1e-12)
    assert np.trace(links[0]["inertia"]) > np.trace(links[1]["inertia"]) + 1e-6


def test_stdout_and_robot_load_of_a_urdf(tmp_path: Path) -> None:
    p = run("robot", "import-urdf", str(UR5), "-o", "-", "--tip", "tool0")
    assert p.returncode == 0, p.stderr
    r = cubearm.Robot.from_toml(p.stdout, "ur5.toml")
    assert r.dof == 6 and r.joint_names[0] == "shoulder_pan_joint"
    # Robot.load takes a .urdf path (default links: the xArm7 has a single leaf, link_eef)
    xarm = urdf("xarm_description/urdf/xarm7.urdf")
    loaded = cubearm.Robot.load(str(xarm))
    assert loaded.description == "imported from xarm7.urdf (base link world, tip link link_eef)"
    same(loaded.to_dict(), cubearm.Robot.from_urdf(xarm, tip_link="link_eef").to_dict())


def test_mistakes_exit_2_with_one_line_and_write_nothing(tmp_path: Path) -> None:
    out = tmp_path / "x.toml"
    cases = [
        ((str(UR5),), "more than one leaf link"),  # ambiguous tip: the leaves are listed
        ((str(UR5), "--tip", "nope"), "nope"),
        ((str(PANDA), "--hold", "panda_finger_joint1"), "--hold: expected JOINT=VALUE"),
        ((str(PANDA), "--hold", "panda_finger_joint1=nan"), "--hold: expected JOINT=VALUE"),
        ((str(PANDA), "--tip", "panda_hand_tcp", "--hold", "no_such_joint=0.1"), "no_such_joint"),
        ((str(tmp_path / "missing.urdf"),), "missing.urdf"),
    ]
    for args, words in cases:
        p = run("robot", "import-urdf", *args, "-o", str(out))
        assert p.returncode == 2, (args, p.stderr)
        assert words in p.stderr and p.stderr.count("\n") == 1 and "Traceback" not in p.stderr, (args, p.stderr)
        assert not out.exists()
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
                   '<child link="b"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>')
    p = run("robot", "import-urdf", str(bad), "-o", str(out))
    assert p.returncode == 2 and 'joint name="j"' in p.stderr, p.stderr


def test_what_needs_a_motor_model_says_which_joint_lacks_it() -> None:
    r = cubearm.Robot.from_urdf(UR5, tip_link="tool0")
    assert not r.has_motor_model
    q = np.zeros(6)
    # kinematics and dynamics need none
    assert r.fk(q).shape == (4, 4) and r.rnea(q, q, q).shape == (6,)
    via = np.array([q, q + 0.2])
    with pytest.raises(cubearm.ModelError, match=r"joint 1 \(shoulder_pan_joint\) motor: missing"):
        cubearm.plan(r, via, current_limit=25.0)
    traj = cubearm.plan(r, via, current_limit=None)
    from cubearm.simulate import simulate

    with pytest.raises(cubearm.ModelError, match=r"joint 1 \(shoulder_pan_joint\) motor: missing"):
        simulate(traj, "powercube")
    assert simulate(traj, "ideal", clean=True).q.shape[1] == 6


def test_robot_show_of_a_urdf() -> None:
    xarm = urdf("xarm_description/urdf/xarm7.urdf")
    p = run("robot", "show", "--toml", "--robot", str(xarm))
    assert p.returncode == 0, p.stderr
    same(cubearm.Robot.from_toml(p.stdout, "xarm7.toml").to_dict(), cubearm.Robot.from_urdf(xarm).to_dict())
    p = run("robot", "show", "--json", "--robot", str(xarm))
    assert p.returncode == 0 and '"dof": 7' in p.stdout, p.stderr


def _splitmix64(seed: int):
    """The core's SplitMix64 (plant/rng.rs), written again: the samples of --skip-colliding-pairs."""
    state = seed
    mask = (1 << 64) - 1
    while True:
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        yield ((z ^ (z >> 31)) >> 11) / float(1 << 53)


def test_srdf_and_always_colliding_pairs(tmp_path: Path) -> None:
    srdf = UR5.parents[1] / "srdf" / "ur5.srdf"
    out = tmp_path / "ur5.toml"
    p = run("robot", "import-urdf", str(UR5), "-o", str(out), "--tip", "tool0", "--srdf", str(srdf))
    assert p.returncode == 0, p.stderr
    assert out.read_text().count("[[collision.skip]]") == 10
    same(cubearm.Robot.from_file(out).to_dict(),
         cubearm.Robot.from_urdf(UR5, tip_link="tool0", srdf=srdf).to_dict())
    # SRDF text works as a path does
    same(cubearm.Robot.from_urdf(UR5, tip_link="tool0", srdf=srdf.read_text()).skip_pairs,
         [(a, b, "SRDF") for a, b, _ in cubearm.Robot.from_file(out).skip_pairs])
    # without --srdf the SRDF beside the URDF is named, not read
    p = run("robot", "import-urdf", str(UR5), "-o", str(out), "--tip", "tool0")
    assert "an SRDF exists beside the URDF" in p.stderr and "ur5.srdf" in p.stderr
    assert "[[collision.skip]]" not in out.read_text()

    # --skip-colliding-pairs N: the pairs in collision at every one of the N poses the core
    # samples (seed 1), found again here from the same samples with the robot without them
    # (panda_collision's boxes over its capsules: link1/link3 and link3/link5 always touch)
    n = 60
    panda = urdf("panda_description/urdf/panda_collision.urdf")
    p = run("robot", "import-urdf", str(panda), "-o", str(out), "--tip", "panda_hand_tcp",
            "--skip-colliding-pairs", str(n))
    assert p.returncode == 0, p.stderr
    got = cubearm.Robot.from_file(out).skip_pairs
    plain = cubearm.Robot.from_urdf(panda, tip_link="panda_hand_tcp")
    g = _splitmix64(1)
    lo = np.where(np.isfinite(plain.q_min), plain.q_min, -np.pi)
    hi = np.where(np.isfinite(plain.q_max), plain.q_max, np.pi)
    always: set[tuple[str, str]] | None = None
    for _ in range(n):
        q = np.array([lo[j] + (hi[j] - lo[j]) * next(g) for j in range(plain.dof)])
        now = {(c.a_body, c.b_body) for c in plain.collisions(q)}
        always = now if always is None else always & now
    order = ["base"] + [f"link{k}" for k in range(1, plain.dof + 1)]
    want = sorted(always or set(), key=lambda ab: (order.index(ab[0]), order.index(ab[1])))
    assert [(a, b) for a, b, _ in got] == want
    assert want, "panda_collision's boxes have pairs that always touch"
    assert all(r == f"always in collision in {n} samples" for _, _, r in got)
    print(f"panda_collision: always in collision in {n} samples: {want}")

    for args, words in [(("--srdf", str(tmp_path / "none.srdf")), "none.srdf"),
                        (("--skip-colliding-pairs", "-1"), "skip_colliding_pairs")]:
        bad = tmp_path / "bad.toml"
        p = run("robot", "import-urdf", str(UR5), "-o", str(bad), "--tip", "tool0", *args)
        assert p.returncode == 2 and words in p.stderr and p.stderr.count("\n") == 1, p.stderr
        assert not bad.exists()

"""Motor parameter identification (paper V-A) against simulated modules with known parameters,
measurement noise and 10 % one-sided outliers: the robust fit recovers Igap, KB and KM within
2 %, ordinary least squares does not."""

from __future__ import annotations

import argparse
import json
import re
import tomllib

import numpy as np
import pytest

import cubearm
from cubearm import identify as ident
from cubearm.can import PowerCubeBackend, SensorNoise, simulated_bus

ROBOT = cubearm.Robot.powercube6()


def test_robust_line_ignores_one_sided_outliers_where_ols_does_not():
    rng = np.random.default_rng(3)
    x = rng.uniform(2, 10, 300)
    y = 1.5 + 20.0 * x + rng.normal(0, 0.5, x.size)
    bad = rng.random(x.size) < 0.1
    y[bad] *= rng.uniform(0.3, 0.8, bad.sum())
    for norm in ("bisquare", "huber"):
        f = ident.robust_line(x, y, norm=norm)
        assert f.slope == pytest.approx(20.0, rel=0.01 if norm == "bisquare" else 0.03)
    o = ident.ols_line(x, y)
    assert abs(o.slope / 20.0 - 1) > 0.03
    igap, kb, _ = ident.fit_igap_kb(x, y)
    assert kb == pytest.approx(1 / 20.0, rel=0.01) and igap == pytest.approx(-1.5 / 20.0, abs=0.02)
    with pytest.raises(cubearm.InputError):
        ident.robust_line(x, y, norm="cauchy")


PROGRESS: list[tuple[str, int, int]] = []  # the identified fixture's progress calls


@pytest.fixture(scope="module")
def identified():
    """One identification run shared by the tests below (about 50 s of simulated time)."""
    rng = np.random.default_rng(7)
    f = rng.uniform(0.85, 1.15, (3, 6))
    f[:, 1:3] = f[:, :1]  # joints 1-3 are one module type (PR-090): one set of true values
    true = {k: ROBOT.actuator(k) * f[i] for i, k in enumerate(("igap", "kb", "km"))}
    payload = ROBOT.with_payload(4.0, [0.15, 0.05, 0.1], np.eye(3) * 0.01)  # a known test mass
    # the Rust plant with the payload's dynamics and the true motor parameters, on the bench
    backend = PowerCubeBackend(payload, igap=true["igap"], kb=true["kb"], km=true["km"], loaded=False)
    noise = SensorNoise(velocity_std=0.002, velocity_rel=0.005, current_std=0.01, outlier_fraction=0.10)
    driver, arm = simulated_bus(ROBOT, backend=backend, noise=noise, seed=11, driver_kwargs={"reset_wait": 0.01})

    def mount():  # phase 1 runs the modules unloaded, phase 2 in the arm
        backend.loaded = True

    poses = ident.default_poses(ROBOT, 12, seed=2)
    result = ident.identify(driver, ROBOT, load_robot=payload, between_phases=mount, levels=7, samples=8, poses=poses,
                            progress=lambda what, done, total: PROGRESS.append((what, done, total)))
    driver.close()
    arm.close()
    return result, true, arm


def test_progress_counts_every_joint_and_pose(identified):
    want = [(f"phase 1 (velocity): joint {j + 1}", j, 18) for j in range(6)]
    want += [(f"phase 2 (torque): pose {k + 1} of 12", 6 + k, 18) for k in range(12)] + [("done", 18, 18)]
    assert PROGRESS == want


def rel_errors(result, true, key, ols=False):
    est = np.array([j.get("ols_" + key, np.nan) for j in result["joints"]]) if ols else np.array(result[key])
    return np.abs(est / true[key] - 1)


def test_robust_fit_recovers_igap_kb_km_within_2_percent(identified):
    result, true, arm = identified
    assert rel_errors(result, true, "igap").max() < 0.02
    assert rel_errors(result, true, "kb").max() < 0.02
    srcs = [j["km_source"] for j in result["joints"]]
    assert srcs[0] == "shared from joint(s) 2, 3"  # no gravity load about joint 1's vertical axis
    assert all(s == "fit" for s in srcs[1:])
    assert rel_errors(result, true, "km").max() < 0.02
    assert all(j["n_velocity"] >= 40 and j["n_torque"] == 96 for j in result["joints"])
    assert all(j["velocity_outliers"] > 0 for j in result["joints"])  # the outliers were there


def test_ordinary_least_squares_misses_by_more_than_2_percent(identified):
    result, true, _ = identified
    for key in ("igap", "kb", "km"):
        assert np.nanmax(rel_errors(result, true, key, ols=True)) > 0.02, key


def test_identification_leaves_the_arm_safe(identified):
    result, true, arm = identified
    assert not any(arm.module(m).watchdog_enabled for m in arm.module_ids)
    assert not any(arm.state(m) & (cubearm.can.State.ERROR | cubearm.can.State.BEYOND_SOFT) for m in arm.module_ids)
    q = arm.positions()
    assert np.all(q > ROBOT.q_min) and np.all(q < ROBOT.q_max)


def test_robot_file_with_the_identified_values(identified, tmp_path):
    result, _, _ = identified
    text = cubearm.builtin_toml("powercube6")
    new = ident.updated_robot_toml(text, result)
    r2 = cubearm.Robot.from_toml(new)
    for k in ("igap", "kb", "km"):
        assert r2.actuator(k) == pytest.approx(result[k], rel=1e-5)
    assert r2.actuator("max_velocity") == pytest.approx(ROBOT.actuator("max_velocity"))
    frag = tomllib.loads(ident.actuator_toml(ROBOT, result))
    assert [j["motor"]["km"] for j in frag["joint"]] == pytest.approx(result["km"], rel=1e-5)
    assert [j["name"] for j in frag["joint"]] == ROBOT.joint_names
    out = tmp_path / "arm.toml"
    ident.write_robot_file(str(out), text, result)
    assert cubearm.Robot.from_file(out).actuator("kb") == pytest.approx(result["kb"], rel=1e-5)
    assert "km source" in ident.format_result(result)


def test_updated_robot_toml_adds_missing_keys():
    text = re.sub(r"^km\s*=.*\n", "", cubearm.builtin_toml("powercube6"), count=1, flags=re.M)
    assert text.count("\nkm") == 5
    res = {"igap": [1.0] * 6, "kb": [0.01] * 6, "km": [5.0] * 6}
    r2 = cubearm.Robot.from_toml(ident.updated_robot_toml(text, res))
    assert r2.actuator("km") == pytest.approx([5.0] * 6)
    with pytest.raises(cubearm.InputError):
        ident.updated_robot_toml(text, {"igap": [1.0], "kb": [1.0], "km": [1.0]})


def test_cli_entry_writes_files(monkeypatch, tmp_path, capsys):
    canned = {
        "robot": "powercube6", "norm": "bisquare", "phases": ["velocity", "torque"],
        "igap": [2.0] * 6, "kb": [0.04] * 6, "km": [11.0] * 6,
        "joints": [{"joint": j + 1, "module": j + 1, "igap": 2.0, "kb": 0.04, "km": 11.0, "km_source": "fit",
                    "igap_source": "fit", "kb_source": "fit"} for j in range(6)],
    }
    seen = {}

    def fake(driver, robot, ids, **kw):
        seen.update(kw, ids=ids, driver=driver)
        return canned

    monkeypatch.setattr(ident, "identify", fake)
    out, frag = tmp_path / "out.toml", tmp_path / "frag.toml"
    assert ident.main(["--bus", "sim", "--out", str(out), "--fragment", str(frag), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["km"] == [11.0] * 6
    assert cubearm.Robot.from_file(out).actuator("km") == pytest.approx([11.0] * 6)
    assert tomllib.loads(frag.read_text())["joint"][0]["motor"]["igap"] == 2.0
    assert seen["phases"] == ("velocity", "torque") and callable(seen["between_phases"])
    p = argparse.ArgumentParser()
    ident.add_arguments(p)
    assert p.parse_args(["--bus", "socketcan:can0", "--phase", "torque"]).phase == "torque"
    assert ident.main(["--bus", "nonsense"]) == 2
    assert "INTERFACE:CHANNEL" in capsys.readouterr().err

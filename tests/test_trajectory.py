"""cubearm.Trajectory against independent sources: the dense check of every limit against a
NumPy computation of the same samples (SciPy's clamped CubicSpline through the knots, Pinocchio's
RNEA on the exported URDF, the current formula written out here) for every maximum and where it
occurs; a trajectory with inserted knots (not the paper's class); the JSON file (an exact round
trip, the old format, every malformed file an InputError naming the field); bounded rates and
sample counts; CSV.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.interpolate import CubicSpline

import cubearm
from cubearm import InputError, Limits, Trajectory
from cubearm.trajectory import CHECK_TOL

R = cubearm.Robot.powercube6()
LIM = Limits.from_robot(R)
GEAR, KB, KM, IGAP = (R.actuator(k) for k in ("gear_ratio", "kb", "km", "igap"))
#: The paper's kind of run: targets close to the joint limits (deg).
EXAMPLE = np.radians([[0, -60, -90, 0, -30, 0], [150, -110, -150, 120, 90, 150],
                      [-150, -200, -40, -150, -100, -160], [0, -60, -90, 0, -30, 0]])


def pin_model() -> tuple[pin.Model, pin.Data]:
    m = pin.buildModelFromXML(R.to_urdf())
    m.gravity.linear = R.gravity_vector
    return m, m.createData()


PIN = pin_model()


def paper(via: np.ndarray, h: list[float], current_limit: float | None = 25.0) -> Trajectory:
    return Trajectory(R, via, h, LIM, current_limit, 10.0, 1.0)


def joined(a: Trajectory, b: Trajectory) -> Trajectory:
    """a then b (b starts where a ends, both at rest there): one trajectory whose middle
    via-point joins two paper-class pieces, so it has four inserted knots (not the paper's
    class)."""
    t0 = a.duration
    times = np.concatenate([a.knot_times, b.knot_times[1:] + t0])
    pos = np.concatenate([a.knot_positions, b.knot_positions[1:]])
    acc = np.concatenate([a.knot_accelerations, b.knot_accelerations[1:]])
    k = len(a.knot_times) - 1
    via = a.via_knots + [k + i for i in b.via_knots[1:]]
    return Trajectory.from_knots(R, times, pos, acc, via, limits=LIM, current_limit=25.0)


def sample_times(duration: float, rate: float) -> np.ndarray:
    """k / rate for every k with k / rate <= duration, and the duration itself."""
    t = np.arange(math.floor(duration * rate) + 2) / rate
    t = t[t <= duration]
    return t if t[-1] == duration else np.append(t, duration)


def by_numpy(traj: Trajectory, rate: float, current_limit: float) -> dict[str, list[tuple[float, float]]]:
    """Per family and joint (ratio, time of the largest ratio), computed here: the clamped cubic
    spline through the knots (SciPy; the unique C2 cubic with zero end velocities), torques
    from Pinocchio, I = sum Igap + KB G |qd| + KM / G |tau|."""
    t = sample_times(traj.duration, rate)
    cs = CubicSpline(traj.knot_times, traj.knot_positions, bc_type="clamped")
    q, qd, qdd, qddd = (cs(t, k) for k in range(4))
    m, d = PIN
    tau = np.array([pin.rnea(m, d, q[i], qd[i], qdd[i]) for i in range(len(t))])
    current = IGAP.sum() + (KB * GEAR * np.abs(qd)).sum(axis=1) + (KM / GEAR * np.abs(tau)).sum(axis=1)
    c, half = LIM.position.mean(axis=1), 0.5 * (LIM.position[:, 1] - LIM.position[:, 0])
    ratios = {
        "velocity": np.abs(qd) / LIM.velocity, "acceleration": np.abs(qdd) / LIM.acceleration,
        "jerk": np.abs(qddd) / LIM.jerk, "position": np.abs(q - c) / half,
        "current": (current / current_limit)[:, None],
    }
    return {f: [(float(r[:, j].max()), float(t[np.argmax(r[:, j])])) for j in range(r.shape[1])]
            for f, r in ratios.items()}


def assert_check_matches_numpy(traj: Trajectory, rate: float) -> None:
    got = traj.check(rate)
    want = by_numpy(traj, rate, 25.0)
    assert got["samples"] == len(sample_times(traj.duration, rate))
    for fam, per_joint in want.items():
        peaks = got["peaks"][fam] if fam != "current" else [got["peaks"]["current"]]
        for j, (ratio, t) in enumerate(per_joint):
            p = peaks[j]
            # SciPy rounds differently; the jerk's sign flips at knots where it is ~0
            assert p["ratio"] == pytest.approx(ratio, rel=1e-9, abs=1e-12), (fam, j)
            if p["t"] != t:  # a near-tie: the ratio at cubearm's time is the maximum too
                at = by_numpy_at(traj, fam, j, p["t"])
                assert at == pytest.approx(ratio, rel=1e-9, abs=1e-12), (fam, j, p["t"], t)
    assert got["current"] == pytest.approx(want["current"][0][0], rel=1e-9)
    assert got["max_current"] == pytest.approx(25.0 * want["current"][0][0], rel=1e-9)


def by_numpy_at(traj: Trajectory, fam: str, j: int, t: float) -> float:
    cs = CubicSpline(traj.knot_times, traj.knot_positions, bc_type="clamped")
    tt = np.array([t])
    q, qd, qdd, qddd = (cs(tt, k)[0] for k in range(4))
    if fam == "velocity":
        return float(abs(qd[j]) / LIM.velocity[j])
    if fam == "acceleration":
        return float(abs(qdd[j]) / LIM.acceleration[j])
    if fam == "jerk":
        return float(abs(qddd[j]) / LIM.jerk[j])
    if fam == "position":
        c, half = LIM.position[j].mean(), 0.5 * (LIM.position[j, 1] - LIM.position[j, 0])
        return float(abs(q[j] - c) / half)
    m, d = PIN
    tau = pin.rnea(m, d, q, qd, qdd)
    return float((IGAP.sum() + (KB * GEAR * np.abs(qd)).sum() + (KM / GEAR * np.abs(tau)).sum()) / 25.0)


@pytest.fixture(scope="module")
def planned() -> Trajectory:
    return cubearm.plan(R, EXAMPLE)


def test_check_of_a_planned_trajectory_matches_numpy(planned: Trajectory) -> None:
    assert_check_matches_numpy(planned, 1000.0)
    c = planned.check(1000.0)
    assert c["ok"] and c["worst"]["ratio"] <= 1 + CHECK_TOL


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_check_of_random_trajectories_matches_numpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    via = rng.uniform(0.7 * R.q_min, 0.7 * R.q_max, (4, 6))
    t = paper(via, list(rng.uniform(0.2, 1.5, 5)))
    assert_check_matches_numpy(t, 700.0)
    c = t.check(700.0)
    # fast random timings break limits: the worst one is named with its joint and time
    w = c["worst"]
    assert not c["ok"] and w["ratio"] > 1
    fam, j = w["family"], w["joint"]
    assert w["message"].startswith(f"{fam} limit of joint {j} exceeded by" if j else f"{fam} limit exceeded by")
    assert f"at t = {w['t']:.3f} s" in w["message"]
    ratios = c[fam] if fam == "current" else c[fam][j - 1]
    every = [max(c[f]) for f in ("velocity", "acceleration", "jerk", "position")] + [c["current"]]
    assert ratios == w["ratio"] == max(every)


def test_inserted_knots_trajectory() -> None:
    a = paper(EXAMPLE[:2], [0.6, 2.5, 0.6])
    b = paper(EXAMPLE[1:3], [0.5, 3.0, 0.7])
    t = joined(a, b)
    assert not t.is_paper_class and len(t.knot_times) == 7 and t.via_knots == [0, 3, 6]
    np.testing.assert_array_equal(t.via_points, EXAMPLE[:3])
    # it is the clamped spline through its knots (SciPy) and each piece where it is
    x = np.linspace(-0.5, t.duration + 0.5, 2001)
    cs = CubicSpline(t.knot_times, t.knot_positions, bc_type="clamped")
    inside = (x >= 0) & (x <= t.duration)
    got = t.sample(x)
    for k in range(4):
        np.testing.assert_allclose(got[k][inside], cs(x[inside], k), rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(got[0][~inside & (x < 0)], np.repeat(EXAMPLE[:1], (x < 0).sum(), axis=0))
    left = x[(x > 0) & (x < a.duration)]
    np.testing.assert_allclose(t.sample(left)[1], a.sample(left)[1], rtol=1e-12, atol=1e-12)
    assert_check_matches_numpy(t, 500.0)
    with pytest.raises(InputError, match="t_star.*paper's class"):
        t.t_star  # noqa: B018
    with pytest.raises(InputError, match="retimed: new interval lengths need the paper's class"):
        t.retimed(t.h)
    # JSON keeps the class
    back = Trajectory.from_json(t.to_json())
    assert back.via_knots == t.via_knots and back.to_json() == t.to_json()


def test_knot_errors_are_input_errors() -> None:
    a = paper(EXAMPLE[:2], [0.6, 2.5, 0.6])
    pos = a.knot_positions.copy()
    pos[1, 2] += 0.01  # a virtual knot moved by hand: no longer at rest at the start
    with pytest.raises(InputError, match=r"knot 0 joint 3: the start velocity \(rad/s\) is"):
        Trajectory.from_knots(R, a.knot_times, pos, a.knot_accelerations, a.via_knots)
    with pytest.raises(InputError, match=r"times\[2\]: knot times must increase strictly"):
        Trajectory.from_knots(R, [0.0, 0.6, 0.6, 3.7], a.knot_positions, a.knot_accelerations, a.via_knots)
    with pytest.raises(InputError, match=r"via: the last via-point must be knot 3"):
        Trajectory.from_knots(R, a.knot_times, a.knot_positions, a.knot_accelerations, [0, 2])
    with pytest.raises(InputError, match=r"trajectory: expected 6 joints \(the robot's, 'powercube6'\), got 2"):
        Trajectory.from_knots(R, [0.0, 1.0], np.zeros((2, 2)), np.zeros((2, 2)), [0, 1])


def test_scaled_is_slower() -> None:
    a = paper(EXAMPLE[:3], [0.6, 2.5, 2.0, 0.6])
    s = a.scaled(2.0)
    assert s.duration == pytest.approx(2 * a.duration, rel=1e-15)
    x = np.linspace(0.0, a.duration, 77)
    for k, (p, q) in enumerate(zip(a.sample(x), s.sample(2 * x))):
        np.testing.assert_allclose(q, p / 2.0**k, rtol=1e-10, atol=1e-12)
    # 1 kHz on the slow one samples the original at 2 kHz
    np.testing.assert_allclose(s.check(1000.0)["velocity"], np.array(a.check(2000.0)["velocity"]) / 2, rtol=1e-9)
    with pytest.raises(InputError, match="time scale must be finite and > 0, got -1"):
        a.scaled(-1.0)


# -- bounded inputs --------------------------------------------------------------------------------

@pytest.mark.parametrize("rate", [0, -5, 0.5, 1e9, float("nan"), float("inf")])
def test_check_rate_out_of_range(rate: float, planned: Trajectory) -> None:
    with pytest.raises(InputError, match=r"rate_hz must be a finite number in \[1, 100000\] Hz"):
        planned.check(rate)


@pytest.mark.parametrize("rate", ["1000", None, True, [1000.0]])
def test_check_rate_wrong_type(rate: object, planned: Trajectory) -> None:
    with pytest.raises(InputError, match="rate_hz: expected a number"):
        planned.check(rate)  # type: ignore[arg-type]


def test_sample_counts_are_capped() -> None:
    long = paper(EXAMPLE[:2], [1000.0, 1000.0, 1000.0])  # 3000 s
    with pytest.raises(InputError, match="more than the 2e\\+07 joint-samples one check may take"):
        long.check(2000.0)
    with pytest.raises(InputError, match=r"t: 3333334 times x 6 joints is more than the 20000000 joint-samples"):
        long.sample(np.zeros(3_333_334))
    with pytest.raises(InputError, match=r"t: 3333334 times x 6 joints"):
        long.current(np.zeros(3_333_334))
    with pytest.raises(InputError, match=r"t\[1\] must be finite, got NaN"):
        long.sample([0.0, float("nan")])
    with pytest.raises(InputError, match="rate_hz"):
        long.to_csv("/nonexistent/never-written.csv", rate_hz=1000.0)  # 3e6 rows > 2e6


def test_current_limit_none_is_measured_not_limited(planned: Trajectory) -> None:
    free = planned.check(1000.0, current_limit=None)
    limited = planned.check(1000.0)
    assert free["current"] == 0.0 and free["max_current"] == limited["max_current"]
    assert free["worst"]["family"] != "current"
    # a tighter current limit than planned for: the check names it
    tight = planned.check(1000.0, current_limit=20.0)
    assert not tight["ok"] and tight["worst"]["family"] == "current" and tight["worst"]["joint"] is None
    assert tight["worst"]["message"].startswith("current limit exceeded by")
    with pytest.raises(InputError, match="current_limit must be finite and > 0 A"):
        planned.check(1000.0, current_limit=-1.0)
    # the robot's limits, not the trajectory's: half the velocity limits
    slow = Limits(LIM.velocity / 2, LIM.acceleration, LIM.jerk, LIM.position)
    c = planned.check(1000.0, limits=slow)
    assert c["velocity"] == pytest.approx(2 * np.array(limited["velocity"]), rel=1e-15)


# -- files -----------------------------------------------------------------------------------------

def test_json_round_trip_is_exact(planned: Trajectory) -> None:
    text = planned.to_json()
    d = json.loads(text)
    assert d["format"] == "cubearm-trajectory-2" and d["robot"] == "powercube6" and d["dof"] == 6
    # plan()'s default class: 3 knots inserted per segment (the virtual ones among them)
    assert d["knots"]["via"] == [0, 4, 8, 12] and d["limits"]["current"] == 25.0
    assert d["settings"]["method"] == "knots" and d["settings"]["knots"] == 3
    back = Trajectory.from_json(text)
    assert back.to_json() == text
    for a, b in ((back.knot_times, planned.knot_times), (back.knot_positions, planned.knot_positions),
                 (back.knot_accelerations, planned.knot_accelerations)):
        assert a.tobytes() == b.tobytes()
    tt = np.concatenate([np.linspace(-1.0, planned.duration + 1.0, 5001), planned.knot_times])
    for a, b in zip(planned.sample(tt), back.sample(tt)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back.h, planned.h)
    assert back.objective == planned.objective and back.current_limit == 25.0
    assert (back.kT, back.kJ, back.abs_torque) == (10.0, 1.0, True)
    assert back.stats["repair_scale"] == planned.stats["repair_scale"]
    assert back.stats["t_star"] == planned.stats["t_star"]  # lists are kept too
    np.testing.assert_array_equal(back.current(tt)[1], planned.current(tt)[1])
    assert back.check(1000.0) == planned.check(1000.0)
    # NaN metadata is written as null and read back as NaN / None
    planned_nan = Trajectory.from_json(text)
    planned_nan.objective = float("nan")
    planned_nan.stats = {"x": float("nan"), "arr": np.array([1.0, 2.0]), "n": np.int64(3)}
    again = Trajectory.from_json(planned_nan.to_json())
    assert math.isnan(again.objective) and again.stats == {"x": None, "arr": [1.0, 2.0], "n": 3}


def test_json_keeps_the_recorded_cell(planned: Trajectory) -> None:
    t = planned.replace(stats={})
    t.environment = {"margin": 0.005, "boxes": [{"name": "table", "center": [0.5, 0.0, -0.2], "size": [0.5, 1.0, 0.04]}]}
    back = Trajectory.from_json(t.to_json())
    assert back.environment == t.environment and back.to_json() == t.to_json()
    assert Trajectory.from_json(planned.to_json()).environment is None
    with pytest.raises(InputError, match="replace: unknown field 'h'"):
        planned.replace(h=[1.0])


def old_format(t: Trajectory) -> str:
    """The file the package wrote before (cubearm-trajectory-1), as its to_json made it."""
    return json.dumps({
        "format": "cubearm-trajectory-1", "robot": t.robot.name, "via_points": t.via_points.tolist(),
        "h": t.h.tolist(), "knot_times": t.knot_times.tolist(), "knot_positions": t.knot_positions.tolist(),
        "duration": t.duration, "objective": float("nan"),
        "settings": {"kT": 10.0, "kJ": 1.0, "current_limit": 25.0, "abs_torque": True},
        "limits": {k: getattr(LIM, k).tolist() for k in ("velocity", "acceleration", "jerk", "position")},
        "stats": {"solver": "slsqp", "repair_scale": 1.0},
    }, indent=1)


def test_reads_the_old_format() -> None:
    planned = cubearm.plan(R, EXAMPLE, method="paper")  # format 1 held the paper's class only
    text = old_format(planned)
    assert "NaN" in text  # Python's json wrote NaN for an unknown objective
    back = Trajectory.from_json(text)
    assert back.is_paper_class and math.isnan(back.objective)
    assert (back.kT, back.kJ, back.current_limit, back.stats["solver"]) == (10.0, 1.0, 25.0, "slsqp")
    tt = np.linspace(0.0, planned.duration, 999)
    for a, b in zip(planned.sample(tt), back.sample(tt)):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("text, match", [
    ("[1]", r"\(top level\): expected an object, got an array"),
    ("null", r"\(top level\): expected an object, got null"),
    ("", r"not valid JSON"),
    ("{\"format\": \"cubearm-trajectory-2\"", r"not valid JSON"),
    ("[" * 5000 + "]" * 5000, r"recursion limit exceeded"),
    ("{\"format\": \"other\"}", r"format: expected \"cubearm-trajectory-2\""),
])
def test_malformed_json(text: str, match: str) -> None:
    with pytest.raises(InputError, match=match):
        Trajectory.from_json(text)


def edited(t: Trajectory, edit) -> str:  # type: ignore[no-untyped-def]
    d = json.loads(t.to_json())
    edit(d)
    return json.dumps(d)


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(limits=[1, 2]), r"limits: expected an object, got an array"),
    (lambda d: d["knots"]["positions"][2].__setitem__(1, None), r"knots.positions\[2\]\[1\]: expected a number, got null"),
    (lambda d: d["knots"]["times"].__setitem__(2, 0.0), r"knots: times\[2\]: knot times must increase strictly"),
    (lambda d: d["knots"]["accelerations"].pop(), r"knots.accelerations: expected 13 rows"),
    (lambda d: d["knots"].update(via=[0, 1]), r"knots: via: the last via-point must be knot 12"),
    (lambda d: d.update(dof=7), r"knots.positions\[0\]: expected 7 numbers, got 6"),
    (lambda d: d.update(duration=1.0), r"duration: 1 s differs from the last knot time"),
    (lambda d: d.pop("knots"), r"knots: missing"),
    (lambda d: d.update(robot=None), r"robot: expected a string, got null"),
    (lambda d: d["settings"].update(kT="10"), r"settings.kT: expected a number, got \"10\""),
    (lambda d: d["settings"].update(abs_torque="no"), r"settings.abs_torque: expected true or false, got \"no\""),
    (lambda d: d["limits"].update(velocity=[1.0] * 5), r"limits.velocity: expected 6 numbers, got 5"),
])
def test_malformed_fields_are_named(planned: Trajectory, edit, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match=match):
        Trajectory.from_json(edited(planned, edit))


def test_json_needs_text_and_a_robot(planned: Trajectory) -> None:
    with pytest.raises(InputError, match="expected the file's text"):
        Trajectory.from_json(planned.to_json().encode())  # type: ignore[arg-type]
    nameless = edited(planned, lambda d: d.update(robot=""))
    with pytest.raises(InputError, match="names no robot; pass robot="):
        Trajectory.from_json(nameless)
    assert Trajectory.from_json(nameless, R).robot is R


def test_csv_columns_and_values(planned: Trajectory, tmp_path: object) -> None:
    path = str(tmp_path) + "/traj.csv"  # type: ignore[operator]
    planned.to_csv(path, rate_hz=50.0)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    want = ["t"] + [f"{n}{j}" for n in ("q", "qd", "qdd", "qddd") for j in range(1, 7)] + ["current_velocity", "current_total"]
    assert head == want
    data = np.array(rows[1:], dtype=np.float64)
    t = sample_times(planned.duration, 50.0)
    assert data.shape == (len(t), len(want))
    # the file holds 10 significant digits: compare with the values at the exact times
    np.testing.assert_allclose(data[:, 0], t, rtol=1e-9, atol=0)
    cs = CubicSpline(planned.knot_times, planned.knot_positions, bc_type="clamped")
    for k in range(4):
        np.testing.assert_allclose(data[:, 1 + 6 * k:7 + 6 * k], cs(t, k), rtol=1e-9, atol=1e-9)
    m, d = PIN
    q, qd, qdd = (cs(t, k) for k in range(3))
    tau = np.array([pin.rnea(m, d, q[i], qd[i], qdd[i]) for i in range(len(t))])
    vel = IGAP.sum() + (KB * GEAR * np.abs(qd)).sum(axis=1)
    np.testing.assert_allclose(data[:, -2], vel, rtol=1e-9)
    np.testing.assert_allclose(data[:, -1], vel + (KM / GEAR * np.abs(tau)).sum(axis=1), rtol=1e-9)

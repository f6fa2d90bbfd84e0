"""cubearm.simulate: closed-loop runs of the paper's controller (sections IV-V) checked against
independent sources: python-control's free response of the designed closed loop
(``control.c2d`` + ``control.place`` + ``control.initial_response``), a least-squares fit of the
error recursion, the continuous overdamped error response for Fig. 3, the paper's measured figures
for Fig. 4 (0.02 rad, 0.03 rad/s after 0.2 s; a current model error of up to about 5 A), and the
motor current model written out here with torques from ``Robot.rnea``.

The example trajectory is planned once per module (the paper's kind of task: targets close to the
joint limits, kT = 10, kJ = 1, 25 A).
"""

from __future__ import annotations

import csv
import math
import os

import control
import numpy as np
import pytest

import cubearm
from cubearm import InputError
from cubearm.control import design_gains
from cubearm.plan import Trajectory
from cubearm.simulate import Run, simulate

R = cubearm.Robot.powercube6()
#: The example via-points (deg), start = end.
EXAMPLE = np.radians([[0, -60, -90, 0, -30, 0], [150, -110, -150, 120, 90, 150],
                      [-150, -200, -40, -150, -100, -160], [0, -60, -90, 0, -30, 0]])
T = 0.0164  # s, the paper's period
POLES = (-8.0, -10.0)  # 1/s
Z = (math.exp(POLES[0] * T), math.exp(POLES[1] * T))  # the designed discrete poles
OFFSET_J2 = np.array([0.0, -math.pi / 2, 0.0, 0.0, 0.0, 0.0])  # Fig. 3: -90 deg on joint 2
#: Seeds of the PowerCube runs (bus jitter, current model error).
SEEDS = range(10)

GEAR, KB, KM, IGAP = (R.actuator(k) for k in ("gear_ratio", "kb", "km", "igap"))


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return cubearm.plan(R, EXAMPLE, kT=10.0, kJ=1.0, current_limit=25.0, method="paper")  # the paper's run


@pytest.fixture(scope="module")
def powercube_runs(traj: Trajectory) -> dict[int, Run]:
    return {s: simulate(traj, "powercube", seed=s) for s in SEEDS}


def closed_loop_free_response(n: int, x0: tuple[float, float]) -> np.ndarray:
    """(e1, e2) over n periods of the designed loop from python-control alone: the double
    integrator sampled by c2d (ZOH), Kd by place, the autonomous loop by initial_response."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    sysd = control.c2d(control.ss(A, B, np.eye(2), np.zeros((2, 1))), T, "zoh")
    K = control.place(sysd.A, sysd.B, np.exp(np.asarray(POLES) * T))
    cl = control.ss(sysd.A - sysd.B @ K, np.zeros((2, 1)), np.eye(2), np.zeros((2, 1)), T)
    r = control.initial_response(cl, T=np.arange(n) * T, X0=list(x0))
    return np.asarray(r.outputs).T  # (n, 2)


def continuous_free_response(t: np.ndarray, e0: float) -> tuple[np.ndarray, np.ndarray]:
    """e1, e2 of e'' + 18 e' + 80 e = 0 (poles -8, -10) from e(0) = e0, e'(0) = 0."""
    a, b = -POLES[0], -POLES[1]
    e = e0 * (b * np.exp(-a * t) - a * np.exp(-b * t)) / (b - a)
    ed = e0 * a * b * (np.exp(-b * t) - np.exp(-a * t)) / (b - a)
    return e, ed


# -- Fig. 3: the ideal plant from -90 deg on joint 2 ------------------------------------------------

@pytest.mark.parametrize("clean", [False, True], ids=["paper-bus", "clean"])
def test_fig3_no_position_overshoot_and_settles(traj: Trajectory, clean: bool) -> None:
    r = simulate(traj, "ideal", initial_offset=OFFSET_J2, clean=clean)
    e, _ = r.errors()
    t, e2 = r.t[:, 1], e[:, 1]
    # placed at rest at the reference's start minus 90 deg; joint 2 is first read a slot later
    q0 = traj.sample(0.0)[0][1]
    assert r.q[0, 1] == pytest.approx(q0 - math.pi / 2, abs=1e-12) and r.qd[0, 1] == 0.0
    assert e2[0] == pytest.approx(-math.pi / 2, abs=1e-5)
    # No position overshoot: the error approaches 0 from below and never crosses it. It is allowed
    # 1e-4 rad above 0: that is not overshoot of the transient but the ZOH tracking residual on a
    # moving reference (the held u differs from the reference's acceleration within a period; the
    # other joints, started on the reference, show the same ~1e-4 rad).
    assert e2.max() < 1e-4
    # the error vanishes: below 1e-3 rad from some time on, and that time is within about 5 s
    # (paper: "vanishing tracking error over the first 5 seconds"; poles -8, -10 give ~1.1 s)
    above = np.flatnonzero(np.abs(e2) >= 1e-3)
    t_settle = t[above[-1] + 1]
    assert t_settle <= 5.0
    # the continuous overdamped response reaches 1e-3 rad at ~1.1 s; the sampled one nearly so
    tc = np.linspace(0, 5, 500001)
    ec, _ = continuous_free_response(tc, -math.pi / 2)
    t_settle_c = tc[np.flatnonzero(np.abs(ec) >= 1e-3)[-1] + 1]
    assert abs(t_settle - t_settle_c) < 0.1
    # and stays there through the whole trajectory
    assert np.abs(e2[t >= t_settle]).max() < 1e-3


@pytest.mark.parametrize("clean", [False, True], ids=["paper-bus", "clean"])
def test_fig3_temporary_velocity_overshoot(traj: Trajectory, clean: bool) -> None:
    r = simulate(traj, "ideal", initial_offset=OFFSET_J2, clean=clean)
    _, ed = r.errors()
    t, ed2 = r.t[:, 1], ed[:, 1]
    # the joint, 90 deg behind, runs ahead of the reference velocity (which starts at rest): the
    # velocity error rises from 0 to a peak of several rad/s and then decays (paper: "some
    # overshoot is produced temporarily increasing the motor currents")
    k = int(np.argmax(ed2))
    assert abs(ed2[0]) < 1e-4  # at rest, the reference barely started
    assert r.qd[k, 1] > r.qd_ref[k, 1] + 1.0
    assert abs(r.qd[k, 1]) > abs(r.qd_ref[k, 1])
    # peak against the continuous response: max at ln(10/8)/2 = 0.112 s, 5.15 rad/s
    tc = np.linspace(0, 1, 100001)
    _, edc = continuous_free_response(tc, -math.pi / 2)
    assert abs(t[k] - tc[np.argmax(edc)]) < T
    assert ed2[k] == pytest.approx(edc.max(), rel=0.03)
    # temporary: gone after 2 s
    assert np.abs(ed2[t > 2.0]).max() < 1e-2


def test_fig3_matches_the_designed_loop_from_python_control(traj: Trajectory) -> None:
    # clean: exact slots at T, so the sampled joint-2 error is the designed loop's free response
    # plus the small tracking residual of the moving reference
    r = simulate(traj, "ideal", initial_offset=OFFSET_J2, clean=True)
    e, ed = r.errors()
    n = 200
    ref = closed_loop_free_response(n, (-math.pi / 2, 0.0))
    r0 = simulate(traj, "ideal", clean=True)  # the residual alone: no offset
    e0, ed0 = r0.errors()
    res = np.abs(e0[:n, 1]).max()
    assert res < 1e-4
    np.testing.assert_allclose(e[:n, 1], ref[:, 0], rtol=0, atol=res + 1e-12)
    np.testing.assert_allclose(ed[:n, 1], ref[:, 1], rtol=0, atol=np.abs(ed0[:n, 1]).max() + 1e-12)


# -- the ideal plant has the designed poles --------------------------------------------------------

def fit_recursion(x: np.ndarray) -> tuple[float, float]:
    """Least squares of x(k+2) = s x(k+1) - p x(k): returns (s, p)."""
    A = np.column_stack([x[1:-1], -x[:-2]])
    s, p = np.linalg.lstsq(A, x[2:], rcond=None)[0]
    return float(s), float(p)


OFFSETS = np.array([0.3, -math.pi / 2, 0.2, -0.4, 0.5, 0.1])


def test_clean_ideal_error_has_the_designed_poles_at_rest(traj: Trajectory) -> None:
    # a reference at rest (every via-point the start pose): the error is the free response alone
    rest = Trajectory(robot=R, via_points=np.repeat(EXAMPLE[:1], 4, axis=0), h=traj.h, limits=traj.limits,
                      current_limit=25.0, kT=10.0, kJ=1.0)
    r = simulate(rest, "ideal", initial_offset=OFFSETS, clean=True, settle=0.0)
    assert np.abs(r.qd_ref).max() == 0.0
    e, _ = r.errors()
    for j in range(6):
        s, p = fit_recursion(e[:80, j])  # 1.3 s, while the error is well above rounding
        assert s == pytest.approx(Z[0] + Z[1], abs=1e-6), j
        assert p == pytest.approx(Z[0] * Z[1], abs=1e-6), j


def test_clean_ideal_error_has_the_designed_poles_on_a_moving_reference(traj: Trajectory) -> None:
    # On the planned trajectory the error also carries the reference's ZOH residual, which biases a
    # direct fit by ~1e-4. The plant is linear, so the run with an offset minus the run without is
    # the offset's free response alone; fit that.
    r1 = simulate(traj, "ideal", initial_offset=OFFSETS, clean=True)
    r0 = simulate(traj, "ideal", clean=True)
    d = r1.errors()[0] - r0.errors()[0]
    dd = r1.errors()[1] - r0.errors()[1]
    for j in range(6):
        s, p = fit_recursion(d[:80, j])
        assert s == pytest.approx(Z[0] + Z[1], abs=1e-6), j
        assert p == pytest.approx(Z[0] * Z[1], abs=1e-6), j
        ref = closed_loop_free_response(150, (OFFSETS[j], 0.0))
        np.testing.assert_allclose(d[:150, j], ref[:, 0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(dd[:150, j], ref[:, 1], rtol=0, atol=1e-8)


def test_ideal_run_records_the_controllers_input(traj: Trajectory) -> None:
    r = simulate(traj, "ideal", initial_offset=OFFSETS, clean=True)
    g = design_gains(T, POLES)
    assert r.kd == g.kd and r.poles == g.poles and r.period == T
    e, ed = r.errors()
    np.testing.assert_allclose(r.u, g.command(e, ed, r.qdd_ref), rtol=1e-12, atol=1e-12)
    # exact slots: joint j read j/6 of a period after joint 1, every T
    np.testing.assert_allclose(np.diff(r.t, axis=0), T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.t[0], np.arange(6) * T / 6, rtol=0, atol=1e-15)
    # the reference is the trajectory sampled at each reading's own time stamp
    q, qd, qdd, _ = traj.sample(r.t[:, 3])
    np.testing.assert_allclose(r.q_ref[:, 3], q[:, 3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.qd_ref[:, 3], qd[:, 3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.qdd_ref[:, 3], qdd[:, 3], rtol=0, atol=1e-12)
    # the run lasts the trajectory plus settle (1 s by default), whole cycles only
    t_end = traj.duration + 1.0
    assert t_end - 2 * T < r.t[-1, 0] and r.t[-1, 5] <= t_end


# -- Fig. 4: the PowerCube plant on the demo task ---------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_fig4_tracking_errors_after_the_transient(powercube_runs: dict[int, Run], seed: int) -> None:
    # paper V-D: "after an initial 0.2 second transient stays under 0.02 rad and 0.03 rad/sec"
    pos, vel = powercube_runs[seed].max_errors_after(0.2)
    assert pos.shape == vel.shape == (6,)
    assert np.all(pos < 0.02), pos
    assert np.all(vel < 0.03), vel
    # max_errors_after against the signals themselves
    r = powercube_runs[seed]
    e, ed = r.errors()
    m = r.t >= 0.2
    assert pos[4] == np.abs(e[m[:, 4], 4]).max() and vel[0] == np.abs(ed[m[:, 0], 0]).max()


def test_fig4_bus_period(powercube_runs: dict[int, Run]) -> None:
    # paper IV: about 16.4 ms between two commands to the same module, six modules on the bus
    r = powercube_runs[0]
    dt = np.diff(r.t, axis=0)
    assert dt.mean() == pytest.approx(T, rel=1e-3)
    assert dt.std() > 0  # jittered, not exact slots
    assert np.all(np.diff(r.t.ravel()) > 0)  # modules read one after another


@pytest.mark.parametrize("seed", SEEDS)
def test_fig4_current_follows_the_prediction(powercube_runs: dict[int, Run], traj: Trajectory, seed: int) -> None:
    r = powercube_runs[seed]
    n = r.t.shape[0]
    assert r.current_t.shape == r.current_measured.shape == r.current_predicted.shape == (n,)
    # one current sample per cycle, at joint 6's reading
    np.testing.assert_array_equal(r.current_t, r.t[:, 5])
    # the prediction is the motor model (paper-notes: motor-side KB, KM, |tau|) on the reference,
    # written out here with torques from Robot.rnea
    q, qd, qdd, _ = traj.sample(r.current_t)
    tau = R.rnea(q, qd, qdd)
    pred = IGAP.sum() + (KB * GEAR * np.abs(qd)).sum(axis=1) + (KM / GEAR * np.abs(tau)).sum(axis=1)
    np.testing.assert_allclose(r.current_predicted, pred, rtol=1e-12, atol=1e-9)
    assert r.current_predicted.max() <= 25.0 * (1 + 1e-6)  # the plan's current limit
    # paper V-D: the measured current follows the prediction with "a variating shift", the largest
    # positive difference "in the range of 5 A"
    d = r.current_measured - r.current_predicted
    assert -1.5 < d.min() and d.max() < 5.5
    assert d.max() > 4.0
    assert d.max() - d.min() > 3.0  # it varies
    assert np.corrcoef(r.current_measured, r.current_predicted)[0, 1] > 0.8
    # "25 A proved to be good practical upper bound": inside the 30 A supply
    assert r.current_measured.max() < 30.0


def test_powercube_is_deterministic_for_a_seed(traj: Trajectory, powercube_runs: dict[int, Run]) -> None:
    a = powercube_runs[0]
    b = simulate(traj, "powercube", seed=0)
    c = powercube_runs[1]
    fields = ("t", "q_ref", "qd_ref", "qdd_ref", "q", "qd", "u", "current_t", "current_measured",
              "current_predicted")
    for f in fields:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert not np.array_equal(a.t, c.t)
    assert not np.array_equal(a.q, c.q)
    assert not np.array_equal(a.current_measured, c.current_measured)


# -- input errors ----------------------------------------------------------------------------------

def test_simulate_input_errors(traj: Trajectory) -> None:
    with pytest.raises(InputError, match="plant must be 'ideal' or 'powercube'"):
        simulate(traj, "simulink")
    with pytest.raises(InputError, match=r"initial_offset: expected shape \(6,\), got \(2,\)"):
        simulate(traj, "ideal", initial_offset=[0.0, 1.0])
    with pytest.raises(InputError, match="initial_offset: expected 6 finite values"):
        simulate(traj, "ideal", initial_offset=[0.0, float("nan"), 0, 0, 0, 0])
    with pytest.raises(InputError, match=r"settle must be a finite number in \[0, 60\] s, got -1"):
        simulate(traj, "ideal", settle=-1.0)
    with pytest.raises(InputError, match=r"T must be a finite number in \[0.0001, 1\] s, got 0"):
        simulate(traj, "ideal", period=0.0)
    with pytest.raises(InputError, match=r"poles\[1\] must be finite and < 0"):
        simulate(traj, "ideal", poles=(-8.0, 1.0))


# -- Run.to_csv ------------------------------------------------------------------------------------

SIGNALS = ("t", "q_ref", "qd_ref", "qdd_ref", "q", "qd", "u")


def read_csv(path: str) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in row] for row in rows[1:]])


@pytest.mark.parametrize("plant", ["powercube", "ideal"])
def test_to_csv(traj: Trajectory, powercube_runs: dict[int, Run], tmp_path, plant: str) -> None:
    r = powercube_runs[3] if plant == "powercube" else simulate(traj, "ideal", initial_offset=OFFSET_J2)
    path = str(tmp_path / "run.csv")
    r.to_csv(path)
    assert os.listdir(tmp_path) == ["run.csv"]  # written whole, no temporary left behind
    header, data = read_csv(path)
    want = [f"{s}{j}" for s in SIGNALS for j in range(1, 7)] + ["current_measured", "current_predicted"]
    assert header == want
    n = r.t.shape[0]
    assert data.shape == (n, 6 * len(SIGNALS) + 2)
    for i, s in enumerate(SIGNALS):
        np.testing.assert_allclose(data[:, 6 * i:6 * i + 6], getattr(r, s), rtol=1e-9, atol=1e-12, err_msg=s)
    np.testing.assert_allclose(data[:, -1], r.current_predicted, rtol=1e-9)
    if plant == "powercube":
        np.testing.assert_allclose(data[:, -2], r.current_measured, rtol=1e-9)
    else:  # the ideal plant measures no current: the column is empty (NaN)
        assert r.current_measured.size == 0
        assert np.all(np.isnan(data[:, -2]))
    # numpy reads it too, by name
    rec = np.genfromtxt(path, delimiter=",", names=True)
    np.testing.assert_allclose(rec["q2"], r.q[:, 1], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(rec["t6"], r.t[:, 5], rtol=1e-9)

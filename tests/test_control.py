"""cubearm.control: the paper's discrete pole-placement design (section IV) checked against the
paper's printed numbers and against python-control (``control.c2d`` for the zero-order-hold
model, ``control.place`` for the gains), plus the controller's input law and its input errors.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import cubearm
from cubearm import InputError
from cubearm.control import PAPER_PERIOD, PAPER_POLES, Gains, design_gains

T_PAPER = 0.0164  # s, paper IV: "approximately 16.4 ms" between two commands to one module
POLES_PAPER = (-8.0, -10.0)  # 1/s, continuous poles of the error dynamics (paper-notes)


def zoh_by_python_control(T: float) -> tuple[np.ndarray, np.ndarray]:
    """The continuous double integrator z1' = z2, z2' = u sampled by python-control (ZOH)."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    sysd = control.c2d(control.ss(A, B, np.eye(2), np.zeros((2, 1))), T, "zoh")
    return np.asarray(sysd.A), np.asarray(sysd.B)


def gains_by_python_control(T: float, poles: tuple[float, float]) -> np.ndarray:
    Ad, Bd = zoh_by_python_control(T)
    return np.asarray(control.place(Ad, Bd, np.exp(np.asarray(poles) * T))).ravel()


# -- the paper's numbers ---------------------------------------------------------------------------

def test_paper_gains_and_poles_to_the_printed_digits() -> None:
    # Paper IV: "Kd = [69.149 16.153] with the closed loop poles pd1 = 0.877 and pd2 = 0.8487".
    g = design_gains(T_PAPER, POLES_PAPER)
    assert round(g.kd[0], 3) == 69.149
    assert round(g.kd[1], 3) == 16.153
    assert round(g.poles[0], 3) == 0.877
    assert round(g.poles[1], 4) == 0.8487
    assert g.period == T_PAPER
    assert g.poles_continuous == POLES_PAPER


def test_defaults_are_the_papers_design() -> None:
    assert PAPER_PERIOD == T_PAPER and tuple(PAPER_POLES) == POLES_PAPER
    assert design_gains() == design_gains(T_PAPER, POLES_PAPER)


def test_discrete_poles_are_exp_of_the_continuous_ones() -> None:
    g = design_gains(T_PAPER, POLES_PAPER)
    assert g.poles == pytest.approx((math.exp(-8 * T_PAPER), math.exp(-10 * T_PAPER)), abs=1e-15)


# -- against python-control ------------------------------------------------------------------------

@pytest.mark.parametrize("T", [T_PAPER, 0.001, 0.01, 0.05, 0.2])
def test_zoh_model_matches_python_control_c2d(T: float) -> None:
    # The model the design uses (paper IV, control.py): A = [[1, T], [0, 1]], B = [T^2/2, T].
    Ad, Bd = zoh_by_python_control(T)
    np.testing.assert_allclose(Ad, [[1.0, T], [0.0, 1.0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Bd.ravel(), [T * T / 2, T], rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("T, poles", [
    (T_PAPER, POLES_PAPER),
    (0.01, (-3.0, -4.0)),
    (0.005, (-20.0, -35.0)),
    (0.05, (-1.0, -2.5)),
    (T_PAPER, (-8.0, -8.5)),
])
def test_gains_match_python_control_place(T: float, poles: tuple[float, float]) -> None:
    g = design_gains(T, poles)
    k_ref = gains_by_python_control(T, poles)
    np.testing.assert_allclose(g.kd, k_ref, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("T, poles", [(T_PAPER, POLES_PAPER), (0.01, (-3.0, -4.0)), (0.05, (-1.0, -2.5))])
def test_closed_loop_eigenvalues_are_the_designed_poles(T: float, poles: tuple[float, float]) -> None:
    g = design_gains(T, poles)
    Ad, Bd = zoh_by_python_control(T)  # the plant from python-control, the gains from cubearm
    eig = np.sort(np.linalg.eigvals(Ad - Bd @ np.atleast_2d(g.kd)).real)[::-1]
    np.testing.assert_allclose(eig, np.sort(np.exp(np.asarray(poles) * T))[::-1], rtol=0, atol=1e-9)
    assert np.sort(g.poles) == pytest.approx(np.sort(eig), abs=1e-9)


def gains_closed_form(T: float, poles: tuple[float, float]) -> tuple[float, float]:
    """Kd written out by hand: A_d - B_d Kd = [[1 - k1 T^2/2, T - k2 T^2/2], [-k1 T, 1 - k2 T]] has
    trace 2 - k1 T^2/2 - k2 T = z1 + z2 and determinant 1 - k2 T + k1 T^2/2 = z1 z2, so
    k1 = (1 - s + p) / T^2 and k2 = (3 - s - p) / (2 T) with s = z1 + z2, p = z1 z2."""
    z1, z2 = (math.exp(x * T) for x in poles)
    s, p = z1 + z2, z1 * z2
    return (1 - s + p) / T**2, (3 - s - p) / (2 * T)


@pytest.mark.parametrize("T, poles", [
    (T_PAPER, POLES_PAPER),
    (T_PAPER, (-9.0, -9.0)),  # repeated: scipy's place_poles refuses, Ackermann does not
    (T_PAPER, (-8.0, -8.000001)),  # nearly repeated: place() loses ~1e-8 relative here
    (0.001, (-40.0, -60.0)),
])
def test_gains_match_the_hand_derived_closed_form(T: float, poles: tuple[float, float]) -> None:
    g = design_gains(T, poles)
    np.testing.assert_allclose(g.kd, gains_closed_form(T, poles), rtol=1e-9)
    Ad, Bd = zoh_by_python_control(T)
    M = Ad - Bd @ np.atleast_2d(g.kd)
    z1, z2 = (math.exp(x * T) for x in poles)
    assert np.trace(M) == pytest.approx(z1 + z2, abs=1e-12)
    assert np.linalg.det(M) == pytest.approx(z1 * z2, abs=1e-12)


# -- the input law ---------------------------------------------------------------------------------

def test_command_is_the_papers_equation_12() -> None:
    # u(k) = -kd1 e1(k) - kd2 e2(k) + z1ref''(k), per joint.
    g = design_gains()
    rng = np.random.default_rng(3)
    e, ed, qdd = rng.normal(size=(3, 6))
    u = g.command(e, ed, qdd)
    assert u.shape == (6,)
    np.testing.assert_allclose(u, -69.14903992600081 * e - 16.153443100682523 * ed + qdd, rtol=1e-12)
    # by hand, one joint: e = 0.01 rad, ed = -0.02 rad/s, qdd_ref = 0.5 rad/s^2
    assert g.command(0.01, -0.02, 0.5) == pytest.approx(-0.6914904 + 0.3230689 + 0.5, abs=1e-6)


def test_gains_is_frozen() -> None:
    g = design_gains()
    assert isinstance(g, Gains)
    with pytest.raises(AttributeError):
        g.kd = (0.0, 0.0)  # type: ignore[misc]


# -- input errors ----------------------------------------------------------------------------------

@pytest.mark.parametrize("T", [0.0, -0.0164, float("nan"), float("inf"), -float("inf")])
def test_bad_period_raises(T: float) -> None:
    with pytest.raises(InputError, match=r"T must be a finite number in \[0.0001, 1\] s, got "):
        design_gains(T, POLES_PAPER)


@pytest.mark.parametrize("poles, which", [
    ((0.0, -10.0), r"poles\[0\]"),
    ((-8.0, 2.0), r"poles\[1\]"),
    ((-8.0, float("nan")), r"poles\[1\]"),
    ((-float("inf"), -10.0), r"poles\[0\]"),
])
def test_unstable_or_non_finite_pole_raises(poles: tuple[float, float], which: str) -> None:
    with pytest.raises(InputError, match=which + r" must be finite and < 0 \(a stable pole\)"):
        design_gains(T_PAPER, poles)


@pytest.mark.parametrize("poles", [(), (-8.0,), (-8.0, -10.0, -12.0)])
def test_wrong_pole_count_raises(poles: tuple[float, ...]) -> None:
    with pytest.raises(InputError, match=rf"expected 2 continuous poles, got {len(poles)}"):
        design_gains(T_PAPER, poles)


def test_input_error_is_a_cubearm_error() -> None:
    with pytest.raises(cubearm.CubearmError):
        design_gains(-1.0)

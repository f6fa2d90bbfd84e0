"""Every way of passing joint values and poses gives the answer of a C-contiguous float64 array.

The native functions read their arguments themselves (no conversion in the facade), on three
paths: one configuration copied out of its float64 buffer, a batch borrowed from NumPy, and
anything else converted by ``numpy.asarray(x, float64)`` (lists, ints, float32, big-endian,
strided or Fortran-ordered arrays, read-only arrays). The identity between those paths is the
oracle here: the same numbers to the last bit.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pytest

import cubearm

R = cubearm.Robot.powercube6()
RNG = np.random.default_rng(7)
QS = RNG.uniform(R.q_min, R.q_max, (5, 6))
Q = QS[0].copy()
QD = RNG.uniform(-1, 1, 6)
T = R.fk(Q)
TS = R.fk(QS)


class Sub(np.ndarray):
    """An ndarray subclass (passed as is, like a float64 array)."""


def variants(a: np.ndarray) -> list[tuple[str, Any]]:
    """The same values as other types and layouts."""
    ro = a.copy()
    ro.flags.writeable = False
    wide = np.zeros(a.shape[:-1] + (2 * a.shape[-1],))
    wide[..., ::2] = a
    out: list[tuple[str, Any]] = [
        ("list", a.tolist()),
        ("big-endian", a.astype(">f8")),
        ("strided", wide[..., ::2]),
        ("read-only", ro),
        ("fortran", np.asfortranarray(a)),
        ("subclass", a.view(Sub)),
    ]
    if np.array_equal(a, np.round(a)):
        out.append(("int", a.astype(np.int64)))
    return out


def same(a: Any, b: Any) -> bool:
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
    return bool(a == b)


#: name -> (call with one argument varied, the valid float64 value of that argument)
CASES: dict[str, tuple[Callable[[Any], Any], np.ndarray]] = {
    "fk": (R.fk, Q), "fk batch": (R.fk, QS),
    "link_poses": (R.link_poses, Q), "jacobian": (R.jacobian, Q), "jacobian batch": (R.jacobian, QS),
    "rnea q": (lambda x: R.rnea(x, QD, QD), Q), "rnea qdd": (lambda x: R.rnea(Q, QD, x), QD),
    "rnea batch": (lambda x: R.rnea(x, QS, QS), QS),
    "gravity": (R.gravity, Q), "coriolis": (lambda x: R.coriolis(Q, x), QD),
    "nonlinear_effects": (lambda x: R.nonlinear_effects(x, QD), Q),
    "mass_matrix": (R.mass_matrix, Q), "mass_matrix batch": (R.mass_matrix, QS),
    "forward_dynamics": (lambda x: R.forward_dynamics(Q, QD, x), QD),
    "ik": (R.ik, T), "ik batch": (R.ik, TS), "ik q_ref": (lambda x: R.ik(T, x), Q),
    "ik_status": (R.ik_status, T),
    "ik_nearest": (lambda x: R.ik_nearest(x, Q), T), "ik_nearest q_ref": (lambda x: R.ik_nearest(T, x), Q),
    "ik_nearest batch": (lambda x: R.ik_nearest(TS, x), QS),
    "collides": (R.collides, Q), "collides batch": (R.collides, QS),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_layout_gives_the_float64_answer(name: str) -> None:
    f, v = CASES[name]
    want = f(v)
    for kind, x in variants(v):
        assert same(f(x), want), f"{name} with a {kind} argument"


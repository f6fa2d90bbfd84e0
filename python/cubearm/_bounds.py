"""Bounded inputs: the one place that says which rates, sample counts, durations, periods,
margins, tolerances and settle times cubearm accepts.

Every such number that reaches the API or the CLI goes through a check here, so that NaN, an
infinity, a negative time, a wrong type or a rate that would allocate gigabytes is refused with
one :class:`~cubearm.errors.InputError` naming the argument, the range and the unit, instead of
hanging, aborting the interpreter or quietly "succeeding". The ranges are wide enough for any
real use of a 1-16 joint arm and narrow enough that the work they imply stays bounded; each
constant below documents its own.

>>> from cubearm import _bounds
>>> _bounds.RATE_HZ.check(1000, "rate_hz")
1000.0
>>> _bounds.RATE_HZ.check(1e9, "rate_hz")
Traceback (most recent call last):
...
cubearm.errors.InputError: rate_hz must be a finite number in [1, 100000] Hz, got 1e+09
>>> _bounds.samples("rate_hz", 1000.0, 10.0, joints=6)
10001

For the command line, ``type=RATE_HZ.arg("--rate")`` makes argparse refuse a bad value with its
usual one-line "argument --rate: ..." error.
"""

from __future__ import annotations

import argparse
import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .errors import InputError


def _describe(value: Any) -> str:
    return f"{type(value).__name__} {value!r}" if not isinstance(value, str) else f"the string {value!r}"


def _scalar(value: Any) -> Any:
    """A 0-d NumPy array as its Python scalar; anything else unchanged."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.item()
    return value


def number(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a float when it is a real number (int, float, NumPy scalar; not a bool or a
    string), else InputError. Finite or not: the range checks decide that."""
    v = _scalar(value)
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        u = f" ({unit})" if unit else ""
        raise InputError(f"{name}: expected a number{u}, got {_describe(value)}")
    return float(v)


def integer(value: Any, name: str) -> int:
    """``value`` as an int when it is an integer (int, NumPy integer; not a bool, a float or a
    string), else InputError."""
    v = _scalar(value)
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
        raise InputError(f"{name}: expected an integer, got {_describe(value)}")
    return int(v)


@dataclass(frozen=True)
class Range:
    """A closed (or half-open) interval of finite numbers with a unit.

    Attributes:
        lo, hi: the bounds, in ``unit``. lo_open, hi_open: whether a bound itself is excluded.
        unit: the SI unit shown in messages (``""`` for a pure number).
    """

    lo: float
    hi: float
    unit: str
    lo_open: bool = False
    hi_open: bool = False

    def __str__(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}{u}"

    def contains(self, x: float) -> bool:
        """Whether ``x`` is finite and inside the range."""
        if not math.isfinite(x):
            return False
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def check(self, value: Any, name: str) -> float:
        """``value`` as a float if it is a finite number inside the range.

        Raises:
            InputError: naming ``name``, the range and the value (wrong type, NaN, infinite,
                outside).
        """
        x = number(value, name, self.unit)
        if not self.contains(x):
            raise InputError(f"{name} must be a finite number in {self}, got {x:g}")
        return x

    def arg(self, name: str) -> Callable[[str], float]:
        """An argparse ``type=`` that parses a float and checks it against this range."""

        def parse(text: str) -> float:
            try:
                x = float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"expected a number ({self.unit or 'no unit'}), got {text!r}") from None
            if not self.contains(x):
                raise argparse.ArgumentTypeError(f"must be a finite number in {self}, got {text}")
            return x

        parse.__name__ = name  # argparse names the type in some messages
        return parse


@dataclass(frozen=True)
class Count:
    """A range of integers (sample counts, iteration limits, indices)."""

    lo: int
    hi: int
    what: str = ""

    def __str__(self) -> str:
        return f"{self.lo}..{self.hi}" + (f" {self.what}" if self.what else "")

    def check(self, value: Any, name: str) -> int:
        """``value`` as an int if it is an integer inside the range, else InputError."""
        n = integer(value, name)
        if not self.lo <= n <= self.hi:
            raise InputError(f"{name} must be an integer in {self}, got {n}")
        return n

    def arg(self, name: str) -> Callable[[str], int]:
        """An argparse ``type=`` that parses an int and checks it against this range."""

        def parse(text: str) -> int:
            try:
                n = int(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
            if not self.lo <= n <= self.hi:
                raise argparse.ArgumentTypeError(f"must be an integer in {self}, got {n}")
            return n

        parse.__name__ = name
        return parse


# -- the documented ranges ------------------------------------------------------------------------

RATE_HZ = Range(1.0, 100_000.0, "Hz")
"""A sample rate: dense limit checks, trajectory CSV files, logs. 1 Hz .. 100 kHz (the control
runs at ~60 Hz, the checks at 1 kHz; 100 kHz is 100 samples per shortest interval)."""

PERIOD_S = Range(1e-4, 1.0, "s")
"""A control or design period: 0.1 ms .. 1 s (the paper's cycle is 16.4 ms)."""

DURATION_S = Range(0.0, 86_400.0, "s")
"""A run length or a time span: 0 .. 24 h."""

SETTLE_S = Range(0.0, 60.0, "s")
"""Time a run keeps tracking after the trajectory's end: 0 .. 60 s."""

TIMEOUT_S = Range(1e-4, 600.0, "s")
"""A timeout (reply, finish, homing): 0.1 ms .. 10 min."""

MARGIN_M = Range(0.0, 1.0, "m")
"""A clearance kept between boxes: 0 .. 1 m (a trajectory sweep needs > 0: SWEEP_MARGIN_M)."""

SWEEP_MARGIN_M = Range(0.0, 1.0, "m", lo_open=True)
"""The margin of a collision sweep along a trajectory (it sets the sampling step): (0, 1] m."""

ANGLE_TOL_RAD = Range(0.0, math.pi, "rad", lo_open=True)
"""A joint-angle tolerance (start, path, goal, position jump): (0, pi] rad."""

FRACTION = Range(0.0, 1.0, "", lo_open=True)
"""A fraction of a limit (e.g. the speed of a slow move to the start): (0, 1]."""

DENSE_SAMPLES = Count(2, 1000, "samples per interval")
"""Samples per interval of a dense constraint (the planner's ``dense_samples``)."""

MAX_ITER = Count(1, 100_000, "iterations")
"""An iteration limit of a solver."""

MAX_JOINT_SAMPLES = 20_000_000
"""The most joint-samples (time samples x joints) one dense check may take: 20 million, about a
second of work and 0.6 GB of sampled state; 10 joints at 1 kHz for 33 minutes."""

MAX_CSV_ROWS = 2_000_000
"""The most rows of a trajectory CSV file (about 0.7 GB of text for 6 joints)."""


def samples(name: str, rate_hz: Any, duration_s: float, *, joints: int, cap: int = MAX_JOINT_SAMPLES) -> int:
    """The number of time samples of ``duration_s`` at ``rate_hz`` (every 1/rate from 0, plus the
    end), after checking the rate against :data:`RATE_HZ` and the total ``samples x joints``
    against ``cap``.

    Raises:
        InputError: a bad rate, or more than ``cap`` joint-samples (naming the rate, the
            duration and what would fit).
    """
    r = RATE_HZ.check(rate_hz, name)
    d = DURATION_S.check(duration_s, "duration")
    n = math.floor(d * r) + 2 if d * r != math.floor(d * r) else math.floor(d * r) + 1
    if n * joints > cap:
        fit = cap / (joints * max(d, 1e-300))
        raise InputError(
            f"{name} = {r:g} Hz over {d:g} s gives {n} samples x {joints} joints, more than the {cap:.3g} "
            f"joint-samples one check may take; use at most {fit:.4g} Hz")
    return n


__all__ = [
    "number",
    "integer",
    "Range",
    "Count",
    "samples",
    "RATE_HZ",
    "PERIOD_S",
    "DURATION_S",
    "SETTLE_S",
    "TIMEOUT_S",
    "MARGIN_M",
    "SWEEP_MARGIN_M",
    "ANGLE_TOL_RAD",
    "FRACTION",
    "DENSE_SAMPLES",
    "MAX_ITER",
    "MAX_JOINT_SAMPLES",
    "MAX_CSV_ROWS",
]

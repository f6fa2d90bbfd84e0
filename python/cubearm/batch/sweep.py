"""Sweeps: planner settings varied over every task, as the product of each key's values.

``kT=1,10 current_limit=20,25`` gives four points, the first key slowest:
``{kT: 1, current_limit: 20}``, ``{kT: 1, current_limit: 25}``, ``{kT: 10, ...}``, ... Each
point overrides the task file's ``[planner]`` values for that run. Units as in code (A for
``current_limit``; ``off`` turns the current limit off).
"""

from __future__ import annotations

import itertools
import json
import math
from typing import Any, Iterable, Mapping, Sequence

from ..errors import InputError

Point = dict[str, Any]

#: The keys a sweep may vary, with what their values are.
KEYS = {
    "kT": "a number >= 0 (weight of the total time)",
    "kJ": "a number >= 0 (weight of the integrated squared jerk)",
    "current_limit": "a number of A > 0, or off",
    "current_mode": "candidates or dense",
    "solver": "slsqp or trust-constr",
    "abs_torque": "true or false",
}
_CHOICES = {"current_mode": ("candidates", "dense"), "solver": ("slsqp", "trust-constr")}


def _value(key: str, v: Any) -> Any:
    """One value of ``key``, checked; text (from the command line) is converted."""
    want = f"sweep {key}: expected {KEYS[key]}, got {v!r}"
    if key in _CHOICES:
        if v not in _CHOICES[key]:
            raise InputError(want)
        return v
    if key == "abs_torque":
        if isinstance(v, str) and v.lower() in ("true", "false"):
            return v.lower() == "true"
        if not isinstance(v, bool):
            raise InputError(want)
        return v
    if key == "current_limit" and (v is None or v is False or (isinstance(v, str) and v.lower() in ("off", "none", "false"))):
        return None
    if isinstance(v, bool):
        raise InputError(want)
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(want) from None
    if not math.isfinite(x) or x < 0 or (key == "current_limit" and x == 0):
        raise InputError(want)
    return x


def expand(sweep: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]] | None) -> list[Point]:
    """The sweep's points, each a dict of planner overrides.

    Args:
        sweep: ``{key: [values]}`` (the product of every key's values, the first key slowest),
            an explicit list of points (dicts), or None (one point: the task files' settings).

    Returns:
        The points, in order, each value checked (see :data:`KEYS`); ``[{}]`` for no sweep.

    Raises:
        InputError: an unknown key (naming the known ones), a bad value, an empty value list,
            or the same point twice.

    Example::

        >>> expand({"kT": [1, 10], "current_limit": ["20", "off"]})[1]
        {'kT': 1.0, 'current_limit': None}
    """
    if sweep is None:
        return [{}]
    if isinstance(sweep, Mapping):
        for k, vs in sweep.items():
            _known(k)
            if isinstance(vs, (str, bytes)) or not isinstance(vs, Iterable) or not list(vs):
                raise InputError(f"sweep {k}: expected a non-empty list of values, got {vs!r}")
        keys = list(sweep)
        values = [[_value(k, v) for v in sweep[k]] for k in keys]
        points = [dict(zip(keys, combo)) for combo in itertools.product(*values)]
    else:
        points = []
        for i, p in enumerate(sweep):
            if not isinstance(p, Mapping):
                raise InputError(f"sweep point {i + 1}: expected a dict of settings, got {type(p).__name__}")
            for k in p:
                _known(k)
            points.append({k: _value(k, v) for k, v in p.items()})
    seen: set[str] = set()
    for p in points:
        c = canonical(p)
        if c in seen:
            raise InputError(f"sweep: the point {c} is given twice")
        seen.add(c)
    return points or [{}]


def _known(key: str) -> None:
    if key not in KEYS:
        raise InputError(f"sweep: unknown key {key!r}; known: {', '.join(KEYS)}")


def parse(items: Sequence[str]) -> dict[str, list[str]]:
    """``["kT=1,10", "current_limit=20,25"]`` (the command line's ``--sweep``) as a dict of
    value lists; :func:`expand` checks and converts the values.

    Raises:
        InputError: an item without ``=``, an empty list or a key given twice.
    """
    out: dict[str, list[str]] = {}
    for item in items:
        key, eq, values = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise InputError(f"--sweep: expected KEY=V1,V2,..., got {item!r}")
        if key in out:
            raise InputError(f"--sweep: {key} is given twice")
        vs = [v.strip() for v in values.split(",") if v.strip()]
        if not vs:
            raise InputError(f"--sweep {key}: no values")
        out[key] = vs
    return out


def canonical(point: Mapping[str, Any]) -> str:
    """The point as sorted, compact JSON: the same text for the same settings."""
    return json.dumps(dict(sorted(point.items())), separators=(",", ":"))

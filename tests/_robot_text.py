"""Helpers for the tests and benches: edit the text of a robot file, and the roboticstoolbox
PUMA 560 as an equivalent cubearm robot (not a test module)."""

from __future__ import annotations

import re

import numpy as np

import cubearm


def _joint_spans(text: str) -> list[tuple[int, int]]:
    starts = [m.start() for m in re.finditer(r"^\[\[joint\]\]\s*$", text, flags=re.M)]
    ends = starts[1:] + [len(text)]
    # a joint block ends at the next [[joint]] or at the next top-level table that is not joint.*
    spans = []
    for s, e in zip(starts, ends):
        m = re.search(r"^\[\[?(?!joint[.\]])", text[s + 1 : e], flags=re.M)
        spans.append((s, s + 1 + m.start() if m else e))
    return spans


def set_joint_key(text: str, joint: int, key: str, value: str | None, unit: str = "") -> str:
    """Replaces the line ``key[_unit] = ...`` of joint ``joint`` (0-based) with
    ``key{unit} = value`` (``value`` is TOML text, ``unit`` a key suffix such as ``_deg``; None
    deletes the line). Exactly one such line must exist in the joint's block."""
    s, e = _joint_spans(text)[joint]
    block = text[s:e]
    pat = re.compile(rf"^{re.escape(key)}(_[a-z0-9]+)?\s*=.*$", flags=re.M)
    found = pat.findall(block)
    assert len(found) == 1, f"joint {joint}: {len(found)} lines for {key!r}"
    block = pat.sub("" if value is None else f"{key}{unit} = {value}", block)
    return text[:s] + block + text[e:]


def set_joint_keys(text: str, joint: int, **values: str | None) -> str:
    for k, v in values.items():
        text = set_joint_key(text, joint, k, v)
    return text


def rtb_puma_as_mdh(p) -> tuple[str, np.ndarray]:
    """The text of a cubearm robot file with the kinematics of the standard-DH roboticstoolbox
    robot ``p`` (Craig MDH rows, p's joint limits), built from builtin_toml('puma560'), and the
    MDH rows (6, 3): alpha, a, d.

    DH row i, T = Rz(q) Tz(d_i) Tx(a_i) Rx(alpha_i), regroups into Craig's MDH row i,
    RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q) TransZ(d_i), with alpha_0 = a_0 = 0; the last
    Tx(a_6) Rx(alpha_6) must be the identity."""
    links = p.links
    assert links[5].a == 0 and links[5].alpha == 0, "the last DH Tx(a6) Rx(alpha6) is not identity"
    assert all(lk.offset == 0 for lk in links)
    rows = []
    for i in range(6):
        alpha = 0.0 if i == 0 else float(links[i - 1].alpha)
        a = 0.0 if i == 0 else float(links[i - 1].a)
        rows.append((alpha, a, float(links[i].d)))
    text = cubearm.builtin_toml("puma560")
    qlim = np.asarray(p.qlim, dtype=float)
    for i, (alpha, a, d) in enumerate(rows):
        text = set_joint_keys(
            text,
            i,
            alpha=repr(alpha),
            a=repr(a),
            d=repr(d),
            theta_offset="0.0",
            q_min=repr(float(qlim[0, i])),
            q_max=repr(float(qlim[1, i])),
        )
    return text, np.array(rows)

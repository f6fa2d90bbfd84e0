"""The OBB test against python-fcl's box-box collision on 100,000+ random pairs.

Four families (25,000+ pairs each): random boxes at random distances; vertex-face near touching
(a corner of b at a signed distance from a face of a, known exactly by construction); edge-edge
near touching (an edge of each box, crossing at a signed distance along their common normal);
parallel boxes (same rotation, or turned by quarter turns) face to face at a signed distance.
The signed gaps are log-uniform from 1e-10 m to 1e-2 m, half of them overlaps.

Borderline pairs are left out: for the constructed families those whose gap is within the
tolerance of touching; for the random family those where FCL's answer changes when both boxes
grow or shrink by the tolerance. FCL is the oracle; our native batch call
``cubearm.obb_intersect`` is one vectorised call, FCL is looped in Python.
"""

from __future__ import annotations

import fcl  # the oracle: a missing peer fails, never skips
import numpy as np
import pytest

import cubearm

N = 25_000  # per family
SIGNS = np.array([[(k & 1) * 2 - 1, ((k >> 1) & 1) * 2 - 1, ((k >> 2) & 1) * 2 - 1] for k in range(8)], dtype=float)
#: The issue's band: pairs within 1e-9 m of touching are borderline.
BAND = 1e-9


def random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)


def fcl_collide(ca, ra, ha, cb, rb, hb, grow: float = 0.0) -> np.ndarray:
    out = np.empty(len(ca), dtype=bool)
    req = fcl.CollisionRequest()
    for i in range(len(ca)):
        a = fcl.CollisionObject(fcl.Box(*(2 * (ha[i] + grow))), fcl.Transform(ra[i], ca[i]))
        b = fcl.CollisionObject(fcl.Box(*(2 * (hb[i] + grow))), fcl.Transform(rb[i], cb[i]))
        out[i] = fcl.collide(a, b, req, fcl.CollisionResult()) > 0
    return out


def signed_gaps(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-10, -2, n)


def family_random(rng):
    ha, hb = rng.uniform(0.005, 0.4, (N, 3)), rng.uniform(0.005, 0.4, (N, 3))
    ra, rb = random_rotations(rng, N), random_rotations(rng, N)
    ca = rng.uniform(-1, 1, (N, 3))
    cb = ca + rng.normal(0, 0.5, (N, 3))
    return ca, ra, ha, cb, rb, hb, None


def family_vertex_face(rng):
    ha, hb = rng.uniform(0.005, 0.4, (N, 3)), rng.uniform(0.005, 0.4, (N, 3))
    ra, rb = random_rotations(rng, N), random_rotations(rng, N)
    ca = rng.uniform(-1, 1, (N, 3))
    gap = signed_gaps(rng, N)
    face = rng.integers(0, 3, N)
    side = rng.choice([-1.0, 1.0], N)
    cb = np.empty_like(ca)
    for i in range(N):
        nrm = side[i] * ra[i][:, face[i]]
        corners = (rb[i] @ (SIGNS * hb[i]).T).T
        k = int(np.argmin(corners @ nrm))  # b's corner deepest towards a
        local = rng.uniform(-0.95, 0.95, 3) * ha[i]
        local[face[i]] = side[i] * (ha[i, face[i]] + gap[i])
        cb[i] = ca[i] + ra[i] @ local - corners[k]
    return ca, ra, ha, cb, rb, hb, gap


def family_edge_edge(rng):
    ha, hb = rng.uniform(0.005, 0.4, (N, 3)), rng.uniform(0.005, 0.4, (N, 3))
    ra = random_rotations(rng, N)
    ca = rng.uniform(-1, 1, (N, 3))
    gap = signed_gaps(rng, N)
    rb, cb = np.empty_like(ra), np.empty_like(ca)
    for i in range(N):
        xa, ya, za = ra[i].T
        phi = rng.uniform(0.05, np.pi / 2 - 0.05)
        nrm = np.cos(phi) * xa + np.sin(phi) * ya  # in the normal cone of a's edge (+x, +y)
        psi = rng.uniform(0.05, np.pi - 0.05)
        d = np.cos(psi) * za + np.sin(psi) * np.cross(nrm, za)
        d /= np.linalg.norm(d)
        chi = rng.uniform(0.05, np.pi / 2 - 0.05)
        w = np.cross(nrm, d)
        bx, by = np.cos(chi) * nrm + np.sin(chi) * w, np.sin(chi) * nrm - np.cos(chi) * w
        rb[i] = np.column_stack([bx, by, d])  # b's edge (-x, -y) faces -nrm
        pa = ca[i] + ha[i, 0] * xa + ha[i, 1] * ya + rng.uniform(-0.9, 0.9) * ha[i, 2] * za
        cb[i] = pa + gap[i] * nrm + hb[i, 0] * bx + hb[i, 1] * by - rng.uniform(-0.9, 0.9) * hb[i, 2] * d
    return ca, ra, ha, cb, rb, hb, gap


def family_parallel(rng):
    ha, hb = rng.uniform(0.005, 0.4, (N, 3)), rng.uniform(0.005, 0.4, (N, 3))
    ra = random_rotations(rng, N)
    # b: a's rotation, or a's turned by a quarter turn about one of its axes (axes parallel)
    quarter = [np.eye(3), np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float),
               np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float), np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], float)]
    turn = rng.integers(0, 4, N)
    rb = np.einsum("nij,njk->nik", ra, np.stack([quarter[t] for t in turn]))
    hb_in_a = np.abs(np.einsum("nji,njk,nk->ni", ra, rb, hb))  # b's half extents along a's axes
    ca = rng.uniform(-1, 1, (N, 3))
    gap = signed_gaps(rng, N)
    face = rng.integers(0, 3, N)
    local = rng.uniform(-0.95, 0.95, (N, 3)) * (ha + hb_in_a)
    local[np.arange(N), face] = rng.choice([-1.0, 1.0], N) * (ha[np.arange(N), face] + hb_in_a[np.arange(N), face] + gap)
    cb = ca + np.einsum("nij,nj->ni", ra, local)
    return ca, ra, ha, cb, rb, hb, gap


FAMILIES = {"random": family_random, "vertex_face": family_vertex_face, "edge_edge": family_edge_edge,
            "parallel": family_parallel}


@pytest.fixture(scope="module")
def cases() -> dict[str, tuple]:
    rng = np.random.default_rng(20240601)
    out = {}
    for name, make in FAMILIES.items():
        ca, ra, ha, cb, rb, hb, gap = make(rng)
        truth = fcl_collide(ca, ra, ha, cb, rb, hb)
        ours = cubearm.obb_intersect(ca, ra, ha, cb, rb, hb, 0.0)
        out[name] = (ca, ra, ha, cb, rb, hb, gap, truth, ours)
    return out


def borderline(case, band: float) -> np.ndarray:
    ca, ra, ha, cb, rb, hb, gap, truth, _ = case
    if gap is not None:
        return np.abs(gap) <= band
    grown = fcl_collide(ca, ra, ha, cb, rb, hb, band)
    shrunk = fcl_collide(ca, ra, ha, cb, rb, hb, -band)
    return grown != shrunk


def test_at_least_100k_pairs_and_constructions_are_exact(cases) -> None:
    assert sum(len(c[0]) for c in cases.values()) >= 100_000
    for name, c in cases.items():
        gap, truth = c[6], c[7]
        if gap is not None:
            # FCL agrees with the construction's known gap (it is exact to well below 1e-9 m)
            keep = np.abs(gap) > BAND
            assert np.array_equal(truth[keep], gap[keep] < 0), name
        assert 0.2 < truth.mean() < 0.8, (name, truth.mean())


def test_never_misses_a_collision_fcl_reports(cases) -> None:
    """Safety: no pair that FCL finds overlapping (beyond 1e-9 m) is called free."""
    for name, c in cases.items():
        truth, ours = c[7], c[8]
        miss = truth & ~ours & ~borderline(c, BAND)
        assert not miss.any(), (name, int(miss.sum()))


def test_agrees_with_fcl_outside_the_sat_epsilon_band(cases) -> None:
    """Full agreement apart from pairs within the core's conservative widening of touching:
    SAT_EPSILON = 1e-6 is added to every |R_ij|, which reports pairs up to about 1e-6 m apart
    across a face and up to ~1e-5 m across nearly parallel edges as touching. Measured band:
    3e-5 m."""
    for name, c in cases.items():
        truth, ours = c[7], c[8]
        keep = ~borderline(c, 3e-5)
        assert keep.sum() > 0.25 * len(truth), name
        bad = (truth != ours) & keep
        assert not bad.any(), (name, int(bad.sum()))


def test_agrees_with_fcl_apart_from_1e9_of_touching(cases) -> None:
    for name, c in cases.items():
        truth, ours = c[7], c[8]
        bad = (truth != ours) & ~borderline(c, BAND)
        assert not bad.any(), (name, int(bad.sum()))


def test_batch_call_validates_shapes() -> None:
    z3, r = np.zeros((2, 3)), np.stack([np.eye(3)] * 2)
    with pytest.raises(cubearm.InputError, match="same number of boxes"):
        cubearm.obb_intersect(z3, r, z3 + 1, z3[:1], r[:1], z3[:1] + 1)
    with pytest.raises(cubearm.InputError, match=r"rotations: expected shape \(2, 3, 3\)"):
        cubearm.obb_intersect(z3, r[:, :2], z3 + 1, z3, r, z3 + 1)
    with pytest.raises(cubearm.InputError, match="must be finite"):
        cubearm.obb_intersect(z3 * np.nan, r, z3 + 1, z3, r, z3 + 1)
    out = cubearm.obb_intersect(z3, r, z3 + 0.5, z3 + [1.05, 0, 0], r, z3 + 0.5, 0.1)
    assert out.dtype == bool and out.tolist() == [True, True]

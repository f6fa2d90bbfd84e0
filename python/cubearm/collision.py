"""Collision checking with oriented boxes (the paper's section III and Figure 1).

The base and each link carry a few boxes (from the robot file), placed by forward kinematics; two
boxes collide when they come closer than a margin (m), by the separating axis test, in Rust.
Pairs that can never meet (the same body, adjacent bodies, pairs proven apart within the joint
limits) are skipped once when the model is built: :func:`collision_pairs` lists both sets.

Bodies are named ``"base"``, ``"link1"`` .. ``"link<dof>"`` and ``"env"`` (environment boxes,
indexed in the order given; :func:`body_names`). Units: m and rad; environment boxes and every box
returned are in the world frame (the robot's base boxes are fixed in its base frame, link boxes in
their link frames, see :attr:`cubearm.Robot.base`).

>>> import cubearm
>>> robot = cubearm.Robot.powercube6()
>>> robot.collides([0, 0, 0, 0, 0, 0])
False
>>> shelf = cubearm.Box(center=[0.5, 0.0, 0.6], size=[0.4, 0.6, 0.04])  # x from 0.3 m
>>> [str(c) for c in robot.collisions([0, 0, 0, 0, 0, 0], env=shelf)]  # the forearm pipe
['link4 box 1 / env box 0']
>>> robot.collides([0, 0, 0, 0, 0, 0], env=cubearm.Box([0.6, 0.0, 0.6], [0.4, 0.6, 0.04]), margin=0.02)
False
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Iterable, Iterator, NamedTuple, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _bounds, _native
from .errors import InputError
from .pose import rpy_to_matrix

if TYPE_CHECKING:  # pragma: no cover
    from .trajectory import Trajectory
    from .robot import Robot

Array = NDArray[np.float64]

def body_names(dof: int) -> tuple[str, ...]:
    """The body names of an arm of ``dof`` joints in chain order, the environment last:
    ``("base", "link1", ..., "link<dof>", "env")``."""
    return ("base", *(f"link{k}" for k in range(1, int(dof) + 1)), "env")


# -- environment boxes ----------------------------------------------------------------------------
def _vec3s(name: str, x: ArrayLike) -> Array:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(f"Box {name}: expected numbers ({e})") from None
    if a.shape == (3,):
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"Box {name}: expected shape (3,) or (n, 3), got {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if len(bad):
        i, j = bad[0]
        raise InputError(f"Box {name}[{i}, {j}] must be finite, got {a[i, j]}")
    return a


class Box:
    """One or more environment boxes, in the world frame.

    Args:
        center: centre, m: (3,) for one box or (n, 3) for n boxes.
        size: full edge lengths along the box's own axes, m, each > 0: (3,) or (n, 3).
        rpy: orientation as roll, pitch, yaw (rad, ``Rz(yaw) Ry(pitch) Rx(roll)``): (3,) or
            (n, 3); default no rotation.
        rotation: instead of ``rpy``, rotation matrices (3, 3) or (n, 3, 3) whose columns are the
            box axes (orthonormal, det +1).
        name: optional label(s) for drawings and messages.

    Raises:
        InputError: wrong shapes, non-finite numbers, a size <= 0, a rotation that is not one,
            or ``rpy`` and ``rotation`` both given.

    >>> Box([0.5, 0, -0.02], [0.6, 1.0, 0.04]).size.tolist()
    [[0.6, 1.0, 0.04]]
    """

    def __init__(self, center: ArrayLike, size: ArrayLike, rpy: ArrayLike | None = None, *,
                 rotation: ArrayLike | None = None, name: str | Sequence[str] | None = None) -> None:
        c = _vec3s("center", center)
        s = _vec3s("size", size)
        n = max(len(c), len(s))
        if len(c) not in (1, n) or len(s) not in (1, n):
            raise InputError(f"Box: center and size must hold the same number of boxes, got {len(c)} and {len(s)}")
        c, s = np.broadcast_to(c, (n, 3)).copy(), np.broadcast_to(s, (n, 3)).copy()
        bad = np.argwhere(~(s > 0))
        if len(bad):
            i, j = bad[0]
            where = f"[{i}]" if n > 1 else ""
            raise InputError(f"Box{where}: size must be > 0 m along every axis, got {s[i].tolist()}")
        if rpy is not None and rotation is not None:
            raise InputError("Box: give rpy or rotation, not both")
        if rotation is not None:
            r = np.asarray(rotation, dtype=np.float64)
            if r.shape == (3, 3):
                r = r[None]
            if r.ndim != 3 or r.shape[1:] != (3, 3) or len(r) not in (1, n):
                raise InputError(f"Box rotation: expected shape (3, 3) or ({n}, 3, 3), got {r.shape}")
            if not np.all(np.isfinite(r)):
                raise InputError("Box rotation must be finite")
            r = np.broadcast_to(r, (n, 3, 3)).copy()
            err = np.abs(np.einsum("nki,nkj->nij", r, r) - np.eye(3)).max(axis=(1, 2))
            det = np.linalg.det(r)
            k = np.flatnonzero((err > 1e-6) | (det < 0))
            if len(k):
                raise InputError(f"Box rotation[{k[0]}] is not a rotation (orthonormal, det +1)")
        else:
            a = _vec3s("rpy", np.zeros(3) if rpy is None else rpy)
            if len(a) not in (1, n):
                raise InputError(f"Box rpy: expected (3,) or ({n}, 3), got {len(a)} rows")
            a = np.broadcast_to(a, (n, 3))
            r = np.stack([rpy_to_matrix(*row) for row in a])
        if name is None:
            names: list[str] = [""] * n
        elif isinstance(name, str):
            names = [name] * n if n == 1 else [f"{name}[{i}]" for i in range(n)]
        else:
            names = [str(x) for x in name]
            if len(names) != n:
                raise InputError(f"Box name: expected {n} names, got {len(names)}")
        for a in (c, s, r):
            a.setflags(write=False)  # a box never changes (its packed arrays are cached)
        self.center: Array = c
        self.size: Array = s
        self.rotation: Array = r
        self.names: list[str] = names
        half = 0.5 * s
        half.setflags(write=False)
        self._half: Array = half

    def __len__(self) -> int:
        return len(self.center)

    def __iter__(self) -> Iterator["Box"]:
        for i in range(len(self)):
            yield Box(self.center[i], self.size[i], rotation=self.rotation[i], name=self.names[i])

    @property
    def half_extents(self) -> Array:
        """Half edge lengths, m, (n, 3)."""
        return self._half

    def vertices(self) -> Array:
        """Corners, m, (n, 8, 3)."""
        return _corners(self.center, self.rotation, self.size)

    def __repr__(self) -> str:
        if len(self) == 1:
            return f"Box(center={self.center[0].tolist()}, size={self.size[0].tolist()})"
        return f"Box({len(self)} boxes)"


EnvLike = Union[None, Box, Iterable[Box]]


def environment(env: EnvLike) -> list[Box]:
    """``env`` as a flat list of single boxes (``None``: none)."""
    if env is None:
        return []
    if isinstance(env, Box):
        return list(env)
    out: list[Box] = []
    for i, b in enumerate(env):
        if not isinstance(b, Box):
            raise InputError(f"env[{i}]: expected a cubearm.Box, got {type(b).__name__}")
        out.extend(b)
    return out


#: Packed arrays of recently used environments: key -> (the boxes, their arrays). Holding the
#: boxes keeps their ids from being reused while cached; boxes never change.
_PACKED: dict[tuple[int, ...], tuple[tuple[Box, ...], tuple[Array, Array, Array]]] = {}


def _env_arrays(env: EnvLike) -> tuple[Array, Array, Array] | None:
    if env is None:
        return None
    if isinstance(env, Box):
        return env.center, env.rotation, env._half
    boxes = tuple(env)
    if not boxes:
        return None
    key = tuple(id(b) for b in boxes)
    hit = _PACKED.get(key)
    if hit is not None:
        return hit[1]
    for i, b in enumerate(boxes):
        if not isinstance(b, Box):
            raise InputError(f"env[{i}]: expected a cubearm.Box, got {type(b).__name__}")
    if len(boxes) == 1:
        packed = (boxes[0].center, boxes[0].rotation, boxes[0]._half)
    else:
        packed = (np.concatenate([b.center for b in boxes]), np.concatenate([b.rotation for b in boxes]),
                  np.concatenate([b._half for b in boxes]))
    if len(_PACKED) >= 16:
        _PACKED.pop(next(iter(_PACKED)))
    _PACKED[key] = (boxes, packed)
    return packed


def _margin(margin: float) -> float:
    return _bounds.MARGIN_M.check(margin, "margin")


# -- results --------------------------------------------------------------------------------------
class Contact(NamedTuple):
    """Two boxes closer than the margin: robot box ``a`` (nearer the base) and robot box or
    environment box ``b``."""

    a_body: str
    a_index: int
    b_body: str
    b_index: int

    @property
    def a(self) -> tuple[str, int]:
        return (self.a_body, self.a_index)

    @property
    def b(self) -> tuple[str, int]:
        return (self.b_body, self.b_index)

    @property
    def bodies(self) -> tuple[str, str]:
        return (self.a_body, self.b_body)

    def __str__(self) -> str:
        return f"{self.a_body} box {self.a_index} / {self.b_body} box {self.b_index}"


#: A tested pair of robot boxes (same fields as :class:`Contact`).
Pair = Contact


class SkippedPair(NamedTuple):
    """A pair of robot boxes that is never tested, and why: ``reason`` is ``same_body``,
    ``adjacent``, ``listed`` (the robot file's ``[[collision.skip]]``, e.g. from an SRDF; then
    ``note`` is the reason it gives) or ``unreachable`` (then ``clearance``, m, is a proven lower
    bound of their distance within the joint limits)."""

    a_body: str
    a_index: int
    b_body: str
    b_index: int
    reason: str
    clearance: float | None
    note: str | None = None

    @property
    def pair(self) -> Contact:
        return Contact(self.a_body, self.a_index, self.b_body, self.b_index)

    def __str__(self) -> str:
        why = self.reason.replace("_", " ")
        if self.clearance is not None:
            why += f" (at least {1e3 * self.clearance:.1f} mm apart)"
        if self.note is not None:
            why += f" ({self.note})"
        return f"{self.pair}: {why}"


@dataclass(frozen=True)
class CollisionPairs:
    """Which pairs a check tests.

    Attributes:
        tested: robot box pairs tested at every configuration.
        skipped: the other robot pairs, each with its reason.
        environment_bodies: bodies whose boxes are tested against every environment box
            (the base is left out by default: its support stands on the table).
        options: the model's options.
    """

    tested: list[Contact]
    skipped: list[SkippedPair]
    environment_bodies: list[str]
    options: dict[str, Any]

    def count(self, reason: str) -> int:
        """Number of skipped pairs with that reason."""
        return sum(1 for s in self.skipped if s.reason == reason)

    def __str__(self) -> str:
        lines = [f"{len(self.tested)} tested pairs, {len(self.skipped)} skipped "
                 f"({self.count('same_body')} same body, {self.count('adjacent')} adjacent, "
                 f"{self.count('listed')} listed, {self.count('unreachable')} unreachable); environment against "
                 f"{', '.join(self.environment_bodies)}"]
        lines += [f"  test {p}" for p in self.tested]
        lines += [f"  skip {s}" for s in self.skipped]
        return "\n".join(lines)


@dataclass(frozen=True)
class RobotBoxes:
    """Every robot box placed at a configuration, in the world frame.

    Attributes:
        body: per box, ``"base"`` or ``"link1"`` .. ``"link<dof>"`` (m entries).
        index: per box, its index among its body's boxes (file order), (m,).
        center: m, (m, 3), or (n, m, 3) for a batch of configurations.
        rotation: columns are the box axes, (m, 3, 3) or (n, m, 3, 3).
        size: full edge lengths, m, (m, 3) (the same at every configuration).
    """

    body: list[str]
    index: NDArray[np.int64]
    center: Array
    rotation: Array
    size: Array

    def __len__(self) -> int:
        return len(self.body)

    def vertices(self) -> Array:
        """Corners, m: (m, 8, 3), or (n, m, 8, 3) for a batch."""
        return _corners(self.center, self.rotation, self.size)


def _corners(center: Array, rotation: Array, size: Array) -> Array:
    signs = np.array([[(k & 1) * 2 - 1, ((k >> 1) & 1) * 2 - 1, ((k >> 2) & 1) * 2 - 1] for k in range(8)],
                     dtype=np.float64)
    local = signs[:, None, :] * (0.5 * size)  # (8, m, 3)
    local = np.moveaxis(local, 0, -2)  # (m, 8, 3)
    return center[..., None, :] + np.einsum("...ij,...kj->...ki", rotation, local)


@dataclass(frozen=True)
class CollisionCheck:
    """The result of :func:`check_collisions` (no exception for a collision).

    Attributes:
        ok: True if no sample collides.
        t: time of the first colliding sample, s (None if ok); the true first contact lies
            after the previous sample, at most ``step`` earlier.
        pair: the first colliding pair there (None if ok).
        q: the configuration there, rad (None if ok).
        margin: the margin used, m.
        step: the sampling step the bound chose, s.
        samples: number of samples of the whole trajectory.
        v_max: the joint speed bounds the step was chosen from, rad/s.
        duration: of the trajectory, s.
    """

    ok: bool
    t: float | None
    pair: Contact | None
    q: Array | None
    margin: float
    step: float
    samples: int
    v_max: Array
    duration: float

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        if self.ok:
            return (f"collision-free within {1e3 * self.margin:g} mm ({self.samples} samples, "
                    f"step {1e3 * self.step:.3f} ms)")
        return f"collision at t = {self.t:.4f} s: {self.pair} (margin {1e3 * self.margin:g} mm)"


# -- the model ------------------------------------------------------------------------------------
class CollisionModel:
    """The collision model of a robot: its boxes, the tested pairs, the checks.

    :meth:`cubearm.Robot.collides` and friends use one with the default options; build one
    yourself to change them.

    Args:
        robot: the arm (its robot file's ``[[base_box]]`` and ``[[joint.box]]`` boxes).
        skip_adjacent: skip pairs of adjacent bodies (the joint limits keep them apart).
        skip_unreachable: skip pairs proven apart within the joint limits.
        skip_base_vs_environment: do not test the base's boxes against the environment (the
            support stands on the table).
        limit_padding: rad; the widening of the joint ranges for the unreachable-pair proof.
        min_clearance: m; a pair is skipped as unreachable only if proven this far apart.
    """

    def __init__(self, robot: "Robot", *, skip_adjacent: bool = True, skip_unreachable: bool = True,
                 skip_base_vs_environment: bool = True, limit_padding: float = 0.05,
                 min_clearance: float = 1e-4) -> None:
        self.robot = robot
        self._m = _native.CollisionModel(robot._r, bool(skip_adjacent), bool(skip_unreachable),
                                         bool(skip_base_vs_environment), float(limit_padding),
                                         float(min_clearance))

    @property
    def options(self) -> dict[str, Any]:
        return dict(self._m.options())

    def collides(self, q: ArrayLike, env: EnvLike = None, margin: float = 0.0) -> bool | NDArray[np.bool_]:
        """Whether the arm at ``q`` (rad, (dof,) or (n, dof)) comes closer than ``margin`` (m)
        to itself or to an environment box: a bool, or an (n,) bool array for a batch."""
        # the common case inline (no env, a float margin in range; NaN fails the comparison):
        # the helpers' calls were 2 us of a 0.5 us check; q is read by the native check itself
        m = margin if type(margin) is float and 0.0 <= margin <= 1.0 else _margin(margin)
        r = self._m.check(q, None if env is None else _env_arrays(env), m)
        return r if r is True or r is False else np.asarray(r, dtype=bool)

    def collisions(self, q: ArrayLike, env: EnvLike = None, margin: float = 0.0) -> list[Contact] | list[list[Contact]]:
        """Every colliding pair at ``q``: a list of :class:`Contact` (robot pairs first, then
        robot box against environment box), or a list of such lists for an (n, dof) batch."""
        return self._m.collisions(_q(q), _env_arrays(env), _margin(margin), Contact)

    def boxes(self, q: ArrayLike) -> RobotBoxes:
        """Every robot box in the world frame at ``q``: see :class:`RobotBoxes`."""
        d = self._m.boxes(_q(q))
        return RobotBoxes(body=list(d["body"]), index=np.asarray(d["index"]), center=np.asarray(d["center"]),
                          rotation=np.asarray(d["rotation"]), size=np.asarray(d["size"]))

    def pairs(self) -> CollisionPairs:
        """The tested pairs and the skipped pairs with their reasons."""
        opts = self.options
        bodies = [b for b in self.bodies[:-1] if not (b == "base" and opts["skip_base_vs_environment"])]
        present = {b for b, _ in self._m.box_ids()}
        return CollisionPairs(tested=[Contact(*p) for p in self._m.pairs()],
                              skipped=[SkippedPair(*s) for s in self._m.skipped()],
                              environment_bodies=[b for b in bodies if b in present], options=opts)

    @property
    def bodies(self) -> tuple[str, ...]:
        """The body names of this arm, the environment last (:func:`body_names`)."""
        return body_names(self.robot.dof)

    def trajectory_step(self, v_max: ArrayLike, margin: float) -> float:
        """The sampling step (s) that provably misses nothing between samples for joint speeds
        bounded by ``v_max`` (rad/s, (dof,)) and a margin (m, > 0)."""
        return float(self._m.trajectory_step(self._v_max(v_max), float(margin)))

    def _v_max(self, v_max: ArrayLike) -> list[float]:
        try:
            va = np.asarray(v_max, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise InputError(f"v_max: expected numbers, got {type(v_max).__name__} ({e})") from None
        if va.shape != (self.robot.dof,):
            raise InputError(f"v_max: expected shape ({self.robot.dof},), got {va.shape}")
        return [float(x) for x in va]

    def check_trajectory(self, traj: "Trajectory", env: EnvLike = None, margin: float = 0.005,
                         v_max: ArrayLike | None = None) -> CollisionCheck:
        """See :func:`check_collisions`."""
        m = _bounds.SWEEP_MARGIN_M.check(margin, "margin")  # > 0: it sets the step
        v = None if v_max is None else self._v_max(v_max)
        d = self._m.first_collision_along_trajectory(traj._t, v, _env_arrays(env), m)
        hit = d["hit"]
        common: dict[str, Any] = dict(margin=m, step=float(d["step"]), samples=int(d["samples"]),
                      v_max=np.asarray(d["v_max"]), duration=traj.duration)
        if hit is None:
            return CollisionCheck(ok=True, t=None, pair=None, q=None, **common)
        t, q, c = hit
        return CollisionCheck(ok=False, t=float(t), pair=Contact(*c), q=np.asarray(q), **common)

    def __repr__(self) -> str:
        return repr(self._m)


def _q(q: ArrayLike) -> Array:
    try:
        return np.require(np.asarray(q, dtype=np.float64), requirements="C")
    except (TypeError, ValueError) as e:
        raise InputError(f"q: expected numbers, got {type(q).__name__} ({e})") from None


def default_model(robot: "Robot") -> CollisionModel:
    """The robot's collision model with the default options (built once, then cached on the
    robot, which never changes)."""
    m = robot.__dict__.get("_collision_model")
    if m is None:
        m = CollisionModel(robot)
        robot.__dict__["_collision_model"] = m
    return m


def check_collisions(traj: "Trajectory", env: EnvLike = None, margin: float = 0.005,
                     v_max: ArrayLike | None = None, model: CollisionModel | None = None) -> CollisionCheck:
    """Checks a whole planned trajectory for collisions, missing nothing between samples.

    The samples are spaced by the core's bound-based step: with every joint speed at most
    ``v_max`` no box point moves more than ``margin / 2`` between samples, so two boxes that touch
    at any instant are within ``margin`` at the nearest sample and get reported.

    Args:
        traj: a :class:`cubearm.Trajectory`.
        env: environment boxes (:class:`Box` or a list of them), world frame.
        margin: m, > 0: pairs closer than this collide (it also sets the step).
        v_max: joint speed bounds, rad/s (dof,); default the trajectory's own exact peak speeds.
        model: the collision model (default: the robot's, default options).

    Returns:
        A :class:`CollisionCheck`: ``.ok``, and for a collision the first colliding time ``.t``,
        pair ``.pair`` and configuration ``.q``. Raises nothing for a collision.

    Raises:
        InputError: bad margin, boxes or bounds. CollisionError: the trajectory breaks its speed
            bound, or needs too many samples.
    """
    m = model if model is not None else default_model(traj.robot)
    return m.check_trajectory(traj, env, margin, v_max)


def obb_intersect(centers_a: ArrayLike, rot_a: ArrayLike, half_a: ArrayLike, centers_b: ArrayLike,
                  rot_b: ArrayLike, half_b: ArrayLike, margin: float = 0.0) -> NDArray[np.bool_]:
    """The separating axis test on n pairs of boxes at once (row i of a against row i of b).

    Args:
        centers_a, centers_b: (n, 3), m. rot_a, rot_b: (n, 3, 3), columns the box axes.
        half_a, half_b: (n, 3) half edge lengths, m. margin: m, >= 0.

    Returns:
        (n,) bool: whether each pair comes closer than the margin (touching counts).
    """
    ca, ra, ha, cb, rb, hb = (np.ascontiguousarray(np.asarray(x, dtype=np.float64))
                              for x in (centers_a, rot_a, half_a, centers_b, rot_b, half_b))
    return np.asarray(_native.obb_intersect(ca, ra, ha, cb, rb, hb, _margin(margin)), dtype=np.bool_)


__all__ = [
    "Box",
    "Contact",
    "Pair",
    "SkippedPair",
    "CollisionPairs",
    "RobotBoxes",
    "CollisionCheck",
    "CollisionModel",
    "check_collisions",
    "default_model",
    "environment",
    "obb_intersect",
    "body_names",
]

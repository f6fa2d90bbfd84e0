"""The :class:`Robot`: a serial arm of 1 to 16 joints, its kinematics, inverse kinematics and
dynamics.

Units are SI everywhere: rad, rad/s, rad/s^2, m, kg, kg m^2, N m, A (m, m/s, N for prismatic
joints). Every method takes a single configuration (shape ``(dof,)``) or a batch (shape
``(n, dof)``) and returns a result of matching shape; batches are computed in Rust without a
Python loop.

Frames: poses are in the world frame. :attr:`Robot.base` is the pose of the arm's base (MDH frame
0) in the world, :attr:`Robot.tool` the pose of the tool frame in the flange frame (the last link
frame); :meth:`Robot.fk`, :meth:`Robot.jacobian` and :meth:`Robot.ik` work with the tool frame in
the world; gravity is given in the world frame.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _native
from .errors import InputError, ModelError

if TYPE_CHECKING:  # pragma: no cover
    from .collision import CollisionModel, CollisionPairs, Contact, EnvLike, RobotBoxes

Array = NDArray[np.float64]


def _f64(name: str, x: ArrayLike) -> Array:
    try:
        # np.require keeps a 0-d input 0-d (ascontiguousarray would make it (1,)), so shape
        # errors report what the caller passed
        a = np.require(np.asarray(x, dtype=np.float64), requirements="C")
    except (TypeError, ValueError) as e:
        raise InputError(f"{name}: expected numbers, got {type(x).__name__} ({e})") from None
    return a


@dataclass(frozen=True)
class IkStatus:
    """Why a pose has (no) IK solutions.

    Attributes:
        reason: ``"solved"``, ``"out_of_reach"``, ``"outside_limits"``, ``"not_converged"`` (the
            numerical solver reached the pose from no start; the message gives the closest it
            came) or ``"unsupported"`` (no IK solver for the arm; no valid robot has that).
        message: a sentence that says how far off the pose is, or which joint blocks it.
        count: the number of solutions within the joint limits.
    """

    reason: str
    message: str
    count: int

    @property
    def ok(self) -> bool:
        """Whether there is at least one solution."""
        return self.reason == "solved"


class Robot:
    """A serial arm of 1 to 16 joints described by a robot file (MDH rows, joint kinds, limits, an
    optional motor model, links, base and tool frames).

    Build one with :meth:`powercube6` (the paper's arm), :meth:`puma560`, :meth:`from_file` or
    :meth:`from_toml`. A robot never changes; :meth:`with_payload` returns a new one.
    """

    def __init__(self, native: Any) -> None:
        self._r = native
        self._d: dict[str, Any] = native.to_dict()
        #: Number of joints.
        self.dof: int = int(native.dof)

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def powercube6(cls) -> "Robot":
        """The paper's arm of six Amtec PowerCube modules (Tables I-V)."""
        return cls(_native.Robot.builtin("powercube6"))

    @classmethod
    def puma560(cls) -> "Robot":
        """The PUMA 560 in Craig's MDH form."""
        return cls(_native.Robot.builtin("puma560"))

    @classmethod
    def builtin(cls, name: str) -> "Robot":
        """A built-in robot by name (see :func:`builtin_names`)."""
        return cls(_native.Robot.builtin(name))

    @classmethod
    def from_toml(cls, text: str, origin: str = "<string>") -> "Robot":
        """A robot from the text of a robot file; ``origin`` names it in error messages."""
        return cls(_native.Robot.from_toml(text, origin))

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> "Robot":
        """A robot from a TOML robot file; errors name the file, the key and the joint."""
        p = os.fspath(path)
        try:
            with open(p, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ModelError(f"{p}: cannot read the robot file: {e.strerror}", origin=p, key="(file)") from None
        except UnicodeDecodeError:
            raise ModelError(f"{p}: the robot file is not UTF-8 text", origin=p, key="(file)") from None
        return cls.from_toml(text, p)

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike[str],
        tip_link: str | None = None,
        base_link: str | None = None,
        held: Mapping[str, float] | None = None,
        package_paths: Sequence[str | os.PathLike[str]] = (),
        skip_missing_meshes: bool = False,
        srdf: str | os.PathLike[str] | None = None,
        skip_colliding_pairs: int = 0,
    ) -> "Robot":
        """The serial chain of a URDF file from ``base_link`` (default: the root) to ``tip_link``
        (default: the single leaf); joints off the chain are held at ``held`` (rad or m, default
        0); limits the URDF lacks get documented defaults; no motor model; ``srdf`` (a file or
        its text) lists body pairs the self-collision check skips. See
        :func:`cubearm.urdf.import_urdf` (which also returns the robot file's text)."""
        from .urdf import import_urdf

        return import_urdf(path, tip_link=tip_link, base_link=base_link, held=held, package_paths=package_paths,
                           skip_missing_meshes=skip_missing_meshes, srdf=srdf,
                           skip_colliding_pairs=skip_colliding_pairs).robot

    @property
    def skip_pairs(self) -> list[tuple[str, str, str]]:
        """Body pairs the self-collision check never tests (the robot file's
        ``[[collision.skip]]``): (body, body, reason), bodies ``"base"``, ``"link1"`` ..."""
        return [tuple(p) for p in self._d["skip_pairs"]]  # type: ignore[misc]

    @classmethod
    def load(cls, name_or_path: str | os.PathLike[str]) -> "Robot":
        """A built-in robot by name, a URDF file (``.urdf``, default base and tip links) or a
        robot file by path."""
        s = os.fspath(name_or_path)
        if s in builtin_names():
            return cls.builtin(s)
        if s.lower().endswith(".urdf"):
            return cls.from_urdf(s)
        return cls.from_file(s)

    def with_payload(self, mass: float, com: Sequence[float], inertia: ArrayLike) -> "Robot":
        """A copy with a payload at the flange: mass (kg), com (m, flange frame), inertia about
        the com (3x3, kg m^2)."""
        i = _f64("inertia", inertia)
        if i.shape != (3, 3):
            raise InputError(f"inertia: expected shape (3, 3), got {i.shape}")
        c = _f64("com", com)
        if c.shape != (3,):
            raise InputError(f"com: expected shape (3,), got {c.shape}")
        return Robot(self._r.with_payload(float(mass), c.tolist(), i.tolist()))

    # -- description ----------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The robot's name."""
        return str(self._d["name"])

    @property
    def description(self) -> str:
        """One line about the robot."""
        return str(self._d["description"])

    @property
    def joint_names(self) -> list[str]:
        """The joint names, base to flange."""
        return [j["name"] for j in self._d["joints"]]

    @property
    def joint_kinds(self) -> list[str]:
        """Per joint ``"revolute"`` or ``"prismatic"`` (a continuous joint is revolute without
        position limits: see :attr:`continuous`)."""
        return [j["kind"] for j in self._d["joints"]]

    @property
    def continuous(self) -> NDArray[np.bool_]:
        """Per joint, whether it is a continuous revolute joint (no position limits), (dof,)."""
        return np.array([j["continuous"] for j in self._d["joints"]], dtype=bool)

    @property
    def base(self) -> Array:
        """Pose of the arm's base (MDH frame 0) in the world frame, (4, 4)."""
        return np.array(self._d["base"], dtype=np.float64)

    @property
    def tool(self) -> Array:
        """Pose of the tool frame in the flange frame (the last link frame), (4, 4)."""
        return np.array(self._d["tool"], dtype=np.float64)

    @property
    def has_motor_model(self) -> bool:
        """Whether every joint has a motor model (what motor currents, the current limit and the
        PowerCube simulation need)."""
        return bool(self._r.has_motor_model)

    @property
    def ik_class(self) -> str:
        """The IK class recognised from the geometry (never the name): ``"opw"`` (joint 2
        perpendicular to joint 1, joint 3 parallel to it, a spherical wrist), ``"three_parallel"``
        (joints 2-4 parallel, the UR family) or ``"numerical"`` (every other arm)."""
        return str(self._d["ik_class"])

    @property
    def ik_no_closed_form(self) -> str:
        """Why no closed-form IK class fits the arm (each recogniser's reason, naming the
        joint), or ``""`` when one does."""
        return str(self._d.get("ik_no_closed_form", ""))

    def _joint_values(self, *path: str) -> Array:
        out = []
        for j in self._d["joints"]:
            v: Any = j
            for k in path:
                v = v[k]
            out.append(v)
        return np.array(out, dtype=np.float64)

    @property
    def q_min(self) -> Array:
        """Lower joint limits, rad (m for prismatic joints; -inf for continuous ones), (dof,)."""
        return self._joint_values("q_min")

    @property
    def q_max(self) -> Array:
        """Upper joint limits, rad (m for prismatic joints; +inf for continuous ones), (dof,)."""
        return self._joint_values("q_max")

    @property
    def mdh(self) -> Array:
        """MDH rows (Craig), shape (dof, 4): alpha_{i-1} (rad), a_{i-1} (m), d_i (m), theta offset (rad)."""
        return np.stack([self._joint_values(k) for k in ("alpha", "a", "d", "theta_offset")], axis=1)

    @property
    def gravity_vector(self) -> Array:
        """Gravity in the world frame, m/s^2, shape (3,)."""
        return np.array(self._d["gravity"], dtype=np.float64)

    _LIMITS = {"max_velocity": "velocity", "max_acceleration": "acceleration", "max_jerk": "jerk",
               "max_torque": "effort", "max_effort": "effort"}
    _MOTOR = ("max_current", "gear_ratio", "igap", "kb", "km")

    def actuator(self, field: str) -> Array:
        """One limit or motor-model field for every joint, shape (dof,).

        Limits (every robot): ``max_velocity`` (rad/s), ``max_acceleration`` (rad/s^2),
        ``max_jerk`` (rad/s^3), ``max_torque`` or ``max_effort`` (N m; m/s, m/s^2, m/s^3 and N
        for prismatic joints). Motor model (``[joint.motor]``, optional in the robot file):
        ``max_current`` (A), ``gear_ratio``, ``igap`` (A), ``kb`` (s A/rad, motor side), ``km``
        (A/(N m), motor side).

        Raises:
            InputError: an unknown field. ModelError: a motor field of a robot whose joint has
                no motor model (naming the joint).
        """
        if field in self._LIMITS:
            return self._joint_values("limits", self._LIMITS[field])
        if field not in self._MOTOR:
            known = (*self._LIMITS, *self._MOTOR)
            raise InputError(f"actuator field {field!r} unknown; known: {', '.join(known)}")
        self._need_motor(field)
        return self._joint_values("motor", field)

    def _need_motor(self, what: str) -> None:
        for i, j in enumerate(self._d["joints"]):
            if j["motor"] is None:
                raise ModelError(f"{self.name}: joint {i + 1} ({j['name']}) motor: missing: {what} needs the motor "
                                 "model ([joint.motor] with module, max_current, gear_ratio, igap, kb, km)",
                                 origin=self.name, key=f"joint {i + 1} ({j['name']}) motor")

    @property
    def modules(self) -> list[str]:
        """Module type of each joint, e.g. ``PR-090``.

        Raises:
            ModelError: a joint has no motor model (naming it)."""
        self._need_motor("the module type")
        return [j["motor"]["module"] for j in self._d["joints"]]

    def to_dict(self) -> dict[str, Any]:
        """Everything in the robot as plain data, SI units."""
        return self._r.to_dict()

    def to_urdf(self) -> str:
        """The robot as a URDF document that Pinocchio and other tools load: collision and visual
        boxes, base and tool frames as fixed joints, cubearm's extra values (acceleration and jerk
        limits, motor model, gravity) in ``<cubearm:...>`` elements that :meth:`from_urdf` reads
        back."""
        return str(_native.to_urdf(self._r))

    def __repr__(self) -> str:
        return f"Robot({self.name!r})"

    # -- kinematics -----------------------------------------------------------------------------
    def fk(self, q: ArrayLike) -> Array:
        """Tool pose in the world frame: q (dof,) -> (4, 4); q (n, dof) -> (n, 4, 4)."""
        return _native.fk(self._r, q)

    def link_poses(self, q: ArrayLike) -> Array:
        """Poses of the link frames in the world frame (the last is the flange): q (dof,) ->
        (dof, 4, 4); q (n, dof) -> (n, dof, 4, 4)."""
        return _native.link_poses(self._r, q)

    def jacobian(self, q: ArrayLike) -> Array:
        """Geometric Jacobian of the tool frame in world axes: (6, dof) or (n, 6, dof).

        Rows 0-2 give the tool origin's linear velocity (m/s), rows 3-5 its angular velocity
        (rad/s), per unit joint velocity (rad/s, or m/s for a prismatic joint)."""
        return _native.jacobian(self._r, q)

    # -- inverse kinematics ---------------------------------------------------------------------
    def ik(self, T: ArrayLike, q_ref: ArrayLike | None = None) -> Array | list[Array]:
        """Every solution within the joint limits, rad.

        Args:
            T: tool pose(s) in the world frame, (4, 4) or (n, 4, 4).
            q_ref: reference configuration (dof,) or (n, dof) that fixes the free angle at
                singular poses (default zeros).

        Returns:
            (k, dof) with k <= 8 for OPW arms whose joint ranges are at most 2 pi (every angle
            representation that fits the limits is listed); a list of those for a batch. An
            unreachable pose, or an arm without an IK solver of its class, gives k = 0:
            :meth:`ik_status` says why.
        """
        return _native.ik(self._r, T, q_ref)

    def ik_batch(self, T: ArrayLike, q_ref: ArrayLike | None = None) -> tuple[Array, NDArray[np.int64]]:
        """Every solution of a batch of poses as one array, the fast form for many poses.

        Args:
            T: (n, 4, 4) tool poses (world frame). q_ref: (dof,) or (n, dof) references for
                singular poses.

        Returns:
            ``(q, index)``: q (total, dof) rad, and index (total,) the pose each solution solves.
        """
        ta = _f64("T", T)
        if ta.ndim != 3:
            raise InputError(f"T: expected shape (n, 4, 4), got {ta.shape}")
        ref = None if q_ref is None else _f64("q_ref", q_ref)
        return _native.ik_batch(self._r, ta, ref)

    def ik_status(self, T: ArrayLike) -> IkStatus | list[IkStatus]:
        """Why a pose has (no) solutions: an :class:`IkStatus`, or a list for a batch."""
        s = _native.ik_status(self._r, T)
        if isinstance(s, list):
            return [IkStatus(*x) for x in s]
        return IkStatus(*s)

    def ik_nearest(self, T: ArrayLike, q_ref: ArrayLike, weights: ArrayLike | None = None) -> Array:
        """The valid solution closest to ``q_ref`` (the paper's selection rule), rad.

        Args:
            T: (4, 4) or (n, 4, 4) tool pose(s) in the world frame.
            q_ref: (dof,) or (n, dof) reference configuration(s), rad.
            weights: optional (dof,) non-negative weights of the squared joint distances.

        Raises:
            IkError: no solution within the limits; ``reason`` and the message say why (and
                ``index`` names the pose of a batch).
        """
        w = None
        if weights is not None:
            wa = _f64("weights", weights)
            if wa.shape != (self.dof,):
                raise InputError(f"weights: expected shape ({self.dof},), got {wa.shape}")
            w = [float(x) for x in wa]
        return _native.ik_nearest(self._r, T, q_ref, w)

    # -- dynamics -------------------------------------------------------------------------------
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Inverse dynamics: joint torques (N m; N for prismatic joints) for q (rad), qd (rad/s),
        qdd (rad/s^2), gravity and friction included; (dof,) or (n, dof)."""
        return _native.rnea(self._r, q, qd, qdd)

    def gravity(self, q: ArrayLike) -> Array:
        """Gravity torques G(q), N m."""
        return _native.gravity(self._r, q)

    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """Coriolis and centripetal torques C(q, qd) qd, N m."""
        return _native.coriolis(self._r, q, qd)

    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """C(q, qd) qd + F(qd) + G(q), N m: the torques at zero acceleration."""
        return _native.nonlinear_effects(self._r, q, qd)

    def mass_matrix(self, q: ArrayLike) -> Array:
        """Joint-space inertia matrix M(q) (CRBA), kg m^2: (dof, dof) or (n, dof, dof)."""
        return _native.mass_matrix(self._r, q)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
        """Joint accelerations (rad/s^2) produced by torques tau (N m) at q, qd."""
        return _native.forward_dynamics(self._r, q, qd, tau)

    # -- collision ------------------------------------------------------------------------------
    def collision_model(self, **options: Any) -> "CollisionModel":
        """The collision model of this robot's boxes: the default one (cached) without
        ``options``, else a new one (see :class:`cubearm.collision.CollisionModel`)."""
        from .collision import CollisionModel, default_model

        return CollisionModel(self, **options) if options else default_model(self)

    def collides(self, q: ArrayLike, env: "EnvLike" = None, margin: float = 0.0) -> "bool | NDArray[np.bool_]":
        """Whether the arm at ``q`` (rad, (dof,) or (n, dof)) comes closer than ``margin`` (m) to
        itself or to the environment boxes ``env`` (:class:`cubearm.Box` or a list of them, world
        frame): a bool, or an (n,) bool array for a batch (computed in Rust, on all cores)."""
        m = self.__dict__.get("_collision_model")  # the cached default model (default_model)
        return (self.collision_model() if m is None else m).collides(q, env, margin)

    def collisions(self, q: ArrayLike, env: "EnvLike" = None, margin: float = 0.0) -> "list[Contact] | list[list[Contact]]":
        """Which boxes collide at ``q``: a list of :class:`cubearm.collision.Contact`
        (``a_body``, ``a_index``, ``b_body``, ``b_index``; bodies ``'base'``, ``'link1'`` ..
        ``'link<dof>'``, ``'env'``), or one such list per row of an (n, dof) batch."""
        return self.collision_model().collisions(q, env, margin)

    def boxes(self, q: ArrayLike) -> "RobotBoxes":
        """Every collision box in the world frame at ``q``: body, index, centre (m), rotation
        (columns are the box axes) and full size (m); see :class:`cubearm.collision.RobotBoxes`."""
        return self.collision_model().boxes(q)

    def collision_pairs(self) -> "CollisionPairs":
        """The box pairs every check tests, and the skipped ones with their reason."""
        return self.collision_model().pairs()


def builtin_names() -> list[str]:
    """Names of the built-in robot files."""
    return list(_native.builtin_robot_names())


def builtin_toml(name: str) -> str:
    """The TOML text of a built-in robot file (a starting point for your own)."""
    return str(_native.builtin_robot_toml(name))

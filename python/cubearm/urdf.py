"""URDF import: the serial chain of a URDF file as a :class:`~cubearm.Robot` and as the text of
a commented robot file (what ``cubearm robot import-urdf`` writes).

The conversion is the core's (``cubearm::urdf``): the chain from the base link to the tip link as
modified DH rows with base and tool frames, bodies on fixed joints and joints off the chain
(gripper fingers, held at a value) merged into their links, collision shapes and meshes as
oriented boxes. What a URDF does not give is filled in and marked ``# DEFAULT`` in the robot file:
velocity limit 1 rad/s (m/s), acceleration 2 x velocity per s, jerk 10 x acceleration per s,
effort 1e7 (no limit); no motor model (kinematics and dynamics need none).
"""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from . import _native
from .errors import InputError
from .robot import Robot


@dataclass(frozen=True)
class ImportedUrdf:
    """The result of :func:`import_urdf`."""

    #: The arm.
    robot: Robot
    #: The text of its robot file (TOML, commented; reads back to the same robot).
    robot_file: str
    #: Choices the import made and things it left out, one sentence each.
    notes: list[str]
    #: The joints off the chain and the value each is held at (rad or m).
    held: dict[str, float]
    #: The URDF links merged into each body (``"base"``, ``"link1"`` .. ``"link<dof>"``, the
    #: names of :attr:`cubearm.collision.RobotBoxes.body`), the joint's child link first.
    bodies: dict[str, list[str]]


def import_urdf(
    path: str | os.PathLike[str],
    *,
    tip_link: str | None = None,
    base_link: str | None = None,
    held: Mapping[str, float] | None = None,
    package_paths: Sequence[str | os.PathLike[str]] = (),
    skip_missing_meshes: bool = False,
    srdf: str | os.PathLike[str] | None = None,
    skip_colliding_pairs: int = 0,
) -> ImportedUrdf:
    """Imports the serial chain of a URDF file.

    Arguments:
        path: the ``.urdf`` file (xacro files must be expanded first).
        tip_link: the link whose frame is the tool frame (default: the single leaf; an error
            lists the leaves when there are several).
        base_link: the link the arm stands on, its frame the world frame (default: the root).
        held: values (rad or m) of joints off the chain, by name (default 0, or the lower limit
            when 0 is outside the limits; mimic joints follow their joint).
        package_paths: directories searched for ``package://NAME/...`` meshes.
        skip_missing_meshes: leave out a collision mesh that is not found (with a note) instead
            of failing.
        srdf: an SRDF file, or SRDF text (a string starting with ``<``): its
            ``<disable_collisions>`` become body pairs the self-collision check skips (reason
            ``"SRDF FILE: REASON"``), each link mapped to the body it was merged into; entries naming a
            link off the chain or two links of one body are dropped with a note. Without it, an
            SRDF found beside the URDF (or in a sibling ``srdf/`` folder) is named in the notes,
            not read.
        skip_colliding_pairs: when > 0, also skip the body pairs in collision in every one of
            this many random poses within the limits (an artifact of the boxes; MoveIt's
            "always in collision" rule). 0: off.

    Raises:
        ModelError: naming the file, the element (with its line) and what is wrong.
        InputError: a held value that is not a finite number; a negative
            ``skip_colliding_pairs``.
    """
    h: dict[str, float] = {}
    for name, v in (held or {}).items():
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InputError(f"held: joint {name!r}: expected a number, got {v!r}") from None
        if not math.isfinite(x):
            raise InputError(f"held: joint {name!r}: the value must be finite, got {x}")
        h[str(name)] = x
    n = operator.index(skip_colliding_pairs)
    if n < 0:
        raise InputError(f"skip_colliding_pairs: expected a number of samples >= 0, got {n}")
    srdf_path = srdf_text = None
    if isinstance(srdf, str) and srdf.lstrip().startswith("<"):
        srdf_text = srdf
    elif srdf is not None:
        srdf_path = os.fspath(srdf)
    native, text, notes, held_at, bodies = _native.import_urdf(
        os.fspath(path), base_link, tip_link, h, [os.fspath(p) for p in package_paths], bool(skip_missing_meshes),
        srdf_path, srdf_text, n)
    return ImportedUrdf(Robot(native), text, list(notes), dict(held_at), {b: list(ls) for b, ls in bodies})

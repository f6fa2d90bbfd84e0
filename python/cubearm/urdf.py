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

    Raises:
        ModelError: naming the file, the element (with its line) and what is wrong.
        InputError: a held value that is not a finite number.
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
    native, text, notes, held_at, bodies = _native.import_urdf(
        os.fspath(path), base_link, tip_link, h, [os.fspath(p) for p in package_paths], bool(skip_missing_meshes))
    return ImportedUrdf(Robot(native), text, list(notes), dict(held_at), {b: list(ls) for b, ls in bodies})

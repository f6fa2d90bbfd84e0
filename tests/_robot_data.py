"""The URDFs of the example-robot-data wheel (a test peer, installed with the test extra)."""

from __future__ import annotations

from pathlib import Path

import pinocchio

#: ``.../cmeel.prefix/share/example-robot-data/robots``: the wheel installs its data beside
#: Pinocchio's prefix (``cmeel.prefix/lib/python3.X/site-packages/pinocchio``).
ROBOTS = Path(pinocchio.__file__).resolve().parents[4] / "share" / "example-robot-data" / "robots"


def urdf(rel: str) -> Path:
    """The path of ``rel`` (e.g. ``ur_description/urdf/ur5_robot.urdf``); fails when missing."""
    p = ROBOTS / rel
    assert p.is_file(), f"example-robot-data: {p} not found"
    return p

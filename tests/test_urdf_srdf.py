"""SRDF ``<disable_collisions>`` in the URDF import, on every example-robot-data arm that ships
an SRDF: the skipped body pairs equal the SRDF's pairs mapped to cubearm's bodies (SRDF parsed
here independently with xml.etree), the share of random poses free of self-collision rises,
contacts of the other pairs are unchanged (identity with the import without the SRDF), and the
pairs Pinocchio removes (``pinocchio.removeCollisionPairs`` with the same SRDF) are the ones
cubearm lists.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin  # oracle of the removed pairs
import pytest

import cubearm
from cubearm.urdf import ImportedUrdf, import_urdf

from _robot_data import ROBOTS, urdf


@dataclass(frozen=True)
class Arm:
    rel: str
    srdf: str
    tip: str
    dof: int


ARMS = [
    Arm("ur_description/urdf/ur5_robot.urdf", "ur_description/srdf/ur5.srdf", "tool0", 6),
    Arm("ur_description/urdf/ur5_joint_limited_robot.urdf", "ur_description/srdf/ur5_joint_limited_robot.srdf",
        "tool0", 6),
    Arm("ur_description/urdf/ur5_gripper.urdf", "ur_description/srdf/ur5_gripper.srdf", "tool0", 6),
    Arm("ur_description/urdf/ur3_gripper.urdf", "ur_description/srdf/ur3_gripper.srdf", "tool0", 6),
    Arm("panda_description/urdf/panda.urdf", "panda_description/srdf/panda.srdf", "panda_hand_tcp", 7),
    Arm("panda_description/urdf/panda_collision.urdf", "panda_description/srdf/panda.srdf", "panda_hand_tcp", 7),
    Arm("xarm_description/urdf/xarm7.urdf", "xarm_description/srdf/xarm7.srdf", "link_eef", 7),
]
IDS = [a.rel.split("/")[-1].removesuffix(".urdf") for a in ARMS]


@lru_cache(maxsize=None)
def imports(arm: Arm) -> tuple[ImportedUrdf, ImportedUrdf]:
    path = urdf(arm.rel)
    without = import_urdf(path, tip_link=arm.tip, package_paths=[ROBOTS.parent])
    with_srdf = import_urdf(path, tip_link=arm.tip, package_paths=[ROBOTS.parent], srdf=ROBOTS / arm.srdf)
    assert with_srdf.robot.dof == arm.dof
    return without, with_srdf


def srdf_entries(path: Path) -> list[tuple[str, str]]:
    root = ET.parse(path).getroot()
    assert root.tag == "robot"
    return [(e.attrib["link1"], e.attrib["link2"]) for e in root.iter("disable_collisions")]


def body_of(imp: ImportedUrdf) -> dict[str, str]:
    return {link: body for body, links in imp.bodies.items() for link in links}


def expected_pairs(arm: Arm, imp: ImportedUrdf) -> set[frozenset[str]]:
    """The SRDF's link pairs as body pairs: both links on the chain, on different bodies."""
    b = body_of(imp)
    out = set()
    for l1, l2 in srdf_entries(ROBOTS / arm.srdf):
        if l1 in b and l2 in b and b[l1] != b[l2]:
            out.add(frozenset((b[l1], b[l2])))
    return out


def random_poses(r: cubearm.Robot, n: int, seed: int) -> np.ndarray:
    lo = np.where(np.isfinite(r.q_min), r.q_min, -np.pi)
    hi = np.where(np.isfinite(r.q_max), r.q_max, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, r.dof))


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_listed_pairs_are_the_srdf_pairs_mapped_to_bodies(arm: Arm) -> None:
    without, imp = imports(arm)
    got = [frozenset(p[:2]) for p in imp.robot.skip_pairs]
    assert len(got) == len(set(got)), imp.robot.skip_pairs
    assert set(got) == expected_pairs(arm, imp)
    name = Path(arm.srdf).name
    assert all(p[2] == f"SRDF {name}" or p[2].startswith(f"SRDF {name}: ") for p in imp.robot.skip_pairs)
    assert without.robot.skip_pairs == []
    # an SRDF of the URDF's stem (example-robot-data drops "_robot") is named, not read
    stem = Path(arm.rel).stem
    beside = Path(arm.srdf).stem in (stem, stem.removesuffix("_robot"))
    assert any("SRDF exists beside the URDF" in n for n in without.notes) == beside, without.notes
    # the robot file written by the import carries the list and reads back to the same robot
    back = cubearm.Robot.from_toml(imp.robot_file)
    assert back.skip_pairs == imp.robot.skip_pairs
    # the collision model reports every box pair of a listed body pair as listed
    listed = set(got)
    pairs = imp.robot.collision_pairs()
    for s in pairs.skipped:
        if frozenset((s.a_body, s.b_body)) in listed and s.reason != "adjacent":
            assert s.reason == "listed" and s.note is not None and s.note.startswith("SRDF ")
    assert not any(frozenset((p.a_body, p.b_body)) in listed for p in pairs.tested)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_share_free_of_self_collision_rises_and_other_pairs_are_unchanged(arm: Arm) -> None:
    without, imp = imports(arm)
    q = random_poses(imp.robot, 2000, 3)
    before = 1.0 - float(np.mean(without.robot.collides(q)))
    after = 1.0 - float(np.mean(imp.robot.collides(q)))
    print(f"{arm.rel}: poses free of self-collision {100 * before:.1f}% without the SRDF, {100 * after:.1f}% with it")
    assert after >= before
    if "ur5" in arm.rel or "panda" in arm.rel:
        assert after > before
    listed = {frozenset(p[:2]) for p in imp.robot.skip_pairs}
    for x in q[:300]:
        a = without.robot.collisions(x)
        b = imp.robot.collisions(x)
        assert b == [c for c in a if frozenset((c.a_body, c.b_body)) not in listed]


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_pinocchio_removes_the_pairs_cubearm_lists(arm: Arm) -> None:
    without, imp = imports(arm)
    path = str(urdf(arm.rel))
    model = pin.buildModelFromUrdf(path)
    geom = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION, package_dirs=[str(ROBOTS.parents[1])])
    geom.addAllCollisionPairs()

    before = {(cp.first, cp.second) for cp in geom.collisionPairs}
    pin.removeCollisionPairs(model, geom, str(ROBOTS / arm.srdf))
    after = {(cp.first, cp.second) for cp in geom.collisionPairs}
    b = body_of(imp)

    def bodies(i: int, j: int) -> frozenset[str] | None:
        l1 = model.frames[geom.geometryObjects[i].parentFrame].name
        l2 = model.frames[geom.geometryObjects[j].parentFrame].name
        if l1 in b and l2 in b and b[l1] != b[l2]:
            return frozenset((b[l1], b[l2]))
        return None

    removed = {bodies(i, j) for i, j in before - after} - {None}
    kept_all = {bodies(i, j) for i, j in after} - {None} - removed
    listed = {frozenset(p[:2]) for p in imp.robot.skip_pairs}
    assert removed, arm
    # every body pair Pinocchio thins is listed; no pair Pinocchio keeps whole is, unless the
    # SRDF names it through links without collision geometry (which Pinocchio cannot remove)
    assert removed <= listed
    geometric = {model.frames[g.parentFrame].name for g in geom.geometryObjects}
    through_bare_links = set()
    for l1, l2 in srdf_entries(ROBOTS / arm.srdf):
        if l1 in b and l2 in b and b[l1] != b[l2] and not (l1 in geometric and l2 in geometric):
            through_bare_links.add(frozenset((b[l1], b[l2])))
    assert listed - removed <= through_bare_links
    assert not (kept_all & listed - through_bare_links)
    # what cubearm tests, Pinocchio keeps
    tested = {frozenset((p.a_body, p.b_body)) for p in imp.robot.collision_pairs().tested}
    assert tested <= kept_all

"""Motor parameter identification over the CAN bus (paper section V-A).

The paper's motor model (Table V, motor-side quantities, paper-notes)::

    current = Igap + KB * G * |qd| + KM * |tau| / G          (G: gear ratio, 161)

Two phases, as the paper:

1. **Igap, KB** (unloaded modules): each module in current mode (FCUR) at a ladder of constant
   currents, both directions; after the velocity has settled, ``samples`` velocity reads
   (ACT_FVEL) per level. The regression is the stabilised motor velocity ``w = G |qd|`` on the
   commanded current (the exactly known quantity), ``w = a + b |I|``, so ``KB = 1 / b`` and
   ``Igap = -a / b`` ("Igap is the shift and KB the slope" of the current-velocity line).
2. **KM** (modules in the arm): the arm stands still at several poses; at each, ``samples``
   current reads (ACT_FCUR) per module. The load torques are computed from the robot model
   (``gravity(q)`` at the measured ``q``; pass ``load_robot`` for a known test payload), and
   ``I - Igap = c + KM |tau| / G`` is fitted per joint (the intercept ``c`` absorbs a small
   Igap error and is reported). A joint whose torques hardly vary over the poses (joint 1
   about a vertical axis has none) is not identifiable: its KM is copied from an identified
   joint of the same module type (``share_by_module``, the paper gives joints 1-3 one value)
   or kept from the robot file, and the result says so.

Every fit is a robust regression, statsmodels ``RLM`` with Tukey's bisquare (the default of
MATLAB's ``robustfit`` the paper used, tuning 4.685, MAD scale) or Huber; the ordinary least
squares fit is reported beside it.

Safety: current mode drives a module without a position target, so the watchdog is enabled
for the whole run and refreshed in every wait, the position is polled and a module is halted
``limit_margin`` before a joint limit, every command goes through
:class:`~cubearm.can.safety.SafetyGuard` (currents within the module's maximum), and a fault
halts every module (SafetyError). Velocities are kept below ``max_speed`` of the module's
maximum: the current ladder stops when a level comes close.

The default poses of phase 2 (:func:`default_poses`) are drawn from the middle of every
joint's range; on a real arm check them for collisions first or pass your own.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _bounds
from ._io import write_atomic
from .can.driver import PowerCubeBus
from .can.protocol import ShortState
from .can.safety import SafetyGuard, require_motor_model
from .errors import CubearmError, InputError
from .robot import Robot

Array = NDArray[np.float64]


# -- regression ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class LineFit:
    """``y = intercept + slope * x`` with standard errors; ``weights`` are the robust weights."""

    intercept: float
    slope: float
    intercept_se: float
    slope_se: float
    n: int
    weights: Array | None = None


def _norm(name: str) -> Any:
    import statsmodels.api as sm

    if name == "bisquare":
        return sm.robust.norms.TukeyBiweight(c=4.685)
    if name == "huber":
        return sm.robust.norms.HuberT(t=1.345)
    raise InputError(f"robust norm {name!r} unknown; use 'bisquare' or 'huber'")


def robust_line(x: ArrayLike, y: ArrayLike, *, norm: str = "bisquare", intercept: bool = True) -> LineFit:
    """Robust straight-line fit as MATLAB's ``robustfit`` (statsmodels RLM, MAD scale).
    Bisquare starts from a Huber fit, so that the redescending norm starts near the bulk."""
    import statsmodels.api as sm

    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    X = sm.add_constant(xa, has_constant="add") if intercept else xa[:, None]
    start = None
    if norm == "bisquare":
        start = sm.RLM(ya, X, M=_norm("huber")).fit(maxiter=100, tol=1e-10).params
    res = sm.RLM(ya, X, M=_norm(norm)).fit(maxiter=200, tol=1e-12, start_params=start)
    p, se = np.asarray(res.params), np.asarray(res.bse)
    if intercept:
        return LineFit(float(p[0]), float(p[1]), float(se[0]), float(se[1]), len(ya), np.asarray(res.weights))
    return LineFit(0.0, float(p[0]), 0.0, float(se[0]), len(ya), np.asarray(res.weights))


def ols_line(x: ArrayLike, y: ArrayLike, *, intercept: bool = True) -> LineFit:
    """Ordinary least squares line, for comparison."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    X = np.column_stack([np.ones_like(xa), xa]) if intercept else xa[:, None]
    p, *_ = np.linalg.lstsq(X, ya, rcond=None)
    r = ya - X @ p
    dof = max(1, len(ya) - X.shape[1])
    cov = (r @ r / dof) * np.linalg.pinv(X.T @ X)
    se = np.sqrt(np.diag(cov))
    if intercept:
        return LineFit(float(p[0]), float(p[1]), float(se[0]), float(se[1]), len(ya))
    return LineFit(0.0, float(p[0]), 0.0, float(se[0]), len(ya))


def fit_igap_kb(current: ArrayLike, motor_velocity: ArrayLike, *, norm: str = "bisquare", robust: bool = True) -> tuple[float, float, LineFit]:
    """(Igap, KB, line) from commanded |current| (A) and stabilised |motor velocity| (rad/s):
    fits ``w = a + b |I|``; KB = 1 / b, Igap = -a / b."""
    f = robust_line(np.abs(current), np.abs(motor_velocity), norm=norm) if robust else ols_line(np.abs(current), np.abs(motor_velocity))
    if f.slope <= 0:
        raise CubearmError(f"velocity does not grow with the current (slope {f.slope:.4g}); check the data")
    return -f.intercept / f.slope, 1.0 / f.slope, f


def fit_km(torque_motor: ArrayLike, current_minus_igap: ArrayLike, *, norm: str = "bisquare", robust: bool = True, intercept: bool = True) -> LineFit:
    """KM as the slope of ``I - Igap`` (A) on ``|tau| / G`` (N m, motor side)."""
    x, y = np.abs(np.asarray(torque_motor, dtype=float)), np.asarray(current_minus_igap, dtype=float)
    return robust_line(x, y, norm=norm, intercept=intercept) if robust else ols_line(x, y, intercept=intercept)


# -- measurements -------------------------------------------------------------------------------
def default_poses(robot: Robot, n: int = 16, *, spread: float = 0.5, seed: int = 0) -> Array:
    """``n`` poses drawn uniformly from the middle ``spread`` of every joint's range (seeded)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_min, robot.q_max
    mid, half = 0.5 * (lo + hi), 0.5 * spread * (hi - lo)
    return rng.uniform(mid - half, mid + half, size=(n, robot.dof))


class _Session:
    """Shared waits (watchdog refreshed) and moves of an identification run."""

    def __init__(self, driver: PowerCubeBus, guard: SafetyGuard, poll: float) -> None:
        self.d, self.g, self.poll = driver, guard, poll

    def wait(self, seconds: float) -> None:
        clock = self.d.clock
        t_end = clock.now_ns() + int(seconds * 1e9)
        while True:
            self.d.refresh_watchdog()
            left = (t_end - clock.now_ns()) * 1e-9
            if left <= 0:
                return
            clock.sleep(min(self.poll, left))

    def move_all(self, q: Array, vel_frac: float, acc_frac: float, timeout: float) -> Array:
        """Ramps every joint to ``q`` and waits until all stand; returns the positions."""
        g = self.g
        for j in range(len(g.ids)):
            self.d.refresh_watchdog()
            g.move_ramp_extended(j, q[j], vel_frac * g.v_max[j], acc_frac * g.a_max[j])
        return self.wait_still(range(len(g.ids)), timeout)

    def wait_still(self, joints: Any, timeout: float) -> Array:
        clock = self.d.clock
        t_end = clock.now_ns() + int(timeout * 1e9)
        pos = np.zeros(len(self.g.ids))
        moving = set(joints)
        while True:
            self.d.refresh_watchdog()
            for j in list(moving):
                e = self.d.read_pos_state(self.g.ids[j])
                self.g.check_reply(j, e.position, e.state)
                pos[j] = e.position
                if not e.state & ShortState.MOTION:
                    moving.discard(j)
            if not moving:
                for j in set(range(len(self.g.ids))) - set(joints):
                    pos[j] = self.d.read_position(self.g.ids[j])
                return pos
            if clock.now_ns() > t_end:
                raise self.g.trip(f"joints {sorted(j + 1 for j in moving)} did not come to rest within {timeout:g} s")
            clock.sleep(self.poll)


def measure_velocity_curve(
    driver: PowerCubeBus,
    guard: SafetyGuard,
    j: int,
    currents: Sequence[float],
    *,
    settle: float = 0.25,
    samples: int = 10,
    sample_period: float = 0.005,
    poll: float = 0.01,
    limit_margin: float = 0.15,
    max_speed: float = 0.85,
) -> tuple[Array, Array]:
    """Constant currents to joint ``j`` (current mode), both directions, toward the middle of
    its range first; returns (commanded |current| A, measured joint velocity rad/s) of every
    velocity read after settling. Stops climbing the ladder when a level's median speed
    exceeds ``max_speed`` of the module's maximum (that level is dropped)."""
    m = guard.ids[j]
    lo, hi = guard.q_min[j] + limit_margin, guard.q_max[j] - limit_margin
    center = 0.5 * (guard.q_min[j] + guard.q_max[j])
    vmax = guard.v_max[j]
    s = _Session(driver, guard, poll)
    xs: list[float] = []
    vs: list[float] = []
    pos = driver.read_position(m)
    for level in currents:
        level_v: list[float] = []
        first = 1.0 if pos <= center else -1.0
        too_fast = False
        for direction in (first, -first):
            guard.set_current(j, direction * level)
            clock = driver.clock
            t_settle = clock.now_ns() + int(settle * 1e9)
            aborted = False
            prev = (pos, clock.now_ns())
            while clock.now_ns() < t_settle:
                s.wait(poll)
                e = driver.read_pos_state(m)
                guard.check_reply(j, e.position, e.state)
                t_now = clock.now_ns()
                v_est = (e.position - prev[0]) / max(1e-9, (t_now - prev[1]) * 1e-9)
                prev = (e.position, t_now)
                pos = e.position
                ahead = pos + v_est * 2 * poll
                if ahead > hi or ahead < lo:
                    aborted = True
                    break
            got: list[float] = []
            if not aborted:
                for _ in range(samples):
                    got.append(driver.read_velocity(m))
                    s.wait(sample_period)
                    e = driver.read_pos_state(m)
                    guard.check_reply(j, e.position, e.state)
                    pos = e.position
                    if pos > hi or pos < lo:
                        break
            if aborted or pos > hi or pos < lo:
                guard.set_current(j, 0.0)
                s.wait(settle)
                pos = driver.read_position(m)
            if got and float(np.median(np.abs(got))) > max_speed * vmax:
                too_fast = True
            level_v += got
        if too_fast:
            break
        xs += [abs(level)] * len(level_v)
        vs += level_v
    guard.set_current(j, 0.0)
    s.wait(settle)
    return np.array(xs), np.array(vs)


def measure_static_currents(
    driver: PowerCubeBus,
    guard: SafetyGuard,
    poses: ArrayLike,
    *,
    samples: int = 10,
    settle: float = 0.2,
    poll: float = 0.02,
    vel_frac: float = 0.4,
    acc_frac: float = 0.5,
    move_timeout: float = 20.0,
) -> tuple[Array, Array]:
    """Moves to every pose, waits, reads every module's current ``samples`` times; returns
    (measured positions (P, dof) rad, currents (P, samples, dof) A)."""
    s = _Session(driver, guard, poll)
    pa = np.asarray(poses, dtype=float)
    qs, cur = [], []
    for q in pa:
        s.move_all(q, vel_frac, acc_frac, move_timeout)
        s.wait(settle)
        qm = np.array([driver.read_position(m) for m in guard.ids])
        c = np.zeros((samples, len(guard.ids)))
        for k in range(samples):
            for j, m in enumerate(guard.ids):
                c[k, j] = driver.read_current(m)
            driver.refresh_watchdog()
        qs.append(qm)
        cur.append(c)
    return np.array(qs), np.array(cur)


# -- the whole identification -------------------------------------------------------------------
def current_ladder(robot: Robot, j: int, levels: int = 8, *, speed: float = 0.7) -> Array:
    """Default currents for joint ``j``: from 15 % of the module's maximum current up to the
    current that the robot file's motor model predicts for ``speed`` x the maximum velocity
    (at most 60 % of the maximum current)."""
    imax = robot.actuator("max_current")[j]
    g = robot.actuator("gear_ratio")[j]
    top = robot.actuator("igap")[j] + robot.actuator("kb")[j] * g * speed * robot.actuator("max_velocity")[j]
    hi = min(0.6 * imax, top)
    lo = max(0.15 * imax, 1.2 * robot.actuator("igap")[j])
    if hi <= lo:
        hi = lo * 1.5
    return np.linspace(lo, hi, levels)


def identify(
    driver: PowerCubeBus,
    robot: Robot,
    module_ids: Sequence[int] | None = None,
    *,
    phases: Sequence[str] = ("velocity", "torque"),
    joints: Sequence[int] | None = None,
    currents: Sequence[Sequence[float]] | None = None,
    levels: int = 8,
    poses: ArrayLike | None = None,
    load_robot: Robot | None = None,
    norm: str = "bisquare",
    samples: int = 10,
    settle: float = 0.25,
    pose_settle: float = 1.0,
    share_by_module: bool = True,
    max_rel_se: float = 0.01,
    between_phases: Callable[[], None] | None = None,
    reset: bool = True,
    guard: SafetyGuard | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, Any]:
    """Identifies Igap, KB (phase ``"velocity"``, unloaded modules) and KM (phase
    ``"torque"``, modules in the arm) of every joint.

    Args:
        driver: the bus driver; robot: the arm (limits, gear ratios, and the prior values kept
            where a parameter is not identified).
        module_ids: module id of each joint (default ``driver.modules`` or 1..dof).
        phases: which phases to run; a skipped phase keeps the robot file's values.
        joints: 0-based joints of phase 1 (default all).
        currents: per joint, the current ladder (default :func:`current_ladder` with
            ``levels`` steps).
        poses: (P, dof) poses of phase 2 (default :func:`default_poses`).
        load_robot: the robot whose gravity loads the motors in phase 2 (e.g.
            ``robot.with_payload(...)`` with a known test mass); default ``robot``.
        norm: ``"bisquare"`` or ``"huber"``.
        samples: reads per level (phase 1) and per pose (phase 2).
        settle: wait after each current step (phase 1), s.
        pose_settle: wait at each pose of phase 2 after the move has ended, s: the modules'
            servos take up the gravity load with their integral, and any motion left shows in
            the current (``kb G |qd|``, 4 A per rad/s on a PR-070). The simulated servos
            (2 Hz integral corner) leave 0.1 A after 0.25 s and 1 mA after 1 s.
        share_by_module: take KM of a non-identifiable joint from an identified joint of the
            same module type.
        max_rel_se: KM counts as identified when its relative standard error is below this.
        between_phases: called after phase 1 (e.g. to prompt for mounting the modules).
        reset: RESET every module first.
        progress: called as ``progress(what, done, total)`` before each joint of phase 1 and
            each pose of phase 2, and once at the end (``done == total``).

    Returns:
        ``{"igap": [dof], "kb": [dof], "km": [dof], "joints": [per-joint dicts with the OLS values,
        the sources, standard errors, sample counts], "norm": ...}``.

    Raises:
        SafetyError: a fault (every module halted first).
    """
    require_motor_model(robot)
    n = robot.dof
    samples = _bounds.Count(2, 10_000).check(samples, "samples")
    levels = _bounds.Count(2, 100).check(levels, "levels")
    settle = _bounds.SETTLE_S.check(settle, "settle")
    pose_settle = _bounds.SETTLE_S.check(pose_settle, "pose_settle")
    max_rel_se = _bounds.Range(0.0, 1.0, "", lo_open=True).check(max_rel_se, "max_rel_se")
    ids = list(module_ids) if module_ids is not None else (list(driver.modules) or list(range(1, n + 1)))
    guard = guard if guard is not None else SafetyGuard(driver, robot, ids)
    lrobot = load_robot if load_robot is not None else robot
    gear = robot.actuator("gear_ratio")
    igap, kb, km = robot.actuator("igap").copy(), robot.actuator("kb").copy(), robot.actuator("km").copy()
    info: list[dict[str, Any]] = [
        {"joint": j + 1, "module": ids[j], "module_type": robot.modules[j], "igap_source": "robot file", "kb_source": "robot file", "km_source": "robot file"}
        for j in range(n)
    ]
    for p in phases:
        if p not in ("velocity", "torque"):
            raise InputError(f"phase {p!r} unknown; use 'velocity' and/or 'torque'")
    pz = default_poses(robot) if poses is None else np.asarray(poses, dtype=float)
    phase1 = list(range(n) if joints is None else joints) if "velocity" in phases else []
    total = len(phase1) + (len(pz) if "torque" in phases else 0)
    done = 0

    def step(what: str) -> None:
        if progress is not None:
            progress(what, done, total)
    with guard.guarded():
        if reset:
            for m in ids:
                driver.reset(m)
        for m in ids:
            driver.enable_watchdog(m)
        if "velocity" in phases:
            sess = _Session(driver, guard, 0.02)
            for j in phase1:
                step(f"phase 1 (velocity): joint {j + 1}")
                center = 0.5 * (guard.q_min[j] + guard.q_max[j])
                here = driver.read_position(ids[j])
                target = here if abs(here - center) < 0.05 else center
                driver.refresh_watchdog()
                guard.move_ramp_extended(j, target, 0.4 * guard.v_max[j], 0.5 * guard.a_max[j], position=here)
                sess.wait_still([j], 20.0)
                ladder = current_ladder(robot, j, levels) if currents is None else np.asarray(currents[j], dtype=float)
                x, v = measure_velocity_curve(driver, guard, j, [float(c) for c in ladder], settle=settle, samples=samples)
                w = np.abs(v) * gear[j]
                keep = w > 1e-3 * max(1.0, float(np.max(w)) if w.size else 1.0)
                x, w = x[keep], w[keep]
                if x.size < 4 or np.unique(x).size < 2:
                    raise guard.trip(
                        f"joint {j + 1} (module {ids[j]}): too few velocity samples ({x.size}) to fit Igap and KB",
                        module=ids[j],
                    )
                ig, k, fr = fit_igap_kb(x, w, norm=norm)
                ig_o, k_o, _ = fit_igap_kb(x, w, robust=False)
                igap[j], kb[j] = ig, k
                info[j].update(
                    igap_source="fit",
                    kb_source="fit",
                    ols_igap=ig_o,
                    ols_kb=k_o,
                    n_velocity=int(x.size),
                    velocity_outliers=int(np.sum(fr.weights < 0.5)) if fr.weights is not None else 0,
                )
                driver.reset(ids[j])
                done += 1
        if "torque" in phases:
            if between_phases is not None:
                for m in ids:
                    driver.enable_watchdog(m, False)
                between_phases()
                for m in ids:
                    driver.reset(m)
                    driver.enable_watchdog(m)
            measured = []
            for k in range(len(pz)):  # one pose at a time, for the progress
                step(f"phase 2 (torque): pose {k + 1} of {len(pz)}")
                measured.append(measure_static_currents(driver, guard, pz[k:k + 1], samples=samples, settle=pose_settle))
                done += 1
            qs = np.concatenate([m[0] for m in measured])
            cur = np.concatenate([m[1] for m in measured])
            tau = np.abs(lrobot.gravity(qs)) / gear  # (P, dof), motor side
            fitted: dict[str, list[tuple[int, float]]] = {}
            for j in range(n):
                x = np.repeat(tau[:, j], cur.shape[1])
                y = cur[:, :, j].ravel() - igap[j]
                info[j]["n_torque"] = int(x.size)
                span = float(np.std(x)) * km[j]
                if span < 1e-3:
                    info[j]["km_note"] = f"load torque hardly varies over the poses (predicted current spread {span:.2g} A)"
                    continue
                f = fit_km(x, y, norm=norm)
                fo = fit_km(x, y, robust=False)
                info[j].update(ols_km=fo.slope, km_rel_se=f.slope_se / abs(f.slope) if f.slope else math.inf, km_intercept=f.intercept)
                if f.slope > 0 and info[j]["km_rel_se"] <= max_rel_se:
                    km[j] = f.slope
                    info[j]["km_source"] = "fit"
                    fitted.setdefault(robot.modules[j], []).append((j, f.slope))
                else:
                    info[j]["km_note"] = f"relative standard error {info[j]['km_rel_se']:.3g} above {max_rel_se:g}"
            if share_by_module:
                for j in range(n):
                    if info[j]["km_source"] != "fit" and robot.modules[j] in fitted:
                        src = fitted[robot.modules[j]]
                        km[j] = float(np.mean([v for _, v in src]))
                        info[j]["km_source"] = "shared from joint(s) " + ", ".join(str(i + 1) for i, _ in src)
        for m in ids:
            driver.enable_watchdog(m, False)
    step("done")
    for j in range(n):
        info[j].update(igap=float(igap[j]), kb=float(kb[j]), km=float(km[j]))
    return {
        "robot": robot.name,
        "norm": norm,
        "phases": list(phases),
        "igap": [float(v) for v in igap],
        "kb": [float(v) for v in kb],
        "km": [float(v) for v in km],
        "joints": info,
    }


# -- robot file output --------------------------------------------------------------------------
def actuator_toml(robot: Robot, result: dict[str, Any]) -> str:
    """The motor section of a robot file (``[[joint]]`` / ``[joint.motor]`` with igap, kb, km
    per joint) for the identified values, with comments on their sources."""
    lines = [
        f"# Motor parameters of {robot.name} identified by cubearm identify ({result.get('norm', 'bisquare')} robust regression).",
        "# Motor model: current = igap + kb * gear_ratio * |qd| + km * |tau| / gear_ratio (motor-side kb, km).",
        "",
    ]
    for j, name in enumerate(robot.joint_names):
        ji = result["joints"][j]
        lines += [
            "[[joint]]",
            f'name = "{name}"',
            "[joint.motor]",
            f"igap = {result['igap'][j]:.6g}  # {ji.get('igap_source', '')}",
            f"kb = {result['kb'][j]:.6g}  # {ji.get('kb_source', '')}",
            f"km = {result['km'][j]:.6g}  # {ji.get('km_source', '')}",
            "",
        ]
    return "\n".join(lines)


def _joint_spans(text: str) -> list[tuple[int, int]]:
    starts = [m.start() for m in re.finditer(r"^\[\[joint\]\]\s*$", text, flags=re.M)]
    spans = []
    for k, s in enumerate(starts):
        e = starts[k + 1] if k + 1 < len(starts) else len(text)
        m = re.search(r"^\[\[?(?!joint[.\]])", text[s + 1 : e], flags=re.M)
        spans.append((s, s + 1 + m.start() if m else e))
    return spans


def updated_robot_toml(text: str, result: dict[str, Any]) -> str:
    """The robot file ``text`` with every joint's igap, kb and km replaced by the identified
    values (lines added to ``[joint.motor]``, or the older ``[joint.actuator]``, where missing);
    the rest is kept verbatim."""
    spans = _joint_spans(text)
    if len(spans) != len(result["igap"]):
        raise InputError(f"the robot file has {len(spans)} [[joint]] tables, the result {len(result['igap'])} joints")
    out, pos = [], 0
    for j, (s, e) in enumerate(spans):
        out.append(text[pos:s])
        block = text[s:e]
        am = re.search(r"^\[joint\.(motor|actuator)\]\s*$", block, flags=re.M)
        if am is None:
            raise InputError(f"joint {j + 1} has no [joint.motor] table (the motor model identify updates)")
        nm = re.search(r"^\[", block[am.end():], flags=re.M)
        a0, a1 = am.end(), am.end() + (nm.start() if nm else len(block) - am.end())
        act = block[a0:a1]
        for key in ("igap", "kb", "km"):
            val = f"{key} = {result[key][j]:.6g}"
            pat = re.compile(rf"^{key}\s*=.*$", flags=re.M)
            if pat.search(act):
                act = pat.sub(val, act, count=1)
            else:
                act = act.rstrip("\n") + "\n" + val + "\n"
        out.append(block[:a0] + act + block[a1:])
        pos = e
    out.append(text[pos:])
    return "".join(out)


def write_robot_file(path: str, robot_text: str, result: dict[str, Any]) -> None:
    """Writes the robot file with the identified values, atomically."""
    write_atomic(path, updated_robot_toml(robot_text, result))


def format_result(result: dict[str, Any]) -> str:
    """A table of the identified values and the OLS ones."""
    rows = ["joint  module     igap (A)  [ols]          kb (s A/rad)  [ols]            km (A/N m)  [ols]         km source"]
    for ji in result["joints"]:
        rows.append(
            f"{ji['joint']:>5}  {ji['module']:>6}  {ji['igap']:9.4f}  [{ji.get('ols_igap', float('nan')):8.4f}]  "
            f"{ji['kb']:12.5f}  [{ji.get('ols_kb', float('nan')):9.5f}]  {ji['km']:12.4f}  [{ji.get('ols_km', float('nan')):9.4f}]  "
            f"{ji['km_source']}"
        )
    return "\n".join(rows)


# -- command line -------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``cubearm identify`` (for cli.py: ``add_arguments(sub)``,
    ``sub.set_defaults(func=cmd_identify)``)."""
    p.add_argument("--bus", required=True, help="INTERFACE:CHANNEL (socketcan:can0, pcan:PCAN_USBBUS1, ...) or 'sim' (simulated modules)")
    p.add_argument("--robot", default="powercube6", help="built-in robot name or robot file (default powercube6)")
    p.add_argument("--ids", default=None, help="module id of each joint, comma separated (default: discovered, sorted)")
    p.add_argument("--phase", choices=("velocity", "torque", "both"), default="both", help="which phase(s) to run")
    p.add_argument("--norm", choices=("bisquare", "huber"), default="bisquare")
    p.add_argument("--samples", type=_bounds.Count(2, 10_000).arg("--samples"), default=10,
                   help="reads per current level / pose, 2..10000")
    p.add_argument("--out", default=None, help="write the robot file with the identified values here (atomically)")
    p.add_argument("--fragment", default=None, help="write only the actuator section (igap/kb/km per joint) here")
    p.add_argument("--log", default=None, help="CSV frame log")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--yes", action="store_true", help="do not wait for Enter between the phases")
    p.add_argument("--timeout", type=_bounds.TIMEOUT_S.arg("--timeout"), default=0.1,
                   help=f"reply timeout, s, in {_bounds.TIMEOUT_S}")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def parse_ids(text: str, dof: int) -> list[int]:
    """``--ids 1,2,3,4,5,6`` (one per joint): one distinct module id in 1..31 per joint, or InputError."""
    try:
        ids = [int(x) for x in text.split(",")]
    except ValueError:
        raise InputError(f"--ids: expected {dof} comma-separated module ids (e.g. {','.join(map(str, range(1, dof + 1)))}), "
                         f"got {text!r}") from None
    if len(ids) != dof:
        raise InputError(f"--ids: expected {dof} values (one per joint), got {len(ids)}")
    if len(set(ids)) != dof or not all(1 <= i <= 31 for i in ids):
        raise InputError(f"--ids: expected {dof} distinct module ids in 1..31, got {ids}")
    return ids


def cmd_identify(args: argparse.Namespace) -> int:
    """Runs ``cubearm identify`` from parsed arguments; returns the exit status."""
    from .can.driver import open_bus
    from .can.log import FrameLog
    from .cli import _same_file, read_text
    from .progress import Bar, bar
    from .robot import builtin_names, builtin_toml

    shown = Bar()

    robot = Robot.load(args.robot)
    require_motor_model(robot)  # before any frame
    text = builtin_toml(args.robot) if args.robot in builtin_names() else read_text(args.robot, "robot file")
    ids = parse_ids(args.ids, robot.dof) if args.ids else None
    if args.log and args.robot not in builtin_names() and _same_file(args.log, args.robot):
        raise InputError(f"--log {args.log}: that is the robot file; give the frame log another name")
    phases = ("velocity", "torque") if args.phase == "both" else (args.phase,)
    arm = None
    between: Callable[[], None] | None = None
    log = FrameLog(args.log, keep=False) if args.log else FrameLog(keep=False)
    driver: PowerCubeBus | None = None
    try:
        if args.bus == "sim":
            from .can.plant_backend import PowerCubeBackend
            from .can.sim import SensorNoise, simulated_bus

            # the Rust plant: modules on the bench in current mode first, then in the arm
            bench = PowerCubeBackend(robot, loaded=False)
            driver, arm = simulated_bus(
                robot,
                backend=bench,
                noise=SensorNoise(velocity_std=0.002, velocity_rel=0.005, current_std=0.01, outlier_fraction=0.1),
                driver_kwargs={"log": log, "timeout": args.timeout, "reset_wait": 0.05},
            )

            def between() -> None:
                bench.loaded = True
        else:
            driver = PowerCubeBus(open_bus(args.bus), log=log, timeout=args.timeout, own_bus=True)
            if not args.yes and len(phases) == 2:

                def between() -> None:
                    with shown.paused():  # the prompt must not be drawn over
                        input("Phase 1 done. Mount the modules in the arm (loaded), then press Enter: ")

        if ids is None and args.bus != "sim":
            found = driver.discover()
            if len(found) != robot.dof:
                raise CubearmError(f"found {len(found)} modules ({[i.module for i in found]}), the robot has {robot.dof} joints; give --ids")
        with bar("identifying", None, args.quiet, counted=True) as shown:
            def progress(what: str, done: int, total: int) -> None:
                shown.update(description=what, completed=done, total=total)

            result = identify(driver, robot, ids, phases=phases, norm=args.norm, samples=args.samples,
                              between_phases=between, progress=progress)
    finally:  # after the halt (identify halts every module on any failure)
        if driver is not None:
            driver.close()
        log.close()
        if arm is not None:
            arm.close()
    if args.out:
        write_robot_file(args.out, text, result)
    if args.fragment:
        write_atomic(args.fragment, actuator_toml(robot, result))
    if args.json:
        print(json.dumps(result))
    else:
        print(format_result(result))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cubearm.identify``: the ``cubearm identify`` command on its own."""
    from .cli import main as cli_main

    return cli_main(["identify", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    raise SystemExit(main())

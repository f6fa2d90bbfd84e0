"""Safety rules between a controller and the modules.

:class:`SafetyGuard` wraps a :class:`~cubearm.can.driver.PowerCubeBus` and the robot file:

* **Targets** are clamped into the joint limits (``q_min + margin .. q_max - margin``, and so that
  the float32 the module receives is inside too); far ramp targets (the paper's
  ``pos +/- (pi - 0.1)``) come from :meth:`SafetyGuard.far_target`, clamped the same way.
* **Velocities, accelerations, currents** are clamped to the module's maxima from the robot file;
  a non-finite value trips the guard.
* **Watchdog.** A ramp target farther than ``far_threshold`` from the module's position is refused
  (the guard trips) unless the module's watchdog is enabled; the caller refreshes it every cycle.
* **Faults** trip the guard: a module that does not answer (``ModuleError``), a reply or state
  with ERROR / HALTED / POWERFAULT, a position outside the limits by more than
  ``position_tolerance``, a bus error (``CanError``). Tripping sends HALT to every module at
  once (back to back, acks collected within ``halt_timeout``), flushes the frame log and
  raises :class:`SafetyError` naming the module and what happened, and which modules did (not)
  acknowledge HALT.
* **Ctrl-C**: inside :meth:`SafetyGuard.guarded`, a KeyboardInterrupt halts every module and is
  re-raised; so does any other exception (a bug, a reference that raises).

A dry run (``PowerCubeBus(dry_run=True)``) goes through the same rules; nothing is sent.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Iterator, Sequence

import numpy as np

from .. import _bounds
from ..errors import InputError
from ..robot import Robot
from . import protocol as P
from .driver import PowerCubeBus
from .errors import CanError, ModuleError, SafetyError
from .protocol import FAULT_STATES, ShortState, State

FAR_OFFSET = math.pi - 0.1
"""The paper's far ramp target offset, rad."""


def require_motor_model(robot: Robot) -> None:
    """Raises :class:`~cubearm.errors.ModelError` naming the first joint of ``robot`` without a
    motor model: a PowerCube module (real or simulated) needs one (current limit, gear ratio).
    Called before any frame is sent."""
    if not robot.has_motor_model:
        robot._need_motor("running on PowerCube modules")


def _f32_inside(x: float, lo: float, hi: float) -> float:
    """``x`` clamped to [lo, hi] such that its float32 value is inside [lo, hi] as well."""
    x = min(max(float(x), lo), hi)
    f = np.float32(x)
    if float(f) > hi:
        f = np.nextafter(f, np.float32(-np.inf))
    if float(f) < lo:
        f = np.nextafter(f, np.float32(np.inf))
    return float(f)


class SafetyGuard:
    """Enforces the safety rules for the modules ``module_ids`` (joint j is module
    ``module_ids[j]``) of ``robot``; see the module docstring.

    Args:
        driver: the bus driver.
        robot: joint limits and actuator maxima (``max_velocity``, ``max_acceleration``,
            ``max_current``).
        module_ids: default ``driver.modules`` or 1..dof.
        margin: distance kept from the joint limits by every target, rad.
        far_offset: the far ramp target offset, rad (pi - 0.1).
        far_threshold: a ramp target farther than this from the position needs the watchdog.
        require_watchdog: refuse far targets on modules without the watchdog.
        position_tolerance: a measured position this far outside the limits trips the guard.
        halt_timeout: how long HALT-all waits for the acks, s.
    """

    def __init__(
        self,
        driver: PowerCubeBus,
        robot: Robot,
        module_ids: Sequence[int] | None = None,
        *,
        margin: float = 1e-3,
        far_offset: float = FAR_OFFSET,
        far_threshold: float = 0.1,
        require_watchdog: bool = True,
        position_tolerance: float = 0.01,
        halt_timeout: float = 0.02,
    ) -> None:
        require_motor_model(robot)
        self.driver = driver
        self.robot = robot
        ids = list(module_ids) if module_ids is not None else (list(driver.modules) or list(range(1, robot.dof + 1)))
        if len(ids) != robot.dof:
            raise InputError(f"module_ids: expected {robot.dof} values (one per joint), got {len(ids)}: {ids}")
        self.ids = ids
        self.q_min, self.q_max = robot.q_min, robot.q_max
        self.v_max = robot.actuator("max_velocity")
        self.a_max = robot.actuator("max_acceleration")
        self.i_max = robot.actuator("max_current")
        self.margin = _bounds.Range(0.0, 0.5, "rad").check(margin, "margin")
        self.far_offset = _bounds.Range(0.0, 2 * math.pi, "rad").check(far_offset, "far_offset")
        self.far_threshold = _bounds.Range(0.0, 2 * math.pi, "rad").check(far_threshold, "far_threshold")
        self.require_watchdog = bool(require_watchdog)
        self.position_tolerance = _bounds.Range(0.0, math.pi, "rad").check(position_tolerance, "position_tolerance")
        self.halt_timeout = _bounds.TIMEOUT_S.check(halt_timeout, "halt_timeout")
        self.t0_ns: int | None = None
        self.tripped: SafetyError | None = None

    # -- values ---------------------------------------------------------------------------------
    def module(self, j: int) -> int:
        return self.ids[j]

    def _finite(self, j: int, what: str, x: float) -> float:
        v = float(x)
        if not math.isfinite(v):
            raise self.trip(f"joint {j + 1} (module {self.ids[j]}): {what} {v} is not a finite number", module=self.ids[j])
        return v

    def clamp_position(self, j: int, x: float) -> float:
        """``x`` inside the limits of joint ``j`` (minus the margin), float32-safe."""
        v = self._finite(j, "target", x)
        return _f32_inside(v, self.q_min[j] + self.margin, self.q_max[j] - self.margin)

    def far_target(self, j: int, position: float, direction: float) -> float:
        """The paper's ramp target: ``position + sign(direction) * (pi - 0.1)``, clamped."""
        s = 1.0 if self._finite(j, "direction", direction) >= 0 else -1.0
        return self.clamp_position(j, self._finite(j, "position", position) + s * self.far_offset)

    def clamp_velocity(self, j: int, v: float) -> float:
        """|v| limited to the module's maximum velocity (float32-safe)."""
        return min(abs(self._finite(j, "velocity", v)), _f32_inside(self.v_max[j], 0.0, self.v_max[j]))

    def clamp_acceleration(self, j: int, a: float) -> float:
        """|a| limited to the module's maximum acceleration (float32-safe)."""
        return min(abs(self._finite(j, "acceleration", a)), _f32_inside(self.a_max[j], 0.0, self.a_max[j]))

    def clamp_current(self, j: int, i: float) -> float:
        v = self._finite(j, "current", i)
        return math.copysign(min(abs(v), self.i_max[j]), v)

    # -- checks ---------------------------------------------------------------------------------
    def check_position(self, j: int, position: float) -> None:
        tol = self.position_tolerance
        if not (self.q_min[j] - tol <= position <= self.q_max[j] + tol):
            raise self.trip(
                f"module {self.ids[j]} (joint {j + 1}) at {math.degrees(position):.2f} deg is outside its limits "
                f"[{math.degrees(self.q_min[j]):.1f}, {math.degrees(self.q_max[j]):.1f}] deg",
                module=self.ids[j],
            )

    def check_reply(self, j: int, position: float, state: ShortState) -> None:
        """Trips on ERROR in the short state byte (reading the full state word for the
        message) or a position outside the limits."""
        if state & ShortState.ERROR:
            m = self.ids[j]
            halted = self.halt_all()  # first: reading the state word for the message may time out
            detail = "ERROR"
            try:
                detail = P.flag_names(self.driver.read_state(m))
            except (ModuleError, CanError):
                pass
            raise self.trip(f"module {m} reports {detail}", module=m, halted=halted)
        self.check_position(j, position)

    def check_state(self, j: int, state: State) -> None:
        """Trips on ERROR / HALTED / POWERFAULT in the state word."""
        if state & FAULT_STATES:
            m = self.ids[j]
            raise self.trip(f"module {m} reports {P.flag_names(state)}", module=m)

    def _watchdog_ok(self, j: int, target: float, position: float | None) -> None:
        if not self.require_watchdog or position is None:
            return
        m = self.ids[j]
        if abs(target - position) > self.far_threshold and m not in self.driver.watchdog_modules:
            raise self.trip(
                f"module {m}: a far ramp target ({abs(target - position):.2f} rad away) needs the watchdog "
                "enabled (enable_watchdog) and refreshed every cycle",
                module=m,
            )

    # -- commands -------------------------------------------------------------------------------
    def set_ramp_velocity(self, j: int, v: float) -> None:
        self.driver.set_ramp_velocity(self.ids[j], self.clamp_velocity(j, v))

    def set_ramp_acceleration(self, j: int, a: float) -> None:
        self.driver.set_ramp_acceleration(self.ids[j], self.clamp_acceleration(j, a))

    def move_ramp_extended(
        self, j: int, target: float, velocity: float, acceleration: float, *, position: float | None = None
    ) -> tuple[float, ShortState]:
        """moveRampExtended (3 round trips) with every value clamped; checks the reply.
        ``position`` (the module's last known one) enables the watchdog rule."""
        tgt = self.clamp_position(j, target)
        self._watchdog_ok(j, tgt, position)
        pos, st = self.driver.move_ramp_extended(
            self.ids[j], tgt, self.clamp_velocity(j, velocity), self.clamp_acceleration(j, acceleration)
        )
        self.check_reply(j, pos, st)
        return pos, st

    def move_ramp_extended_target(self, j: int, target: float, *, position: float | None = None) -> tuple[float, ShortState]:
        """FRAMP_EXT alone (ramp velocity / acceleration set before through this guard)."""
        tgt = self.clamp_position(j, target)
        self._watchdog_ok(j, tgt, position)
        pos, st = self.driver.move_ramp_extended_target(self.ids[j], tgt)
        self.check_reply(j, pos, st)
        return pos, st

    def set_ramp_accelerations(self, accelerations: Sequence[float]) -> None:
        """FRAMPACC to every module at once (pipelined), each clamped."""
        vals = [self.clamp_acceleration(j, a) for j, a in enumerate(accelerations)]
        self.driver.set_param_many(self.ids, P.Param.ACT_FRAMPACC, vals)

    def move_ramp_extended_targets(
        self, targets: Sequence[float], *, positions: Sequence[float] | None = None
    ) -> list[tuple[float, ShortState]]:
        """FRAMP_EXT to every module at once (pipelined), each target clamped; checks replies."""
        tgts = [self.clamp_position(j, x) for j, x in enumerate(targets)]
        for j, x in enumerate(tgts):
            self._watchdog_ok(j, x, None if positions is None else positions[j])
        out = self.driver.move_ramp_extended_targets(self.ids, tgts)
        for j, (pos, st) in enumerate(out):
            self.check_reply(j, pos, st)
        return out

    def move_ramp(self, j: int, target: float, *, position: float | None = None) -> None:
        tgt = self.clamp_position(j, target)
        self._watchdog_ok(j, tgt, position)
        self.driver.move_ramp(self.ids[j], tgt)

    def move_step(self, j: int, target: float, time: float) -> None:
        """FSTEP with the target clamped and its mean velocity within the module's maximum."""
        tgt = self.clamp_position(j, target)
        self.driver.move_step(self.ids[j], tgt, time)

    def set_current(self, j: int, current: float) -> None:
        self.driver.set_current(self.ids[j], self.clamp_current(j, current))

    def set_current_extended(self, j: int, current: float) -> tuple[float, ShortState]:
        pos, st = self.driver.set_current_extended(self.ids[j], self.clamp_current(j, current))
        self.check_reply(j, pos, st)
        return pos, st

    # -- stopping -------------------------------------------------------------------------------
    def halt_all(self) -> tuple[list[int], list[int]]:
        """HALT to every module at once; returns (acknowledged, not acknowledged)."""
        acks = self.driver.halt_all(self.ids, timeout=self.halt_timeout)
        self.driver.log.flush()
        return [m for m, ok in acks.items() if ok], [m for m, ok in acks.items() if not ok]

    def trip(self, reason: str, *, module: int | None = None,
             halted: tuple[list[int], list[int]] | None = None) -> SafetyError:
        """Halts every module (unless ``halted``, the result of a :meth:`halt_all` just sent, is
        given) and returns the :class:`SafetyError` to raise; a frame-log failure is named after
        the halt."""
        acked, not_halted = halted if halted is not None else self.halt_all()
        if self.driver.log.error is not None and "frame log" not in reason:
            reason = f"{reason.rstrip('.')}; the frame log failed: {self.driver.log.error}"
        t = None
        if self.t0_ns is not None:
            t = (self.driver.clock.now_ns() - self.t0_ns) * 1e-9
        err = SafetyError(reason, module=module, halted=acked, not_halted=not_halted, t=t)
        self.tripped = err
        return err

    @contextmanager
    def guarded(self) -> Iterator["SafetyGuard"]:
        """Turns module / bus errors into a halt of every module and a SafetyError, and halts
        every module on Ctrl-C (re-raised)."""
        try:
            yield self
        except SafetyError:
            raise
        except KeyboardInterrupt as e:  # Ctrl-C, and SIGTERM / SIGHUP (signals.Terminated)
            e.halted = self.halt_all()  # type: ignore[attr-defined]
            raise
        except ModuleError as e:
            raise self.trip(e.message, module=getattr(e, "module", None)) from e
        except CanError as e:
            raise self.trip(e.message) from e
        except Exception:  # anything else (a bug, a bad reference): stop the arm, then re-raise
            self.halt_all()
            raise
        finally:
            self.driver.log.flush()

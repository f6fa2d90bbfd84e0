"""Errors of the CAN layer. Each message names the module id (where one is at fault) and what
happened, e.g. ``module 3: no reply to SETMOVE FRAMP_EXT within 100 ms``."""

from __future__ import annotations

from typing import Any, Sequence

from ..errors import CubearmError


class CanError(CubearmError):
    """The bus itself failed: a frame could not be sent, an error frame arrived, the interface
    could not be opened. ``cause`` holds the python-can exception, if any."""

    cause: BaseException | None = None


class ModuleError(CubearmError):
    """A module did not answer, answered wrongly, or reports a fault.

    Attributes:
        module: the module id (1..31).
        state: the state word or short state byte last read from it, if any.
        request: a description of the request that failed, if any.
    """

    def __init__(self, module: int, message: str, **attrs: Any) -> None:
        attrs.setdefault("state", None)
        attrs.setdefault("request", None)
        super().__init__(f"module {module}: {message}", module=module, **attrs)


class SafetyError(CubearmError):
    """A safety rule stopped the arm. Every module was sent HALT before this was raised.

    Attributes:
        reason: what tripped the rule (one sentence).
        module: the module id at fault, or None (bus error, Ctrl-C, a bad command value).
        halted: module ids that acknowledged HALT.
        not_halted: module ids that did not (their watchdog stops them if it is enabled).
        t: time of the fault in seconds since the run started, if known.
    """

    def __init__(
        self,
        reason: str,
        *,
        module: int | None = None,
        halted: Sequence[int] = (),
        not_halted: Sequence[int] = (),
        t: float | None = None,
        **attrs: Any,
    ) -> None:
        parts = [reason.rstrip(".")]
        if halted or not_halted:
            h = ", ".join(str(m) for m in halted) or "none"
            parts.append(f"HALT acknowledged by module(s) {h}")
        if not_halted:
            n = ", ".join(str(m) for m in not_halted)
            parts.append(
                f"not acknowledged by module(s) {n} (an enabled watchdog stops them when its "
                "refresh stops)"
            )
        if t is not None:
            parts[0] = f"t = {t:.4f} s: {parts[0]}"
        super().__init__(
            "; ".join(parts),
            reason=reason,
            module=module,
            halted=list(halted),
            not_halted=list(not_halted),
            t=t,
            **attrs,
        )


class TrajectoryRefused(CubearmError):
    """A trajectory (or a start state) that must not move the arm: refused before the first
    motion command.

    Attributes:
        limit: what it breaks: ``"velocity"``, ``"acceleration"``, ``"jerk"``, ``"position"``,
            ``"torque"``, ``"module current"``, ``"current"``, ``"interval"``, ``"via-point"``,
            ``"collision"``, ``"robot"`` or ``"start"``.
        joint: the joint at fault (1-based), or None.
        t: the time of the worst violation, s, or None.
        value, bound: the offending value and its bound in SI units (None where not a number).
    """

    limit: str = ""
    joint: int | None = None
    t: float | None = None
    value: float | None = None
    bound: float | None = None


__all__ = ["CanError", "ModuleError", "SafetyError", "TrajectoryRefused"]

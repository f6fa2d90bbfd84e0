"""SIGTERM and SIGHUP stop a run the way Ctrl-C does.

``systemd``, ``docker stop``, ``timeout`` and a closed terminal send SIGTERM or SIGHUP, whose
default action kills the process at once: no HALT would reach the modules. Inside
:func:`halting_signals` both raise :class:`Terminated`, a ``KeyboardInterrupt``, so every path
that halts the arm on Ctrl-C halts it on them too; the command line exits with 128 + the signal
number (143 for SIGTERM, 129 for SIGHUP).
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from types import FrameType
from typing import Iterator

SIGNALS = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None)


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM or SIGHUP inside :func:`halting_signals`.

    Attributes:
        signum: the signal number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def exit_status(self) -> int:
        """128 + the signal number, as a shell reports a process the signal killed."""
        return 128 + self.signum


def _raise(signum: int, frame: FrameType | None) -> None:
    raise Terminated(signum)


@contextmanager
def halting_signals() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated` in the main thread.

    A signal whose handler the application set itself is left alone, and nothing changes outside
    the main thread (Python delivers signals only there). The previous handlers come back after.
    """
    saved: dict[int, object] = {}
    if threading.current_thread() is threading.main_thread():
        for s in SIGNALS:
            if signal.getsignal(s) in (signal.SIG_DFL, None):
                saved[s] = signal.signal(s, _raise)
    try:
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h)  # type: ignore[arg-type]


__all__ = ["Terminated", "halting_signals", "SIGNALS"]

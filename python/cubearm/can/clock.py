"""Clocks: the wall clock, and a simulated clock that makes a run against simulated modules
fast and deterministic.

The driver never calls ``time`` or ``bus.recv`` directly; it asks its clock for the time, to sleep
and to wait for a frame. :class:`RealClock` does that with ``time.perf_counter_ns`` and
``bus.recv(timeout)``. :class:`SimClock` keeps a virtual time in integer nanoseconds: waiting
for a frame runs the attached actors (the :class:`~cubearm.can.sim.SimulatedArm`, a
discrete-event simulation of the modules and the bus wire) and jumps the time to their next
event, so a 10 s control run over a python-can ``virtual`` bus takes well under a second and
gives the same frames and time stamps every time.

The virtual bus of python-can hands a sent frame to every other bus on the channel inside
``send()``; the simulated clock relies on that (the arm sees a frame at the virtual time it was
sent). Over a real or cross-process bus use :class:`RealClock` and run the arm in real time.
"""

from __future__ import annotations

import queue
import time
from typing import Any, Protocol


def poll(bus: Any) -> Any:
    """A frame waiting in ``bus``, or None, without blocking. For python-can's virtual bus
    this looks at its queue first (``recv(0)`` costs several microseconds even when empty)."""
    q = getattr(bus, "queue", None)
    if isinstance(q, queue.Queue) and q.empty():
        return None
    try:
        return bus.recv(0)
    except Exception:  # a closed bus, a CanError: nothing to read
        return None


class Actor(Protocol):
    """What a :class:`SimClock` drives."""

    def pump(self, t_ns: int) -> None:
        """Handle every frame and event up to virtual time ``t_ns``."""

    def next_event_ns(self) -> int | None:
        """Virtual time of the next scheduled event, or None."""


class Clock(Protocol):
    simulated: bool

    def now_ns(self) -> int: ...

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...

    def recv(self, bus: Any, timeout: float) -> Any: ...


class RealClock:
    """Wall-clock time (``time.perf_counter_ns``, monotonic) and blocking ``bus.recv``."""

    simulated = False

    def now_ns(self) -> int:
        return time.perf_counter_ns()

    def now(self) -> float:
        return time.perf_counter_ns() * 1e-9

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    def recv(self, bus: Any, timeout: float) -> Any:
        return bus.recv(timeout=max(0.0, timeout))


class SimClock:
    """Virtual time for in-process simulations: nothing waits for real.

    ``recv(bus, timeout)`` pumps the attached actors, returns a frame as soon as one is in the
    bus queue, else jumps to the actors' next event (or the deadline) and tries again.
    """

    simulated = True

    def __init__(self, start: float = 0.0) -> None:
        self._t = int(round(start * 1e9))
        self._actors: list[Actor] = []

    def attach(self, actor: Actor) -> None:
        self._actors.append(actor)
        actor.pump(self._t)

    def detach(self, actor: Actor) -> None:
        if actor in self._actors:
            self._actors.remove(actor)

    def now_ns(self) -> int:
        return self._t

    def now(self) -> float:
        return self._t * 1e-9

    def _pump(self) -> None:
        for a in self._actors:
            a.pump(self._t)

    def _next(self) -> int | None:
        ts = [t for t in (a.next_event_ns() for a in self._actors) if t is not None]
        return min(ts) if ts else None

    def advance_to(self, t_ns: int) -> None:
        """Runs every event up to ``t_ns`` and sets the time there."""
        self._pump()
        while True:
            nxt = self._next()
            if nxt is None or nxt > t_ns:
                break
            self._t = max(self._t, nxt)
            self._pump()
        self._t = max(self._t, t_ns)
        self._pump()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.advance_to(self._t + int(round(seconds * 1e9)))
        else:
            self._pump()

    def recv(self, bus: Any, timeout: float) -> Any:
        deadline = self._t + max(0, int(round(timeout * 1e9)))
        while True:
            self._pump()
            q = getattr(bus, "queue", None)
            msg = None if isinstance(q, queue.Queue) and q.empty() else bus.recv(0)
            if msg is not None:
                return msg
            nxt = self._next()
            if nxt is None or nxt > deadline:
                if self._t >= deadline:
                    return None
                self._t = deadline
                continue
            self._t = max(self._t, nxt)

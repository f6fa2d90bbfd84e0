"""Progress on long work (``cubearm batch``, ``identify``, ``demo``, ``plan``), drawn by rich.

Shown on stderr only when it is a terminal and ``--quiet`` was not given, so a pipe, a log file
or CI gets the command's output and nothing else. rich rather than tqdm: one library draws the
bars, the spinners and the batch's summary table, and its live display keeps ``print`` output
above the bar instead of tearing it.
"""

from __future__ import annotations

import os
import sys
import time
from contextlib import contextmanager
from typing import Any, Iterator, TextIO


def shown(quiet: bool = False, stream: TextIO | None = None) -> bool:
    """Whether progress is drawn: not ``quiet``, the stream (default stderr) is a terminal and
    ``TERM`` is not ``dumb``."""
    s = sys.stderr if stream is None else stream
    isatty = getattr(s, "isatty", None)
    return not quiet and bool(isatty and isatty()) and os.environ.get("TERM") != "dumb"


class Bar:
    """A counted task on a progress display (a no-op when progress is not shown)."""

    def __init__(self, progress: Any = None, task: Any = None) -> None:
        self._p, self._t = progress, task

    def advance(self, n: float = 1.0, **fields: Any) -> None:
        """Counts ``n`` more done; ``fields`` update the extra columns (e.g. ``ok``, ``error``)."""
        if self._p is not None:
            self._p.update(self._t, advance=n, **fields)

    def update(self, **fields: Any) -> None:
        """Changes the description, total, completed count or extra fields."""
        if self._p is not None:
            self._p.update(self._t, **fields)

    @contextmanager
    def paused(self) -> Iterator[None]:
        """Takes the display off the terminal for the block (e.g. around a prompt)."""
        if self._p is None:
            yield
            return
        self._p.stop()
        try:
            yield
        finally:
            self._p.start()


@contextmanager
def bar(description: str, total: float | None, quiet: bool = False, extra: str = "",
        counted: bool | None = None) -> Iterator[Bar]:
    """A progress bar over ``total`` steps on stderr (a spinner when ``total`` is None).

    Args:
        description: what is being done. total: the number of steps, or None when unknown.
        quiet: draw nothing. extra: a rich format string for more columns, e.g.
            ``"ok {task.fields[ok]}"`` (the fields ``ok`` and ``error`` start at 0).
        counted: draw the bar and the count (default: when ``total`` is given; True for a
            total given later with ``Bar.update(total=...)``).

    Example::

        with bar("planning", len(jobs)) as b:
            for j in jobs:
                run(j)
                b.advance()
    """
    if not shown(quiet):
        yield Bar()
        return
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    counted = total is not None if counted is None else counted
    columns: list[Any] = [SpinnerColumn(), TextColumn("{task.description}")]
    if counted:
        columns += [BarColumn(), MofNCompleteColumn()]
    if extra:
        columns.append(TextColumn(extra))
    columns.append(TimeElapsedColumn())
    if counted:
        columns.append(TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as p:
        yield Bar(p, p.add_task(description, total=total, ok=0, error=0))


class Stages:
    """Named stages of one long job, each timed; a bar over the stages on a terminal."""

    def __init__(self, bar: Bar) -> None:
        self._bar = bar
        self.timings: list[tuple[str, float]] = []

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Times the block as stage ``name`` and shows it as the current stage."""
        self._bar.update(description=name)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timings.append((name, time.perf_counter() - t0))
            self._bar.advance()


@contextmanager
def stages(total: int | None, quiet: bool = False) -> Iterator[Stages]:
    """A :class:`Stages` whose bar counts ``total`` stages (a spinner when None)."""
    with bar("starting", total, quiet) as b:
        yield Stages(b)

"""The frame log: every frame the driver sends or receives, time-stamped, as CSV.

Columns: ``t_ns`` (the driver's clock, integer nanoseconds), ``t_s`` (seconds since the log's
first record), ``dir`` (``tx`` / ``rx``), ``id`` (hex), ``dlc``, ``data`` (hex bytes), ``what``
(a human reading of the frame) and ``note`` (``skipped: ...``, ``timeout``, ``dry-run: not
sent``, ``stale``, ``error frame``, ``send failed: ...``).

The file is flushed after every frame (``flush="frame"``, the default) or at every
:meth:`FrameLog.end_cycle` (``flush="cycle"``), and always when the log is closed or a run
stops on a fault, so the file holds every frame up to the fault.

Writing the file never raises: a failed write (a full disk, a removed USB stick) must not stop
the HALT of the next module. The first failure is kept in :attr:`FrameLog.error`, the file is
given up (the records in memory go on), and the control loop stops the run on it after the
halt, naming the error.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from ..errors import InputError
from .protocol import Frame, describe


@dataclass(frozen=True)
class FrameRecord:
    """One logged frame."""

    t_ns: int
    direction: str
    can_id: int
    data: bytes
    note: str = ""

    @property
    def frame(self) -> Frame:
        return Frame(self.can_id, self.data)


class FrameLog:
    """Frames in memory (``keep=True``) and/or in a CSV file (``path``)."""

    COLUMNS = ("t_ns", "t_s", "dir", "id", "dlc", "data", "what", "note")

    def __init__(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        flush: str = "frame",
        keep: bool = True,
        describe_frames: bool = True,
    ) -> None:
        if flush not in ("frame", "cycle", "close"):
            raise InputError(f"flush must be 'frame', 'cycle' or 'close', got {flush!r}")
        self.path = Path(path) if path is not None else None
        self.flush_mode = flush
        self.keep = keep
        self.describe_frames = describe_frames
        self.records: list[FrameRecord] = []
        self.count = {"tx": 0, "rx": 0}
        self._t0: int | None = None
        self.error: OSError | None = None
        """The first failed write of the file (then no more are tried), or None."""
        self._file: io.TextIOWrapper | None = None
        self._csv: csv.writer | None = None  # type: ignore[valid-type]
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "w", encoding="utf-8", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(self.COLUMNS)
            self._file.flush()

    def record(self, t_ns: int, direction: str, frame: Frame, note: str = "") -> None:
        if self._t0 is None:
            self._t0 = t_ns
        self.count[direction] = self.count.get(direction, 0) + 1
        if self.keep:
            self.records.append(FrameRecord(t_ns, direction, frame.can_id, frame.data, note))
        if self._csv is not None and self._file is not None:
            try:
                self._write(t_ns, direction, frame, note)
            except OSError as e:
                self._give_up(e)

    def _write(self, t_ns: int, direction: str, frame: Frame, note: str) -> None:
        assert self._csv is not None and self._file is not None and self._t0 is not None
        self._csv.writerow(
            (
                t_ns,
                f"{(t_ns - self._t0) * 1e-9:.9f}",
                direction,
                f"0x{frame.can_id:03X}",
                frame.dlc,
                frame.data.hex(" "),
                describe(frame) if self.describe_frames else "",
                note,
            )
        )
        if self.flush_mode == "frame":
            self._file.flush()

    def tx(self, t_ns: int, frame: Frame, note: str = "") -> None:
        self.record(t_ns, "tx", frame, note)

    def rx(self, t_ns: int, frame: Frame, note: str = "") -> None:
        self.record(t_ns, "rx", frame, note)

    def end_cycle(self) -> None:
        """Flushes the file when ``flush="cycle"``."""
        if self.flush_mode == "cycle":
            self.flush()

    def _give_up(self, e: OSError) -> None:
        """Keeps the first write error and stops writing the file (closing it quietly)."""
        if self.error is None:
            self.error = e
        f, self._file, self._csv = self._file, None, None
        if f is not None:
            try:
                f.close()
            except OSError:
                pass

    def flush(self) -> None:
        if self._file is not None and not self._file.closed:
            try:
                self._file.flush()
            except OSError as e:
                self._give_up(e)

    def close(self) -> None:
        if self._file is not None and not self._file.closed:
            try:
                self._file.flush()
                self._file.close()
            except OSError as e:
                self._give_up(e)

    def __enter__(self) -> "FrameLog":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def frames(self, direction: str | None = None) -> list[FrameRecord]:
        """The kept records, optionally only ``"tx"`` or ``"rx"``."""
        return [r for r in self.records if direction is None or r.direction == direction]

    def __iter__(self) -> Iterator[FrameRecord]:
        return iter(self.records)

    def __len__(self) -> int:
        return sum(self.count.values())


def read_csv(path: str | os.PathLike[str]) -> list[FrameRecord]:
    """The records of a frame-log CSV file."""
    out = []
    with open(path, encoding="utf-8", newline="") as f:
        for row in csv.DictReader(f):
            out.append(
                FrameRecord(
                    int(row["t_ns"]),
                    row["dir"],
                    int(row["id"], 16),
                    bytes.fromhex(row["data"]),
                    row["note"],
                )
            )
    return out

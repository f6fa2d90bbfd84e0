"""The results folder of a batch, written as results arrive so that nothing finished is lost.

Layout::

    OUT/rows/KEY.parquet          one finished job's row (written after its trajectory file)
    OUT/trajectories/KEY.json     its trajectory (Trajectory.to_json, without wall-clock stats)
    OUT/results.parquet           the table of the last run's jobs, written at its end

Every file is written whole through a temporary file and a rename, and a row only after its
trajectory file, so a job is done exactly when its row file exists: a killed client or worker
leaves finished jobs done and the rest to do. One small Parquet file per job rather than one
growing file: a Parquet file is unreadable until its footer is written, and a later run reads
the row files as one dataset anyway.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from .._io import write_atomic
from .columns import SCHEMA
from .job import Outcome


def _parquet(table: pa.Table) -> bytes:
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return buf.getvalue()


def table(rows: Iterable[dict[str, Any]]) -> pa.Table:
    """The rows as a table with the results schema (:data:`cubearm.batch.columns.SCHEMA`)."""
    return pa.Table.from_pylist(list(rows), schema=SCHEMA)


class Store:
    """The results folder ``out`` (created if missing)."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.out = Path(out)
        self.rows = self.out / "rows"
        self.trajectories = self.out / "trajectories"
        for d in (self.rows, self.trajectories):
            d.mkdir(parents=True, exist_ok=True)

    def row_path(self, key: str) -> Path:
        return self.rows / f"{key}.parquet"

    def trajectory_path(self, key: str) -> Path:
        return self.trajectories / f"{key}.json"

    def done(self) -> set[str]:
        """The keys of every finished job in the folder."""
        return {p.name[: -len(".parquet")] for p in self.rows.iterdir()
                if p.name.endswith(".parquet") and not p.name.startswith(".")}

    def read(self, keys: Iterable[str]) -> dict[str, dict[str, Any]]:
        """The stored rows of ``keys`` (each must be done), by key."""
        paths = [str(self.row_path(k)) for k in keys]
        if not paths:
            return {}
        rows = pq.ParquetDataset(paths, schema=SCHEMA).read().to_pylist()
        return {r["key"]: r for r in rows}

    def write(self, outcome: Outcome) -> dict[str, Any]:
        """Stores a finished job: its trajectory file first, then its row (naming the file);
        returns the row as stored."""
        row = dict(outcome.row)
        key = row["key"]
        if outcome.trajectory is not None:
            write_atomic(self.trajectory_path(key), outcome.trajectory)
            row["trajectory"] = f"trajectories/{key}.json"
        write_atomic(self.row_path(key), _parquet(table([row])))
        return row

    def write_results(self, rows: Iterable[dict[str, Any]]) -> Path:
        """Writes ``results.parquet`` (whole or not at all) and returns its path."""
        return write_atomic(self.out / "results.parquet", _parquet(table(rows)))

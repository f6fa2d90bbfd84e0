"""The summary printed at the end of ``cubearm batch``: counts, a table, the failures."""

from __future__ import annotations

import sys
from collections import defaultdict
from typing import Any, TextIO

from .engine import BatchResult

#: Up to this many rows the table lists every job; beyond, one line per sweep point.
ROWS_LISTED = 40
FAILURES_LISTED = 10


def _num(v: Any, fmt: str) -> str:
    return "" if v is None else format(v, fmt)


def _short(text: str | None, n: int = 150) -> str:
    t = " ".join((text or "").split())
    return t if len(t) <= n else t[: n - 3] + "..."


def print_summary(result: BatchResult, file: TextIO | None = None) -> None:
    """Prints the counts, the results table (every job, or one line per sweep point for long
    batches) and the first failures with their messages."""
    from rich.console import Console
    from rich.table import Table

    f = sys.stdout if file is None else file
    con = Console(file=f, width=None if f.isatty() else 160, highlight=False, markup=False)
    rows = result.table.to_pylist()
    ok = sum(r["status"] == "ok" for r in rows)
    con.print(f"batch: {len(rows)} results, {ok} ok, {len(rows) - ok} error; {result.ran} run now, "
              f"{result.skipped} already done" + (f"; {len(result.lost)} not finished (rerun to finish them)"
                                                  if result.lost else "")
              + (" (interrupted)" if result.interrupted else ""))
    if rows:
        t = Table(show_edge=False, pad_edge=False)
        if len(rows) <= ROWS_LISTED:
            for c in ("task", "sweep", "status", "duration s", "peak A", "objective", "iterations", "job s"):
                t.add_column(c, justify="left" if c in ("task", "sweep", "status") else "right")
            for r in rows:
                status = r["status"] if r["status"] == "ok" else f"{r['error_type']}"
                t.add_row(r["task_name"] or r["task_path"], r["sweep"], status, _num(r["duration_s"], ".3f"),
                          _num(r["peak_current_A"], ".2f"), _num(r["objective"], ".2f"),
                          _num(r["iterations"], "d"), _num(r["time_total_s"], ".2f"))
        else:
            groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
            for r in rows:
                groups[r["sweep"]].append(r)
            for c in ("sweep", "jobs", "ok", "error", "mean duration s", "max duration s", "max peak A", "mean job s"):
                t.add_column(c, justify="left" if c == "sweep" else "right")
            for point, g in groups.items():
                good = [r for r in g if r["status"] == "ok"]
                dur = [r["duration_s"] for r in good]
                peak = [r["peak_current_A"] for r in good]
                secs = [r["time_total_s"] for r in g if r["time_total_s"] is not None]
                t.add_row(point, str(len(g)), str(len(good)), str(len(g) - len(good)),
                          _num(sum(dur) / len(dur) if dur else None, ".3f"), _num(max(dur) if dur else None, ".3f"),
                          _num(max(peak) if peak else None, ".2f"), _num(sum(secs) / len(secs) if secs else None, ".2f"))
        con.print(t)
    bad = [r for r in rows if r["status"] != "ok"]
    for r in bad[:FAILURES_LISTED]:
        con.print(f"error: {r['task_path']} {r['sweep']}: {r['error_type']}: {_short(r['error_message'])}")
    if len(bad) > FAILURES_LISTED:
        con.print(f"... and {len(bad) - FAILURES_LISTED} more errors (status = 'error' in results.parquet)")
    for lo in result.lost:
        con.print(f"not finished: {lo.path} {lo.point or ''}: {lo.reason}")
    if result.results is not None:
        con.print(f"results: {result.results} (trajectories in {result.out / 'trajectories'}/)")

"""Progress on long work: drawn on stderr when it is a terminal (a pseudo-terminal here), never
when it is piped or with --quiet; stdout carries the same output either way."""

from __future__ import annotations

import io
import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import pytest

from cubearm.progress import bar, shown, stages

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pick_place.toml"


def test_shown_only_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    primary, secondary = pty.openpty()
    with os.fdopen(secondary, "w") as tty:
        monkeypatch.setenv("TERM", "xterm")
        assert shown(stream=tty)
        assert not shown(quiet=True, stream=tty)
        assert not shown(stream=io.StringIO())
        monkeypatch.setenv("TERM", "dumb")
        assert not shown(stream=tty)
    os.close(primary)


def test_stages_time_each_stage_without_a_terminal() -> None:
    with stages(2) as st:
        with st.stage("one"):
            pass
        with st.stage("two"):
            pass
    assert [n for n, _ in st.timings] == ["one", "two"] and all(dt >= 0 for _, dt in st.timings)
    with bar("nothing drawn", 3) as b:  # not a terminal: a no-op that takes the same calls
        b.advance(ok=1)
        b.update(description="x", total=4)
        with b.paused():
            pass


def _run_on_a_terminal(args: list[str]) -> tuple[int, str, str]:
    """Runs the command with stderr on a pseudo-terminal (stdout piped); returns the status, stdout
    and everything drawn on the terminal."""
    primary, secondary = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "cubearm.cli", *args], stdout=subprocess.PIPE, stderr=secondary,
                         env={**os.environ, "TERM": "xterm", "COLUMNS": "120"})
    os.close(secondary)
    drawn = b""
    while True:
        r, _, _ = select.select([primary], [], [], 60)
        if not r:
            break
        try:
            chunk = os.read(primary, 65536)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        drawn += chunk
    out = p.stdout.read().decode() if p.stdout else ""
    os.close(primary)
    return p.wait(), out, drawn.decode(errors="replace")


@pytest.mark.parametrize("quiet", [False, True])
def test_plan_shows_progress_on_a_terminal(tmp_path: Path, quiet: bool) -> None:
    args = ["plan", str(EXAMPLE), "--out", str(tmp_path)] + (["--quiet"] if quiet else [])
    status, out, drawn = _run_on_a_terminal(args)
    assert status == 0 and "pick and place: 6 Cartesian targets" in out
    if quiet:
        assert drawn == ""
    else:
        assert "planning pick and place" in drawn
    # piped: tests/test_batch.py and tests/test_view3d.py run the commands with stderr captured


def test_batch_shows_its_count_on_a_terminal(tmp_path: Path) -> None:
    status, out, drawn = _run_on_a_terminal(["batch", str(EXAMPLE), "--serial", "--out", str(tmp_path),
                                             "--sweep", "kT=5,10"])
    assert status == 0 and "batch: 2 results, 2 ok, 0 error; 2 run now" in out
    assert "planning" in drawn and "/2" in drawn and "ok " in drawn

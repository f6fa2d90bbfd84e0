"""Batch planning on Dask: a real scheduler and two workers (one killed mid-run) give exactly the
serial run's results; reruns skip; failures are recorded; sweeps expand; the LocalCluster
default. The oracle of every number is the public API called directly (plan_task, check) and the
serial run: the batch must add nothing and lose nothing."""

from __future__ import annotations

import json
import math
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

import cubearm
from cubearm.batch import RESULT_COLUMNS, expand, plan_many
from cubearm.errors import InputError
from cubearm.task import load_task

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SWEEP = {"kT": [1.0, 10.0], "current_limit": [25.0, 30.0]}


def _tasks(tmp: Path) -> list[Path]:
    """Two good task files, one with an unreachable target, one malformed."""
    good = EXAMPLES / "pick_place.toml"
    near = EXAMPLES / "near_limits.toml"
    text = good.read_text(encoding="utf-8")
    far = tmp / "unreachable.toml"
    far.write_text(text.replace("position = [0.5, 0.0, -0.07]", "position = [2.5, 0.0, -0.07]", 1), encoding="utf-8")
    bad = tmp / "malformed.toml"
    bad.write_text(text.replace("kJ = 1.0", "kJ = 1.0\nkX = 2.0", 1), encoding="utf-8")
    return [good, near, far, bad]


def _rows(table: Any) -> dict[tuple[str, str], dict[str, Any]]:
    return {(Path(r["task_path"]).name, r["sweep"]): r for r in table.to_pylist()}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b)


def _assert_equal_runs(a: Any, b: Any) -> None:
    """Equal result columns and byte-equal trajectory files of two BatchResults."""
    ra, rb, out_a, out_b = _rows(a.table), _rows(b.table), a.out, b.out
    assert ra.keys() == rb.keys() and len(ra) == 16
    for k in ra:
        for c in RESULT_COLUMNS:
            if c == "task_path":
                continue
            assert _same(ra[k][c], rb[k][c]), (k, c, ra[k][c], rb[k][c])
        if ra[k]["trajectory"] is not None:
            assert (out_a / ra[k]["trajectory"]).read_bytes() == (out_b / rb[k]["trajectory"]).read_bytes(), k


class _Proc:
    """A child process whose stderr lines are collected, to wait for its ready line."""

    def __init__(self, args: list[str], env: dict[str, str] | None = None) -> None:
        self.p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                  env={**os.environ, **(env or {})})
        self.lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.p.stderr is not None
        for line in self.p.stderr:
            self.lines.put(line)

    def wait_for(self, pattern: str, timeout: float = 60.0) -> re.Match[str]:
        end = time.monotonic() + timeout
        seen = []
        while time.monotonic() < end:
            try:
                line = self.lines.get(timeout=max(end - time.monotonic(), 0.01))
            except queue.Empty:
                break
            seen.append(line)
            m = re.search(pattern, line)
            if m:
                return m
        raise AssertionError(f"no line matching {pattern!r} within {timeout} s; got:\n{''.join(seen)}")

    def stop(self) -> None:
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[Path], Any]:
    tmp = tmp_path_factory.mktemp("serial")
    tasks = _tasks(tmp)
    r = plan_many(tasks, "serial", SWEEP, tmp / "out")
    assert r.ran == 16 and r.skipped == 0 and not r.lost
    assert pq.read_table(r.results).equals(r.table)
    return tasks, r


def test_serial_rows_equal_the_public_api(serial: tuple[list[Path], Any]) -> None:
    tasks, ref = serial
    rows, out = _rows(ref.table), ref.out
    for point in expand(SWEEP):
        task = load_task(tasks[0])
        direct = cubearm.plan_task(None, task, **point)
        check = direct.trajectory.check(1000.0)
        r = rows[("pick_place.toml", f'{{"current_limit":{point["current_limit"]},"kT":{point["kT"]}}}')]
        assert r["status"] == "ok" and r["task_name"] == "pick and place"
        assert (r["kT"], r["current_limit"], r["kJ"]) == (point["kT"], point["current_limit"], 1.0)
        assert r["duration_s"] == direct.trajectory.duration
        assert r["objective"] == direct.trajectory.objective
        assert r["peak_current_A"] == check["max_current"]
        assert r["max_ratio_jerk"] == max(check["jerk"])
        assert r["iterations"] == direct.trajectory.stats["iterations"]
        assert r["collision_ok"] is True and r["collision_samples"] == direct.collision.samples
        traj = cubearm.Trajectory.from_json((out / r["trajectory"]).read_text(encoding="utf-8"))
        assert np.array_equal(traj.h, direct.trajectory.h)
        assert "wall_time_s" not in traj.stats and traj.stats["iterations"] == r["iterations"]
        assert r["time_plan_s"] > 0 and r["time_total_s"] >= r["time_plan_s"]


def test_failures_are_recorded(serial: tuple[list[Path], Any]) -> None:
    rows = _rows(serial[1].table)
    for point in expand(SWEEP):
        s = f'{{"current_limit":{point["current_limit"]},"kT":{point["kT"]}}}'
        far, bad = rows[("unreachable.toml", s)], rows[("malformed.toml", s)]
        assert (far["status"], far["error_type"]) == ("error", "TargetError")
        assert "target 2 ('pick') is unreachable" in far["error_message"]
        assert far["trajectory"] is None and far["traceback"] is None
        assert (bad["status"], bad["error_type"]) == ("error", "TaskError")
        assert bad["error_message"].endswith("planner.kX: unknown key; known: " + ", ".join(sorted(
            {"kT", "kJ", "current_limit", "current_mode", "solver", "abs_torque", "method", "knots",
             "velocity_deg_s", "acceleration_deg_s2", "jerk_deg_s3"})))
        assert bad["task_name"] is None and bad["kT"] == point["kT"]


def test_infeasible_plan_is_recorded(tmp_path: Path) -> None:
    text = (EXAMPLES / "near_limits.toml").read_text(encoding="utf-8")
    weak = tmp_path / "weak.toml"
    weak.write_text(text.replace("current_limit = 25.0", "current_limit = 3.0", 1), encoding="utf-8")
    row = plan_many([weak], "serial", out=tmp_path / "out").table.to_pylist()[0]
    assert (row["status"], row["error_type"], row["current_limit"]) == ("error", "PlanningError", 3.0)
    try:  # the same error as the direct call
        cubearm.plan_task(None, load_task(weak))
    except cubearm.PlanningError as e:
        assert row["error_message"] == str(e)
    else:
        raise AssertionError("3 A is below the holding current: the direct call must fail too")


def test_dask_scheduler_and_two_workers_one_killed(serial: tuple[list[Path], Any], tmp_path: Path) -> None:
    from distributed import Client

    tasks, ref = serial
    env = {"RAYON_NUM_THREADS": "1", "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
           "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "1s"}  # as cubearm.batch.engine's docstring says
    sched = _Proc([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"])
    workers: list[_Proc] = []
    try:
        addr = sched.wait_for(r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)").group(1)
        for name in ("w1", "w2"):
            w = _Proc([sys.executable, "-m", "dask", "worker", addr, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                       "--host", "127.0.0.1", "--name", name], env)
            w.wait_for(r"Registered to:")
            workers.append(w)
        killed: dict[str, Any] = {}
        with Client(addr) as client:
            names = {a: info["name"] for a, info in client.scheduler_info(n_workers=-1)["workers"].items()}
            pids = {names[a]: pid for a, pid in client.run(os.getpid).items()}

            def kill_one(row: dict[str, Any]) -> None:
                if killed:
                    return
                busy = {names[a]: ks for a, ks in client.processing().items() if ks}
                if not busy:
                    return
                name = sorted(busy)[0]
                w = workers[["w1", "w2"].index(name)]
                assert w.p.pid == pids[name]
                os.kill(w.p.pid, signal.SIGKILL)
                w.p.wait(10)
                killed.update(name=name, processing=busy[name], after=row["key"])

            r = plan_many(tasks, client, SWEEP, tmp_path / "out", on_result=kill_one)
        assert killed and killed["processing"], "no worker was busy when the first result came"
        assert r.ran == 16 and r.skipped == 0 and not r.lost, r.lost
        survivor = "w2" if killed["name"] == "w1" else "w1"
        by_worker = {row["worker"].split(":")[1] for row in r.table.to_pylist()}
        assert str(pids[survivor]) in by_worker
        _assert_equal_runs(ref, r)
    finally:
        for w in workers:
            w.stop()
        sched.stop()


def test_rerun_skips_what_is_done(serial: tuple[list[Path], Any]) -> None:
    tasks, out = serial[0], serial[1].out
    before = {p.name: p.stat().st_mtime_ns for p in (out / "rows").iterdir()}
    assert len(before) == 16
    ran: list[str] = []
    r = plan_many(tasks, "serial", SWEEP, out, on_result=lambda row: ran.append(row["key"]))
    assert (r.ran, r.skipped, ran) == (0, 16, [])
    assert {p.name: p.stat().st_mtime_ns for p in (out / "rows").iterdir()} == before
    assert len(r.table) == 16 and r.count("ok") == 8 and r.count("error") == 8
    # a new sweep point runs only the new jobs; retry_errors reruns the failed ones
    r2 = plan_many(tasks[:1], "serial", {"kT": [10.0], "current_limit": [30.0, 35.0]}, out)
    assert (r2.ran, r2.skipped) == (1, 1)
    r3 = plan_many(tasks[2:], "serial", {"kT": [10.0]}, out, retry_errors=True)
    assert (r3.ran, r3.skipped) == (2, 0)


def test_killed_client_keeps_what_was_finished(tmp_path: Path) -> None:
    good = EXAMPLES / "pick_place.toml"
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cubearm.cli", "batch", str(good), "--serial", "--quiet", "--out", str(out),
           "--sweep", "kT=1,2,3,4,5,6,7,8"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    rows = out / "rows"
    end = time.monotonic() + 120
    while time.monotonic() < end and not (rows.is_dir() and any(f.suffix == ".parquet" for f in rows.iterdir())):
        assert p.poll() is None, p.stderr.read() if p.stderr else ""
        time.sleep(0.02)
    p.kill()
    p.wait()
    kept = {f.name for f in rows.iterdir() if f.suffix == ".parquet" and not f.name.startswith(".")}
    assert 1 <= len(kept) < 8
    for f in kept:  # each kept row is whole and its trajectory file is there
        row = pq.read_table(rows / f).to_pylist()[0]
        assert row["status"] == "ok" and (out / row["trajectory"]).is_file()
    q = subprocess.run(cmd, capture_output=True, text=True)
    assert q.returncode == 0, q.stderr
    assert f"batch: 8 results, 8 ok, 0 error; {8 - len(kept)} run now, {len(kept)} already done" in q.stdout


def test_local_cluster_default(serial: tuple[list[Path], Any], tmp_path: Path) -> None:
    tasks, ref = serial
    r = plan_many(tasks, sweep=SWEEP, out=tmp_path / "out", workers=2)
    assert r.ran == 16 and not r.lost
    assert len({row["worker"] for row in r.table.to_pylist()}) == 2  # both worker processes ran jobs
    _assert_equal_runs(ref, r)


def test_sweep_expansion() -> None:
    pts = expand({"kT": ["1", 10], "current_limit": [20, "off"], "current_mode": ["dense"]})
    assert pts == [{"kT": 1.0, "current_limit": 20.0, "current_mode": "dense"},
                   {"kT": 1.0, "current_limit": None, "current_mode": "dense"},
                   {"kT": 10.0, "current_limit": 20.0, "current_mode": "dense"},
                   {"kT": 10.0, "current_limit": None, "current_mode": "dense"}]
    assert expand(None) == [{}]
    assert expand([{"kJ": 2}, {"abs_torque": "false"}]) == [{"kJ": 2.0}, {"abs_torque": False}]
    for bad, needle in [({"kt": [1]}, "unknown key 'kt'; known: kT, kJ"), ({"kT": [-1]}, "sweep kT: expected a number >= 0"),
                        ({"current_limit": [0]}, "a number of A > 0, or off"), ({"kT": []}, "non-empty list"),
                        ({"solver": ["ipopt"]}, "slsqp or trust-constr"), ([{"kT": 1}, {"kT": 1.0}], "given twice")]:
        with pytest.raises(InputError, match=re.escape(needle)):
            expand(bad)


def test_cli_batch_summary_and_errors(serial: tuple[list[Path], Any], tmp_path: Path) -> None:
    tasks, out = serial[0], serial[1].out
    p = subprocess.run([sys.executable, "-m", "cubearm.cli", "batch", *map(str, tasks), "--out", str(out), "--serial",
                        "--sweep", "kT=1,10", "current_limit=25,30"], capture_output=True, text=True)
    assert p.returncode == 1, p.stderr  # some jobs failed
    assert p.stderr == ""  # no progress bar when piped
    assert "batch: 16 results, 8 ok, 8 error; 0 run now, 16 already done" in p.stdout, p.stdout
    assert "unreachable.toml" in p.stdout and "TargetError" in p.stdout
    bad = subprocess.run([sys.executable, "-m", "cubearm.cli", "batch", str(tasks[0]), "--sweep", "kT=x",
                          "--out", str(tmp_path)], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.strip() == \
        "cubearm: error: sweep kT: expected a number >= 0 (weight of the total time), got 'x'"


def test_collision_is_recorded_with_its_trajectory(tmp_path: Path) -> None:
    # a post in the arm's way in the middle of its longest move (as in tests/test_view3d.py)
    text = (EXAMPLES / "pick_place.toml").read_text(encoding="utf-8")
    traj = cubearm.plan_task(None, load_task(EXAMPLES / "pick_place.toml")).trajectory
    seg = int(np.argmax(np.diff(traj.via_times)))
    boxes = traj.robot.boxes(traj.sample(float(traj.via_times[seg:seg + 2].mean()))[0])
    c = boxes.center[boxes.body.index("link4")]
    hit = tmp_path / "hit.toml"
    hit.write_text(text + f'\n[[environment.box]]\nname = "post"\ncenter = [{float(c[0])!r}, {float(c[1])!r}, '
                   f'{float(c[2])!r}]\nsize = [0.05, 0.05, 0.05]\n', encoding="utf-8")
    r = plan_many([hit], "serial", out=tmp_path / "out")
    row = r.table.to_pylist()[0]
    with pytest.raises(cubearm.TrajectoryCollisionError) as e:
        cubearm.plan_task(None, load_task(hit))
    assert (row["status"], row["error_type"], row["error_message"]) == ("error", "TrajectoryCollisionError", str(e.value))
    assert row["collision_ok"] is False and row["collision_t_s"] == e.value.t
    assert row["collision_pair"] == str(e.value.pair) and "env box 3" in row["collision_pair"]
    saved = cubearm.Trajectory.from_json((r.out / row["trajectory"]).read_text(encoding="utf-8"))
    assert np.array_equal(saved.h, e.value.plan.trajectory.h)  # the colliding trajectory, to look at


def test_summary_of_a_long_batch_groups_by_sweep_point(serial: tuple[list[Path], Any]) -> None:
    import io

    from cubearm.batch import BatchResult
    from cubearm.batch.store import table
    from cubearm.batch.summary import print_summary

    rows = serial[1].table.to_pylist() * 3  # 48 rows: more than are listed one by one
    buf = io.StringIO()
    print_summary(BatchResult(out=serial[1].out, table=table(rows), ran=0, skipped=48), buf)
    text = buf.getvalue()
    assert text.startswith("batch: 48 results, 24 ok, 24 error; 0 run now, 48 already done\n")
    for point in expand(SWEEP):
        line = next(ln for ln in text.splitlines() if ln.startswith(json.dumps(point, separators=(",", ":"),
                                                                                sort_keys=True)))
        assert [c for c in line.split() if c != "│"][1:4] == ["12", "6", "6"]  # jobs, ok, error
    assert text.count("error: ") == 10 and "... and 14 more errors" in text


def test_key_changes_with_the_build(monkeypatch: pytest.MonkeyPatch) -> None:
    """A result cached by one build is not reused by another with the same version string: the
    key includes the fingerprint of the native module and the package sources."""
    from cubearm.batch import job as job_mod
    from cubearm._build import fingerprint

    j = job_mod.Job(path="t.toml", text="[task]\n")
    a = j.key
    assert len(fingerprint()) == 64 and fingerprint() == fingerprint()
    monkeypatch.setattr(job_mod, "fingerprint", lambda: "0" * 64)
    assert j.key != a

"""Batch planning throughput on Dask: ``python bench/batch.py [--quick]``.

Not a test. Plans the pick-and-place example (``examples/pick_place.toml``: 6 Cartesian targets,
8 via-points, IK, plan at 25 A, collision check, 1 kHz dense check) at ``--jobs`` sweep points
(kT spread over 1 .. 20, every job distinct), and measures:

  * the single-process rate: the same jobs one after another (``plan_many(..., "serial")``) in a
    child process with the workers' environment (one thread: ``RAYON_NUM_THREADS=1`` and one BLAS
    thread), after one warm-up job, jobs per second;
  * the throughput of ``plan_many`` on a ``LocalCluster`` of one single-threaded worker process
    per core (the default of ``cubearm batch``), each worker warmed up first, from the first
    submission to the last row written, jobs per second; the cluster's start-up is printed apart;
  * the ratio throughput / (cores x single-process rate) (target >= 0.8);
  * the engine's overhead per job: (wall x workers - the jobs' own time on the workers) / jobs,
    i.e. the time a worker slot spends per job on anything but planning (scheduling, transfer,
    the client writing the row and trajectory files); and, apart, Dask's round trip of an empty
    task and the time of writing one job's files;
  * the CPU time per job of the single process and of the whole cluster (worker processes, and
    this process: scheduler, nannies, client), whose ratio is what the throughput ratio would be
    on free cores: on a machine busy with other work the wall-clock ratio measures that work.

``--quick`` (CI) runs 6 jobs and checks only that every job succeeded (a ratio over six jobs on a
busy machine says little); the full run (48 jobs) also exits with status 1 when the ratio misses
the target. Times depend on the machine and its load (printed).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

import cubearm
from cubearm.batch import plan_many
from cubearm.batch.engine import QUIET_CONFIG, WORKER_ENV, _cores

TASK = Path(__file__).resolve().parent.parent / "examples" / "pick_place.toml"
TARGET = 0.8
WARM_UP = {"kT": 0.5}


def points(n: int) -> list[dict[str, float]]:
    return [{"kT": float(k)} for k in np.linspace(1.0, 20.0, n)]


def serial_child(n: int) -> None:
    """The single-process measurement (run in a child with the workers' environment)."""
    with tempfile.TemporaryDirectory() as tmp:
        plan_many([TASK], "serial", [WARM_UP], Path(tmp) / "warm")
        t0, c0 = time.perf_counter(), time.process_time()
        r = plan_many([TASK], "serial", points(n), Path(tmp) / "out")
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(json.dumps({"wall": wall, "cpu": cpu, "ok": r.count("ok"), "n": len(r.table)}))


def _warm(task: str) -> float:
    """On a worker: imports and one plan, so the timed jobs find everything loaded."""
    from cubearm.batch.job import make_job, run_job

    t0 = time.perf_counter()
    run_job(make_job(task, WARM_UP))
    return time.perf_counter() - t0


def _noop(i: int) -> int:
    return i


def _cpu(procs: list[psutil.Process]) -> float:
    """User + system CPU time of the processes, s."""
    return sum(t.user + t.system for t in (p.cpu_times() for p in procs))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 jobs, no target check (CI)")
    ap.add_argument("--jobs", type=int, default=None, help="jobs (default 48, 6 with --quick)")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: the cores)")
    ap.add_argument("--serial-child", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serial_child is not None:
        serial_child(args.serial_child)
        return 0
    n = args.jobs or (6 if args.quick else 48)
    cores = args.workers or _cores()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"cubearm {cubearm.__version__}, Python {platform.python_version()}, {platform.machine()}, {_cores()} cores, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"{n} jobs: {TASK.name} at kT = 1 .. 20 (25 A), IK + plan + collision check + 1 kHz dense check\n")

    child = subprocess.run([sys.executable, __file__, "--serial-child", str(n)], capture_output=True, text=True,
                           env={**os.environ, **WORKER_ENV}, check=True)
    s = json.loads(child.stdout.strip().splitlines()[-1])
    single = s["n"] / s["wall"]

    import dask
    from distributed import Client, LocalCluster, as_completed

    t0 = time.perf_counter()
    with dask.config.set(QUIET_CONFIG):  # as plan_many's own cluster
        cluster = LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=40, env=WORKER_ENV)
    client = Client(cluster)
    start_up = time.perf_counter() - t0
    try:
        client.run(_warm, str(TASK))
        procs = [psutil.Process()] + [psutil.Process(p) for p in client.run(os.getpid).values()]
        rows: list[dict[str, object]] = []
        with tempfile.TemporaryDirectory() as tmp:
            # the client's side first: writing one job's files (the first write also imports what
            # pyarrow needs, about 0.6 s once)
            from cubearm.batch.job import make_job, run_job
            from cubearm.batch.store import Store

            outcome = run_job(make_job(TASK, {"kT": 21.0}))
            store = Store(Path(tmp) / "write")
            store.write(outcome)
            t1 = time.perf_counter()
            for _ in range(20):
                store.write(outcome)
            write_ms = 1e3 * (time.perf_counter() - t1) / 20
            c0 = _cpu(procs)
            t0 = time.perf_counter()
            r = plan_many([TASK], client, points(n), Path(tmp) / "out", on_result=rows.append)
            wall = time.perf_counter() - t0
            cluster_cpu = _cpu(procs) - c0
        t1 = time.perf_counter()
        empty = 200
        for f in as_completed(client.map(_noop, range(empty), pure=False)):
            f.result()
        round_trip_ms = 1e3 * (time.perf_counter() - t1) / empty
    finally:
        client.close()
        cluster.close()
    busy = sum(float(x["time_total_s"]) for x in rows)  # type: ignore[arg-type]
    throughput = len(rows) / wall
    ratio = throughput / (cores * single)
    overhead_ms = 1e3 * (wall * cores - busy) / max(len(rows), 1)
    print(f"{'':<46}{'jobs/s':>9}{'wall s':>9}")
    print(f"{'single process (1 thread)':<46}{single:>9.2f}{s['wall']:>9.2f}")
    print(f"{f'LocalCluster, {cores} workers x 1 thread':<46}{throughput:>9.2f}{wall:>9.2f}")
    cpu_ratio = (s["cpu"] / s["n"]) / (cluster_cpu / len(rows))
    print(f"\nthroughput / (cores x single-process rate): {ratio:.3f} (target >= {TARGET})")
    print(f"CPU per job: single process {1e3 * s['cpu'] / s['n']:.1f} ms, cluster {1e3 * cluster_cpu / len(rows):.1f} ms "
          f"(workers, scheduler, nannies and client): the ratio on {cores} free cores would be about {cpu_ratio:.3f}")
    print(f"engine overhead per job: {overhead_ms:.1f} ms of a worker slot (mean job on a worker "
          f"{1e3 * busy / max(len(rows), 1):.1f} ms); Dask round trip of an empty task {round_trip_ms:.2f} ms; "
          f"writing one job's row and trajectory {write_ms:.2f} ms")
    print(f"cluster start-up {start_up:.2f} s (not in the throughput)")
    bad = (r.count("ok") != n) or (s["ok"] != n)
    if bad:
        print(f"FAILED: {r.count('ok')} of {n} cluster jobs and {s['ok']} of {n} serial jobs ok")
        return 1
    if not args.quick and ratio < TARGET:
        print("target missed")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

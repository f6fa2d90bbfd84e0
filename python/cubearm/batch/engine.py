"""Plans many task files, over sweeps of planner settings, on Dask distributed.

Dask's futures API rather than a process pool of our own: the same code runs on a
:class:`distributed.LocalCluster` of worker processes (the default, nothing to start) and on a
cluster of many machines (``dask scheduler`` and ``dask worker`` processes), and Dask already
reschedules the jobs of a worker that dies (up to ``distributed.scheduler.allowed-failures``
times, 3 by default) and balances the load. The client writes each result as it arrives
(:mod:`cubearm.batch.store`), so workers need no shared file system.

Workers should run one job at a time each, single-threaded (the planner's batches otherwise
spread over every core of the machine in every worker), and with Dask's periodic monitors slowed
(:data:`QUIET_CONFIG`: its sampling profiler walks the worker's stacks every 10 ms, its event-loop
check runs every 20 ms; measured on 2 cores, idle, 0.46 -> 0.10 s of CPU per 5 s for a scheduler
and two workers, about 12 % of a job's CPU time at 4 pick-and-place jobs a second)::

    dask scheduler --port 8786
    export RAYON_NUM_THREADS=1 DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False \
           DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL=1s
    dask worker tcp://HOST:8786 --nthreads 1 --nworkers 4     # on each machine, one per core
    cubearm batch tasks/*.toml --out results/ --scheduler tcp://HOST:8786

The LocalCluster of the default is started so.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import pyarrow as pa

from ..errors import CubearmError, InputError
from ..progress import bar
from .job import CHECK_RATE_HZ, Job, Outcome, make_job, run_job, run_jobs
from .store import Store, table
from .sweep import Point, expand

#: Environment of the LocalCluster's workers: one thread each (see the module's docstring).
WORKER_ENV = {"RAYON_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}
#: Dask settings of the LocalCluster: its periodic monitors slowed (see the module's docstring).
QUIET_CONFIG = {
    "distributed.worker.profile.enabled": False,  # the sampling profiler, every 10 ms
    "distributed.admin.tick.interval": "1s",  # the event loop's blockage check, every 20 ms
    "distributed.admin.system-monitor.interval": "2s",  # CPU, memory, network use, every 0.5 s
    "distributed.worker.memory.monitor-interval": "1s",  # the worker's memory, every 0.1 s
}


#: Most jobs in one Dask task. A task costs the cluster a few ms of CPU (scheduling, transfer,
#: the worker's bookkeeping) besides the job: measured on 2 cores with 48 pick-and-place jobs of
#: ~50 ms, one job per task gave 67.3 ms of cluster CPU per job against 50.7 ms in one process
#: (throughput ratio 0.711). Chunks of jobs amortise it; about eight chunks per worker keep the
#: load balanced at the end of a batch (same 48 jobs, chunks of 3: ratio 0.832, 0.92 by CPU).
MAX_CHUNK = 16
CHUNKS_PER_WORKER = 8


def chunks(jobs: Sequence[Job], workers: int) -> list[list[Job]]:
    """``jobs`` in consecutive chunks of equal size (the last may be shorter): about
    :data:`CHUNKS_PER_WORKER` per worker, at most :data:`MAX_CHUNK` jobs each."""
    size = max(1, min(MAX_CHUNK, -(-len(jobs) // (CHUNKS_PER_WORKER * max(workers, 1)))))
    return [list(jobs[i:i + size]) for i in range(0, len(jobs), size)]


@dataclass
class Lost:
    """A job that did not finish (its worker died too often, or the run was interrupted): it
    has no row, and the next run with the same ``out`` runs it."""

    path: str
    point: Point
    reason: str


@dataclass
class BatchResult:
    """The outcome of :func:`plan_many`.

    Attributes:
        out: the results folder. table: one row per task file and sweep point that finished
            (before or now), in the order asked (columns: :mod:`cubearm.batch.columns`).
        ran: jobs run now. skipped: jobs already done in ``out``. lost: jobs that did not
            finish. results: the path of ``results.parquet``. interrupted: the run was stopped.
    """

    out: Path
    table: pa.Table
    ran: int
    skipped: int
    lost: list[Lost] = field(default_factory=list)
    results: Path | None = None
    interrupted: bool = False

    def count(self, status: str) -> int:
        """Number of rows with that status (``ok`` or ``error``)."""
        return sum(1 for s in self.table.column("status").to_pylist() if s == status)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def plan_many(
    tasks: Iterable[str | os.PathLike[str]],
    client: Any = None,
    sweep: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]] | None = None,
    out: str | os.PathLike[str] = "results",
    *,
    workers: int | None = None,
    retry_errors: bool = False,
    quiet: bool = True,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    rate_hz: float = CHECK_RATE_HZ,
) -> BatchResult:
    """Plans every task file at every sweep point: task -> IK -> plan -> collision check ->
    dense check of every limit, one job per pair, and keeps the results in ``out``.

    Args:
        tasks: task files (TOML).
        client: where the jobs run: None (a LocalCluster of ``workers`` processes, started and
            stopped here), a scheduler address (``"tcp://HOST:8786"``), a
            :class:`distributed.Client`, or ``"serial"`` (one after another in this process,
            no Dask: the reference run).
        sweep: planner settings to vary (see :func:`cubearm.batch.sweep.expand`): ``{key:
            [values]}`` or a list of points; None plans each task with its file's settings.
        out: the results folder (see :mod:`cubearm.batch.store`). Jobs done there already
            (same task and robot content, point and settings) are skipped.
        workers: worker processes of the default LocalCluster (default: this machine's cores).
        retry_errors: run again the jobs whose stored row is an error.
        quiet: no progress bar (it is drawn on stderr only when that is a terminal anyway).
        on_result: called with each new row as it is stored, in the client's thread.
        rate_hz: rate of the dense check, Hz.

    Returns:
        A :class:`BatchResult`; ``results.parquet`` in ``out`` holds its table.

    Raises:
        InputError: a bad sweep, ``workers`` or ``client``. A task that fails (a malformed or
        missing file, an unreachable target, a collision, no feasible plan) raises nothing: its
        row has ``status = "error"`` with the error's type and message.

    Example::

        >>> from cubearm.batch import plan_many                             # doctest: +SKIP
        >>> r = plan_many(["cell.toml"], sweep={"current_limit": [20, 25]}, out="results")
        >>> r.table.select(["current_limit", "status", "duration_s"]).to_pylist()
    """
    _check_client(client)
    points = expand(sweep)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers: expected an integer >= 1, got {workers!r}")
    paths = [os.fspath(t) for t in tasks]
    if not paths:
        raise InputError("tasks: give at least one task file")
    store = Store(out)
    asked = [make_job(p, pt, rate_hz) for p in paths for pt in points]
    done = store.done()
    stored = store.read(sorted(done & {j.key for j in asked}))
    if retry_errors:
        stored = {k: r for k, r in stored.items() if r["status"] == "ok"}
    todo: dict[str, Job] = {}
    unreadable: dict[str, dict[str, Any]] = {}
    for j in asked:
        if j.key in stored or j.key in todo or j.key in unreadable:
            continue
        if j.text is None:
            unreadable[j.key] = run_job(j).row  # not stored: the file may appear later
        else:
            todo[j.key] = j
    new: dict[str, dict[str, Any]] = {}
    lost: list[Lost] = []
    interrupted = False

    def keep(o: Outcome) -> None:
        new[o.row["key"]] = row = store.write(o)
        if on_result is not None:
            on_result(row)

    counts = {"ok": 0, "error": 0}
    try:
        with bar("planning", len(todo), quiet, extra="ok {task.fields[ok]} error {task.fields[error]}") as b:
            def counted(o: Outcome) -> None:
                keep(o)
                counts[o.row["status"]] += 1
                b.advance(**counts)

            if client == "serial":
                for j in todo.values():
                    counted(run_job(j))
            elif todo:
                _run_dask(list(todo.values()), client, workers, counted, lost)
    except KeyboardInterrupt:
        interrupted = True
        lost += [Lost(j.path, j.point, "interrupted") for k, j in todo.items() if k not in new]
    rows = []
    for j in asked:
        r = new.get(j.key) or stored.get(j.key) or unreadable.get(j.key)
        if r is not None:
            rows.append({**r, "task_path": j.path})
    result = BatchResult(out=store.out, table=table(rows), ran=len(new), skipped=sum(j.key in stored for j in asked),
                         lost=lost, interrupted=interrupted)
    result.results = store.write_results(rows)
    return result


def _check_client(client: Any) -> None:
    if client is None or client == "serial":
        return
    if isinstance(client, str):
        if not client.startswith(("tcp://", "tls://", "ucx://", "inproc://", "ws://", "wss://")):
            raise InputError(f"expected a Dask scheduler address like tcp://HOST:8786 (or 'serial'), got {client!r}")
        return
    from distributed import Client

    if not isinstance(client, Client):
        raise InputError(f"client: expected None, a scheduler address, 'serial' or a distributed.Client, "
                         f"got {type(client).__name__}")


def _run_dask(jobs: list[Job], client: Any, workers: int | None, keep: Callable[[Outcome], None],
              lost: list[Lost]) -> None:
    import dask
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    own = not isinstance(client, Client)
    if client is None:
        with dask.config.set(QUIET_CONFIG):
            cluster = LocalCluster(n_workers=workers or _cores(), threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR, env=WORKER_ENV)
        c = Client(cluster)
    elif isinstance(client, str):
        try:
            c = Client(client, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise CubearmError(f"cannot reach the Dask scheduler at {client}: {e}") from None
    else:
        c = client
    try:
        n_workers = len(c.scheduler_info().get("workers", {})) or workers or _cores()
        # one task per chunk of jobs, keyed by its jobs (a rerun of the same jobs is the same task)
        by_key = {f"cubearm-batch-{ch[0].key}-{len(ch)}": ch for ch in chunks(jobs, n_workers)}
        futures = [c.submit(run_jobs, ch, key=k, pure=False) for k, ch in by_key.items()]
        try:
            for fut in as_completed(futures):
                ch = by_key[fut.key]
                if fut.status == "finished":
                    for o in fut.result():
                        keep(o)
                elif fut.status == "error":  # the jobs never raise: this is the cluster giving up on them
                    err = fut.exception()
                    lost += [Lost(j.path, j.point, f"{type(err).__name__}: {err}") for j in ch]
                else:
                    lost += [Lost(j.path, j.point, f"the cluster lost it ({fut.status})") for j in ch]
                fut.release()
        except BaseException:
            c.cancel(futures)
            raise
    finally:
        if own:
            c.close()
        if cluster is not None:
            cluster.close()

"""``cubearm batch``: the command (registered by ``cubearm.cli`` through :func:`add_parser`)."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import CubearmError


def cmd_batch(args: argparse.Namespace) -> int:
    from .engine import plan_many
    from .summary import print_summary
    from .sweep import parse

    if args.scheduler and args.workers is not None:
        raise CubearmError("--workers sizes the local cluster; with --scheduler the cluster's own workers run the jobs")
    if args.serial and (args.scheduler or args.workers is not None):
        raise CubearmError("--serial runs the jobs in this process: no --scheduler or --workers with it")
    client: Any = "serial" if args.serial else (args.scheduler or None)
    result = plan_many(args.tasks, client=client, sweep=parse(args.sweep) if args.sweep else None, out=args.out,
                       workers=args.workers, retry_errors=args.retry_errors, quiet=args.quiet)
    print_summary(result)
    if result.interrupted:
        return 130
    return 0 if not result.lost and result.count("error") == 0 else 1


def add_parser(sub: Any) -> None:
    """Adds ``batch`` to the ``cubearm`` subcommands."""
    b = sub.add_parser("batch", help="plan many task files (and sweeps of settings) on Dask; results to Parquet",
                       description="Plans every task file at every sweep point (task -> IK -> plan -> collision "
                       "check -> dense check) on a Dask LocalCluster of this machine's cores, or on a running "
                       "scheduler's workers, and writes one row per task and point to OUT/results.parquet, with "
                       "the trajectories in OUT/trajectories/. A rerun with the same --out skips what is done. "
                       "Exit status 0 when every job is ok, 1 when some failed or did not finish.")
    b.add_argument("tasks", nargs="+", metavar="TASK", help="task files (TOML)")
    b.add_argument("--out", default="results", help="results folder (default results/)")
    b.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://HOST:8786 "
                   "(default: a local cluster of worker processes)")
    b.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster "
                   "(default: the machine's cores)")
    b.add_argument("--sweep", nargs="+", metavar="KEY=V1,V2", help="planner settings to vary, every combination: "
                   "kT, kJ, current_limit (A, or off), current_mode, solver, abs_torque; e.g. kT=1,10 current_limit=20,25")
    b.add_argument("--retry-errors", action="store_true", help="run again the jobs that failed in an earlier run")
    b.add_argument("--serial", action="store_true", help="run the jobs one after another in this process (no Dask)")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=cmd_batch)

"""Batch planning: many task files, over sweeps of planner settings, on Dask distributed.

>>> from cubearm.batch import plan_many                                       # doctest: +SKIP
>>> r = plan_many(["a.toml", "b.toml"], sweep={"kT": [1, 10]}, out="results")  # a LocalCluster
>>> r.table.to_pandas()[["task_name", "kT", "status", "duration_s", "peak_current_A"]]

See :func:`plan_many`, the table's columns (:mod:`cubearm.batch.columns`) and the results
folder (:mod:`cubearm.batch.store`).
"""

from .columns import COLUMNS, RESULT_COLUMNS, RUN_COLUMNS, SCHEMA
from .engine import BatchResult, Lost, plan_many
from .job import Job, Outcome, make_job, run_job
from .sweep import expand

__all__ = ["plan_many", "BatchResult", "Lost", "Job", "Outcome", "make_job", "run_job", "expand", "COLUMNS",
           "RESULT_COLUMNS", "RUN_COLUMNS", "SCHEMA"]

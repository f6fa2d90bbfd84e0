"""The columns of the results table: one row per task file and sweep point.

Columns marked *run* (timings, the worker) change from run to run; every other column is a
function of the task file, the robot file, the sweep point and the settings alone, so two runs
of the same batch, serial or on any cluster, give equal values there (and the same trajectory
file, byte for byte).
"""

from __future__ import annotations

import pyarrow as pa

#: name -> (arrow type, unit or meaning); the order is the table's.
COLUMNS: dict[str, tuple[pa.DataType, str]] = {
    "key": (pa.string(), "stable key of task content + robot + sweep point + settings (sha256, hex)"),
    "task_path": (pa.string(), "the task file as given"),
    "task_name": (pa.string(), "the task's [task] name (null if the file did not parse)"),
    "task_sha256": (pa.string(), "sha256 of the task file's bytes"),
    "sweep": (pa.string(), "the sweep point, sorted compact JSON ({} without a sweep)"),
    "kT": (pa.float64(), "the weight of the total time used"),
    "kJ": (pa.float64(), "the weight of the integrated squared jerk used"),
    "current_limit": (pa.float64(), "A; null when the current limit is off"),
    "current_mode": (pa.string(), "candidates or dense, as asked (see plan_current_mode)"),
    "status": (pa.string(), "ok or error"),
    "error_type": (pa.string(), "the exception's class (TaskError, TargetError, PlanningError, ...)"),
    "error_message": (pa.string(), "the error's one-line message"),
    "traceback": (pa.string(), "for an unexpected (non-cubearm) exception only"),
    "duration_s": (pa.float64(), "s, of the planned trajectory"),
    "objective": (pa.float64(), "the planner's objective kT N T + kJ sum integral jerk^2"),
    "peak_current_A": (pa.float64(), "A, largest predicted total current of the dense check"),
    "peak_current_time_s": (pa.float64(), "s, where it occurs"),
    "iterations": (pa.int64(), "solver iterations of the attempt returned"),
    "iterations_all_attempts": (pa.int64(), "solver iterations of every attempt"),
    "evaluations": (pa.int64(), "objective evaluations"),
    "repair_scale": (pa.float64(), "the uniform slow-down after the dense check (1: none)"),
    "plan_current_mode": (pa.string(), "how the current was constrained in the end (plan's stats)"),
    "via_points": (pa.int64(), "number of joint via-points"),
    "max_ratio_velocity": (pa.float64(), "largest ratio to the velocity limits (<= 1 passes)"),
    "max_ratio_acceleration": (pa.float64(), "largest ratio to the acceleration limits"),
    "max_ratio_jerk": (pa.float64(), "largest ratio to the jerk limits"),
    "max_ratio_position": (pa.float64(), "largest ratio to the position ranges"),
    "max_ratio_current": (pa.float64(), "peak current over its limit (0 when off)"),
    "collision_ok": (pa.bool_(), "the check along the trajectory passed (null when off)"),
    "collision_t_s": (pa.float64(), "s, first colliding sample"),
    "collision_pair": (pa.string(), "the first colliding pair"),
    "collision_samples": (pa.int64(), "configurations checked along the trajectory"),
    "trajectory": (pa.string(), "the trajectory JSON, relative to the results folder"),
    "time_parse_s": (pa.float64(), "run: s, reading the task and robot"),
    "time_ik_s": (pa.float64(), "run: s, start/via-point checks, IK and the choice of solutions"),
    "time_plan_s": (pa.float64(), "run: s, cubearm.plan"),
    "time_collision_s": (pa.float64(), "run: s, the collision check along the trajectory"),
    "time_dense_check_s": (pa.float64(), "run: s, the dense check of every limit"),
    "time_total_s": (pa.float64(), "run: s, the whole job on the worker"),
    "worker": (pa.string(), "run: host:pid of the process that ran it"),
}

SCHEMA = pa.schema([pa.field(k, t) for k, (t, _) in COLUMNS.items()])

#: The columns that change from run to run.
RUN_COLUMNS = tuple(k for k, (_, doc) in COLUMNS.items() if doc.startswith("run:"))

#: The columns that are the same in every run of the same job.
RESULT_COLUMNS = tuple(k for k in COLUMNS if k not in RUN_COLUMNS)


def empty_row() -> dict[str, object]:
    """A row with every column null."""
    return dict.fromkeys(COLUMNS)

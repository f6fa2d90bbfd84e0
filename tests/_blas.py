"""One BLAS thread while a block runs, for the OpenBLAS copies NumPy and SciPy load (Linux).

SciPy's SLSQP and trust-constr work on small dense matrices (a few hundred constraint rows by
m + 2 variables); OpenBLAS's worker threads make those calls 10-100x slower on a busy 2-core
machine (measured: a 3-point trust-constr solve 0.2 s with one thread, 2-9 s with the default).
The results do not depend on the thread count; the run time of the planner tests does. This is
what threadpoolctl's ``threadpool_limits(1, "blas")`` does, without the extra dependency: find the
loaded ``*openblas*`` libraries and call their ``*_set_num_threads`` entry point. Where none is
found (another BLAS, another OS) it does nothing.
"""

from __future__ import annotations

import ctypes
import re
from contextlib import contextmanager
from typing import Iterator

_PAIRS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
          ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
          ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
          ("openblas_get_num_threads", "openblas_set_num_threads"))


def _libraries() -> list[tuple[object, object]]:
    try:
        with open("/proc/self/maps") as f:
            paths = sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", f.read())))
    except OSError:
        return []
    out = []
    for p in paths:
        try:
            lib = ctypes.CDLL(p)
        except OSError:
            continue
        for get, set_ in _PAIRS:
            if hasattr(lib, get) and hasattr(lib, set_):
                out.append((getattr(lib, get), getattr(lib, set_)))
                break
    return out


@contextmanager
def single_threaded_blas() -> Iterator[int]:
    """Sets every loaded OpenBLAS to one thread, restores the previous counts; yields how many
    libraries it changed."""
    libs = _libraries()
    before = [get() for get, _ in libs]  # type: ignore[operator]
    for _, set_ in libs:
        set_(1)  # type: ignore[operator]
    try:
        yield len(libs)
    finally:
        for (_, set_), n in zip(libs, before):
            set_(n)  # type: ignore[operator]

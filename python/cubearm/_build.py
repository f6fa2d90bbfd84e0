"""A fingerprint of the cubearm build that is running: the native module's bytes and the Python
package's sources. Results cached under a key (batch planning) are valid only for the build that
made them; the version string alone does not change when the planner does."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from . import _native


@functools.lru_cache(maxsize=1)
def fingerprint() -> str:
    """sha256 (hex) of ``cubearm._native``'s shared library and every ``.py`` file of the package,
    in path order; computed once per process (about 10 ms)."""
    h = hashlib.sha256()
    pkg = Path(__file__).resolve().parent
    files = [Path(_native.__file__).resolve(), *sorted(pkg.rglob("*.py"))]
    for f in files:
        h.update(str(f.relative_to(pkg) if f.is_relative_to(pkg) else f.name).encode())
        h.update(f.read_bytes())
    return h.hexdigest()

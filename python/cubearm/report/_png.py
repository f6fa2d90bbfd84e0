"""Saving matplotlib figures whole or not at all."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from .._io import write_atomic


def save(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Renders ``fig`` to PNG in memory, then writes it atomically, and closes it."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return write_atomic(path, buf.getvalue())

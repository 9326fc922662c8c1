"""The two steps every figure of the package shares: pyplot on a file-only backend, and saving to a path.

Library code draws on matplotlib's Agg backend, so a figure is written on a machine without a display (CI,
a cluster node) and never opens a window; matplotlib is imported only when a figure is drawn, keeping it off
the start-up of commands that draw none.
"""

from __future__ import annotations

import os
from pathlib import Path


def pyplot():
    """``matplotlib.pyplot``, with the Agg backend selected."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(figure, path: str | os.PathLike, dpi: int = 110, **savefig) -> Path:
    """Write ``figure`` to ``path`` (its folder made as needed), close it, and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi, **savefig)
    pyplot().close(figure)
    return path

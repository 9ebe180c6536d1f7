"""The one figure style of the reports: matplotlib's object API on the Agg canvas (no pyplot, so no
global figure state and no backend to switch), constrained layout, PNG written whole.

    fig, axes = figure((10, 6), 2, 1, sharex=True)
    ...
    save_png(fig, path, dpi=110)
"""
from __future__ import annotations

import base64
import io
from pathlib import Path

from ..atomic import atomic_outputs


def figure(size: tuple[float, float], rows: int = 1, cols: int = 1, **subplots):
    """A figure of size (width, height) [in] and its rows x cols axes (fig.subplots(**subplots))."""
    # Here, not at the top: a module that draws imports this one without loading matplotlib.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, **subplots)


def save_png(fig, path, dpi: int) -> Path:
    """Write fig as PNG to path, whole or not at all (atomic_outputs); returns the path."""
    path = Path(path)
    with atomic_outputs(path) as (tmp,):
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def png_data_uri(fig, dpi: int) -> str:
    """fig as a PNG data URI, for a self-contained HTML page."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()

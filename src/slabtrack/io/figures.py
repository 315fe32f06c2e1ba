"""Writing matplotlib figures — the one figure saver: tight layout, atomic write, figure closed
afterwards; the format follows the file suffix (PNG by default), PNG files can carry metadata
(e.g. the provenance JSON).

Figures are built with :func:`subplots` (a :class:`matplotlib.figure.Figure`, not pyplot): no plotting
function switches the backend or touches pyplot's state, so the same functions draw inline in Jupyter
(pass ``ax=``) and headless in the CLI."""

from __future__ import annotations

import io
from pathlib import Path

from slabtrack.io.atomic import atomic_path


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] | None = None, **kwargs):
    """``(figure, axes)`` like ``matplotlib.pyplot.subplots`` but on a standalone
    :class:`~matplotlib.figure.Figure` (no pyplot figure manager, no backend selection).

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes.
    figsize : tuple of float, optional
        Width and height, inches.
    **kwargs
        Passed to :meth:`matplotlib.figure.Figure.subplots` (``squeeze``, ``sharex``, …).

    Returns
    -------
    tuple
        The figure and its axes (one ``Axes`` or an array of them, as pyplot's ``subplots``).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save_png(fig, path: str | Path, dpi: int = 120, *, metadata: dict[str, str] | None = None,
             tight: bool = True) -> Path:
    """Save ``fig`` to ``path`` atomically and close it (figures are never reused).

    ``metadata`` goes into the PNG text chunks; ``tight`` applies ``tight_layout`` first."""
    import matplotlib.pyplot as plt

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    if tight:
        fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=metadata if fmt == "png" else None)
    plt.close(fig)
    return path


def png_bytes(fig, dpi: int = 110) -> bytes:
    """``fig`` as PNG bytes (tight bounding box, for embedding in a report), figure closed."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()

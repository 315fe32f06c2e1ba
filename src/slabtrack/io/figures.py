"""Writing matplotlib figures: tight layout, atomic PNG write, figure closed afterwards."""

from __future__ import annotations

from pathlib import Path

from slabtrack.io.atomic import atomic_path


def save_png(fig, path: str | Path, dpi: int = 120) -> Path:
    """Save ``fig`` as PNG to ``path`` atomically and close it (figures are never reused)."""
    import matplotlib.pyplot as plt

    path = Path(path)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)
    return path

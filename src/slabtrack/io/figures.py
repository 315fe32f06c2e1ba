"""Writing matplotlib figures — the one figure saver: tight layout, atomic write, figure closed
afterwards; the format follows the file suffix (PNG by default), PNG files can carry metadata
(e.g. the provenance JSON)."""

from __future__ import annotations

import io
from pathlib import Path

from slabtrack.io.atomic import atomic_path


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

"""``[modal]``: modal-analysis options (spec dynamic_model.md §3)."""

from __future__ import annotations

from pydantic import Field

from slabtrack.config.base import StrictModel


class ModalConfig(StrictModel):
    fmax: float = Field(default=1000.0, gt=0, description="keep complex modes with |λ|/2π below this, Hz")
    real_mode_factor: float = Field(default=1.5, ge=1.0, description="real modes are computed up to this × fmax")
    static_correction: bool = Field(default=False, description="residual flexibility of truncated modes")
    cache_dir: str | None = Field(default=None, description="modal-basis cache folder; None: ~/.cache/slabtrack")

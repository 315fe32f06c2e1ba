"""The slab-track design: one source of truth for the dimensions of panel (1) and roadbed (2)."""

from __future__ import annotations

from pydantic import Field

from slabtrack.config.base import StrictModel


class Reinforcement(StrictModel):
    """Panel reinforcement: the same mesh at top and bottom, bars in both directions (paper Table 4)."""

    cover: float = Field(default=0.020, gt=0, description="concrete cover to the outer bar, m")
    bar_diameter: float = Field(default=0.020, gt=0, description="m")
    spacing: float = Field(default=0.140, gt=0, description="bar spacing, m")


class SlabTrackDesign(StrictModel):
    """Two-layer slab track: prefabricated panel (t1, w1, panel class) on a hydraulically bound roadbed
    (t2, w2).  Thicknesses and widths in metres.  ``t2 = 0`` is the single-layer variant."""

    panel_class: str = "C25/30"
    t1: float = Field(default=0.19, gt=0, le=2.0, description="panel thickness, m")
    w1: float = Field(default=2.6, gt=0, le=20.0, description="panel width, m")
    t2: float = Field(default=0.26, ge=0, le=5.0, description="roadbed thickness, m (0: single layer)")
    w2: float = Field(default=3.2, gt=0, le=20.0, description="roadbed width, m")
    reinforcement: Reinforcement = Reinforcement()

    @property
    def single_layer(self) -> bool:
        return self.t2 == 0.0

    def with_(self, **changes) -> SlabTrackDesign:
        """A validated copy with some fields changed."""
        return type(self).model_validate({**self.model_dump(), **changes})


#: The paper's optimised C25/30 design (Table 5), used by the dynamic study of §5.2.
PAPER_DESIGN = SlabTrackDesign()

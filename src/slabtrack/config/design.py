"""The slab-track design: one source of truth for the dimensions of panel (1) and roadbed (2)."""

from __future__ import annotations

from pydantic import Field

from slabtrack.config.base import StrictModel


class Reinforcement(StrictModel):
    """Panel reinforcement: the same mesh at top and bottom, bars in both directions (paper Table 4)."""

    cover: float = Field(default=0.020, gt=0, description="concrete cover to the outer bar, m", le=0.2, json_schema_extra={"typical": [0.01, 0.08]})
    bar_diameter: float = Field(default=0.020, gt=0, description="m", le=0.1, json_schema_extra={"typical": [0.006, 0.04]})
    spacing: float = Field(default=0.140, gt=0, description="bar spacing, m", le=2.0, json_schema_extra={"typical": [0.05, 0.4]})


class SlabTrackDesign(StrictModel):
    """Two-layer slab track: prefabricated panel (t1, w1, panel class) on a hydraulically bound roadbed
    (t2, w2).  Thicknesses and widths in metres.  ``t2 = 0`` is the single-layer variant."""

    panel_class: str = "C25/30"
    t1: float = Field(default=0.19, le=1.0, description="panel thickness, m", ge=0.01, json_schema_extra={"typical": [0.08, 0.5]})
    w1: float = Field(default=2.6, le=8.0, description="panel width, m", ge=0.1, json_schema_extra={"typical": [1.5, 4.0]})
    t2: float = Field(default=0.26, ge=0, le=1.0, description="roadbed thickness, m (0: single layer)", json_schema_extra={"typical": [0.0, 0.6]})
    w2: float = Field(default=3.2, le=10.0, description="roadbed width, m", ge=0.1, json_schema_extra={"typical": [1.5, 6.0]})
    reinforcement: Reinforcement = Reinforcement()

    @property
    def single_layer(self) -> bool:
        return self.t2 == 0.0

    def with_(self, **changes) -> SlabTrackDesign:
        """A validated copy with some fields changed."""
        return type(self).model_validate({**self.model_dump(), **changes})


#: The paper's optimised C25/30 design (Table 5), used by the dynamic study of §5.2.
PAPER_DESIGN = SlabTrackDesign()

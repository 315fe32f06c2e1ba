"""``[stress]``: stress recovery and thickness-study options (spec dynamic_model.md §8)."""

from __future__ import annotations

from slabtrack.config.base import StrictModel


class StressConfig(StrictModel):
    pass

"""``[study]``: parameter sweeps, the results store and the reproduction report."""

from __future__ import annotations

from slabtrack.config.base import StrictModel


class StudyConfig(StrictModel):
    pass

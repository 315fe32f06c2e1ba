"""``[rc]``: reinforced-concrete panel model options (Eurocode 2; spec rc_model.md)."""

from __future__ import annotations

from slabtrack.config.base import StrictModel


class RCConfig(StrictModel):
    pass

"""``[static]``: rule constants of the EN 16432-2 reconstruction and optimisation options.

Owned by the static-design module; see ``slabtrack.codes.en16432``."""

from __future__ import annotations

from slabtrack.config.base import StrictModel


class StaticConfig(StrictModel):
    pass

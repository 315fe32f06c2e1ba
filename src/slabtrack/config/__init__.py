"""One TOML schema for the whole chain.

Each section lives in its own module of this package; :class:`SlabtrackConfig` composes them.
Unknown keys anywhere are rejected, every value is range-checked, all units are SI.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

from slabtrack.config.base import StrictModel, read_toml, validate_model
from slabtrack.config.design import SlabTrackDesign
from slabtrack.config.dynamic_design import DynamicDesignConfig
from slabtrack.config.dynamics import IrregularityConfig, SimulationConfig, VehicleConfig
from slabtrack.config.materials import MaterialsConfig
from slabtrack.config.modal import ModalConfig
from slabtrack.config.output import OutputConfig
from slabtrack.config.rc import RCConfig
from slabtrack.config.static import StaticConfig
from slabtrack.config.stress import StressConfig
from slabtrack.config.study import StudyConfig
from slabtrack.config.track import TrackConfig


class SlabtrackConfig(StrictModel):
    # sections added later, at their defaults left out of the dump (run and modal-cache keys unchanged)
    NEUTRAL: ClassVar[dict[str, Any]] = {"output": OutputConfig()}

    design: SlabTrackDesign = SlabTrackDesign()
    materials: MaterialsConfig = MaterialsConfig()
    static: StaticConfig = StaticConfig()
    rc: RCConfig = RCConfig()
    track: TrackConfig = TrackConfig()
    modal: ModalConfig = ModalConfig()
    vehicle: VehicleConfig = VehicleConfig()
    irregularity: IrregularityConfig = IrregularityConfig()
    simulation: SimulationConfig = SimulationConfig()
    stress: StressConfig = StressConfig()
    study: StudyConfig = StudyConfig()
    dynamic_design: DynamicDesignConfig = DynamicDesignConfig()
    output: OutputConfig = OutputConfig()

    def updated(self, changes: dict[str, Any]) -> SlabtrackConfig:
        """A validated copy with nested changes, e.g. ``{"design": {"t1": 0.18}}``."""
        return validate_model(type(self), _deep_merge(self.model_dump(), changes))


def _deep_merge(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> SlabtrackConfig:
    """Load and validate a TOML config (``None``: the defaults), then apply nested ``overrides``.

    Errors are :class:`slabtrack.errors.SlabtrackInputError` naming the dotted field."""
    data: dict[str, Any] = read_toml(path) if path is not None else {}
    if overrides:
        data = _deep_merge(data, overrides)
    return validate_model(SlabtrackConfig, data)


__all__ = ["SlabtrackConfig", "StrictModel", "load_config"]

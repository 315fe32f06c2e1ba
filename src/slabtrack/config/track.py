"""``[track]``: data of the dynamic track model (paper Section 3, Table 1; docs/fe_model.md, Model)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from slabtrack.config.base import StrictModel


class RailConfig(StrictModel):
    """One rail as a Rayleigh–Timoshenko beam (paper Section 3)."""

    EI: float = Field(default=6.4e6, gt=0, le=1e9, description="bending stiffness, N·m²", json_schema_extra={"typical": [1000000.0, 20000000.0]})
    kappa_GA: float = Field(default=250e6, gt=0, le=1e12, description="shear stiffness κGA, N", json_schema_extra={"typical": [10000000.0, 10000000000.0]})
    mass_per_length: float = Field(default=60.0, gt=0, description="kg/m", le=1e4, json_schema_extra={"typical": [30, 100]})
    rotary_inertia: float = Field(default=0.24, ge=0, le=100.0, description="m r², kg·m")
    lateral_position: float = Field(default=0.75, gt=0, description="|y| of each rail axis, m", le=5, json_schema_extra={"typical": [0.5, 1.0]})


class RailPadConfig(StrictModel):
    """Rail pad per seat; distributed over its footprint as n_x × n_y parallel spring–dampers."""

    stiffness: float = Field(default=34e6, gt=0, le=1e12, json_schema_extra={"typical": [5e6, 1e9]}, description="N/m per seat")
    damping: float = Field(default=5.8e3, ge=0, description="N·s/m per seat", le=1e8, json_schema_extra={"typical": [100, 1e5]})
    footprint_x: float = Field(default=0.15, gt=0, description="m [assumption]", le=5)
    footprint_y: float = Field(default=0.15, gt=0, description="m [assumption]", le=5)
    springs_x: int = Field(default=3, ge=1, le=100)
    springs_y: int = Field(default=3, ge=1, le=100)


class SlabMatConfig(StrictModel):
    """3 mm rubber slab mat between panel and roadbed, springs in x, y and z (per area)."""

    stiffness: float = Field(default=1.0e9, gt=0, le=1e13, description="N/m³, vertical")
    damping: float = Field(default=250e3, ge=0, le=1e10, description="N·s/m³, vertical")
    shear_stiffness_ratio: float = Field(default=1.0, ge=0, le=100.0, description="in-plane / vertical [assumption]")


class FoundationConfig(StrictModel):
    """Winkler foundation under the roadbed (vertical)."""

    stiffness: float = Field(default=100e6, gt=0, description="bed modulus, N/m³")
    damping: float = Field(default=82e3, ge=0, description="N·s/m³")


class LayoutConfig(StrictModel):
    """Track length and the zones of shell and beam modelling."""

    seat_spacing: float = Field(default=0.65, gt=0, description="m", le=5, json_schema_extra={"typical": [0.5, 0.8]})
    n_seats: int = Field(default=120, ge=8, description="rail seats along the model (120 → 78 m)", le=100000, json_schema_extra={"typical": [24, 400]})
    seats_per_panel: int = Field(default=8, ge=1, description="8 seats → 5.2 m panels", le=1000)
    shell_panels: int = Field(default=5, ge=0, description="panels modelled with shells in the middle", le=1000)
    end_condition: Literal["clamped", "free"] = "clamped"


class MeshConfig(StrictModel):
    element_size: float = Field(default=0.11, gt=0, description="target shell element size, m", le=100, json_schema_extra={"typical": [0.03, 0.5]})
    rail_elements_per_bay: int = Field(default=4, ge=1, description="rail elements between two seats", le=100)
    max_memory_bytes: float = Field(default=8 * 2**30, gt=0, description="refuse meshes estimated above this")


class TrackConfig(StrictModel):
    """``base = "rigid"``: the rails on their pads on a rigid base (no panel, roadbed or soil), for
    rail-on-pads checks (``slabtrack.fe.rigid_base``); ``"slab"``: the slab track of the paper."""

    NEUTRAL: ClassVar[dict[str, Any]] = {"base": "slab"}

    base: Literal["slab", "rigid"] = Field(default="slab", description="what carries the rail pads")
    rail: RailConfig = RailConfig()
    pad: RailPadConfig = RailPadConfig()
    slab_mat: SlabMatConfig = SlabMatConfig()
    foundation: FoundationConfig = FoundationConfig()
    layout: LayoutConfig = LayoutConfig()
    mesh: MeshConfig = MeshConfig()
    roadbed_E: float | None = Field(
        default=None, gt=0, description="roadbed modulus for the dynamic model, Pa; None: materials.roadbed.E"
    )
    cracked_panel_mass: Literal["gross", "equivalent"] = Field(
        default="gross",
        description="mass of a cracked panel (panel_t override): gross section or equivalent thickness [assumption]",
    )
    concrete_damping: float = Field(default=0.0, ge=0, description="stiffness-proportional β of concrete", le=1.0, json_schema_extra={"typical": [0, 0.001]})

"""``[track]``: data of the dynamic track model (paper Section 3, Table 1; docs/fe_model.md, Model)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field, model_validator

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


# ------------------------------------------------------------------ non-uniform foundation (docs/fe_model.md,
# "Non-uniform support"); every field below is key-neutral at its default (a uniform bed)

class _Rectangle(StrictModel):
    """A rectangle in the model frame (x from the clamped end, y lateral from the centre line), m."""

    x_min: float = Field(description="m, along the track from the clamped end")
    x_max: float = Field(description="m")
    y_min: float = Field(description="m, lateral from the track centre line")
    y_max: float = Field(description="m")

    @model_validator(mode="after")
    def _ordered(self):
        if not self.x_max > self.x_min:
            raise ValueError(f"x_max ({self.x_max} m) must exceed x_min ({self.x_min} m)")
        if not self.y_max > self.y_min:
            raise ValueError(f"y_max ({self.y_max} m) must exceed y_min ({self.y_min} m)")
        return self


class FoundationZoneConfig(_Rectangle):
    """A rectangle of the roadbed with its own bed modulus (later zones override earlier ones)."""

    stiffness: float = Field(gt=0, le=1e11, description="bed modulus in the zone, N/m³")
    damping: float | None = Field(
        default=None, ge=0, le=1e9, description="N·s/m³; None: the ratio c_f/k_f of the uniform bed is kept"
    )


class FoundationVoidConfig(_Rectangle):
    """A washout: no support (springs and dampers removed) inside the rectangle."""

    gap_depth: float | None = Field(
        default=None, gt=0, le=1.0,
        description="m, depth of the gap below the roadbed; the dead-weight output says whether the deflection closes it",
    )


class FoundationFieldConfig(StrictModel):
    """Lognormal random field of the bed modulus around the deterministic one (gstools, randomisation
    method).  The correlation lengths are the integral scales (gstools ``len_scale``) of the
    underlying Gaussian field ln k_f; its scale of fluctuation is twice that (docs/fe_model.md)."""

    cov: float = Field(default=0.3, gt=0, le=2.0, description="coefficient of variation of k_f (0…2) [assumption]")
    correlation_length_x: float = Field(
        default=10.0, gt=0, le=1e4, description="m, integral scale of ln k_f along the track [assumption]"
    )
    correlation_length_y: float = Field(
        default=10.0, gt=0, le=1e4, description="m, integral scale of ln k_f across the track [assumption]"
    )
    model: Literal["gaussian", "exponential"] = Field(default="exponential", description="correlation model of ln k_f")
    seed: int = Field(default=0, ge=0, le=2**31 - 1, description="realisation")


#: Largest settlement amplitude accepted, m: beyond 50 mm a slab track is out of service and the small-
#: displacement, always-in-contact Winkler model says nothing useful (docs/fe_model.md, Settlement).
SETTLEMENT_LIMIT = 0.05


class FoundationSettlementConfig(StrictModel):
    """Differential settlement u_s(x[, y]) of the ground under the bed (m, downward positive): a sine
    u₀ sin(2π(x − x0)/λ), a ramp 0 → u₀ over [x0, x0 + ramp_length] (u₀ beyond), or a CSV profile."""

    shape: Literal["sine", "ramp", "file"] = Field(default="sine", description="settlement profile")
    amplitude: float = Field(
        default=0.005, ge=-SETTLEMENT_LIMIT, le=SETTLEMENT_LIMIT, description="u₀, m (downward positive; |u₀| ≤ 0.05 m)"
    )
    wavelength: float = Field(default=20.0, gt=0, le=1e4, description="λ of the sine, m")
    x0: float = Field(default=0.0, ge=-1e4, le=1e4, description="m: the sine's zero or the ramp's start")
    ramp_length: float = Field(default=10.0, gt=0, le=1e4, description="m")
    file: str | None = Field(
        default=None, description="shape = 'file': CSV x_m,settlement_m or x_m,y_m,settlement_m (grid), m"
    )
    bending: bool = Field(default=True, description="superpose the static state of the settled slab on the stresses")
    rail_profile: bool = Field(default=True, description="add the settled rail to the irregularity the vehicle sees")

    @model_validator(mode="after")
    def _file(self):
        if (self.shape == "file") != (self.file is not None):
            raise ValueError("a settlement file goes with shape = 'file' (and only with it)")
        return self


class FoundationConfig(StrictModel):
    """Winkler foundation under the roadbed (vertical); uniform unless zones, a map, a random field or
    voids are given (docs/fe_model.md, Non-uniform support)."""

    NEUTRAL: ClassVar[dict[str, Any]] = {"zones": (), "map": None, "field": None, "voids": (), "settlement": None}

    stiffness: float = Field(default=100e6, gt=0, description="bed modulus, N/m³")
    damping: float = Field(default=82e3, ge=0, description="N·s/m³")
    zones: tuple[FoundationZoneConfig, ...] = Field(default=(), description="rectangles with their own modulus")
    map: str | None = Field(
        default=None,
        description="CSV of the bed modulus on a grid, columns x_m,y_m,stiffness_N_per_m3[,damping] (SI); "
        "interpolated bilinearly (a single y: constant across the track)",
    )
    field: FoundationFieldConfig | None = Field(default=None, description="lognormal random field of k_f")
    voids: tuple[FoundationVoidConfig, ...] = Field(default=(), description="unsupported rectangles (washouts)")
    settlement: FoundationSettlementConfig | None = Field(default=None, description="differential settlement")

    @property
    def uniform_bed(self) -> bool:
        """True when the bed modulus is the uniform (stiffness, damping) everywhere (today's matrices)."""
        return not (self.zones or self.map is not None or self.field is not None or self.voids)

    @property
    def uniform(self) -> bool:
        """True for today's support: a uniform bed on level ground (no settlement)."""
        return self.uniform_bed and self.settlement is None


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

"""``[dynamic_design]``: CO2-optimal slab track under dynamic constraints (``slabtrack design``).

``[design]`` stays the geometry of one design; this section says what the optimiser may vary, which
constraints it must satisfy and how the characteristic dynamic response is formed (docs/design.md).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field, field_validator, model_validator

from slabtrack.config.base import StrictModel
from slabtrack.config.study import SWEEPABLE_SECTIONS

ConstraintName = Literal["static", "dynamic_uncracked", "dynamic_rc", "roadbed"]
CONSTRAINT_NAMES: tuple[str, ...] = ("static", "dynamic_uncracked", "dynamic_rc", "roadbed")


def _distinct(v, what: str):
    if len(set(v)) != len(v):
        raise ValueError(f"{what} must be distinct")
    return v


def _distinct_within(v, lo: float, hi: float, message: str, what: str):
    """A list option whose entries must each lie in [lo, hi] (else ``message``) and be ``_distinct``."""
    if any(not (lo <= x <= hi) for x in v):
        raise ValueError(message)
    return _distinct(v, what)


#: Sections a design load case may override (the design itself and its optimiser are not load).
LOAD_CASE_SECTIONS = tuple(s for s in SWEEPABLE_SECTIONS if s != "design")


class LoadCaseConfig(StrictModel):
    """A named design load case: a partial config ``overrides`` (e.g. ``vehicle.wheel_defects``,
    ``irregularity.track_class``, ``simulation.speed`` in m/s) merged onto the design's config, with its own
    ``realisations`` (default ``dynamic_design.realisations``).  Run beside the plain cases, not multiplied
    by them (docs/design.md, "Load cases")."""

    name: str = Field(min_length=1, max_length=80, description="name of the case (reports, JSON)")
    overrides: dict[str, Any] = Field(default_factory=dict, description="partial config merged onto the design's")
    realisations: int | None = Field(default=None, ge=1, le=100, description="irregularity realisations of the case")

    @field_validator("overrides")
    @classmethod
    def _sections(cls, v):
        for key in v:
            if key in ("design", "dynamic_design"):
                raise ValueError(f"a load case may not override {key}.* (the design and its optimiser are not load)")
            if key not in LOAD_CASE_SECTIONS:
                raise ValueError(f"unknown config section {key!r} (one of {', '.join(LOAD_CASE_SECTIONS)})")
            if not isinstance(v[key], dict):
                raise ValueError(f"{key} must be a table of that section's keys")
        return v


class DynamicDesignConfig(StrictModel):
    """Options of the dynamic CO2 optimiser; SI units (bed moduli N/m³, lengths m, stresses Pa)."""

    NEUTRAL: ClassVar[dict[str, Any]] = {"load_cases": []}

    constraints: tuple[ConstraintName, ...] = Field(
        default=("static", "dynamic_uncracked", "roadbed"), min_length=1,
        description="constraints the design must satisfy: static (EN 16432-2-style check), dynamic_uncracked "
        "(characteristic σ_I + curling ≤ f_ctm,fl/γ_ct), dynamic_rc (cracked panel: crack width, steel "
        "stress, fatigue), roadbed (HBL stress ≤ its limit)",
    )
    concrete_classes: tuple[str, ...] = Field(
        default=("C25/30", "C40/50", "C50/60"), min_length=1, description="panel classes to optimise (the paper's three)"
    )
    realisations: int = Field(
        default=5, ge=1, le=100, json_schema_extra={"typical": [3, 20]},
        description="N irregularity realisations per load case (seeds simulation.seed … seed+N−1)",
    )
    fractile_factor: float | None = Field(
        default=None, ge=0, le=10, json_schema_extra={"typical": [0.0, 3.5]},
        description="k of the characteristic value mean + k·std; None: EN 1990 Annex D k_n for N, "
        "variance unknown (2.33 for N = 5); N = 1 needs k = 0",
    )
    temperature: bool = Field(
        default=True, description="add the panel's curling stress of [static.temperature] to the dynamic σ_I"
    )
    # -- temperature combination (docs/design.md, Temperature: Bradbury bound or FE load case)
    temperature_model: Literal["bradbury", "fe"] = Field(
        default="bradbury", json_schema_extra={"key_neutral": "bradbury"},
        description="with temperature on: 'bradbury' adds the static method's curling stress (Bradbury's "
        "finite-slab factor) to the characteristic dynamic σ_I, wherever each occurs (an upper bound); 'fe' "
        "superposes the curling FE load case on the dynamic resultants point by point (stress.curling)",
    )
    gamma_ct: float = Field(
        default=1.0, ge=1.0, le=3.0, json_schema_extra={"typical": [1.0, 1.5]},
        description="partial factor on the flexural tensile strength f_ctm,fl (1.0 as in the paper)",
    )
    track_classes: tuple[Literal["A", "B", "C", "D", "E"], ...] = Field(
        default=("C",), min_length=1, description="track irregularity classes of the design traffic"
    )
    speeds_kmh: tuple[float, ...] = Field(
        default=(250.0, 300.0), min_length=1, description="design speeds, km/h"
    )
    bed_moduli: tuple[float, ...] = Field(
        default=(100e6,), min_length=1, description="soil bed moduli the design must hold on, N/m³"
    )
    bar_diameters: tuple[float, ...] = Field(
        default=(0.010, 0.012, 0.016, 0.020), min_length=1, description="candidate bar diameters, m"
    )
    spacing: Literal["grid", "continuous"] = Field(
        default="grid", description="bar spacing on the rc.spacing_range grid, or continuous (EC2 minimum exactly)"
    )
    roadbed_stress_limit: float | None = Field(
        default=None, gt=0, json_schema_extra={"typical": [0.5e6, 5e6]},
        description="HBL tensile stress limit under the dynamic load, Pa; None: materials.roadbed.f_flex",
    )
    t1_min: float = Field(default=0.06, gt=0.02, le=1.0, description="smallest panel thickness searched, m")
    t1_max: float = Field(default=0.30, gt=0.02, le=1.0, description="largest panel thickness searched, m")
    t1_step: float = Field(
        default=0.005, gt=0, le=0.05, json_schema_extra={"typical": [0.002, 0.01]},
        description="panel thickness grid of the search (the result is a grid value), m",
    )
    t2_values: tuple[float, ...] = Field(
        default=(0.20, 0.26, 0.32), min_length=1,
        description="roadbed thicknesses where the critical t1 is bracketed first, m",
    )
    t2_step: float = Field(
        default=0.02, gt=0, le=0.2, description="finest roadbed step of the zoom along the boundary, m"
    )
    rc_max_iterations: int = Field(
        default=4, ge=1, le=20, description="dynamic_rc: iterations of the cracked-stiffness fixed point"
    )
    # named load cases (docs/design.md, "Load cases"); key-neutral at the default
    load_cases: list[LoadCaseConfig] = Field(
        default_factory=list, description="named load cases added to the plain track_classes × speeds_kmh × bed_moduli ones")
    monotonicity_check_steps: int = Field(
        default=2, ge=0, le=20,
        description="one extra trial this many t1 steps above a dynamic boundary to check that the margin "
        "keeps rising (0: off)",
    )
    verify: bool = Field(
        default=False,
        description="--quick: also re-evaluate each optimum on the reference model (the full design, without "
        "--quick, always refines the optimum there)",
    )
    quick_overrides: dict[str, Any] = Field(
        default_factory=lambda: {"track": {"layout": {"n_seats": 48, "shell_panels": 2}},
                                 "modal": {"fmax": 400.0, "real_mode_factor": 1.25}},
        description="config changes of the quick model on top of the thickness study's ([stress] study_*): by "
        "default the quick reproduction's 3D stress model (48 seats, 2 shell panels, modes below 400 Hz) "
        "[assumption: cost]; {} : the thickness-study model itself",
    )
    dynamic_only: bool = Field(
        default=True, description="also report the optimum without the static constraint"
    )
    sensitivity_bed_moduli: tuple[float, ...] = Field(
        default=(), description="extra bed moduli of the sensitivity (at the optimum t2), N/m³; () : none"
    )
    sensitivity_speeds_kmh: tuple[float, ...] = Field(
        default=(), description="extra speeds of the sensitivity (at the optimum t2), km/h; () : none"
    )
    max_evaluations: int = Field(
        default=400, ge=1, description="budget of design-point evaluations per run (each is one modal basis per bed modulus)"
    )

    @field_validator("constraints", "concrete_classes", "track_classes")
    @classmethod
    def _unique(cls, v):
        return _distinct(v, "entries")

    @field_validator("speeds_kmh", "sensitivity_speeds_kmh")
    @classmethod
    def _speeds(cls, v):
        return tuple(_distinct_within(v, 10.0, 500.0, "every speed must lie in [10, 500] km/h", "speeds"))

    @field_validator("bed_moduli", "sensitivity_bed_moduli")
    @classmethod
    def _moduli(cls, v):
        return tuple(_distinct_within(v, 1e6, 1e10, "every bed modulus must lie in [1e6, 1e10] N/m³", "bed moduli"))

    @field_validator("bar_diameters")
    @classmethod
    def _bars(cls, v):
        return tuple(sorted(_distinct_within(v, 0.004, 0.05, "every bar diameter must lie in [0.004, 0.05] m",
                                             "bar diameters")))

    @field_validator("quick_overrides")
    @classmethod
    def _quick_sections(cls, v):
        for key in v:
            if key not in SWEEPABLE_SECTIONS:
                raise ValueError(f"unknown config section {key!r}")
        return v

    @field_validator("t2_values")
    @classmethod
    def _t2(cls, v):
        message = "every roadbed thickness must lie in [0.02, 2.0] m (the single layer is not searched)"
        return tuple(sorted(_distinct_within(v, 0.02, 2.0, message, "roadbed thicknesses")))

    @model_validator(mode="after")
    def _consistent(self):
        if self.t1_max <= self.t1_min:
            raise ValueError(f"t1_max must exceed t1_min = {self.t1_min:g} m")
        k = self.fractile_factor
        if self.realisations < 2 and (k is None or k > 0):
            raise ValueError("realisations N < 2 has no standard deviation: give N ≥ 2 or fractile_factor = 0")
        names = [c.name for c in self.load_cases]
        if len(set(names)) != len(names):
            raise ValueError("load_cases: every name must be distinct")
        if k is None or k > 0:
            for c in self.load_cases:
                if c.realisations is not None and c.realisations < 2:
                    raise ValueError(f"load case {c.name!r}: realisations N < 2 has no standard deviation")
        return self

    def k(self) -> float:
        """The fractile factor in use: the given k, else EN 1990 Annex D k_n (variance unknown)."""
        if self.fractile_factor is not None:
            return float(self.fractile_factor)
        from slabtrack.codes.en1990 import fractile_factor

        return fractile_factor(self.realisations)

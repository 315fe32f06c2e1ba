"""``[static]``: the named method model of the EN 16432-2-style static check, and optimisation options.

The standard's clause text is not public (docs/static_method.md), so every rule constant of the
reconstructed calculation chain lives here, in ONE documented model that a user holding the standard can
override from TOML.  Tags in the descriptions follow docs/verification.md (Sources and tolerances): [paper], [standard] (classical formula, quoted
from memory), [assumption] (reconstruction choice).  SI units throughout (N, m, Pa, kg, K).

The clause functions are in :mod:`slabtrack.codes.en16432`; the chain that uses these constants is
:mod:`slabtrack.static.chain`.  The choice of the defaults is documented in ``docs/static_method.md``.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from slabtrack.config.base import StrictModel


class LoadModel(StrictModel):
    """Vehicle load and its distribution (docs/static_method.md, §1 design wheel load / §2 load)."""

    axle_load: float = Field(default=17000.0, le=100000.0, description="axle load, kg [paper]", ge=100, json_schema_extra={"typical": [5000, 40000]})
    g: float = Field(default=9.81, ge=9.7, description="gravity, m/s² [assumption]; 10 is the other option", le=10.0, json_schema_extra={"typical": [9.78, 10.0]})
    daf: float = Field(default=1.5, ge=1.0, description="dynamic amplification factor [paper]", le=10, json_schema_extra={"typical": [1.0, 3.0]})
    wheels: Literal["wheelset", "bogie"] = Field(
        default="wheelset", description="load group on the rail: one wheelset or a two-axle bogie [assumption]"
    )
    wheelbase: float = Field(default=2.5, gt=0, description="bogie wheelbase, m (only for wheels='bogie')", le=50, json_schema_extra={"typical": [1.5, 4.0]})
    wheel_position: Literal["above_seat", "mid_span"] = Field(
        default="above_seat", description="position of the (first) wheel relative to the seats [assumption]"
    )
    gauge_load_spacing: float = Field(
        default=1.5, gt=0, description="lateral distance of the two rail seat loads s_g, m [paper value]"
    )


class RailModel(StrictModel):
    """Rail beam on smeared elastic supports (Zimmermann; docs/static_method.md, §1 rail seat loads)."""

    EI: float = Field(default=6.4e6, gt=0, le=1e9, description="rail bending stiffness, N·m² [paper]", json_schema_extra={"typical": [1000000.0, 20000000.0]})
    seat_spacing: float = Field(default=0.65, gt=0, description="rail seat spacing a, m [paper]", le=5, json_schema_extra={"typical": [0.5, 0.8]})
    pad_stiffness: float = Field(default=34e6, gt=0, description="rail pad stiffness k_p, N/m [paper]", le=1e12, json_schema_extra={"typical": [5000000.0, 1000000000.0]})
    support_stiffness: float | None = Field(
        default=None, gt=0, description="optional series support stiffness per seat, N/m [assumption]"
    )
    seats_each_side: int = Field(default=8, ge=3, le=40, description="seats modelled on each side of the wheel")


class SlabModel(StrictModel):
    """Plate model of the concrete parts (docs/static_method.md, §1 slab model: Westergaard interior load + kei superposition)."""

    enabled: bool = Field(default=True, description="include the slab model in max(beam, slab) [paper]")
    plate: Literal["composite", "panel"] = Field(
        default="composite",
        description="'composite': the bonded two-layer plate on the bed modulus; 'panel': the prefabricated "
        "panel alone as a plate on the roadbed, which acts only as a stiffer support (docs/static_method.md Q1 (a)) [assumption]",
    )
    support_factor: float = Field(
        default=1.0, gt=0, description="panel plate: support modulus under the panel = factor × bed modulus"
    )
    pad_length: float = Field(default=0.15, gt=0, le=2.0, json_schema_extra={"typical": [0.1, 0.4]}, description="loaded pad area length, m [assumption]")
    pad_width: float = Field(default=0.15, gt=0, le=2.0, json_schema_extra={"typical": [0.1, 0.4]}, description="loaded pad area width, m [assumption]")


class LateralModel(StrictModel):
    """Free-free lateral beam on Winkler springs (docs/static_method.md, §1 lateral model)."""

    enabled: bool = True
    effective_width: Literal["seat_spacing", "beam_length", "fixed"] = Field(
        default="beam_length",
        description="b_eff: seat spacing a, the longitudinal characteristic length L_s, or 'fixed' [assumption]",
    )
    fixed_width: float = Field(default=1.0, gt=0, le=20.0, description="b_eff when effective_width='fixed', m")


class TemperatureModel(StrictModel):
    """Temperature gradients used as the lower stress of the fatigue rule (docs/static_method.md, §1 temperature) [assumption]."""

    load: Literal["gradient", "difference"] = Field(
        default="difference",
        description="'difference': a fixed linear temperature difference ΔT (K) across the layer, as the ΔT_M "
        "components of EN 1991-1-5 §6.1.4.1; 'gradient': ΔT = g·t (K/m times the layer depth)",
    )
    positive_difference: float = Field(
        default=15.0, ge=0, description="top warmer, K (EN 1991-1-5 Table 6.1, concrete slab, ΔT_M,heat)"
    )
    negative_difference: float = Field(
        default=8.0, ge=0, description="top cooler, K (EN 1991-1-5 Table 6.1, concrete slab, ΔT_M,cool)"
    )
    positive_gradient: float = Field(default=90.0, ge=0, description="top warmer, K/m (0.09 K/mm)", le=1000, json_schema_extra={"typical": [0, 200]})
    negative_gradient: float = Field(default=45.0, ge=0, description="top cooler, K/m (0.045 K/mm)", le=1000, json_schema_extra={"typical": [0, 200]})
    acts_on: Literal["none", "panel", "roadbed", "panel_and_roadbed", "composite"] = Field(
        default="panel", description="layer(s) over whose depth the linear gradient acts"
    )
    model: Literal["restrained", "bradbury"] = Field(
        default="bradbury", description="infinite restrained plate, or Bradbury finite-slab factor"
    )
    bradbury_stiffness: Literal["layer", "composite"] = Field(
        default="composite",
        description="radius of relative stiffness of the Bradbury factor: the heated layer alone, or the "
        "bonded composite on the bed modulus [assumption]",
    )
    panel_length: float = Field(default=5.2, gt=0, description="panel length between joints, m [paper]", le=100, json_schema_extra={"typical": [2, 20]})
    roadbed_length: float = Field(
        default=5.2, gt=0, description="roadbed length between (notched) joints for Bradbury, m [assumption]"
    )
    alpha_T: float = Field(default=1.0e-5, gt=0, description="thermal expansion coefficient, 1/K", le=1e-3, json_schema_extra={"typical": [5e-06, 2e-05]})


class FatigueRule(StrictModel):
    """Goodman-type fatigue limit f_lim = f (a + b σ_min/f) ≤ c f (docs/static_method.md, §1 fatigue and safety factors, EN 1992-1-1 6.8.7 analogy)."""

    rule: Literal["goodman", "constant"] = "goodman"
    a: float = Field(default=0.5, gt=0, le=1.0, description="limit at σ_min = 0, fraction of f")
    b: float = Field(default=0.45, ge=0, le=1.0, description="slope on σ_min/f")
    c: float = Field(default=0.9, gt=0, le=1.0, description="cap, fraction of f")
    constant: float = Field(default=0.25, gt=0, le=1.0, description="f_lim = constant·f for rule='constant'")


class StrengthModel(StrictModel):
    """Reference flexural tensile strengths f of the fatigue rule (docs/static_method.md, §1 strength) [assumption]."""

    panel_basis: Literal["f_ctm", "f_ctk_005", "f_ctd"] = Field(
        default="f_ctm", description="panel strength from the concrete class (paper Table 3 values)"
    )
    gamma_c: float = Field(default=1.5, ge=1.0, description="partial factor for basis 'f_ctd' [standard]")
    panel_size_effect: bool = Field(
        default=False, description="f_ctm,fl = max((1.6 - h) f_ctm, f_ctm), EN 1992-1-1 Eq. 3.23"
    )
    roadbed_from_panel_class: bool = Field(
        default=False,
        description="diagnostic mode of docs/static_method.md Q2 only: roadbed takes the panel class E and f_ctm "
        "(contradicts the paper's fixed roadbed)",
    )
    poisson: float = Field(default=0.15, ge=0, lt=0.5, description="ν of both layers [paper dynamic model]")
    use_formula_modulus: bool = Field(
        default=False, description="panel E from 22 (f_cm/10)^0.3 GPa instead of the Table 3.1 value"
    )
    use_formula_f_ctm: bool = Field(
        default=False, description="panel f_ctm from 0.3 f_ck^(2/3) instead of the Table 3.1 value"
    )


class OptimiseOptions(StrictModel):
    """Structured global search of paper Eqs. 1-3 (bisection in t2 for each t1, then a 1D scan + refine)."""

    t1_min: float = Field(default=0.05, gt=0, description="lower end of the t1 search, m")
    t1_max: float = Field(default=0.60, gt=0, description="upper end of the t1 search, m")
    t2_max: float = Field(default=1.20, gt=0, description="largest roadbed thickness considered, m")
    t1_scan_points: int = Field(default=111, ge=11, le=5001, description="coarse t1 scan (0.5 cm step)")
    tolerance: float = Field(default=5.0e-5, gt=0, description="thickness tolerance of bisection/refine, m")
    single_layer: bool = Field(default=False, description="optimise the single-layer variant (t2 = 0)")

    @model_validator(mode="after")
    def _ordered(self) -> OptimiseOptions:
        if self.t1_max <= self.t1_min:
            raise ValueError("t1_max must exceed t1_min")
        return self


class StaticConfig(StrictModel):
    """The ``[static]`` section: ONE named method model of the reconstructed EN 16432-2 static check.

    ``method_name`` labels the rule set in every output; change it when you change the constants."""

    method_name: str = Field(default="slabtrack-2026.1", description="label of this rule set")
    bond: Literal["full", "none"] = Field(default="full", description="panel-roadbed bond [paper: full]")
    bed_modulus: float = Field(default=100e6, gt=0, description="Winkler modulus k under the roadbed, N/m³", le=1e12, json_schema_extra={"typical": [1000000.0, 1000000000.0]})
    load: LoadModel = LoadModel()
    rail: RailModel = RailModel()
    slab: SlabModel = SlabModel()
    lateral: LateralModel = LateralModel()
    temperature: TemperatureModel = TemperatureModel()
    fatigue: FatigueRule = FatigueRule()
    strength: StrengthModel = StrengthModel()
    panel_min_thickness: float = Field(
        default=0.18,
        ge=0,
        description="constructive minimum panel thickness, m (docs/static_method.md Q1 (e); e.g. 2 × 50 mm cover + 4 layers of "
        "φ20), inferred from paper §5.1/Fig. 7; 0 switches it off [assumption]",
    )
    optimise: OptimiseOptions = OptimiseOptions()

"""``[rc]``: reinforced-concrete panel model options (Eurocode 2; paper §4 and §5.3; docs/rc_model.md).

Reinforcement geometry (cover, bar diameter, spacing) is part of ``[design.reinforcement]``; the
concrete and steel data come from ``[materials]``.  This section holds the creep and shrinkage
inputs, the crack-width options, the external-restraint model, the fatigue check and the study
grids.  SI units (m, Pa, N); times in days and the relative humidity in percent, as in EC2.

Items marked [assumption] are our interpretation of the paper where it is silent or illegible;
they are documented with their defaults in docs/rc_model.md.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from slabtrack import paper
from slabtrack.config.base import StrictModel


class RCConfig(StrictModel):
    """Options of the reinforced-concrete panel model."""

    # --- creep and shrinkage (EC2 3.1.4, Annex B) -------------------------------------------------
    RH: float = Field(default=80.0, gt=0, lt=100, description="relative humidity, % [assumption]", json_schema_extra={"typical": [20, 100]})
    t0_days: float = Field(default=28.0, gt=0, description="age at loading, days [assumption]", le=1e6)
    t_days: float | None = Field(
        default=None, gt=0, description="age at evaluation, days; None = final values t → ∞"
    )
    t_s_days: float = Field(default=28.0, ge=0, description="age at start of drying, days (finite t only)")
    cement_class: Literal["S", "N", "R"] = Field(default="N", description="EC2 cement class [assumption]")
    h0_rule: Literal["exposed_perimeter", "thickness", "value"] = Field(
        default="exposed_perimeter",
        description="notional size h0: 2A_c/u with u = top + two long sides of the panel [assumption], "
        "h0 = t1, or h0_value",
    )
    h0_value: float | None = Field(default=None, gt=0, description="m, used with h0_rule = 'value'")
    eps_cd0_source: Literal["paper_table3", "ec2_b11"] = Field(
        default="paper_table3",
        description="ε_cd,0 from paper Table 3 (classes not in it fall back to EC2 Eq. B.11), or B.11",
    )

    # --- section and crack width (paper Eqs. 11–19, EC2 7.3.4) ------------------------------------
    bar_layer: Literal["outer", "inner"] = Field(
        default="outer",
        description="bars of the analysed direction in the outer layer (d1 = c + φ/2) or the inner one "
        "(d1 = c + 3φ/2) [assumption, supported by Table 9]",
    )
    k_t_short: float = Field(default=0.6, gt=0, le=1, description="EC2 Eq. 7.9, short-term loading")
    k_t_long: float = Field(default=0.4, gt=0, le=1, description="EC2 Eq. 7.9, long-term loading")
    k1: float = Field(default=0.8, gt=0, description="EC2 7.3.4 (3), high-bond bars")
    k2: float = Field(default=0.5, ge=0.5, le=1.0, description="EC2 7.3.4 (3), bending")
    k3: float = Field(default=3.4, ge=0, description="EC2 7.3.4 (3), recommended")
    k4: float = Field(default=0.425, ge=0, description="EC2 7.3.4 (3), recommended")
    wide_spacing_rule: bool = Field(
        default=True, description="EC2 Eq. 7.14: s_r,max = 1.3 (t1 − x) when s > 5 (c + φ/2)"
    )
    alpha_e: Literal["beta", "Es/Ecm"] = Field(
        default="beta", description="α_e in EC2 Eq. 7.9: the paper's β (default) or E_s/E_cm"
    )
    crack_strain_denominator: Literal["Es", "Ec"] = Field(
        default="Es",
        description="E_s as EC2 Eq. 7.9 (default); 'Ec' reproduces the paper's printed typo, comparison only",
    )
    crack_width_limit: float = Field(default=0.3e-3, gt=0, description="w_k limit, m (paper §5.3)", le=0.01, json_schema_extra={"typical": [5e-05, 0.001]})
    cracking_strength: Literal["f_ctm_fl", "f_ctm"] = Field(
        default="f_ctm_fl",
        description="stress at which the State I extreme fibre cracks (state = 'auto') [assumption]",
    )

    # --- external restraint (paper Eqs. 20–23) ----------------------------------------------------
    l_res: float = Field(default=5.2, gt=0, description="length between restraints, m (panel length) [assumption]", le=1000, json_schema_extra={"typical": [1, 50]})
    w_mc_coefficient: float = Field(default=0.52, gt=0, description="leading constant of Eq. 21 (mm, MPa)")
    w_mc_exponent: float = Field(
        default=0.75, gt=0, le=1.5, description="exponent p of Eq. 21 (illegible in the paper) [assumption]"
    )
    w_mc_bond_factor: float = Field(default=0.22, gt=0, description="bond strength factor 0.22 f_cm of Eq. 21")
    w_mc_free_length: float = Field(
        default=4.0, ge=0, description="bond-free length term 4 σ φ / E_s of Eq. 21 (×φ/E_s)"
    )
    restraint_criterion: Literal["paper", "two_layers", "uncracked_concrete"] = Field(
        default="paper",
        description="new-crack test: F_res of one layer vs N_cr (as printed), both layers, or the "
        "concrete stress between cracks vs f_ctm [assumption]",
    )
    restrained_crack_width: Literal["w_mc", "ec2_total", "max"] = Field(
        default="ec2_total",
        description="reported crack width with full restraint: EC2 Eq. 7.8 at σ_s,tot (default: the only "
        "choice that reproduces the paper's Fig. 14c rise with cover and Fig. 17's 'steel stress governs'), "
        "w_m,c(σ_s,res) of Eq. 21 (the earlier default, independent of the cover), or the larger [assumption]",
    )
    max_cracks: int = Field(default=2000, ge=1, description="cap of the crack-count iteration")

    # --- fatigue (paper §5.3; EC2 6.8 option) -----------------------------------------------------
    fatigue_check: Literal["swt", "ec2_6_8_4", "ec2_6_8_6"] = Field(
        default="swt",
        description="SWT equivalent stress vs k_tot f_u/2 (paper), EC2 6.8.4 (Δσ ≤ Δσ_Rsk/γ_s,fat) or "
        "EC2 6.8.6 (Δσ ≤ 70 MPa)",
    )
    fatigue_k_tot: float = Field(default=0.85, gt=0, le=1, description="total reduction factor (paper)")
    fatigue_limit_ratio: float = Field(default=0.5, gt=0, le=1, description="nominal fatigue limit / f_u (paper)")
    fatigue_sigma_min: Literal["zero", "shrinkage"] = Field(
        default="zero",
        description="pulsating loading σ_min = 0 (paper) or the shrinkage-only steel stress [assumption]",
    )
    fatigue_delta_sigma_Rsk: float = Field(default=162.5e6, gt=0, description="EC2 Table 6.3N, Pa")
    fatigue_gamma_s_fat: float = Field(default=1.15, gt=0, description="EC2 2.4.2.4")
    fatigue_gamma_F_fat: float = Field(default=1.0, gt=0, description="EC2 2.4.2.3")
    fatigue_simplified_range: float = Field(default=70e6, gt=0, description="EC2 6.8.6 (1), Pa")

    # --- loads, panel and steel quantities --------------------------------------------------------
    moment_per_m: float = Field(
        default=paper.FIG10_MAX_MOMENT_LATERAL_NM_PER_M,
        description="default bending moment per metre, N·m/m: the paper's maximum lateral moment 9.72 kNm/m",
        ge=-1e7, le=1e7, json_schema_extra={"typical": [-100000.0, 100000.0]},
    )
    panel_length: float = Field(default=5.2, gt=0, description="panel length, m (8 × 0.65 m) [assumption]", le=100, json_schema_extra={"typical": [2, 20]})
    panel_width: float | None = Field(default=None, gt=0, description="panel width, m; None = design.w1 (2.6 m)", le=20, json_schema_extra={"typical": [1.5, 4]})
    steel_layers_per_panel: int = Field(default=4, ge=1, description="2 directions × top/bottom (Fig. 17)")
    steel_ratio_layers: Literal[1, 2] = Field(
        default=2, description="layers of one direction in the steel ratio of Fig. 15 [assumption]"
    )

    # --- equivalent panel for the dynamic model (docs/stress.md, Panel states) ------------------------------------------
    equivalent_mass: Literal["follows_thickness", "keep_mass"] = Field(
        default="follows_thickness",
        description="the equivalent cracked panel's mass follows the reduced thickness, or keeps ρ t1 "
        "(density scaled) [assumption]",
    )

    # --- studies (Figs. 13–17, Table 9) -----------------------------------------------------------
    study_classes: dict[str, float] = Field(
        default_factory=lambda: dict(paper.TABLE5_T1_M),
        description="panel class → thickness (m) for Table 9 and Figs. 13–14 (paper Table 5)",
    )
    cover_range: tuple[float, float, float] = Field(
        default=(0.010, 0.050, 0.001), description="Figs. 13–14 covers: start, stop, step, m [assumption]"
    )
    fig15_spacings: tuple[float, ...] = Field(
        default=(0.10, 0.14, 0.20), description="Figs. 15–16 spacings, m [assumption]"
    )
    fig15_bar_diameters: tuple[float, float, float] = Field(
        default=(0.006, 0.025, 0.0005), description="Figs. 15–16 bar-diameter sweep start, stop, step, m"
    )
    fig17_bar_diameters: tuple[float, ...] = Field(
        default=(0.008, 0.010, 0.012, 0.016, 0.020, 0.025), description="Fig. 17 bar diameters, m"
    )
    spacing_range: tuple[float, float, float] = Field(
        default=(0.050, 1.300, 0.005),
        description="minimum-steel search spacings: start, stop, step, m; stop = half the panel width "
        "(two bars across it) [grid is an assumption]",
    )

    @field_validator("cover_range", "fig15_bar_diameters", "spacing_range")
    @classmethod
    def _grid(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        start, stop, step = v
        if not (start > 0 and stop > start and step > 0):
            raise ValueError("grid must be (start > 0, stop > start, step > 0)")
        return v

    @field_validator("fig15_spacings", "fig17_bar_diameters")
    @classmethod
    def _positive_list(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if not v or any(not x > 0 for x in v):
            raise ValueError("must be a non-empty list of positive numbers")
        return v

    @field_validator("study_classes")
    @classmethod
    def _thicknesses(cls, v: dict[str, float]) -> dict[str, float]:
        if not v or any(not 0 < t <= 2.0 for t in v.values()):
            raise ValueError("needs at least one class with a thickness in (0, 2] m")
        return v

    @model_validator(mode="after")
    def _h0_value_given(self) -> RCConfig:
        if self.h0_rule == "value" and self.h0_value is None:
            raise ValueError("h0_rule = 'value' needs h0_value")
        return self

"""The paper's published values — ONE place, imported by config defaults, studies and the report.

Transcribed from Aggestam et al., *Eng. Struct.* 254 (2022) 113749 (tables and figure captions of §5 and
§6; the bracketed IDs are the checks of docs/verification.md).  Tolerances are the acceptance bands of
the reproduction report; a tolerance marked "band" is a plausibility band for results driven by random
irregularities or unpublished inputs, not a precision claim.  Units are SI unless the name says
otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

from slabtrack.types import PANEL_CLASSES, PANEL_STATES, TRACK_CLASSES

__all__ = ["PANEL_CLASSES", "PANEL_STATES", "TRACK_CLASSES"]  # re-exported for the report

SOURCE = "Aggestam, Nielsen, Lundgren, Zandi, Ekberg, Eng. Struct. 254 (2022) 113749"

PANEL_STATE_LABELS = {"uncracked": "uncracked", "cracked_short": "cracked st", "cracked_long": "cracked lt"}


@dataclass(frozen=True)
class Tol:
    """Acceptance band: |ours − paper| ≤ abs, or |ours/paper − 1| ≤ rel, or ours/paper within factor."""

    abs: float | None = None
    rel: float | None = None
    factor: float | None = None
    label: str = ""

    def accepts(self, ours: float, paper: float) -> bool:
        if self.abs is not None:
            return abs(ours - paper) <= self.abs + 1e-12
        if self.rel is not None:
            return abs(ours / paper - 1.0) <= self.rel + 1e-12
        if self.factor is not None:
            return paper / self.factor <= ours <= paper * self.factor
        return True

    def describe(self, scale: float = 1.0, unit: str = "") -> str:
        if self.label:
            return self.label
        if self.abs is not None:
            return f"±{self.abs * scale:g}{(' ' + unit) if unit else ''}"
        if self.rel is not None:
            return f"±{self.rel * 100:g} %"
        if self.factor is not None:
            return f"factor {self.factor:g}"
        return "–"


# ---------------------------------------------------------------------------------- §5.1 static
#: Table 5 (17 t axle load): CO2 kg/m, t1 m, w1 m, t2 m, w2 m per panel class [S6–S8].
TABLE5 = {
    "C25/30": {"co2_kg_per_m": 137.0, "t1_m": 0.19, "w1_m": 2.6, "t2_m": 0.26, "w2_m": 3.2},
    "C40/50": {"co2_kg_per_m": 147.0, "t1_m": 0.18, "w1_m": 2.6, "t2_m": 0.15, "w2_m": 3.2},
    "C50/60": {"co2_kg_per_m": 152.0, "t1_m": 0.18, "w1_m": 2.6, "t2_m": 0.090, "w2_m": 3.2},
}
#: Acceptance bands for Table 5.
TABLE5_TOL = {
    "co2_kg_per_m": Tol(rel=0.03),
    "t1_m": Tol(abs=0.01),
    "t2_m": Tol(abs=0.02),
    "w1_m": Tol(abs=1e-3),
    "w2_m": Tol(abs=1e-3),
}
TABLE5_AXLE_LOAD_T = 17.0
#: Fig. 6: pass/fail maps at these axle loads; Fig. 7: axle loads 15–30 t.
FIG6_AXLE_LOADS_T = (17.0, 25.0)
FIG7_RANGE_T = (15.0, 30.0)
#: Fig. 7 trend targets: t1 varies by at most this over 15–30 t; t2 rises monotonically.
FIG7_MAX_T1_VARIATION_M = 0.02
DAF = 1.5  # [S4]

# ------------------------------------------------------------------------------------ §5.3 RC
#: Table 9 stiffness ratios EI_II/EI_I (c = 20 mm, φ20/140, Table 5 thicknesses) [R15, R16].
TABLE9_T1_M = {"C25/30": 0.19, "C40/50": 0.18, "C50/60": 0.18}
TABLE9_RATIO_SHORT = {"C25/30": 0.339, "C40/50": 0.318, "C50/60": 0.307}
TABLE9_RATIO_LONG = {"C25/30": 0.274, "C40/50": 0.266, "C50/60": 0.261}
TABLE9_RATIO_SHORT_TOL = Tol(abs=0.005, label="±0.5 points")
#: Table 9 as (State II short / State I, State II long / State I) per class (the table is garbled in
#: the available text; the percentages are the legible part).
TABLE9 = {c: (TABLE9_RATIO_SHORT[c], TABLE9_RATIO_LONG[c]) for c in TABLE9_RATIO_SHORT}
TABLE9_RATIO_LONG_TOL = Tol(abs=0.010, label="±1 point (C25/30 target)")
#: Legible EI values of Table 9 for C25/30, MN·m²/m (the other classes' printed values are garbled) [R17].
TABLE9_EI_C2530_MNm2 = {"state2_short": 7.0, "state2_long": 5.7}
TABLE9_EI_TOL = Tol(abs=0.15e6, label="±0.15 MN·m²/m")
#: Mean flexural tensile strength of C25/30 at t1 = 0.19 m (Eq. 24) [T5].
F_CTM_FL_C2530_019_PA = 3.67e6
F_CTM_FL_TOL = Tol(abs=0.005e6, label="±0.005 MPa (rounding)")
#: The paper's maximum lateral moment used by the RC study (Figs 13–17), N·m/m [T2].
RC_MOMENT_NM_PER_M = 9.72e3  # = FIG10_MAX_MOMENT_LATERAL_NM_PER_M
CRACK_WIDTH_LIMIT_M = 0.3e-3  # [R28]
YIELD_STRESS_PA = 500e6  # f_ys, Table 4
#: The standard's example reinforcement (φ20/140, 4 layers) per 5.2 × 2.6 m panel [R25], derived.
STANDARD_STEEL_KG_PER_PANEL = 946.6
STANDARD_STEEL_CO2_KG_PER_PANEL = 518.7

# ------------------------------------------------------------------------------ §5.2 dynamics
SPEEDS_KMH = (250.0, 300.0)
#: Table 6 (250 km/h) and Table 7 (300 km/h): std/mean of the maximum contact force over 5 realisations
#: per track class and panel state [V17, V18].
TABLE6 = {
    "A": (0.027, 0.026, 0.028),
    "B": (0.035, 0.034, 0.036),
    "C": (0.050, 0.049, 0.051),
    "D": (0.062, 0.059, 0.062),
    "E": (0.069, 0.067, 0.069),
}
TABLE7 = {
    "A": (0.020, 0.016, 0.021),
    "B": (0.028, 0.022, 0.028),
    "C": (0.037, 0.030, 0.040),
    "D": (0.045, 0.038, 0.048),
    "E": (0.050, 0.041, 0.054),
}
SPREAD_TABLES = {250.0: TABLE6, 300.0: TABLE7}
#: Tables 6–7 per (speed km/h, panel state): {class: std/mean}.
TABLES_6_7: dict[tuple[int, str], dict[str, float]] = {
    (int(v), state): {c: row[j] for c, row in table.items()}
    for v, table in SPREAD_TABLES.items()
    for j, state in enumerate(PANEL_STATES)
}
#: The one criterion of Tables 6–8 (docs/verification.md, Reproduction targets): the paper's spreads are
#: themselves 5-realisation estimates, so ours/paper is judged against the sampling of such estimates.
SPREAD_CRITERION = ("ours/paper inside the 90 % range of the ratio of two independent estimates from as many "
                    "realisations")
N_REALISATIONS = 5
#: Fig. 8 statements: F_max/P0 ≤ DAF for classes A and B at 250 km/h; above DAF in some class ≥ C [V15].
FIG8_DAF_CONSERVATIVE_CLASSES = ("A", "B")

# ------------------------------------------------------------------------------ §5.2 stresses
#: Figs 9–11 (C25/30, t1 0.19, t2 0.26, class C, 250 km/h, uncracked, one realisation) [T1–T3].
FIG9_MAX_MOMENT_LONGITUDINAL_NM_PER_M = 8.54e3
FIG10_MAX_MOMENT_LATERAL_NM_PER_M = 9.72e3
FIG11_MAX_PRINCIPAL_STRESS_PA = 1.63e6
STRESS_TOL = Tol(rel=0.25)
#: Field name of each stress quantity in a stress result (``StressField.summary``).
STRESS_FIELDS = {
    "moment_longitudinal": "max_moment_longitudinal_Nm_per_m",
    "moment_lateral": "max_moment_lateral_Nm_per_m",
    "principal_stress": "max_principal_stress_Pa",
}
#: The three maxima of Figs 9–11 under those field names (N·m/m, N·m/m, Pa).
STRESS_MAXIMA = dict(zip(STRESS_FIELDS.values(), (FIG9_MAX_MOMENT_LONGITUDINAL_NM_PER_M,
                                                  FIG10_MAX_MOMENT_LATERAL_NM_PER_M,
                                                  FIG11_MAX_PRINCIPAL_STRESS_PA), strict=True))
#: Table 8: std/mean over five realisations [T4].
TABLE8 = {"moment_lateral": 0.072, "moment_longitudinal": 0.059, "principal_stress": 0.071}
#: Table 8 under the field names of a stress result.
TABLE8_BY_FIELD = {STRESS_FIELDS[k]: v for k, v in TABLE8.items()}

# ------------------------------------------------------------------------------ §5.2 thickness
#: Fig. 12: the panel cracks for t1 ≤ 10 cm; smallest crack-free thickness reported as 10 cm (±2 cm) [T7].
FIG12_CRACK_THICKNESS_M = 0.10
FIG12_TOL = Tol(abs=0.02)
#: §6: 19 → 10 cm cuts the concrete CO2 by 35 %; Eq. 1 gives 33.4 % (137.7 → 91.7 kg/m) [T9].
CO2_SAVING_FRACTION = 0.35
CO2_SAVING_EQ1_FRACTION = 0.334
CO2_SAVING_TOL = Tol(abs=0.02, label="±2 points")

# ------------------------------------------------------------------------------ §2, §4 inputs
#: Table 3: basic drying shrinkage ε_cd,0 of the three panel classes (RH 80 %, cement N).
TABLE3_EPS_CD_0 = {"C25/30": 2.9e-4, "C40/50": 2.4e-4, "C50/60": 2.1e-4}
#: Table 5: optimised panel thickness of each class (used by Table 9 and Figs 13–14), m.
TABLE5_T1_M = {c: row["t1_m"] for c, row in TABLE5.items()}
#: Cement content of the three panel classes, kg/m³ (Section 2.2).
CEMENT_CONTENT_KG_PER_M3 = {"C25/30": 290.0, "C40/50": 390.0, "C50/60": 430.0}

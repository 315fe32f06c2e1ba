"""Doubly reinforced panel strip per metre width: State I (uncracked, transformed) and State II
(cracked) section properties, bending stiffness, shrinkage load and stresses (paper Eqs. 11–15,
docs/rc_model.md, Model and equations).

Conventions: SI units, width w = 1 m so areas are m²/m, inertias m⁴/m, forces N/m and moments
N·m/m.  Depths are measured from the top face; the bars of one layer have the area per unit width
a_s = A_s/s.  Tension is positive; z is measured downward from the neutral axis, so a positive
(sagging) moment puts the bottom layer in tension.  The section is symmetric, so a negative moment
gives the same results with the top layer in tension.

All panel functions broadcast over NumPy arrays (cover, bar diameter, spacing, moment, ...), which
is what makes the Fig. 17 spacing search and the cover studies loop-free.  The general
:func:`transformed_section` (any T-shape, any bar layers) is used for the textbook checks and as an
independent cross-check of the panel closed forms.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.rc.materials import PanelMaterials, Term

Layer = Literal["outer", "inner"]


# --------------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PanelGeometry:
    """Strip geometry: thickness t1, cover c to the outer bars, bar diameter φ and spacing s (m).

    Scalars or broadcastable arrays.  Bars of the analysed direction lie in the outer layer
    (d1 = c + φ/2) or under the crossing bars (d1 = c + 3φ/2) [assumption, docs/rc_model.md, Model and equations]."""

    t1: ArrayLike
    cover: ArrayLike
    bar_diameter: ArrayLike
    spacing: ArrayLike
    layer: Layer = "outer"

    @property
    def d1(self) -> np.ndarray:
        """Depth of the top bars of the analysed direction, m."""
        extra = 0.5 if self.layer == "outer" else 1.5
        return np.asarray(self.cover, dtype=float) + extra * np.asarray(self.bar_diameter, dtype=float)

    @property
    def d2(self) -> np.ndarray:
        """Depth of the bottom bars, d2 = t1 − d1 (symmetric mesh), m."""
        return np.asarray(self.t1, dtype=float) - self.d1

    @property
    def bar_cover(self) -> np.ndarray:
        """Concrete cover of the analysed bars (c for the outer layer, c + φ for the inner one), m;
        the c of EC2 Eq. 7.11."""
        return self.d1 - 0.5 * np.asarray(self.bar_diameter, dtype=float)

    @property
    def a_s(self) -> np.ndarray:
        """Steel area of one layer per unit width, π φ²/4 / s (m²/m)."""
        phi = np.asarray(self.bar_diameter, dtype=float)
        return np.pi * phi**2 / 4.0 / np.asarray(self.spacing, dtype=float)

    def validate(self, prefix: str = "design") -> PanelGeometry:
        """Raise :class:`SlabtrackInputError` naming the field for impossible geometry."""
        f = f"{prefix}.reinforcement"
        t1 = np.asarray(self.t1, dtype=float)
        for name, value, field in (
            ("t1", t1, f"{prefix}.t1"),
            ("cover", self.cover, f"{f}.cover"),
            ("bar_diameter", self.bar_diameter, f"{f}.bar_diameter"),
            ("spacing", self.spacing, f"{f}.spacing"),
        ):
            v = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise SlabtrackInputError(field, f"{name} must be a finite number > 0, got {_show(value)}")
        if np.any(np.asarray(self.cover, dtype=float) >= t1 / 2):
            raise SlabtrackInputError(f"{f}.cover", f"cover must be < t1/2, got {_show(self.cover)} with t1 = {_show(t1)}")
        if np.any(np.asarray(self.spacing, dtype=float) <= np.asarray(self.bar_diameter, dtype=float)):
            raise SlabtrackInputError(
                f"{f}.spacing", f"spacing must exceed the bar diameter, got {_show(self.spacing)} ≤ {_show(self.bar_diameter)}"
            )
        if np.any(self.d1 >= t1 / 2):
            raise SlabtrackInputError(
                f"{f}.bar_diameter", "the bars do not fit: cover + bar diameter reaches the mid-depth of the panel"
            )
        return self

    @classmethod
    def from_design(cls, design, layer: Layer = "outer") -> PanelGeometry:
        """Geometry of a :class:`~slabtrack.config.design.SlabTrackDesign`, validated."""
        r = design.reinforcement
        return cls(design.t1, r.cover, r.bar_diameter, r.spacing, layer).validate()


def _show(v: ArrayLike) -> str:
    a = np.asarray(v, dtype=float)
    return f"{float(a):g}" if a.ndim == 0 else f"[{a.min():g} … {a.max():g}]"


# --------------------------------------------------------------------------------------------------
# Section properties of the panel strip
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SectionProperties:
    """Neutral-axis depth x (m from the top), transformed area A (m²/m) and centroidal inertia I
    (m⁴/m) in the concrete units of the modular ratio β used.  ``top_in_tension`` flags State II
    sections whose neutral axis lies above the top bars (docs/rc_model.md, Model and equations)."""

    state: Literal["I", "II"]
    x: np.ndarray
    A: np.ndarray
    I: np.ndarray
    beta: np.ndarray
    top_in_tension: np.ndarray


def state1_properties(t1: ArrayLike, d1: ArrayLike, d2: ArrayLike, a_s: ArrayLike, beta: ArrayLike) -> SectionProperties:
    """State I transformed section (docs/rc_model.md, Model and equations, [derived]; not printed in the paper):
    A_I = t1 + 2 (β − 1) a_s, centroid at t1/2, I_I = t1³/12 + (β − 1) a_s [(t1/2 − d1)² + (d2 − t1/2)²]."""
    t1, d1, d2, a_s, beta = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (t1, d1, d2, a_s, beta)))
    x = t1 / 2.0
    A = t1 + 2.0 * (beta - 1.0) * a_s
    I = t1**3 / 12.0 + (beta - 1.0) * a_s * ((x - d1) ** 2 + (d2 - x) ** 2)
    return SectionProperties("I", x, A, I, beta, np.zeros(x.shape, dtype=bool))


def state2_properties(d1: ArrayLike, d2: ArrayLike, a_s: ArrayLike, beta: ArrayLike) -> SectionProperties:
    """State II (cracked) section, paper Eqs. (11)–(12).

    Neutral axis from the first-moment condition x²/2 + (β − 1) a_s (x − d1) − β a_s (d2 − x) = 0,
    closed form x = −B + √(B² − 2C), B = (2β − 1) a_s, C = −[(β − 1) a_s d1 + β a_s d2] (valid for
    x ≥ d1).  If that root lies above the top bars they are in cracked tension and the equation
    becomes x²/2 + β a_s (x − d1) − β a_s (d2 − x) = 0 (flagged as ``top_in_tension``)
    [assumption, docs/rc_model.md, Model and equations].  A_eff = x + (β − 1) a_s + β a_s and
    I_eff = x³/3 + (β − 1) a_s (x − d1)² + β a_s (d2 − x)² (Eq. 12), centroidal because x solves Eq. 11."""
    d1, d2, a_s, beta = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (d1, d2, a_s, beta)))
    B = (2.0 * beta - 1.0) * a_s
    C = -((beta - 1.0) * a_s * d1 + beta * a_s * d2)
    x = -B + np.sqrt(B**2 - 2.0 * C)
    top_tension = x < d1
    # Top bars in tension: B' = 2 β a_s, C' = −β a_s (d1 + d2).
    B_t = 2.0 * beta * a_s
    x_t = -B_t + np.sqrt(B_t**2 + 2.0 * beta * a_s * (d1 + d2))
    x = np.where(top_tension, x_t, x)
    n_top = np.where(top_tension, beta, beta - 1.0)
    A = x + n_top * a_s + beta * a_s
    I = x**3 / 3.0 + n_top * a_s * (x - d1) ** 2 + beta * a_s * (d2 - x) ** 2
    return SectionProperties("II", x, A, I, beta, top_tension)


def section_properties(geom: PanelGeometry, beta: ArrayLike, state: Literal["I", "II"]) -> SectionProperties:
    """State I or State II properties of the strip ``geom`` for modular ratio β."""
    if state == "I":
        return state1_properties(geom.t1, geom.d1, geom.d2, geom.a_s, beta)
    return state2_properties(geom.d1, geom.d2, geom.a_s, beta)


# --------------------------------------------------------------------------------------------------
# Loads and stresses
# --------------------------------------------------------------------------------------------------


def shrinkage_force(E_s: ArrayLike, eps_cs: ArrayLike, a_s: ArrayLike) -> np.ndarray:
    """Shrinkage load of one layer per metre, F_cs = E_s ε_cs,∞ A_s w/s, paper Eq. (13) (N/m).  It acts
    at both layers and puts the concrete in tension."""
    return np.asarray(E_s, dtype=float) * np.asarray(eps_cs, dtype=float) * np.asarray(a_s, dtype=float)


def concrete_stress(
    z: ArrayLike, props: SectionProperties, F_cs: ArrayLike, M: ArrayLike, d1: ArrayLike, d2: ArrayLike
) -> np.ndarray:
    """Navier stress in the (transformed) concrete at z below the neutral axis, paper Eq. (14):

        σ_c(z) = 2 F_cs/A_eff + [F_cs (e_s1 + e_s2) + M]/I_eff · z,  e_s1 = d1 − x, e_s2 = d2 − x.

    In State I, x = t1/2 and A_I, I_I are used (docs/rc_model.md, Model and equations).  Pa; tension positive."""
    F = np.asarray(F_cs, dtype=float)
    e_sum = (np.asarray(d1, dtype=float) - props.x) + (np.asarray(d2, dtype=float) - props.x)
    return 2.0 * F / props.A + (F * e_sum + np.asarray(M, dtype=float)) / props.I * np.asarray(z, dtype=float)


@dataclass(frozen=True)
class PanelStresses:
    """Stresses of the strip under moment and shrinkage (Pa, tension positive)."""

    sigma_c_top: np.ndarray  #: concrete, top fibre (Eq. 14 at z = −x)
    sigma_c_bottom: np.ndarray  #: concrete, bottom fibre (meaningful in State I only)
    sigma_s_tension: np.ndarray  #: steel of the tension layer (Eq. 15 at e_s2)
    sigma_s_compression: np.ndarray  #: steel of the other layer (Eq. 15 at e_s1)
    sigma_s_shrinkage: np.ndarray  #: tension-layer steel stress under shrinkage alone (M = 0)


def panel_stresses(
    geom: PanelGeometry, props: SectionProperties, E_s: float, eps_cs: float, M: ArrayLike
) -> PanelStresses:
    """Concrete and steel stresses, paper Eqs. (13)–(15):

        σ_s = −F_cs s/(A_s w) + β σ_c(e_s2)   (the first term equals −E_s ε_cs).

    ``M`` is used by magnitude (symmetric section, see the module docstring)."""
    Mabs = np.abs(np.asarray(M, dtype=float))
    d1, d2 = geom.d1, geom.d2
    F = shrinkage_force(E_s, eps_cs, geom.a_s)
    t1 = np.asarray(geom.t1, dtype=float)

    def sig(z: ArrayLike, m: ArrayLike) -> np.ndarray:
        return concrete_stress(z, props, F, m, d1, d2)

    free = -E_s * eps_cs
    return PanelStresses(
        sigma_c_top=sig(-props.x, Mabs),
        sigma_c_bottom=sig(t1 - props.x, Mabs),
        sigma_s_tension=free + props.beta * sig(d2 - props.x, Mabs),
        sigma_s_compression=free + props.beta * sig(d1 - props.x, Mabs),
        sigma_s_shrinkage=free + props.beta * sig(d2 - props.x, 0.0),
    )


# --------------------------------------------------------------------------------------------------
# Bending stiffness (Table 9)
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SectionStiffness:
    """Bending stiffness per metre (N·m²/m) of the panel strip, paper Table 9.

    ``EI = E_c,eff I`` with I of the transformed section in units of the same E_c,eff; the ratios
    are relative to the short-term State I stiffness (docs/rc_model.md, Model and equations)."""

    panel_class: str
    t1: float
    EI_state1: float
    EI_state1_long: float
    EI_state2_short: float
    EI_state2_long: float
    ratio_short: float
    ratio_long: float
    x_state2_short: float
    x_state2_long: float
    phi_creep: float
    eps_cs: float
    h0: float
    E_c: float
    E_c_eff_long: float
    beta_short: float
    beta_long: float


def stiffness(geom: PanelGeometry, mat: PanelMaterials) -> SectionStiffness:
    """State I and State II, short and long term, bending stiffness of one strip (scalar geometry)."""
    out = {}
    for term in ("short", "long"):
        beta = mat.beta(term)
        E = mat.E_c_eff(term)
        p1 = section_properties(geom, beta, "I")
        p2 = section_properties(geom, beta, "II")
        out[term] = (E * float(p1.I), E * float(p2.I), float(p2.x), beta)
    EI1 = out["short"][0]
    return SectionStiffness(
        panel_class=mat.panel_class,
        t1=float(geom.t1),
        EI_state1=EI1,
        EI_state1_long=out["long"][0],
        EI_state2_short=out["short"][1],
        EI_state2_long=out["long"][1],
        ratio_short=out["short"][1] / EI1,
        ratio_long=out["long"][1] / EI1,
        x_state2_short=out["short"][2],
        x_state2_long=out["long"][2],
        phi_creep=mat.phi_creep,
        eps_cs=mat.eps_cs,
        h0=mat.h0,
        E_c=mat.E_c,
        E_c_eff_long=mat.E_c_eff("long"),
        beta_short=out["short"][3],
        beta_long=out["long"][3],
    )


def section_stiffness(config: SlabtrackConfig, panel_class: str | None = None, t1: float | None = None) -> SectionStiffness:
    """Table 9 stiffness of the panel of ``config`` (optionally another class/thickness; the
    reinforcement is ``config.design.reinforcement``)."""
    from slabtrack.rc.materials import panel_materials

    design = config.design
    if panel_class is not None or t1 is not None:
        design = design.with_(
            **({"panel_class": panel_class} if panel_class is not None else {}), **({"t1": t1} if t1 is not None else {})
        )
    geom = PanelGeometry.from_design(design, config.rc.bar_layer)
    return stiffness(geom, panel_materials(config, design.panel_class, design.t1))


def term_stiffness(geom: PanelGeometry, mat: PanelMaterials, term: Term, state: Literal["I", "II"]) -> float:
    """E_c,eff I of one state and term (N·m²/m)."""
    return mat.E_c_eff(term) * float(section_properties(geom, mat.beta(term), state).I)


# --------------------------------------------------------------------------------------------------
# General transformed section (textbook checks; independent of the panel closed forms)
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TransformedSection:
    """Result of :func:`transformed_section`: neutral axis / centroid depth ``x`` from the top, area
    and centroidal inertia in concrete units."""

    x: float
    A: float
    I: float
    cracked: bool

    def concrete_stress(self, M: float, depth: float) -> float:
        """σ = M (depth − x)/I at a concrete fibre (tension positive for a sagging M)."""
        return M * (depth - self.x) / self.I

    def steel_stress(self, M: float, depth: float, n: float) -> float:
        """σ_s = n M (d − x)/I at a bar at ``depth``."""
        return n * M * (depth - self.x) / self.I


def transformed_section(
    h: float,
    b_web: float,
    bars: Sequence[tuple[float, float]],
    n: float,
    cracked: bool,
    b_flange: float | None = None,
    h_flange: float = 0.0,
) -> TransformedSection:
    """Transformed elastic section of a rectangle or T-section under sagging bending.

    ``bars`` are (area, depth from top).  Uncracked: gross concrete plus (n − 1) A_s for every bar.
    Cracked (State II): concrete in compression only; bars in the compression zone count (n − 1) A_s,
    bars in tension n A_s; x solves the first-moment condition (e.g. Warner et al. 2007, §3; paper
    Eq. 11 for the symmetric panel).  Consistent units (mm or m)."""
    bf = b_web if b_flange is None else b_flange
    hf = h_flange if b_flange is not None else 0.0

    def width_moments(x: float, power: int) -> float:
        """∫_0^x b(y) (x − y)^power dy for the T-shaped outline (power 0, 1, 2)."""
        def strip(y0: float, y1: float, b: float) -> float:
            y1c = min(max(y1, y0), x)
            if y1c <= y0:
                return 0.0
            return b * ((x - y0) ** (power + 1) - (x - y1c) ** (power + 1)) / (power + 1)

        return strip(0.0, hf, bf) + strip(hf, h, b_web)

    if not cracked:
        A = bf * hf + b_web * (h - hf)
        S = bf * hf * hf / 2 + b_web * (h - hf) * (hf + h) / 2
        for a, d in bars:
            A += (n - 1.0) * a
            S += (n - 1.0) * a * d
        xc = S / A
        I = (
            bf * hf**3 / 12 + bf * hf * (xc - hf / 2) ** 2
            + b_web * (h - hf) ** 3 / 12 + b_web * (h - hf) * (xc - (hf + h) / 2) ** 2
        )
        I += sum((n - 1.0) * a * (d - xc) ** 2 for a, d in bars)
        return TransformedSection(xc, A, I, False)

    def factor(d: float, x: float) -> float:
        return n - 1.0 if d < x else n

    def first_moment(x: float) -> float:
        return width_moments(x, 1) + sum(factor(d, x) * a * (x - d) for a, d in bars)

    x = brentq(first_moment, 1e-12 * h, h, xtol=1e-14 * h, rtol=1e-14)
    A = width_moments(x, 0) + sum(factor(d, x) * a for a, d in bars)
    I = width_moments(x, 2) + sum(factor(d, x) * a * (d - x) ** 2 for a, d in bars)
    return TransformedSection(x, A, I, True)

"""Minimum reinforcement per panel and its CO2 (paper Fig. 17, docs/rc_model.md, Model and equations).

For every bar diameter, the largest spacing on the search grid whose State II long-term response
at the design moment satisfies fatigue (σ_eq ≤ σ_f,red), crack width (w ≤ 0.3 mm) and yield
(σ_s ≤ f_yk).  The grid is scanned (not bisected) because pass/fail is not monotone across the
EC2 7.3.4 (3) switch at s = 5 (c + φ/2).  One vectorised evaluation covers all diameters × spacings.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.codes import ec2
from slabtrack.codes.co2 import steel_co2
from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.rc.check import Restraint, evaluate
from slabtrack.rc.materials import Term, panel_materials
from slabtrack.rc.section import PanelGeometry


def steel_mass_per_area(bar_diameter: ArrayLike, spacing: ArrayLike, density: float, layers: int = 4) -> np.ndarray:
    """Steel mass per panel area, layers · (π φ²/4)/s · ρ_s (kg/m²; 4 layers = 2 directions × top/bottom)."""
    phi = np.asarray(bar_diameter, dtype=float)
    return layers * np.pi * phi**2 / 4.0 / np.asarray(spacing, dtype=float) * density


def panel_area(config: SlabtrackConfig) -> float:
    """Panel plan area, m² (``rc.panel_length`` × ``rc.panel_width`` or ``design.w1``) [assumption 5.2 × 2.6 m]."""
    width = config.rc.panel_width if config.rc.panel_width is not None else config.design.w1
    return config.rc.panel_length * width


def steel_mass_per_panel(config: SlabtrackConfig, bar_diameter: ArrayLike, spacing: ArrayLike) -> np.ndarray:
    """Steel mass of one panel, kg (paper Fig. 17; ρ_s = 7800 kg/m³)."""
    steel = config.materials.steel
    return steel_mass_per_area(bar_diameter, spacing, steel.density, config.rc.steel_layers_per_panel) * panel_area(config)


def steel_ratio(bar_diameter: ArrayLike, spacing: ArrayLike, t1: ArrayLike, layers: int = 2) -> np.ndarray:
    """Steel ratio of Fig. 15: steel area of ``layers`` layers of one direction over the slab section,
    layers · (π φ²/4)/(s t1) [assumption: both layers]."""
    phi = np.asarray(bar_diameter, dtype=float)
    return layers * np.pi * phi**2 / 4.0 / (np.asarray(spacing, dtype=float) * np.asarray(t1, dtype=float))


def spacing_grid(config: SlabtrackConfig) -> np.ndarray:
    start, stop, step = config.rc.spacing_range
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    return start + step * np.arange(n)


@dataclass(frozen=True)
class MinSteelResult:
    """Largest admissible spacing for one bar diameter and the panel's steel and CO2 (SI, kg)."""

    bar_diameter_m: float
    max_spacing_m: float | None  #: None: no spacing on the grid passes
    steel_kg_per_panel: float | None
    co2_kg_per_panel: float | None
    governing: str  #: criterion failing just beyond max_spacing: fatigue, crack_width, yield, restraint, spacing_range
    steel_stress_Pa: float | None
    crack_width_m: float | None
    fatigue_equivalent_stress_Pa: float | None
    steel_ratio: float | None
    meets_ec2_7_1: bool | None  #: one layer ≥ A_s,min of EC2 Eq. 7.1 (k_c 0.4, σ_s = f_yk); information only
    reference_steel_kg_per_panel: float  #: φ20/140 (EN 16432-2 example, paper Table 4)
    reference_co2_kg_per_panel: float
    restraint: str
    moment_Nm_per_m: float

    def to_dict(self) -> dict:
        return asdict(self)


_CRITERIA = ("fatigue", "crack_width", "yield", "restraint")


def min_steel_search(
    config: SlabtrackConfig,
    moment_per_m: float | None = None,
    restraint: Restraint = "none",
    term: Term = "long",
    bar_diameters: ArrayLike | None = None,
) -> list[MinSteelResult]:
    """Fig. 17 search for ``config.rc.fig17_bar_diameters`` (or ``bar_diameters``) over
    ``config.rc.spacing_range``; State II, long term by default (docs/rc_model.md, Model and equations: the moment is reused for
    all steel configurations)."""
    rc = config.rc
    M = float(rc.moment_per_m if moment_per_m is None else moment_per_m)
    if not np.isfinite(M):
        raise SlabtrackInputError("moment", f"must be finite, got {M!r}")
    if restraint not in ("none", "full"):
        raise SlabtrackInputError("restraint", f"must be 'none' or 'full', got {restraint!r}")
    phis = np.asarray(rc.fig17_bar_diameters if bar_diameters is None else bar_diameters, dtype=float).reshape(-1)
    s = spacing_grid(config)
    design = config.design
    t1, c = float(design.t1), float(design.reinforcement.cover)
    PanelGeometry(t1, c, phis, max(s.max(), phis.max() * 1.0001), rc.bar_layer).validate()
    geom = PanelGeometry(t1, c, phis[:, None], s[None, :], rc.bar_layer)
    mat = panel_materials(config)
    r = evaluate(geom, mat, rc, M, restraint, term, "II")
    allowed = s[None, :] > phis[:, None]
    ok = {
        "fatigue": r.fatigue_ok,
        "crack_width": r.crack_ok,
        "yield": r.yield_ok,
        "restraint": r.restraint_converged,
    }
    util = {
        "fatigue": r.fatigue_equivalent / r.fatigue_limit,
        "crack_width": r.w / rc.crack_width_limit,
        "yield": r.sigma_s_max / mat.f_yk,
        "restraint": np.where(r.restraint_converged, 0.0, np.inf),
    }
    passed = r.passed & allowed
    mass = steel_mass_per_panel(config, phis[:, None], s[None, :])
    ref_mass = float(steel_mass_per_panel(config, 0.020, 0.140))
    a_min = ec2.A_s_min(
        ec2.k_c_bending_rectangular(0.0, t1, mat.f_ctm), ec2.k_size(t1), mat.f_ctm, t1 / 2.0, mat.f_yk
    )
    out = []
    for i, phi in enumerate(phis):
        idx = np.flatnonzero(passed[i])
        if idx.size == 0:
            j_fail = int(np.flatnonzero(allowed[i])[0]) if allowed[i].any() else 0
            out.append(
                MinSteelResult(
                    float(phi), None, None, None, _governing(ok, util, i, j_fail), None, None, None, None, None,
                    ref_mass, float(steel_co2(config.materials.steel.alpha_s, ref_mass)), restraint, M,
                )
            )
            continue
        j = int(idx[-1])
        governing = "spacing_range" if j == s.size - 1 else _governing(ok, util, i, j + 1)
        m = float(mass[i, j])
        a_s = float(np.pi * phi**2 / 4.0 / s[j])
        out.append(
            MinSteelResult(
                bar_diameter_m=float(phi),
                max_spacing_m=float(s[j]),
                steel_kg_per_panel=m,
                co2_kg_per_panel=float(steel_co2(config.materials.steel.alpha_s, m)),
                governing=governing,
                steel_stress_Pa=float(r.sigma_s_max[i, j]),
                crack_width_m=float(r.w[i, j]),
                fatigue_equivalent_stress_Pa=float(r.fatigue_equivalent[i, j]),
                steel_ratio=float(steel_ratio(phi, s[j], t1, rc.steel_ratio_layers)),
                meets_ec2_7_1=bool(a_s >= a_min),
                reference_steel_kg_per_panel=ref_mass,
                reference_co2_kg_per_panel=float(steel_co2(config.materials.steel.alpha_s, ref_mass)),
                restraint=restraint,
                moment_Nm_per_m=M,
            )
        )
    return out


def _governing(ok: dict, util: dict, i: int, j: int) -> str:
    failing = [k for k in _CRITERIA if not bool(ok[k][i, j])]
    if not failing:
        return "spacing_grid"
    return max(failing, key=lambda k: float(util[k][i, j]))

"""Constraints of the dynamic CO2 design (docs/design.md): characteristic values, margins, reinforcement.

Every margin is ``1 − demand/capacity``: ≥ 0 where the constraint holds.  The cheap ones (static check,
reinforcement fit and EC2 minimum steel, the curling stress) are closed forms evaluated here; the dynamic
demand comes from passages on the 3D model (:mod:`slabtrack.design.evaluate`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from slabtrack.codes import ec2
from slabtrack.codes.co2 import concrete_co2_per_m, steel_co2
from slabtrack.config import SlabtrackConfig
from slabtrack.rc.min_steel import spacing_grid, steel_mass_per_area

#: Minimum clear distance between bars, EC2 8.2 (2): max(k1 φ, d_g + k2, 20 mm) with k1 = 1, k2 = 5 mm and
#: an assumed maximum aggregate size d_g = 16 mm.
MIN_CLEAR_SPACING = 0.021
#: EC2 9.3.1.1 (3): maximum bar spacing of slabs in areas with concentrated loads, min(2h, 250 mm).
MAX_SPACING_ABS = 0.25


# ------------------------------------------------------------------------------------------ statistics
@dataclass(frozen=True)
class Characteristic:
    """Statistic over N realisations of a per-realisation maximum: mean + k·std (std with ddof = 1)."""

    n: int
    k: float
    mean: float
    std: float
    value: float
    #: 95 % sampling interval of the mean (Student t, N ≥ 2), (mean, mean) for N = 1
    mean_interval: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def characteristic(values: Sequence[float], k: float) -> Characteristic:
    """Characteristic value of ``values`` (one maximum per realisation) with factor ``k``."""
    v = np.asarray(values, dtype=float)
    n = int(v.size)
    mean = float(v.mean())
    if n < 2:
        return Characteristic(n, float(k), mean, 0.0, mean, (mean, mean))
    from scipy import stats

    std = float(v.std(ddof=1))
    half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n))
    return Characteristic(n, float(k), mean, std, mean + k * std, (mean - half, mean + half))


def margin(demand: float, capacity: float) -> float:
    """``1 − demand/capacity`` (≥ 0 where satisfied)."""
    return float(1.0 - demand / capacity)


# ------------------------------------------------------------------------------------------ CO2
def co2_concrete(config: SlabtrackConfig, panel_class: str, t1: float, t2: float, w1: float, w2: float) -> float:
    """Cement CO2 of panel + roadbed per metre of track (paper Eq. 1), kg/m."""
    mat = config.materials
    c_panel = mat.concrete_class(panel_class, field="dynamic_design.concrete_classes").require_cement_content()
    return float(concrete_co2_per_m(mat.alpha_c, c_panel, w1, t1, mat.roadbed.cement_content, w2, t2))


def co2_steel(config: SlabtrackConfig, bar_diameter: float, spacing: float, w1: float) -> float:
    """Reinforcement CO2 per metre of track: the mesh mass per panel area (all ``rc.steel_layers_per_panel``
    layers) over the panel width, times α_s (paper §5.3), kg/m."""
    steel = config.materials.steel
    mass = float(steel_mass_per_area(bar_diameter, spacing, steel.density, config.rc.steel_layers_per_panel)) * w1
    return float(steel_co2(steel.alpha_s, mass))


# ------------------------------------------------------------------------------------------ static
def static_margins(config: SlabtrackConfig, panel_class: str, t1: float, t2: float, w1: float, w2: float,
                   with_min_thickness: bool) -> tuple[float, dict[str, float], float]:
    """(margin, safety factors, max panel curling stress Pa) of the EN 16432-2-style static check.

    ``static.panel_min_thickness`` enters only ``with_min_thickness`` (the static constraint chosen).
    The curling stress is the largest tensile temperature stress of the panel fibres (both faces, both
    directions) of ``[static.temperature]``, used by the dynamic check."""
    from slabtrack.static.chain import StaticChain
    from slabtrack.static.check import active_checks

    chain = StaticChain(config.static, config.materials, panel_class)
    r = chain.evaluate(t1, t2, w1, w2)
    names = [n for n in active_checks(config) if with_min_thickness or n != "panel_min_thickness"]
    sf = {n: float(np.asarray(r[f"sf_{n}"]).reshape(-1)[0]) for n in names}
    sig_t = max(float(np.asarray(r[k]).reshape(-1)[0]) for k in r if k.startswith("sigmaT_panel"))
    return float(1.0 - 1.0 / min(sf.values())), sf, sig_t


def added_curling_stress(temperature: bool, temperature_model: str, curling_stress: float) -> float:
    """What the dynamic σ_I check adds to the characteristic dynamic stress for temperature, Pa.

    Parameters
    ----------
    temperature : bool
        ``dynamic_design.temperature``.
    temperature_model : str
        ``dynamic_design.temperature_model``.
    curling_stress : float
        The static method's (Bradbury) curling stress of the panel, Pa.

    Returns
    -------
    float
        ``curling_stress`` with "bradbury" (an upper bound: the two maxima need not share point, face or
        direction); 0 with "fe" (the curling cases are already in the passages' σ_I, point by point:
        :func:`fe_curling`) or with the temperature off, Pa."""
    return float(curling_stress) if temperature and temperature_model == "bradbury" else 0.0


def fe_curling(config: SlabtrackConfig) -> bool:
    """True when the design's passages superpose the FE curling cases (``stress.curling``)."""
    dd = config.dynamic_design
    return bool(dd.temperature and dd.temperature_model == "fe")


# ------------------------------------------------------------------------------------------ reinforcement
@dataclass(frozen=True)
class Reinforcement:
    """One mesh (same at top and bottom, both directions), its EC2 minimum and CO2.  ``qualified``: it
    fits the section and meets the EC2 minimum (and the RC spacing limit it was chosen under)."""

    bar_diameter_m: float
    spacing_m: float
    area_per_layer_m2_per_m: float
    area_min_m2_per_m: float
    max_spacing_m: float
    co2_kg_per_m: float
    fits: bool
    qualified: bool
    #: 1 − (cover + 2φ)/(t1/2): what is left of each half of the panel beside its two layers (:func:`fits`)
    depth_margin: float = math.inf

    @property
    def margin(self) -> float:
        """The smaller of 1 − A_s,min/A_s (≥ 0: the EC2 minimum is met) and :attr:`depth_margin` (≥ 0: the
        mesh fits), so that at the thinnest panel the mesh fits in, the reinforcement is what governs;
        −1 if no mesh of the list fits the section."""
        if not self.fits:
            return -1.0
        return float(min(1.0 - self.area_min_m2_per_m / self.area_per_layer_m2_per_m, self.depth_margin))

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "margin": self.margin}


def minimum_area(config: SlabtrackConfig, panel_class: str, t1: float, bar_diameter: float) -> float:
    """EC2 minimum steel per layer and direction, m²/m: the larger of Eq. 7.1 (k_c = 0.4 in bending,
    k(h), f_ct,eff = f_ctm, A_ct = t1/2, σ_s = f_yk) and 9.2.1.1 (1) (0.26 f_ctm/f_yk b d ≥ 0.0013 b d)."""
    cc = config.materials.concrete_class(panel_class, field="dynamic_design.concrete_classes")
    f_yk = config.materials.steel.f_yk
    a71 = float(ec2.A_s_min(ec2.k_c_bending_rectangular(0.0, t1, cc.f_ctm), ec2.k_size(t1), cc.f_ctm, t1 / 2.0, f_yk))
    d = t1 - config.design.reinforcement.cover - 1.5 * bar_diameter  # inner layer of the two each way
    a921 = max(0.26 * cc.f_ctm / f_yk * d, 0.0013 * d)
    return max(a71, a921)


def fits(config: SlabtrackConfig, t1: float, bar_diameter: float) -> bool:
    """Two layers each way at top and at bottom: cover + 2 φ within each half of the panel."""
    return bool(config.design.reinforcement.cover + 2.0 * bar_diameter < t1 / 2.0)


def depth_margin(config: SlabtrackConfig, t1: float, bar_diameter: float) -> float:
    """1 − (cover + 2 φ)/(t1/2): the share of each half of the panel left beside its two layers."""
    return float(1.0 - (config.design.reinforcement.cover + 2.0 * bar_diameter) / (t1 / 2.0))


def spacing_limits(t1: float, bar_diameter: float) -> tuple[float, float]:
    """(smallest, largest) admissible spacing: clear distance EC2 8.2 (2), maximum EC2 9.3.1.1 (3)."""
    return bar_diameter + max(bar_diameter, MIN_CLEAR_SPACING), min(2.0 * t1, MAX_SPACING_ABS)


def _mesh(config: SlabtrackConfig, panel_class, t1, w1, phi, s, qualified) -> Reinforcement:
    lo, hi = spacing_limits(t1, phi)
    return Reinforcement(phi, s, math.pi * phi**2 / 4.0 / s, minimum_area(config, panel_class, t1, phi), hi,
                         co2_steel(config, phi, s, w1), fits(config, t1, phi), qualified, depth_margin(config, t1, phi))


def minimum_reinforcement(config: SlabtrackConfig, panel_class: str, t1: float, w1: float, bar_diameters: Sequence[float],
                          continuous: bool = False, s_allowed: dict[float, float] | None = None) -> Reinforcement:
    """The lightest mesh of ``bar_diameters`` that fits and meets the EC2 minimum, with the largest spacing
    ≤ ``s_allowed[φ]`` (the crack/fatigue/yield limit of the RC check, when given).

    Spacings lie on the ``rc.spacing_range`` grid unless ``continuous``.  If no mesh qualifies, the heaviest
    fitting one (largest bar at its smallest spacing) is returned with ``qualified = False`` so that the
    caller's margins show the violation."""
    grid = spacing_grid(config)
    best: Reinforcement | None = None
    heavy: Reinforcement | None = None
    for phi in (float(p) for p in bar_diameters):
        lo, hi = spacing_limits(t1, phi)
        s_lim = min(hi, math.pi * phi**2 / 4.0 / minimum_area(config, panel_class, t1, phi))
        if s_allowed is not None:
            s_lim = min(s_lim, s_allowed.get(phi, 0.0))
        if continuous:
            s_ok = s_lim if s_lim >= lo else None
            s_small = lo
        else:
            on = grid[(grid >= lo - 1e-12) & (grid <= s_lim + 1e-12)]
            s_ok = float(on.max()) if on.size else None
            above = grid[grid >= lo - 1e-12]
            s_small = float(above.min()) if above.size else lo
        if not fits(config, t1, phi):
            continue
        if s_ok is not None:
            r = _mesh(config, panel_class, t1, w1, phi, s_ok, True)
            if best is None or r.co2_kg_per_m < best.co2_kg_per_m:
                best = r
        r = _mesh(config, panel_class, t1, w1, phi, s_small, False)
        if heavy is None or r.area_per_layer_m2_per_m > heavy.area_per_layer_m2_per_m:
            heavy = r
    if best is not None:
        return best
    if heavy is not None:
        return heavy
    phi = float(min(bar_diameters))
    return _mesh(config, panel_class, t1, w1, phi, spacing_limits(t1, phi)[0], False)


# ------------------------------------------------------------------------------------------ RC check
def rc_margins(config: SlabtrackConfig, panel_class: str, t1: float, reinforcement: Reinforcement, moment: float
               ) -> dict[str, float]:
    """Crack width, steel stress and SWT fatigue margins of the cracked panel (State II, long term,
    ``slabtrack.rc.check_panel``) under the characteristic moment per metre."""
    from slabtrack.rc import check_panel

    cfg = config.updated({"design": {"panel_class": panel_class, "t1": float(t1), "reinforcement": {
        "bar_diameter": reinforcement.bar_diameter_m, "spacing": reinforcement.spacing_m}}})
    c = check_panel(cfg, moment_per_m=float(moment), restraint="none", term="long", state="II")
    return {"crack_width": margin(c.crack_width_m, c.crack_width_limit_m),
            "steel_stress": margin(c.steel_stress_Pa, c.yield_stress_Pa),
            "fatigue": margin(c.fatigue_equivalent_stress_Pa, c.fatigue_limit_Pa)}


def rc_reinforcement(config: SlabtrackConfig, panel_class: str, t1: float, w1: float, moment: float, bar_diameters: Sequence[float],
                     continuous: bool = False) -> tuple[Reinforcement, dict[str, float]]:
    """The lightest mesh that satisfies the RC check under ``moment`` (the minimum-steel search of Fig. 17,
    ``slabtrack.rc.min_steel.min_steel_search``) as well as the EC2 minimum and detailing; its RC margins."""
    from slabtrack.rc.min_steel import min_steel_search

    cfg = config.updated({"design": {"panel_class": panel_class, "t1": float(t1)}})
    phis = [float(p) for p in bar_diameters if fits(config, t1, float(p))]
    allowed: dict[float, float] = {}
    if phis:
        for r in min_steel_search(cfg, moment_per_m=float(moment), bar_diameters=phis):
            allowed[r.bar_diameter_m] = 0.0 if r.max_spacing_m is None else float(r.max_spacing_m)
    reinf = minimum_reinforcement(config, panel_class, t1, w1, bar_diameters, continuous, allowed)
    if not reinf.fits:
        return reinf, {"crack_width": -1.0, "steel_stress": -1.0, "fatigue": -1.0}
    return reinf, rc_margins(config, panel_class, t1, reinf, moment)

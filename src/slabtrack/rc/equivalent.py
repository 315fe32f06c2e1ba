"""Equivalent panel for the dynamic model (paper §5.2; docs/stress.md, Panel states; docs/verification.md R32).

The dynamic model represents a cracked panel by a homogeneous shell with the State II bending
stiffness of the reinforced-concrete model:

* ``uncracked``: E_cm and t1 (the design);
* ``cracked_short``: keep E_c and reduce the thickness until E_c t³/12 = EI_II,short;
* ``cracked_long``: use E_c,eff = E_c/(1 + φ) and t with E_c,eff t³/12 = EI_II,long.

Whether the mass follows the reduced thickness is not stated in the paper; by default it does
(density unchanged), option ``rc.equivalent_mass = "keep_mass"`` scales the density to keep ρ t1
[assumption].
"""

from __future__ import annotations

from dataclasses import dataclass

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.rc.materials import panel_materials
from slabtrack.rc.section import PanelGeometry, term_stiffness
from slabtrack.types import PanelState

EquivalentState = PanelState


@dataclass(frozen=True)
class EquivalentPanel:
    """Homogeneous panel with the same bending stiffness per metre: E (Pa), t (m), density (kg/m³)."""

    state: str
    E: float
    t: float
    density: float
    EI_per_m: float  #: E t³/12, N·m²/m


def equivalent_panel_properties(config: SlabtrackConfig, state: EquivalentState) -> EquivalentPanel:
    """E, t and density of the equivalent panel of ``config`` in ``state``."""
    design = config.design
    concrete = config.materials.concrete_class(design.panel_class, field="design.panel_class")
    rho = concrete.density
    if state == "uncracked":
        E, t = concrete.E_cm, float(design.t1)
    elif state in ("cracked_short", "cracked_long"):
        term = "short" if state == "cracked_short" else "long"
        geom = PanelGeometry.from_design(design, config.rc.bar_layer)
        mat = panel_materials(config)
        E = mat.E_c_eff(term)
        EI = term_stiffness(geom, mat, term, "II")
        t = (12.0 * EI / E) ** (1.0 / 3.0)
    else:
        raise SlabtrackInputError("state", f"must be uncracked, cracked_short or cracked_long, got {state!r}")
    if config.rc.equivalent_mass == "keep_mass":
        rho = rho * float(design.t1) / t
    return EquivalentPanel(state, float(E), float(t), float(rho), float(E * t**3 / 12.0))


def equivalent_panel(config: SlabtrackConfig, state: EquivalentState) -> tuple[float, float]:
    """(E, t) of the equivalent homogeneous panel for the dynamic model (Pa, m)."""
    p = equivalent_panel_properties(config, state)
    return p.E, p.t

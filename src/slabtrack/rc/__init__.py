"""Reinforced-concrete panel model (Eurocode 2; paper §4 and §5.3; docs/rc_model.md).

Library entry points (used by the CLI, the report and the dynamic model):

* :func:`check_panel` (config, moment_per_m, restraint, term, state) → :class:`CrackCheck`
* :func:`section_stiffness` (config) → :class:`SectionStiffness` (Table 9 stiffness)
* :func:`equivalent_panel` (config, state) → (E, t) for the dynamic model (docs/stress.md, Panel states)
* :func:`min_steel_search` (config, moment_per_m, restraint) → list of :class:`MinSteelResult` (Fig. 17)
* :func:`table9` (config) and the figure studies in :mod:`slabtrack.rc.parametric`
"""

from slabtrack.rc.check import CrackCheck, PanelResponse, check_panel, evaluate
from slabtrack.rc.equivalent import EquivalentPanel, equivalent_panel, equivalent_panel_properties
from slabtrack.rc.materials import PanelMaterials, panel_materials
from slabtrack.rc.min_steel import MinSteelResult, min_steel_search, steel_mass_per_panel, steel_ratio
from slabtrack.rc.parametric import Table9Row, table9
from slabtrack.rc.section import PanelGeometry, SectionStiffness, section_stiffness

__all__ = [
    "CrackCheck",
    "EquivalentPanel",
    "MinSteelResult",
    "PanelGeometry",
    "PanelMaterials",
    "PanelResponse",
    "SectionStiffness",
    "Table9Row",
    "check_panel",
    "equivalent_panel",
    "equivalent_panel_properties",
    "evaluate",
    "min_steel_search",
    "panel_materials",
    "section_stiffness",
    "steel_mass_per_panel",
    "steel_ratio",
    "table9",
]

"""Static EN 16432-2-style design check and CO2 optimisation (paper §2, §5.1; docs/static_method.md).

Library API (used by the CLI and the report):

* :class:`slabtrack.static.chain.StaticChain` — vectorised calculation chain; ``CHECK_NAMES``.
* :func:`slabtrack.static.check.check_design` → :class:`DesignCheck` (named SFs, ``limiting``, ``passed``,
  ``co2_kg_per_m``).
* :func:`slabtrack.static.optimise.optimise_class` / :func:`optimise_classes` → :class:`OptimalDesign`;
  :func:`best_design` (Eq. 3); :func:`width_penalty_check` (docs/static_method.md Q7).
* :func:`slabtrack.static.feasibility.feasibility_map` → :class:`FeasibilityMap` (Fig. 6);
  :func:`axle_load_study` → :class:`AxleLoadStudy` (Fig. 7).
"""

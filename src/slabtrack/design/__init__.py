"""CO2-optimal slab track under dynamic constraints (``slabtrack design``; docs/design.md).

Layers: :mod:`~slabtrack.design.constraints` (closed-form checks, characteristic values, reinforcement),
:mod:`~slabtrack.design.evaluate` (passages on the 3D model, cached in a study store),
:mod:`~slabtrack.design.point` (one design point: the problem, its result and evaluation),
:mod:`~slabtrack.design.search` (bracket-and-bisect of the critical t1(t2), CO2 along the boundary;
its predictor in :mod:`~slabtrack.design.predict`),
:mod:`~slabtrack.design.result` (the typed result, saved and plotted) and
:mod:`~slabtrack.design.optimise` (:func:`run_design`).
"""

from slabtrack.design.result import EXIT_INFEASIBLE, DesignResult

__all__ = ["EXIT_INFEASIBLE", "DesignResult", "run_design"]


def run_design(*args, **kwargs) -> DesignResult:
    """See :func:`slabtrack.design.optimise.run_design`."""
    from slabtrack.design.optimise import run_design as _run

    return _run(*args, **kwargs)

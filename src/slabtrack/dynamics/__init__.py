"""Vehicle–track dynamics (paper §3, §5.2): the bogie models (:mod:`~slabtrack.dynamics.vehicle`), random
irregularities (:mod:`~slabtrack.dynamics.irregularity`), the coupled modal simulation
(:mod:`~slabtrack.dynamics.interaction` with its compiled :mod:`~slabtrack.dynamics.kernels`), one passage
as a pure function (:mod:`~slabtrack.dynamics.passage`) and the contact-force study of Fig. 8 and
Tables 6–7 (:mod:`~slabtrack.dynamics.contact_study`)."""

import importlib

#: Public names of the subpackage → the module that defines them; loaded on first use (PEP 562), so
#: importing one submodule (e.g. the vehicle) does not compile the interaction kernels.
PUBLIC = {
    "interaction": ("Passage", "RunGeometry", "simulate_modal"),
    "newmark": ("simulate_newmark",),
    "passage": ("run_passage", "build_track", "track_and_basis", "vehicle_for", "truncation_check",
                "panel_properties"),
    "irregularity": ("Irregularity", "RailProfile", "generate", "irregularity_from_config", "psd"),
    "vehicle": ("VehicleModel", "build_bogie", "build_half_bogie_2d", "build_moving_load", "static_wheel_load"),
    "receivers": ("Receivers", "receiver_histories"),
    "contact_study": ("ContactStudy", "run_contact_study", "contact_study_tasks", "aggregate_contact_study"),
}
_HOME = {name: module for module, names in PUBLIC.items() for name in names}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    if name in _HOME:
        return getattr(importlib.import_module(f"slabtrack.dynamics.{_HOME[name]}"), name)
    raise AttributeError(f"module 'slabtrack.dynamics' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOME])

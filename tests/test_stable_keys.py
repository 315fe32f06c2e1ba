"""Stable keys: run keys and modal-cache keys hash the effective values that change the numbers.

* Reference: the keys of the default config computed by the release before the validation layer
  (commit 7b2d57c).  Stored runs and cached bases of users stay valid only if these do not move, so
  the literal values are the specification here (a change must be deliberate and documented).
* A field added later whose default reproduces the old behaviour declares it
  (``json_schema_extra={"key_neutral": value}``, docs/config_reference.md) and leaves the keys alone;
  a non-neutral value, or a default changed away from the neutral value, changes them.
"""

from __future__ import annotations

from pydantic import Field

from slabtrack.config import SlabtrackConfig
from slabtrack.config.design import SlabTrackDesign
from slabtrack.study import make_run
from slabtrack.study.spec import content_hash, hashable_config

#: Keys of the default config of this release.  They moved from those of commit 7b2d57c (co2
#: e9fe92dbaf, simulate 050eec266f, modal2d 694b41ea…) by four deliberate changes that change numbers:
#: the default irregularity scaling became ``psd`` and the stress maxima ``refine`` (both enter every
#: run key, which hashes the whole config), the 2D builder assembles in the reduced numbering (its
#: matrices differ by summation order, ≈ 1e-16 relative, and the modal-cache key fingerprints them),
#: and the static correction of the truncated modes is on by default (``modal.static_correction``:
#: it moves max/min/std of the contact force by 2–6 % at the 1000 Hz cut, docs/dynamics.md, Modal
#: truncation; the modal basis then also holds the residual flexibility, so its cache key moves, and
#: every run key with it: co2 68d45093ef → 9a4386521c, simulate e03163e3f9 → 5ab55755e7, default 2D
#: basis 8bc6335afb… → e13b931e89…).  Then the CMS cuts became automatic (``modal.cms_cuts_per_panel``
#: 1 → None: two substructures per panel at the 0.11 m reference mesh, frequencies below fmax up by
#: ≤ 0.1 %, one per panel at 0.22 m and coarser, whose cached bases keep their keys): every run key
#: hashes the whole config, co2 9a4386521c → 2d1061ea7c, simulate 5ab55755e7 → c59f1ae918.  Every field
#: added since is key-neutral (the last test below checks that the earlier behaviour's values are the only
#: difference in the dumped config), and so is the ``[output]`` section (receivers) at its default.
REFERENCE_KEYS = {
    "co2": "2d1061ea7c",
    "simulate": "c59f1ae918",
    "modal2d": "0290376011f5b5e2bdd795f5bb9bf20d76d3c67c",
    "basis2d": "e13b931e89c0764d5eee60d6edb3a1da86ec796b",
}
#: The keys with one CMS cut per panel (the release before the automatic cuts).
KEYS_WITH_ONE_CUT_PER_PANEL = {"co2": "9a4386521c", "simulate": "5ab55755e7"}
#: The same keys with the static correction off too (the release before it became the default).
KEYS_WITHOUT_STATIC_CORRECTION = {"co2": "68d45093ef", "simulate": "e03163e3f9",
                                  "basis2d": "8bc6335afb75d6bb0deac4ff1674b44883a74731"}


def _basis_options(modal) -> dict:
    """The result-changing options ``modal_basis`` hashes for a 2D track without an extras hook (the
    first test checks this against the key ``modal_basis`` itself records)."""
    return {"fmax": modal.fmax, "real_mode_factor": modal.real_mode_factor,
            "static_correction": modal.static_correction, "method": modal.method, "all_modes": modal.all_modes,
            "complex_coverage_damping": modal.complex_coverage_damping, "extras_key": None}


def _keys(cfg: SlabtrackConfig) -> dict[str, str]:
    from slabtrack.fe.track2d import build_track2d
    from slabtrack.modal.cache import cache_key
    from slabtrack.modal.solve import rail_dofs

    track = build_track2d(cfg)
    sim = make_run(cfg, "s", "simulate", {"simulation.seed": 3, "irregularity.track_class": "B"},
                   {"panel_state": "uncracked"})
    return {"co2": make_run(cfg, "s", "co2").key, "simulate": sim.key,
            "modal2d": cache_key(track, {"fmax": 1000.0}),
            "basis2d": cache_key(track, _basis_options(cfg.modal), rail_dofs(track))}


def test_basis_options_are_what_modal_basis_hashes(tmp_path):
    """The literal options of :func:`_basis_options` give the key that ``modal_basis`` records (a
    12-seat 2D track, solved once), so the pinned default-basis key below is the real one."""
    from slabtrack.config import load_config
    from slabtrack.fe.track2d import build_track2d
    from slabtrack.modal.cache import cache_key
    from slabtrack.modal.solve import modal_basis, rail_dofs

    cfg = load_config(overrides={"track": {"layout": {"n_seats": 12, "shell_panels": 1}}})
    track = build_track2d(cfg)
    basis = modal_basis(track, cfg.modal, cache=False)
    assert basis.meta["cache_key"] == cache_key(track, _basis_options(cfg.modal), rail_dofs(track))


def test_default_keys_unchanged_since_the_previous_release():
    assert _keys(SlabtrackConfig()) == REFERENCE_KEYS


def test_only_the_static_correction_and_the_cuts_moved_the_keys():
    """Set back to one cut per panel, the keys are the previous release's; with the static correction
    off too, those of the release before (the ``[output]`` section and every other addition are
    key-neutral)."""
    one_cut = SlabtrackConfig().updated({"modal": {"cms_cuts_per_panel": 1}})
    assert {k: v for k, v in _keys(one_cut).items() if k in KEYS_WITH_ONE_CUT_PER_PANEL} == KEYS_WITH_ONE_CUT_PER_PANEL
    old = _keys(one_cut.updated({"modal": {"static_correction": False}}))
    assert {k: old[k] for k in KEYS_WITHOUT_STATIC_CORRECTION} == KEYS_WITHOUT_STATIC_CORRECTION
    assert old["modal2d"] == REFERENCE_KEYS["modal2d"]
    receivers = SlabtrackConfig().updated({"output": {"receivers": [{"x": 5.0}]}})
    assert make_run(receivers, "s", "co2").key != REFERENCE_KEYS["co2"]  # a used section does count


class _DesignWithNeutral(SlabTrackDesign):
    """The design section as if a field had been added later, whose default keeps the old numbers."""

    new_factor: float = Field(default=1.0, gt=0, json_schema_extra={"key_neutral": 1.0})


class _DesignWithChangedDefault(SlabTrackDesign):
    """The same field after its default was changed to one that changes the numbers."""

    new_factor: float = Field(default=1.3, gt=0, json_schema_extra={"key_neutral": 1.0})


def _key(design_dump: dict) -> str:
    dump = SlabtrackConfig().model_dump(mode="json")
    dump["design"] = design_dump
    return content_hash({"task": "co2", "options": {}, "config": hashable_config(dump)})


def test_new_field_at_its_neutral_default_keeps_the_key():
    old = SlabTrackDesign().model_dump(mode="json")
    new = _DesignWithNeutral().model_dump(mode="json")
    assert new == old and _key(new) == REFERENCE_KEYS["co2"]
    # the round trip keeps the value (the dump leaves out only what the default restores)
    assert _DesignWithNeutral.model_validate(new).new_factor == 1.0


def test_non_neutral_value_or_changed_default_changes_the_key():
    changed = _DesignWithNeutral(new_factor=1.2).model_dump(mode="json")
    assert changed["new_factor"] == 1.2 and _key(changed) != REFERENCE_KEYS["co2"]
    moved = _DesignWithChangedDefault().model_dump(mode="json")
    assert moved["new_factor"] == 1.3 and _key(moved) != REFERENCE_KEYS["co2"]
    # a neutral value that is no longer the default is written out, so a reload keeps it
    explicit = _DesignWithChangedDefault(new_factor=1.0).model_dump(mode="json")
    assert explicit["new_factor"] == 1.0
    assert _DesignWithChangedDefault.model_validate(explicit).new_factor == 1.0


def test_execution_only_fields_and_the_study_section_do_not_enter_run_keys(tmp_path):
    cfg = SlabtrackConfig()
    moved = cfg.updated({"modal": {"cache_dir": str(tmp_path), "workers": 1},
                         "study": {"n_workers": 7, "max_runs": 10}})
    assert make_run(moved, "s", "co2").key == REFERENCE_KEYS["co2"]
    assert make_run(cfg.updated({"design": {"t1": 0.2}}), "s", "co2").key != REFERENCE_KEYS["co2"]


def test_only_the_deliberately_changed_defaults_differ_from_the_previous_release():
    """The dumped default config differs from 7b2d57c's only where a default was changed on purpose:
    set back to the earlier behaviour, the co2 key differs from 7b2d57c's exactly by the two fields
    added since (they are written out: a value that is no longer the default must survive a reload);
    ``modal.static_correction`` and ``modal.cms_cuts_per_panel`` existed then, so false and 1 restore
    their old dump exactly."""
    old_behaviour = SlabtrackConfig().updated({"irregularity": {"scaling": "sample"},
                                               "stress": {"maxima_method": "brute"},
                                               "modal": {"static_correction": False, "cms_cuts_per_panel": 1}})
    dump = old_behaviour.model_dump(mode="json")
    assert dump["irregularity"].pop("scaling") == "sample"
    assert dump["stress"].pop("maxima_method") == "brute"
    dump.pop("study", None)
    assert content_hash({"task": "co2", "options": {}, "config": hashable_config(dump)}) == "e9fe92dbaf"


def test_old_receiver_spelling_is_refused_with_the_new_place():
    """One home for receivers: ``[[simulation.receivers]]`` (the earlier spelling) is an error that
    names ``[[output.receivers]]``."""
    import pytest

    from slabtrack.errors import SlabtrackInputError

    with pytest.raises(SlabtrackInputError, match=r"output\.receivers") as err:
        SlabtrackConfig().updated({"simulation": {"receivers": [{"x": 1.0}]}})
    assert err.value.field == "simulation.receivers"

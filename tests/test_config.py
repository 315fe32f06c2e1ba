"""Config loading: unknown keys rejected, ranges checked, errors name the dotted field."""

import pytest

from slabtrack.config import SlabtrackConfig, load_config
from slabtrack.errors import SlabtrackInputError


def test_defaults_are_the_paper_case():
    cfg = load_config()
    assert isinstance(cfg, SlabtrackConfig)
    assert (cfg.design.t1, cfg.design.w1, cfg.design.t2, cfg.design.w2) == (0.19, 2.6, 0.26, 3.2)
    assert cfg.track.pad.stiffness == 34e6
    assert cfg.track.foundation.stiffness == 100e6


def test_unknown_key_rejected(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[design]\nt1 = 0.2\nthickness = 3\n")
    with pytest.raises(SlabtrackInputError) as info:
        load_config(p)
    assert info.value.field == "design.thickness"
    assert "unknown" in info.value.message


def test_range_checked(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[design]\nt1 = -0.2\n")
    with pytest.raises(SlabtrackInputError) as info:
        load_config(p)
    assert info.value.field == "design.t1"


def test_malformed_toml(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[design\nt1 = 0.2\n")
    with pytest.raises(SlabtrackInputError) as info:
        load_config(p)
    assert info.value.field == "config"


def test_overrides_merge():
    cfg = load_config(None, {"design": {"t1": 0.15}})
    assert cfg.design.t1 == 0.15 and cfg.design.t2 == 0.26
    assert cfg.updated({"track": {"pad": {"stiffness": 25e6}}}).track.pad.stiffness == 25e6

"""Paper §5.3 studies (slabtrack.rc.parametric): trends of Figs. 13–14 and the written outputs.

References: the qualitative results of paper Figs. 13–14 (docs/verification.md R29, R30) and Table 9 (R15).
The trend tests use covers 20–40 mm: below 18 mm the φ20/140 mesh switches to EC2 Eq. 7.14
(s > 5 (c + φ/2)), and above ≈ 41 mm the top bars of the short-term section fall into the tension zone,
both of which are discontinuities of the code model, not of the paper's trend.
"""

import csv

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.rc.parametric import cover_study, table9, write_studies


@pytest.fixture(scope="module")
def study():
    return cover_study(load_config(None, {"rc": {"cover_range": (0.020, 0.040, 0.002)}}))


def test_fig13_trends_R29(study):
    """R29: σ_s < 500 MPa in all four cases; State I falls and State II rises with cover; long term with
    full restraint is highest; class differences are small compared with the effect of restraint."""
    s = study.steel_stress
    for key in s:
        assert np.all(s[key] < 500e6)
    assert np.all(np.diff(s["state1_short_none"], axis=1) < 0)
    for key in ("state2_short_none", "state2_long_none", "state2_long_full"):
        assert np.all(np.diff(s[key], axis=1) > 0), key
    assert np.all(s["state1_short_none"] < s["state2_short_none"])
    assert np.all(s["state2_long_full"] > s["state2_long_none"])
    assert np.all(s["state2_long_full"] > s["state2_short_none"])
    spread = {k: np.ptp(v, axis=0).max() for k, v in s.items()}
    restraint_gap = (s["state2_long_full"] - s["state2_long_none"]).min()
    assert max(spread.values()) < restraint_gap


def test_fig14_trends_R30(study):
    """R30: the crack width rises with cover and stays below 0.3 mm in all three cases."""
    for key in ("state2_short_none", "state2_long_none", "state2_long_full"):
        w = study.crack_width[key]
        assert np.all(np.diff(w, axis=1) > 0), key
        assert np.all(w < 0.3e-3)


def test_table9_rows():
    """Table 9 rows carry the paper's percentages next to ours (R15)."""
    rows = table9(load_config())
    assert [r.panel_class for r in rows] == ["C25/30", "C40/50", "C50/60"]
    for r in rows:
        assert abs(r.ratio_short - r.paper_ratio_short) < 0.005


def _small(**extra):
    return load_config(None, {"rc": {"cover_range": (0.015, 0.045, 0.005), "fig15_bar_diameters": (0.008, 0.025, 0.004)} | extra})


STEMS = ("fig13_steel_stress_vs_cover", "fig14_crack_width_vs_cover", "fig15_steel_stress_vs_ratio",
         "fig16_crack_width_vs_ratio", "fig17_min_steel")


def test_write_studies_csv(tmp_path):
    """All Table 9 / Fig. 13–17 CSV files are written, with provenance; the Fig. 17 CSV carries the
    reference φ20/140 quantity of T8 (946.6 kg)."""
    paths = write_studies(_small(), tmp_path, plots=False)
    names = {p.name for p in paths}
    assert {f"{s}.csv" for s in STEMS} | {"table9.csv", "rc_studies_provenance.json"} == names
    with open(tmp_path / "fig17_min_steel.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12
    assert float(rows[0]["reference_steel_kg_per_panel"]) == pytest.approx(946.6, rel=1e-4)
    with open(tmp_path / "table9.csv") as fh:
        t9 = list(csv.DictReader(fh))
    assert float(t9[0]["ratio_short"]) == pytest.approx(0.339, abs=0.0015)


def test_fig17_png(tmp_path):
    from slabtrack.io.figures import save_png as _save
    from slabtrack.rc.parametric import min_steel_study, plot_fig17

    cfg = _small()
    fig = plot_fig17(min_steel_study(cfg), cfg)
    assert len(fig.axes) >= 2
    assert _save(fig, tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_write_studies_png(tmp_path):
    """Every figure is rendered to a PNG (slow on a loaded machine: ~5 s of matplotlib)."""
    paths = write_studies(_small(), tmp_path)
    for stem in STEMS:
        assert (tmp_path / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
    assert len(paths) == 12

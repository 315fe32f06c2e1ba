"""Minimum steel per panel and its CO2 (slabtrack.rc.min_steel, paper Fig. 17).

References: RC case T8 / docs/verification.md R25 (70.013 kg/m², 946.6 kg, 518.7 kg CO2), R26 (steel ratio
2.362 % / 1.181 %), a brute-force scalar re-check of the vectorised search with ``check_panel``, and
the qualitative results of paper Figs. 15–17 (R31).
"""

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.rc import check_panel, min_steel_search, steel_mass_per_panel, steel_ratio
from slabtrack.rc.min_steel import spacing_grid, steel_mass_per_area


def test_steel_quantity_T8_R25():
    cfg = load_config()
    assert float(steel_mass_per_area(0.020, 0.140, 7800.0)) == pytest.approx(70.013, rel=1e-4)
    m = float(steel_mass_per_panel(cfg, 0.020, 0.140))
    assert m == pytest.approx(946.6, rel=1e-4)
    assert 0.548 * m == pytest.approx(518.7, rel=1e-4)


def test_steel_ratio_R26():
    assert float(steel_ratio(0.020, 0.140, 0.19)) * 100 == pytest.approx(2.362, rel=1e-3)
    assert float(steel_ratio(0.020, 0.140, 0.19, layers=1)) * 100 == pytest.approx(1.181, rel=1e-3)


@pytest.fixture(scope="module")
def results():
    cfg = load_config()
    return cfg, {r: min_steel_search(cfg, 9720.0, r) for r in ("none", "full")}


@pytest.mark.parametrize("restraint", ["none", "full"])
def test_search_agrees_with_scalar_check(results, restraint):
    """Cross-check: at the reported spacing check_panel (State II, long term) passes, and at every larger
    grid spacing it fails (scalar re-evaluation, independent of the vectorised search)."""
    cfg, res = results
    grid = spacing_grid(cfg)
    for row in res[restraint][:4]:
        phi, s = row.bar_diameter_m, row.max_spacing_m
        c = cfg.updated({"design": {"reinforcement": {"bar_diameter": phi, "spacing": s}}})
        assert check_panel(c, 9720.0, restraint, "long", "II").passed
        for s2 in grid[grid > s + 1e-12][::20]:
            c2 = cfg.updated({"design": {"reinforcement": {"bar_diameter": phi, "spacing": float(s2)}}})
            assert not check_panel(c2, 9720.0, restraint, "long", "II").passed
        assert row.steel_kg_per_panel == pytest.approx(float(steel_mass_per_panel(cfg, phi, s)))
        assert row.co2_kg_per_panel == pytest.approx(0.548 * row.steel_kg_per_panel)


def test_fig17_trends_R31(results):
    """R31 (paper Figs. 15–17): restraint dominates (much more steel with full restraint); much less steel
    than φ20/140 without restraint; steel stress (fatigue) governs most configurations."""
    cfg, res = results
    ref = res["none"][0].reference_steel_kg_per_panel
    none = np.array([r.steel_kg_per_panel for r in res["none"]])
    full = np.array([r.steel_kg_per_panel for r in res["full"]])
    assert np.all(full > 1.5 * none)
    assert full.min() > 3 * none.min()  # the optimum over diameters
    assert none.max() < 0.2 * ref
    assert full.max() < ref  # even fully restrained the standard's example is conservative
    gov = [r.governing for k in ("none", "full") for r in res[k]]
    assert gov.count("fatigue") > len(gov) / 2


def test_fig15_trends_R31():
    """R31 (Fig. 15): at the paper's moment the long-term steel stress is far lower with no restraint than
    with full restraint, for every spacing and steel ratio."""
    from slabtrack.rc.parametric import ratio_study

    rs = ratio_study(load_config())
    a, b = rs.steel_stress["none"], rs.steel_stress["full"]
    ok = np.isfinite(a) & np.isfinite(b)
    assert np.all(b[ok] > 2 * a[ok])
    assert rs.fatigue_stress_line / 1e6 == pytest.approx(324.56, rel=1e-5)
    # stress falls with steel ratio for each spacing (more steel, lower stress)
    for k in range(len(rs.spacings)):
        row = a[k][np.isfinite(a[k])]
        assert np.all(np.diff(row) < 0)


def test_bad_inputs():
    from slabtrack.errors import SlabtrackInputError

    with pytest.raises(SlabtrackInputError) as e:
        min_steel_search(load_config(), 9720.0, "partial")
    assert e.value.field == "restraint"
    with pytest.raises(SlabtrackInputError) as e:
        min_steel_search(load_config(), float("nan"))
    assert e.value.field == "moment"

"""Reinforcement fatigue (slabtrack.rc.fatigue).

References: RC case T7 / docs/verification.md R24 (SWT closed form √(σ_max σ_a), paper §5.3 limit
0.85 · f_u/2 = 229.5 MPa, derived bound σ_max ≤ 324.56 MPa); EC2 6.8.4 Table 6.3N and 6.8.6 values.
"""

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.rc import check_panel
from slabtrack.rc.fatigue import (
    fatigue_assessment,
    reduced_fatigue_limit,
    swt_equivalent_stress,
    swt_max_stress_limit,
)


def test_swt_T7():
    """T7: pulsating σ_max 300 → 212.13 MPa; 125.81 → 88.96 MPa (< 229.5)."""
    assert swt_equivalent_stress(300e6) / 1e6 == pytest.approx(212.13, rel=1e-4)
    assert swt_equivalent_stress(125.81e6) / 1e6 == pytest.approx(88.96, rel=1e-4)
    # general SWT with σ_min: √(σ_max (σ_max − σ_min)/2)
    assert swt_equivalent_stress(200e6, 50e6) == pytest.approx(np.sqrt(200e6 * 75e6))
    assert swt_equivalent_stress(-10e6) == 0.0


def test_fatigue_limit_R24():
    """R24: σ_f,red = 0.85 · 540/2 = 229.5 MPa, σ_max ≤ 324.56 MPa."""
    assert reduced_fatigue_limit(540e6) == pytest.approx(229.5e6)
    assert swt_max_stress_limit(540e6) / 1e6 == pytest.approx(324.56, rel=1e-5)


def test_check_panel_fatigue_T6_T7():
    """T6 + T7: full restraint at 9.72 kNm/m: σ_max 125.81 MPa → σ_eq 88.96 MPa vs 229.5 MPa."""
    r = check_panel(load_config(), 9720.0, "full", "long")
    assert r.fatigue_equivalent_stress_Pa / 1e6 == pytest.approx(88.96, rel=1e-3)
    assert r.fatigue_limit_Pa == pytest.approx(229.5e6) and r.fatigue_ok


def test_ec2_options():
    """EC2 6.8.4: γ_F,fat Δσ ≤ 162.5/1.15 = 141.3 MPa; 6.8.6: Δσ ≤ 70 MPa (pulsating Δσ = σ_max)."""
    rc = load_config(None, {"rc": {"fatigue_check": "ec2_6_8_4"}}).rc
    f = fatigue_assessment(np.array([100e6, 150e6]), 0.0, 540e6, rc)
    assert f.limit == pytest.approx(141.30e6, rel=1e-4)
    assert f.ok.tolist() == [True, False]
    rc = load_config(None, {"rc": {"fatigue_check": "ec2_6_8_6"}}).rc
    f = fatigue_assessment(np.array([60e6, 80e6]), 0.0, 540e6, rc)
    assert f.limit == 70e6 and f.ok.tolist() == [True, False]


def test_sigma_min_shrinkage_option():
    """[assumption] σ_min = shrinkage-only steel stress: with no restraint it is compressive (−2.275 MPa,
    T5 at M = 0), so the equivalent stress rises slightly above σ_max/√2."""
    base = check_panel(load_config(), 40e3, "none", "long", "II")
    opt = check_panel(load_config(None, {"rc": {"fatigue_sigma_min": "shrinkage"}}), 40e3, "none", "long", "II")
    smax = base.steel_stress_Pa
    assert base.fatigue_equivalent_stress_Pa == pytest.approx(smax / np.sqrt(2))
    assert opt.fatigue_equivalent_stress_Pa == pytest.approx(np.sqrt(smax * (smax + 2.275e6) / 2), rel=1e-4)

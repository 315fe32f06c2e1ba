"""Materials against EN 1992-1-1 Table 3.1 and the paper (Table 3, Section 2.2, Eq. 1)."""

import pytest

from slabtrack.config.materials import DEFAULT_MATERIALS, EC2_CONCRETE_CLASSES, MaterialsConfig
from slabtrack.errors import SlabtrackInputError


def test_paper_table3_values():
    # Paper Table 3 (docs/verification.md R1): f_cm, f_ck, f_ctm in MPa, E_c in GPa.
    expected = {"C25/30": (33, 25, 2.6, 31), "C40/50": (48, 40, 3.5, 35), "C50/60": (58, 50, 4.1, 37)}
    for name, (fcm, fck, fctm, ec) in expected.items():
        c = DEFAULT_MATERIALS.concrete_class(name)
        assert c.f_cm == pytest.approx(fcm * 1e6)
        assert c.f_ck == pytest.approx(fck * 1e6)
        assert c.f_ctm == pytest.approx(fctm * 1e6)
        assert c.E_cm == pytest.approx(ec * 1e9)


def test_cement_and_co2_factors():
    # docs/verification.md S1, S2: paper Section 2.2 and Eq. 1.
    got = [DEFAULT_MATERIALS.concrete_class(n).cement_content for n in ("C25/30", "C40/50", "C50/60")]
    assert got == [290.0, 390.0, 430.0]
    assert DEFAULT_MATERIALS.roadbed.cement_content == 72.0
    assert DEFAULT_MATERIALS.roadbed.cement_content == pytest.approx(0.03 * 2400)
    assert DEFAULT_MATERIALS.alpha_c == 0.678


def test_ec2_formulas_against_table():
    # EC2 Table 3.1 prints the formulas rounded: E_cm = 22 (f_cm/10)^0.3, f_ctm = 0.3 f_ck^(2/3).
    for c in EC2_CONCRETE_CLASSES.values():
        assert c.E_cm_formula() == pytest.approx(c.E_cm, abs=0.6e9)
        assert c.f_ctm_formula() == pytest.approx(c.f_ctm, abs=0.06e6)
    # docs/static_method.md and docs/verification.md (S20) quote E = 31.48/35.22/37.28 GPa from the formula.
    assert DEFAULT_MATERIALS.concrete_class("C25/30").E_cm_formula() == pytest.approx(31.48e9, rel=1e-3)
    assert DEFAULT_MATERIALS.concrete_class("C40/50").E_cm_formula() == pytest.approx(35.22e9, rel=1e-3)
    assert DEFAULT_MATERIALS.concrete_class("C50/60").E_cm_formula() == pytest.approx(37.28e9, rel=1e-3)


def test_unknown_class_names_field():
    with pytest.raises(SlabtrackInputError) as info:
        DEFAULT_MATERIALS.concrete_class("C99/99")
    assert info.value.field == "panel_class"


def test_override_and_new_class():
    m = MaterialsConfig.model_validate({"concrete": {"C25/30": {"cement_content": 300.0}}})
    assert m.concrete_class("C25/30").cement_content == 300.0
    assert m.concrete_class("C25/30").f_ctm == pytest.approx(2.6e6)
    with pytest.raises(SlabtrackInputError, match="cement_content"):
        DEFAULT_MATERIALS.concrete_class("C30/37").require_cement_content()

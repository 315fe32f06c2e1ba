"""Thickness study bookkeeping (slabtrack.stress.thickness; paper Fig. 12, §6, Eq. 24).

References: paper §5.2 f_ctm,fl = 3.67 MPa at t1 = 0.19 m (docs/verification.md T5); paper Eq. 1 with the
Table 5 dimensions, 137.7 → 91.7 kg/m, 33.4 % for 19 → 10 cm (docs/verification.md T9, S5); a synthetic
stress curve whose crossing with Eq. 24 is known analytically.
"""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.stress.thickness import assemble_study, co2_per_m, crack_initiation, study_config


def _records(cfg, sigma_of_t):
    return [{"t1_m": t, "bed_modulus_N_per_m3": k, "max_principal_stress_Pa": sigma_of_t(t, k)}
            for k in cfg.stress.bed_moduli for t in cfg.stress.thicknesses]


def test_f_ctm_fl_T5_and_co2_T9():
    cfg = load_config(None)
    st = assemble_study(cfg, _records(cfg, lambda t, k: 1.0e6))
    i = list(cfg.stress.thicknesses).index(0.20)
    # Eq. 24 at 0.20 m: (1.6 − 0.2)·2.6 = 3.64 MPa; at 0.19 m the paper's 3.67 (3.666) MPa
    assert st.f_ctm_fl[i] == pytest.approx(3.64e6, rel=1e-9)
    cfg19 = cfg.updated({"stress": {"thicknesses": [0.10, 0.19]}})
    st19 = assemble_study(cfg19, _records(cfg19, lambda t, k: 1.0e6))
    assert st19.f_ctm_fl[1] == pytest.approx(3.666e6, rel=1e-3)
    assert co2_per_m(cfg, 0.19) == pytest.approx(137.7, abs=0.05)
    assert co2_per_m(cfg, 0.10) == pytest.approx(91.7, abs=0.05)
    assert 1 - co2_per_m(cfg, 0.10) / co2_per_m(cfg, 0.19) == pytest.approx(0.334, abs=5e-4)


def test_crack_initiation_from_known_crossing():
    """σ_I = f_ctm,fl(t) + α (t0 − t): linear margin, exact crossing at t0 = 0.107 m for the worst k_f."""
    cfg = load_config(None)
    fctm = cfg.materials.concrete_class("C25/30").f_ctm

    def sigma(t, k):
        f = max((1.6 - t) * fctm, fctm)
        return f + 3.0e7 * (0.107 - t) - (0.0 if k == 200e6 else 2e5)

    st = assemble_study(cfg, _records(cfg, sigma))
    assert st.crack_free_min_t1_m == pytest.approx(0.12)
    assert st.crack_initiation_t1_m == pytest.approx(0.107, abs=1e-9)
    assert st.co2_reduction_fraction == pytest.approx(1 - co2_per_m(cfg, 0.12) / co2_per_m(cfg, 0.19))
    d = st.to_dict()
    assert d["crack_free_min_t1_m"] == pytest.approx(0.12)
    assert set(d["max_principal_stress_Pa"]) == {"5e+07", "1e+08", "2e+08"}


def test_crack_initiation_edge_cases():
    t = np.array([0.1, 0.2, 0.3])
    assert crack_initiation(t, np.array([-1.0, -1.0, -1.0])) == (0.1, None)  # never cracks
    assert crack_initiation(t, np.array([1.0, 1.0, 1.0])) == (None, None)  # always cracks
    # non-monotone: free at 0.1, cracks at 0.2 → the crack-free range starts at 0.3
    free, init = crack_initiation(t, np.array([-1.0, 1.0, -1.0]))
    assert free == 0.3 and init == pytest.approx(0.25)


def test_study_config_and_validation(tmp_path):
    cfg = load_config(None)
    c = study_config(cfg, 0.12, 200e6)
    assert c.design.t1 == 0.12
    assert c.track.foundation.stiffness == 200e6
    # c_f/k_f kept [assumption]
    assert c.track.foundation.damping / 200e6 == pytest.approx(cfg.track.foundation.damping / cfg.track.foundation.stiffness)
    assert c.track.mesh.element_size == cfg.stress.study_element_size
    with pytest.raises(SlabtrackInputError, match="stress.thicknesses"):
        cfg.updated({"stress": {"thicknesses": [0.1, 5.0]}})
    with pytest.raises(SlabtrackInputError, match="stress.bed_moduli"):
        cfg.updated({"stress": {"bed_moduli": [-1.0]}})
    with pytest.raises(SlabtrackInputError, match="stress.nonsense"):
        cfg.updated({"stress": {"nonsense": 1}})

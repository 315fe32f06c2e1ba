"""Fatigue of the reinforcement (paper §5.3): Smith–Watson–Topper equivalent stress for pulsating
loading against the reduced fatigue limit k_tot f_u/2, with the EC2 6.8.4 / 6.8.6 rebar checks as
options (``rc.fatigue_check``).  Pa; vectorised."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.codes import ec2


def swt_equivalent_stress(sigma_max: ArrayLike, sigma_min: ArrayLike = 0.0) -> np.ndarray:
    """Smith–Watson–Topper equivalent fully reversed amplitude σ_eq = √(σ_max σ_a), σ_a = (σ_max − σ_min)/2.

    Pulsating loading (σ_min = 0) gives σ_eq = σ_max/√2.  A cycle whose maximum is not tensile does
    not open fatigue cracks in the SWT model (σ_eq = 0)."""
    smax = np.asarray(sigma_max, dtype=float)
    amp = (smax - np.asarray(sigma_min, dtype=float)) / 2.0
    return np.sqrt(np.clip(smax, 0.0, None) * np.clip(amp, 0.0, None))


def reduced_fatigue_limit(f_u: float, k_tot: float = 0.85, ratio: float = 0.5) -> float:
    """σ_f,red = k_tot · (ratio · f_u): nominal fatigue limit f_u/2 reduced by k_tot = 0.85 (paper §5.3)."""
    return k_tot * ratio * f_u


def swt_max_stress_limit(f_u: float, k_tot: float = 0.85, ratio: float = 0.5) -> float:
    """Largest σ_max of a pulsating cycle with σ_eq ≤ σ_f,red: √2 σ_f,red (324.6 MPa for f_u = 540 MPa;
    the horizontal line of paper Fig. 15)."""
    return float(np.sqrt(2.0) * reduced_fatigue_limit(f_u, k_tot, ratio))


@dataclass(frozen=True)
class FatigueResult:
    equivalent: np.ndarray  #: the quantity compared with the limit (SWT σ_eq or a stress range), Pa
    limit: float  #: Pa
    method: str

    @property
    def ok(self) -> np.ndarray:
        return self.equivalent <= self.limit


def fatigue_assessment(sigma_max: ArrayLike, sigma_min: ArrayLike, f_u: float, rc) -> FatigueResult:
    """The configured fatigue check of the tension reinforcement.

    * ``swt`` (default, paper): σ_eq (SWT) ≤ k_tot f_u/2;
    * ``ec2_6_8_4``: γ_F,fat Δσ ≤ Δσ_Rsk(N*)/γ_s,fat (EC2 Eq. 6.71 with the damage-equivalent range
      taken as the stress range of the cycle, straight bars, Table 6.3N);
    * ``ec2_6_8_6``: Δσ ≤ 70 MPa (EC2 6.8.6 (1) simplified check).
    ``sigma_min`` is 0 for pulsating loading (``rc.fatigue_sigma_min``)."""
    smax = np.asarray(sigma_max, dtype=float)
    smin = np.asarray(sigma_min, dtype=float)
    if rc.fatigue_check == "swt":
        return FatigueResult(
            swt_equivalent_stress(smax, smin),
            reduced_fatigue_limit(f_u, rc.fatigue_k_tot, rc.fatigue_limit_ratio),
            "swt",
        )
    delta = np.clip(smax - smin, 0.0, None)
    if rc.fatigue_check == "ec2_6_8_4":
        limit = ec2.fatigue_limit_6_8_4(rc.fatigue_delta_sigma_Rsk, rc.fatigue_gamma_s_fat)
        return FatigueResult(rc.fatigue_gamma_F_fat * delta, limit, "ec2_6_8_4")
    return FatigueResult(delta, rc.fatigue_simplified_range, "ec2_6_8_6")

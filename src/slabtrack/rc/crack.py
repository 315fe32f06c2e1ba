"""Crack width of the panel strip for the load case, EC2 7.3.4 as used by the paper (Eqs. 16–19).

Vectorised over the strip geometry.  The strain difference is divided by E_s (EC2 Eq. 7.9); the
paper's printed E_c is a typesetting slip, available only as ``crack_strain_denominator = "Ec"``
for comparison (see :func:`slabtrack.codes.ec2.eps_sm_minus_eps_cm`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.codes import ec2
from slabtrack.rc.materials import PanelMaterials, Term
from slabtrack.rc.section import PanelGeometry


@dataclass(frozen=True)
class CrackWidth:
    """EC2 crack width and its ingredients (m, strains)."""

    w_k: np.ndarray
    s_r_max: np.ndarray
    eps_diff: np.ndarray
    rho_p_eff: np.ndarray
    h_c_ef: np.ndarray
    wide_spacing: np.ndarray  #: True where EC2 Eq. 7.14 was used


def crack_width(
    geom: PanelGeometry, mat: PanelMaterials, sigma_s: ArrayLike, x: ArrayLike, term: Term, rc
) -> CrackWidth:
    """w_k = s_r,max Δε_m for tension-steel stress σ_s and cracked neutral-axis depth x (paper Eqs. 16–19).

    * t1,eff = min[2.5 (t1 − d2), (t1 − x)/3, t1/2] (Eq. 17) and ρ_p,eff = a_s/t1,eff;
    * Δε_m of EC2 Eq. 7.9 with k_t = ``rc.k_t_short``/``rc.k_t_long``, f_ct,eff = f_ctm and α_e = β
      (paper) or E_s/E_cm (``rc.alpha_e``);
    * s_r,max = k3 c + k1 k2 k4 φ/ρ_p,eff (Eq. 19), or 1.3 (t1 − x) where s > 5 (c + φ/2) when
      ``rc.wide_spacing_rule`` (EC2 Eq. 7.14); c is the cover of the analysed bars.
    """
    t1 = np.asarray(geom.t1, dtype=float)
    hce = ec2.h_c_ef(t1, geom.d2, x)
    rho = ec2.rho_p_eff(geom.a_s, hce)
    kt = rc.k_t_short if term == "short" else rc.k_t_long
    alpha_e = mat.beta(term) if rc.alpha_e == "beta" else mat.E_s / mat.E_c
    E_den = mat.E_s if rc.crack_strain_denominator == "Es" else mat.E_c
    eps = ec2.eps_sm_minus_eps_cm(sigma_s, alpha_e, rho, kt, mat.f_ctm, E_den)
    c = geom.bar_cover
    phi = np.asarray(geom.bar_diameter, dtype=float)
    sr = ec2.s_r_max_bonded(c, phi, rho, rc.k1, rc.k2, rc.k3, rc.k4)
    if rc.wide_spacing_rule:
        wide = np.asarray(geom.spacing, dtype=float) > ec2.wide_spacing_threshold(c, phi)
        sr = np.where(wide, ec2.s_r_max_wide(t1, x), sr)
    else:
        wide = np.zeros(np.shape(sr), dtype=bool)
    sr, eps = np.broadcast_arrays(sr, eps)
    return CrackWidth(ec2.w_k(sr, eps), sr, eps, np.broadcast_to(rho, sr.shape), np.broadcast_to(hce, sr.shape), np.broadcast_to(wide, sr.shape))

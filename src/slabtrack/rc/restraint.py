"""Full external restraint of the panel (paper Eqs. 20–23, docs/rc_model.md, Model and equations).

The paper bounds the real behaviour by no restraint (the panel is free to shorten) and full
restraint (the shortening is prevented over l_res).  With full restraint the shrinkage that cannot
occur is taken up by steel stress σ_s,res and by the opening of n_cr cracks (deformation condition,
Eq. 20):

    (σ_s,res A_s + F_cs)/(E_c,eff A_I,eff) l_res + n_cr w_m,c(σ_s,res) − ε_cs l_res = 0,

with [assumption] A_s = 2 a_s w and F_cs = 2 F_cs,layer (both layers, dimensionally consistent) and
the bond–slip crack width of Eq. 21

    w_m,c = 0.52 (φ σ²/(0.22 f_cm E_s))^p + 4 σ φ/E_s      (mm, MPa inside; p = 0.75 [assumption]).

Cracks are added (Eqs. 22–23) while the restraint force F_res exceeds N_cr = f_ctm A_I,eff.  Every
new-crack test is a threshold on σ_s,res, and σ_s,res falls as n_cr grows, so the paper's
one-crack-at-a-time iteration ends at the smallest n_cr whose σ_s,res is below the threshold; that
n_cr is computed directly (``crack_count``) and the literal iteration is reproduced in the tests.
All functions broadcast over arrays (Fig. 17 search).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.units import MPa
from slabtrack.units import mm as MM


def w_mc(
    sigma_s: ArrayLike,
    phi: ArrayLike,
    f_cm: ArrayLike,
    E_s: float,
    coefficient: float = 0.52,
    exponent: float = 0.75,
    bond_factor: float = 0.22,
    free_length: float = 4.0,
) -> np.ndarray:
    """Crack width under cyclic or sustained load, paper Eq. (21), in m (SI in, SI out).

    The empirical formula is evaluated in mm and MPa because its exponent makes it unit-dependent.
    The default exponent p = 0.75 follows from a single-crack bond analysis with τ = C s^(1/3),
    whose leading coefficient 2 (1/6)^0.75 = 0.522 is the printed 0.52 [assumption, docs/rc_model.md, Model and equations]; the
    second term is the bond-free length 2φ on each side of the crack.  σ ≤ 0 gives 0."""
    s = np.clip(np.asarray(sigma_s, dtype=float) / MPa, 0.0, None)
    ph = np.asarray(phi, dtype=float) / MM
    Es = E_s / MPa
    slip = coefficient * (ph * s**2 / (bond_factor * np.asarray(f_cm, dtype=float) / MPa * Es)) ** exponent
    return (slip + free_length * s * ph / Es) * MM


@dataclass(frozen=True)
class RestraintInputs:
    """Per-metre quantities of Eq. 20 (broadcastable arrays, SI)."""

    a_s: np.ndarray  #: steel area of one layer per unit width, m²/m
    F_cs: np.ndarray  #: shrinkage load of one layer, N/m (Eq. 13)
    A_I: np.ndarray  #: A_I,eff = t1 + 2 (β − 1) a_s, m²/m
    E_c_eff: float
    eps_cs: float
    f_ctm: float
    f_cm: float
    E_s: float
    phi: np.ndarray  #: bar diameter, m
    l_res: float
    coefficient: float = 0.52
    exponent: float = 0.75
    bond_factor: float = 0.22
    free_length: float = 4.0

    def w(self, sigma: ArrayLike) -> np.ndarray:
        return w_mc(sigma, self.phi, self.f_cm, self.E_s, self.coefficient, self.exponent, self.bond_factor, self.free_length)

    def free_elongation(self, sigma: ArrayLike) -> np.ndarray:
        """l_res [ε_cs − (2 a_s σ + 2 F_cs)/(E_c,eff A_I,eff)]: the shortening the cracks must absorb, m."""
        return self.l_res * (self.eps_cs - (2.0 * self.a_s * np.asarray(sigma, dtype=float) + 2.0 * self.F_cs) / (self.E_c_eff * self.A_I))

    def residual(self, sigma: ArrayLike, n: ArrayLike) -> np.ndarray:
        """Left-hand side of Eq. 20 (m); increasing in σ."""
        return np.asarray(n, dtype=float) * self.w(sigma) - self.free_elongation(sigma)

    def sigma_uncracked(self) -> np.ndarray:
        """σ_s,res for n_cr = 0 (no cracks; Eq. 20 is then linear), Pa."""
        return (self.eps_cs * self.E_c_eff * self.A_I - 2.0 * self.F_cs) / (2.0 * self.a_s)

    def cracks_for_stress(self, sigma: ArrayLike) -> np.ndarray:
        """The (real) crack count at which Eq. 20 gives σ_s,res = σ; decreasing in σ."""
        s = np.asarray(sigma, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            n = self.free_elongation(s) / self.w(s)
        return np.where(s > 0, n, np.inf)


def restraint_stress(inp: RestraintInputs, n_cr: ArrayLike, iterations: int = 64) -> np.ndarray:
    """σ_s,res solving Eq. 20 for a given number of cracks (vectorised bisection, Pa).

    The residual is monotone in σ and negative at σ = 0 (t1 > 2 a_s), so a bracket [0, hi] with hi
    doubled from 540 MPa until the residual is positive always exists; n_cr = 0 is solved exactly."""
    n = np.asarray(n_cr, dtype=float)
    shape = np.broadcast_shapes(n.shape, np.shape(inp.a_s), np.shape(inp.F_cs), np.shape(inp.A_I), np.shape(inp.phi))
    n = np.broadcast_to(n, shape)
    lo = np.zeros(shape)
    hi = np.full(shape, 540.0 * MPa)
    cracked = n > 0
    for _ in range(60):
        bad = cracked & (inp.residual(hi, n) < 0)
        if not bad.any():
            break
        hi = np.where(bad, 2.0 * hi, hi)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        pos = inp.residual(mid, n) > 0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    root = 0.5 * (lo + hi)
    root = np.where(inp.eps_cs <= 0, 0.0, root)
    return np.where(cracked, root, np.broadcast_to(inp.sigma_uncracked(), shape))


def stop_threshold(inp: RestraintInputs, sigma_s: ArrayLike, criterion: str) -> np.ndarray:
    """σ_s,res at or below which no new crack forms (Eqs. 22–23), Pa.

    * ``paper``: F_res = σ_s,tot a_s w ≤ N_cr = f_ctm A_I,eff (one layer, as printed);
    * ``two_layers``: σ_s,tot 2 a_s w ≤ N_cr;
    * ``uncracked_concrete``: concrete stress between cracks (2 a_s σ_s,res + 2 F_cs)/A_I,eff ≤ f_ctm
      (independent of the bending stress)."""
    N_cr = inp.f_ctm * inp.A_I
    s = np.asarray(sigma_s, dtype=float)
    if criterion == "paper":
        return N_cr / inp.a_s - s
    if criterion == "two_layers":
        return N_cr / (2.0 * inp.a_s) - s
    if criterion == "uncracked_concrete":
        return (N_cr - 2.0 * inp.F_cs) / (2.0 * inp.a_s) + 0.0 * s
    raise ValueError(f"unknown restraint criterion {criterion!r}")


def crack_count(inp: RestraintInputs, sigma_s: ArrayLike, criterion: str, max_cracks: int) -> tuple[np.ndarray, np.ndarray]:
    """Number of cracks where the paper's iteration stops, and whether it stopped within ``max_cracks``.

    The iteration starts at n_cr = 1 (paper); the ``uncracked_concrete`` criterion first checks
    n_cr = 0, i.e. whether E_c,eff ε_cs < f_ctm (docs/rc_model.md, Model and equations)."""
    thr = stop_threshold(inp, sigma_s, criterion)
    need = np.ceil(inp.cracks_for_stress(np.where(thr > 0, thr, 1.0)) - 1e-9)
    need = np.where(thr > 0, need, np.inf)
    n_min = 1.0
    if criterion == "uncracked_concrete":
        no_crack = inp.E_c_eff * inp.eps_cs < inp.f_ctm
        need = np.where(no_crack, 0.0, np.maximum(need, 1.0))
        n_min = 0.0
    n = np.maximum(need, n_min)
    converged = n <= max_cracks
    return np.where(converged, n, float(max_cracks)), converged


@dataclass(frozen=True)
class RestraintResult:
    """Full-restraint response (arrays, SI)."""

    n_cr: np.ndarray
    sigma_s_res: np.ndarray  #: Eq. 20
    sigma_s_tot: np.ndarray  #: Eq. 22
    F_res: np.ndarray  #: Eq. 23 (one layer, as printed)
    N_cr: np.ndarray
    w_mc: np.ndarray  #: Eq. 21 at σ_s,res (0 when n_cr = 0)
    converged: np.ndarray
    exceeds_yield: np.ndarray  #: σ_s,res > f_ys (docs/rc_model.md, Model and equations: flag failure)


def full_restraint(inp: RestraintInputs, sigma_s: ArrayLike, criterion: str, max_cracks: int, f_yk: float) -> RestraintResult:
    """Eqs. 20–23 for tension-steel stress σ_s (Eq. 15 at the design moment, no restraint)."""
    n, conv = crack_count(inp, sigma_s, criterion, max_cracks)
    s_res = restraint_stress(inp, n)
    s_tot = np.asarray(sigma_s, dtype=float) + s_res
    w = np.where(n > 0, inp.w(s_res), 0.0)
    return RestraintResult(
        n_cr=n,
        sigma_s_res=s_res,
        sigma_s_tot=s_tot,
        F_res=s_tot * inp.a_s,
        N_cr=np.broadcast_to(inp.f_ctm * inp.A_I, np.shape(s_tot)),
        w_mc=w,
        converged=conv,
        exceeds_yield=s_res > f_yk,
    )

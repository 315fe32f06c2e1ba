"""Panel check for one bending moment: state, steel stress, crack width, restraint, fatigue.

:func:`evaluate` is the vectorised kernel (arrays of geometry and moments, used by the studies and
the Fig. 17 search); :func:`check_panel` is the library entry point for one design and one moment
per metre (the dynamic model feeds its maximum moment through it) and returns a :class:`CrackCheck`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.rc.crack import crack_width
from slabtrack.rc.fatigue import fatigue_assessment
from slabtrack.rc.materials import PanelMaterials, Term, panel_materials
from slabtrack.rc.restraint import RestraintInputs, full_restraint
from slabtrack.rc.section import PanelGeometry, panel_stresses, section_properties, shrinkage_force

Restraint = Literal["none", "full"]
StateOption = Literal["auto", "I", "II"]


@dataclass(frozen=True)
class PanelResponse:
    """Vectorised response (arrays broadcast over the geometry and moment inputs; SI)."""

    cracked: np.ndarray  #: State II used
    sigma_c1: np.ndarray  #: State I extreme-fibre tensile stress under M + shrinkage
    f_crack: float  #: cracking strength used by ``state = "auto"``
    x: np.ndarray  #: neutral-axis depth of the state used
    sigma_s_bending: np.ndarray  #: Eq. 15, tension layer, no restraint
    sigma_s_shrinkage: np.ndarray  #: Eq. 15 at M = 0
    sigma_s_res: np.ndarray
    sigma_s_max: np.ndarray  #: governing tension-steel stress (σ_s or σ_s,tot)
    sigma_c_top: np.ndarray
    w_ec2: np.ndarray  #: EC2 Eq. 7.8 at σ_s_max (0 in State I)
    w_mc: np.ndarray  #: Eq. 21 at σ_s,res (full restraint only)
    w: np.ndarray  #: reported crack width
    s_r_max: np.ndarray
    rho_p_eff: np.ndarray
    n_cracks: np.ndarray  #: cracks over l_res (full restraint); 0 in State I; NaN = not modelled
    restraint_converged: np.ndarray
    fatigue_equivalent: np.ndarray
    fatigue_limit: float
    fatigue_method: str
    top_in_tension: np.ndarray
    yield_ok: np.ndarray
    crack_ok: np.ndarray
    fatigue_ok: np.ndarray

    @property
    def passed(self) -> np.ndarray:
        return self.yield_ok & self.crack_ok & self.fatigue_ok & self.restraint_converged


def evaluate(
    geom: PanelGeometry,
    mat: PanelMaterials,
    rc,
    moment_per_m: ArrayLike,
    restraint: Restraint = "none",
    term: Term = "long",
    state: StateOption = "auto",
) -> PanelResponse:
    """Steel stress, crack width and fatigue of the strip ``geom`` under ``moment_per_m`` (N·m/m).

    * State: ``"I"`` / ``"II"`` as the paper's separate cases (Fig. 13), or ``"auto"``: State II when
      the State I extreme fibre reaches f_ctm,fl (Eq. 24; ``rc.cracking_strength``) under M plus
      shrinkage, or when full restraint cracks the panel (n_cr ≥ 1) [assumption, docs/rc_model.md, Model and equations].
    * No restraint: σ_s of Eq. 15 and w_k of Eqs. 16–19.
    * Full restraint: σ_s,tot = σ_s(State II) + σ_s,res (Eqs. 20–23), crack width per
      ``rc.restrained_crack_width`` (w_m,c(σ_s,res) by default).
    * Checks: σ_s ≤ f_yk, w ≤ ``rc.crack_width_limit``, fatigue per ``rc.fatigue_check``.
    """
    beta = mat.beta(term)
    M = np.abs(np.asarray(moment_per_m, dtype=float))
    p1 = section_properties(geom, beta, "I")
    p2 = section_properties(geom, beta, "II")
    s1 = panel_stresses(geom, p1, mat.E_s, mat.eps_cs, M)
    s2 = panel_stresses(geom, p2, mat.E_s, mat.eps_cs, M)
    f_crack = mat.f_ctm_fl if rc.cracking_strength == "f_ctm_fl" else mat.f_ctm
    sigma_c1 = s1.sigma_c_bottom

    shape = np.broadcast_shapes(np.shape(sigma_c1), np.shape(s2.sigma_s_tension))
    zeros = np.zeros(shape)
    if restraint == "full":
        inp = RestraintInputs(
            a_s=geom.a_s,
            F_cs=shrinkage_force(mat.E_s, mat.eps_cs, geom.a_s),
            A_I=p1.A,
            E_c_eff=mat.E_c_eff(term),
            eps_cs=mat.eps_cs,
            f_ctm=mat.f_ctm,
            f_cm=mat.f_cm,
            E_s=mat.E_s,
            phi=np.asarray(geom.bar_diameter, dtype=float),
            l_res=rc.l_res,
            coefficient=rc.w_mc_coefficient,
            exponent=rc.w_mc_exponent,
            bond_factor=rc.w_mc_bond_factor,
            free_length=rc.w_mc_free_length,
        )
        res = full_restraint(inp, s2.sigma_s_tension, rc.restraint_criterion, rc.max_cracks, mat.f_yk)
        restrained_cracks = np.broadcast_to(res.n_cr > 0, shape)
    else:
        res = None
        restrained_cracks = np.zeros(shape, dtype=bool)

    if state == "I":
        cracked = np.zeros(shape, dtype=bool)
    elif state == "II":
        cracked = np.ones(shape, dtype=bool)
    else:
        cracked = np.broadcast_to(sigma_c1 >= f_crack, shape) | restrained_cracks

    sig_bend = np.where(cracked, s2.sigma_s_tension, s1.sigma_s_tension)
    sig_shr = np.where(cracked, s2.sigma_s_shrinkage, s1.sigma_s_shrinkage)
    x = np.where(cracked, p2.x, p1.x)
    if res is not None:
        # Without cracks (n_cr = 0) the restraint still stresses the steel of the uncracked section.
        sig_res = np.broadcast_to(res.sigma_s_res, shape)
        n_cr = np.broadcast_to(res.n_cr, shape)
        converged = np.broadcast_to(res.converged, shape)
        res_yield = np.broadcast_to(res.exceeds_yield, shape)
        wmc = np.where(cracked, np.broadcast_to(res.w_mc, shape), 0.0)
    else:
        sig_res = zeros
        # Without restraint the crack count is not modelled (crack pattern out of scope): NaN.
        n_cr = np.where(cracked, np.nan, 0.0)
        converged = np.ones(shape, dtype=bool)
        res_yield = np.zeros(shape, dtype=bool)
        wmc = zeros
    sig_max = sig_bend + sig_res

    cw = crack_width(geom, mat, sig_max, p2.x, term, rc)
    w_ec2 = np.where(cracked, cw.w_k, 0.0)
    if res is None:
        w = w_ec2
    elif rc.restrained_crack_width == "w_mc":
        w = wmc
    elif rc.restrained_crack_width == "ec2_total":
        w = w_ec2
    else:
        w = np.maximum(wmc, w_ec2)

    sig_min = zeros if rc.fatigue_sigma_min == "zero" else sig_shr + sig_res
    fat = fatigue_assessment(sig_max, sig_min, mat.f_u, rc)
    return PanelResponse(
        cracked=cracked,
        sigma_c1=np.broadcast_to(sigma_c1, shape),
        f_crack=float(f_crack),
        x=x,
        sigma_s_bending=sig_bend,
        sigma_s_shrinkage=sig_shr,
        sigma_s_res=sig_res,
        sigma_s_max=sig_max,
        sigma_c_top=np.where(cracked, s2.sigma_c_top, s1.sigma_c_top),
        w_ec2=w_ec2,
        w_mc=wmc,
        w=w,
        s_r_max=np.where(cracked, cw.s_r_max, 0.0),
        rho_p_eff=cw.rho_p_eff,
        n_cracks=n_cr,
        restraint_converged=converged,
        fatigue_equivalent=np.broadcast_to(fat.equivalent, shape),
        fatigue_limit=float(fat.limit),
        fatigue_method=fat.method,
        top_in_tension=np.where(cracked, p2.top_in_tension, False),
        yield_ok=(sig_max <= mat.f_yk) & ~res_yield,
        crack_ok=w <= rc.crack_width_limit,
        fatigue_ok=np.broadcast_to(fat.ok, shape),
    )


@dataclass(frozen=True)
class CrackCheck:
    """Result of :func:`check_panel` for one design and one moment per metre (SI; JSON keys carry units)."""

    panel_class: str
    t1_m: float
    moment_Nm_per_m: float
    restraint: str
    term: str
    state: str  #: "I" or "II"
    steel_stress_Pa: float  #: governing tension-steel stress (σ_s, or σ_s,tot with full restraint)
    steel_stress_bending_Pa: float  #: Eq. 15
    steel_stress_restraint_Pa: float  #: Eq. 20 (0 without restraint)
    concrete_stress_top_Pa: float
    state1_fibre_stress_Pa: float
    cracking_strength_Pa: float
    crack_width_m: float
    crack_width_ec2_m: float
    crack_width_wmc_m: float
    crack_width_limit_m: float
    s_r_max_m: float
    n_cracks: int | None  #: cracks over l_res with full restraint; None = not modelled (no restraint, State II)
    fatigue_equivalent_stress_Pa: float
    fatigue_limit_Pa: float
    fatigue_method: str
    yield_stress_Pa: float
    yield_ok: bool
    crack_ok: bool
    fatigue_ok: bool
    restraint_converged: bool
    top_bars_in_tension: bool
    phi_creep: float
    eps_cs: float
    passed: bool

    def to_dict(self) -> dict:
        return asdict(self)


def check_panel(
    config: SlabtrackConfig,
    moment_per_m: float | None = None,
    restraint: Restraint = "none",
    term: Term = "long",
    state: StateOption = "auto",
) -> CrackCheck:
    """Check the panel of ``config`` (design, ``[rc]``, ``[materials]``) under a bending moment per
    metre width (N·m/m; default ``config.rc.moment_per_m`` = the paper's maximum lateral moment 9.72
    kNm/m).  This is the entry point through which the dynamic model's maximum moment is checked."""
    M = config.rc.moment_per_m if moment_per_m is None else moment_per_m
    try:
        M = float(M)
    except (TypeError, ValueError):
        raise SlabtrackInputError("moment", f"must be a number, got {M!r}") from None
    if not np.isfinite(M):
        raise SlabtrackInputError("moment", f"must be finite, got {M!r}")
    if restraint not in ("none", "full"):
        raise SlabtrackInputError("restraint", f"must be 'none' or 'full', got {restraint!r}")
    if term not in ("short", "long"):
        raise SlabtrackInputError("term", f"must be 'short' or 'long', got {term!r}")
    if state not in ("auto", "I", "II"):
        raise SlabtrackInputError("state", f"must be 'auto', 'I' or 'II', got {state!r}")
    geom = PanelGeometry.from_design(config.design, config.rc.bar_layer)
    mat = panel_materials(config)
    r = evaluate(geom, mat, config.rc, M, restraint, term, state)

    def f(a) -> float:
        return float(np.asarray(a).reshape(-1)[0])

    def b(a) -> bool:
        return bool(np.asarray(a).reshape(-1)[0])

    return CrackCheck(
        panel_class=mat.panel_class,
        t1_m=float(config.design.t1),
        moment_Nm_per_m=M,
        restraint=restraint,
        term=term,
        state="II" if b(r.cracked) else "I",
        steel_stress_Pa=f(r.sigma_s_max),
        steel_stress_bending_Pa=f(r.sigma_s_bending),
        steel_stress_restraint_Pa=f(r.sigma_s_res),
        concrete_stress_top_Pa=f(r.sigma_c_top),
        state1_fibre_stress_Pa=f(r.sigma_c1),
        cracking_strength_Pa=r.f_crack,
        crack_width_m=f(r.w),
        crack_width_ec2_m=f(r.w_ec2),
        crack_width_wmc_m=f(r.w_mc),
        crack_width_limit_m=config.rc.crack_width_limit,
        s_r_max_m=f(r.s_r_max),
        n_cracks=None if np.isnan(f(r.n_cracks)) else int(round(f(r.n_cracks))),
        fatigue_equivalent_stress_Pa=f(r.fatigue_equivalent),
        fatigue_limit_Pa=r.fatigue_limit,
        fatigue_method=r.fatigue_method,
        yield_stress_Pa=mat.f_yk,
        yield_ok=b(r.yield_ok),
        crack_ok=b(r.crack_ok),
        fatigue_ok=b(r.fatigue_ok),
        restraint_converged=b(r.restraint_converged),
        top_bars_in_tension=b(r.top_in_tension),
        phi_creep=mat.phi_creep,
        eps_cs=mat.eps_cs,
        passed=b(r.passed),
    )

"""Material inputs of the panel model: concrete class, steel, creep and shrinkage (paper Tables 3–4,
EC2 3.1.4 and Annex B, paper Eqs. 9–10).

:func:`panel_materials` turns a :class:`~slabtrack.config.SlabtrackConfig` (panel class, t1,
``[rc]`` creep inputs, ``[materials]``) into a frozen :class:`PanelMaterials` with everything the
section, crack and restraint models need.  SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from slabtrack.codes import ec2
from slabtrack.config import SlabtrackConfig
from slabtrack.paper import TABLE3_EPS_CD_0 as PAPER_EPS_CD_0

Term = Literal["short", "long"]


@dataclass(frozen=True)
class PanelMaterials:
    """Concrete and steel data of one panel (Pa, strains, m)."""

    panel_class: str
    E_c: float  #: short-term modulus E_cm (paper Table 3 = EC2 Table 3.1 printed), Pa
    E_s: float
    f_ck: float
    f_cm: float
    f_ctm: float
    f_ctm_fl: float  #: EC2 Eq. 3.23 / paper Eq. 24 at the panel thickness
    f_yk: float
    f_u: float
    phi_creep: float  #: φ(∞, t0) (or φ(t, t0) for a finite evaluation age)
    eps_cs: float  #: total shrinkage ε_cs = ε_cd + ε_ca (positive = contraction)
    eps_cd_0: float
    h0: float  #: notional size used for creep and shrinkage, m

    def E_c_eff(self, term: Term) -> float:
        """Paper Eq. (9): E_c short term, E_c/(1 + φ) long term."""
        return float(ec2.E_c_eff(self.E_c, self.phi_creep if term == "long" else 0.0))

    def beta(self, term: Term) -> float:
        """Paper Eq. (10): β = E_s/E_c,eff."""
        return float(ec2.modular_ratio(self.E_s, self.E_c_eff(term)))


def notional_size(rule: str, t1: float, panel_width: float, value: float | None = None) -> float:
    """h0 for creep and shrinkage, m [assumption]: ``exposed_perimeter`` is EC2 Eq. (B.6) with
    A_c = w t1 and u = w + 2 t1 (top face and the two long sides dry; the bottom lies on the roadbed),
    i.e. h0 = 2 w t1/(w + 2 t1); ``thickness`` is h0 = t1; ``value`` is a given h0."""
    if rule == "exposed_perimeter":
        return float(ec2.h_0(panel_width * t1, panel_width + 2.0 * t1))
    if rule == "thickness":
        return float(t1)
    if value is None:
        raise ValueError("h0_rule 'value' needs h0_value")
    return float(value)


def panel_materials(config: SlabtrackConfig, panel_class: str | None = None, t1: float | None = None) -> PanelMaterials:
    """Materials of the panel of ``config`` (a :class:`~slabtrack.config.SlabtrackConfig`), optionally
    for another class or thickness (the studies sweep over Table 5's three panels).

    Creep φ = φ(t, t0) of EC2 Annex B (B.1–B.9) with t → ∞ by default; shrinkage
    ε_cs = β_ds k_h ε_cd,0 + β_as ε_ca(∞) (EC2 3.8–3.13) with ε_cd,0 from paper Table 3 by default."""
    rc = config.rc
    name = panel_class if panel_class is not None else config.design.panel_class
    thickness = float(t1 if t1 is not None else config.design.t1)
    concrete = config.materials.concrete_class(name, field="design.panel_class")
    steel = config.materials.steel
    width = rc.panel_width if rc.panel_width is not None else config.design.w1
    h0 = notional_size(rc.h0_rule, thickness, width, rc.h0_value)

    phi = float(ec2.phi(h0, concrete.f_cm, rc.RH, rc.t0_days, rc.t_days, rc.cement_class))
    if rc.eps_cd0_source == "paper_table3" and name in PAPER_EPS_CD_0:
        eps_cd_0 = PAPER_EPS_CD_0[name]
    else:
        eps_cd_0 = float(ec2.eps_cd_0(concrete.f_cm, rc.RH, rc.cement_class))
    eps_cd = ec2.eps_cd(ec2.beta_ds(rc.t_days, rc.t_s_days, h0), ec2.k_h(h0), eps_cd_0)
    eps_ca = ec2.eps_ca(ec2.beta_as(rc.t_days), ec2.eps_ca_inf(concrete.f_ck))
    return PanelMaterials(
        panel_class=name,
        E_c=concrete.E_cm,
        E_s=steel.E_s,
        f_ck=concrete.f_ck,
        f_cm=concrete.f_cm,
        f_ctm=concrete.f_ctm,
        f_ctm_fl=float(ec2.f_ctm_fl(concrete.f_ctm, thickness)),
        f_yk=steel.f_yk,
        f_u=steel.f_u,
        phi_creep=phi,
        eps_cs=float(ec2.eps_cs(eps_cd, eps_ca)),
        eps_cd_0=eps_cd_0,
        h0=h0,
    )

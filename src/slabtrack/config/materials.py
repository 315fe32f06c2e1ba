"""Materials: Eurocode 2 concrete classes, the hydraulically bound roadbed layer, reinforcing steel,
cement contents and CO2 factors.

Sources:
* EN 1992-1-1 Table 3.1 (printed, rounded values) for f_ck, f_ck,cube, f_cm = f_ck + 8 MPa, f_ctm,
  f_ctk,0.05 and E_cm.  The paper's Table 3 uses exactly these rounded values (E = 31/35/37 GPa,
  f_ctm = 2.6/3.5/4.1 MPa for C25/30, C40/50, C50/60).  The unrounded EC2 formulas are available as
  :meth:`ConcreteClass.E_cm_formula` and :meth:`ConcreteClass.f_ctm_formula`.
* Cement contents 290/390/430 kg/m³ (C25/30, C40/50, C50/60), roadbed 3 % of 2400 kg/m³ = 72 kg/m³ and
  α_c = 0.678 kg CO2/kg cement: paper Section 2.2 and Eq. (1).
* Steel (paper Table 4): E_s = 210 GPa, f_yk = 500 MPa, f_u = 540 MPa, 7800 kg/m³, α_s = 0.548 kg CO2/kg.

Everything here can be overridden from the ``[materials]`` table of a TOML config.
"""

from __future__ import annotations

import math

from pydantic import Field, model_validator

from slabtrack.config.base import StrictModel
from slabtrack.errors import SlabtrackInputError
from slabtrack.paper import CEMENT_CONTENT_KG_PER_M3
from slabtrack.units import GPa, MPa

# (name, f_ck, f_ck_cube, f_ctm, f_ctk_0.05, E_cm) — EN 1992-1-1 Table 3.1, MPa / GPa as printed.
_EC2_TABLE_3_1 = (
    ("C12/15", 12, 15, 1.6, 1.1, 27),
    ("C16/20", 16, 20, 1.9, 1.3, 29),
    ("C20/25", 20, 25, 2.2, 1.5, 30),
    ("C25/30", 25, 30, 2.6, 1.8, 31),
    ("C30/37", 30, 37, 2.9, 2.0, 33),
    ("C35/45", 35, 45, 3.2, 2.2, 34),
    ("C40/50", 40, 50, 3.5, 2.5, 35),
    ("C45/55", 45, 55, 3.8, 2.7, 36),
    ("C50/60", 50, 60, 4.1, 2.9, 37),
    ("C55/67", 55, 67, 4.2, 3.0, 38),
    ("C60/75", 60, 75, 4.4, 3.1, 39),
    ("C70/85", 70, 85, 4.6, 3.2, 41),
    ("C80/95", 80, 95, 4.8, 3.4, 42),
    ("C90/105", 90, 105, 5.0, 3.5, 44),
)



#: Usual range of a concrete modulus, Pa.  From 5 GPa: the cracked long-term panel state enters the
#: dynamic model as a class override with its effective modulus E_c,eff = E_cm / (1 + φ) (≈ 11 GPa for
#: C25/30), a legitimate value that must not warn in every reproduction.
E_CM_TYPICAL = (5e9, 6e10)


class ConcreteClass(StrictModel):
    """One concrete strength class; stresses and moduli in Pa, densities in kg/m³."""

    name: str
    f_ck: float = Field(gt=0, le=1e9, json_schema_extra={"typical": [8000000.0, 120000000.0]})
    f_ck_cube: float = Field(gt=0)
    f_cm: float = Field(gt=0)
    f_ctm: float = Field(gt=0, le=1e8, json_schema_extra={"typical": [1000000.0, 8000000.0]})
    f_ctk_005: float = Field(gt=0)
    E_cm: float = Field(gt=0, le=1e12, json_schema_extra={"typical": list(E_CM_TYPICAL)})
    cement_content: float | None = Field(default=None, gt=0, description="kg cement per m³", le=2000, json_schema_extra={"typical": [50, 600]})
    density: float = Field(default=2400.0, gt=0, le=20000, json_schema_extra={"typical": [1500, 8000]})
    poisson: float = Field(default=0.15, ge=0, lt=0.5)

    def E_cm_formula(self) -> float:
        """Unrounded secant modulus E_cm = 22 (f_cm/10)^0.3 GPa (EN 1992-1-1 Table 3.1)."""
        return 22.0 * GPa * (self.f_cm / (10.0 * MPa)) ** 0.3

    def f_ctm_formula(self) -> float:
        """Unrounded mean tensile strength (EN 1992-1-1 Table 3.1).

        0.30 f_ck^(2/3) for ≤ C50/60, 2.12 ln(1 + f_cm/10) above (MPa inside the formula)."""
        fck = self.f_ck / MPa
        if fck <= 50:
            return 0.30 * fck ** (2.0 / 3.0) * MPa
        return 2.12 * math.log(1.0 + (self.f_cm / MPa) / 10.0) * MPa

    def require_cement_content(self) -> float:
        if self.cement_content is None:
            raise SlabtrackInputError(
                f"materials.concrete.{self.name}.cement_content",
                f"no cement content known for {self.name}; give it in the [materials] config",
            )
        return self.cement_content


def _ec2_classes() -> dict[str, ConcreteClass]:
    out = {}
    for name, fck, fcube, fctm, fctk, ecm in _EC2_TABLE_3_1:
        out[name] = ConcreteClass(
            name=name,
            f_ck=fck * MPa,
            f_ck_cube=fcube * MPa,
            f_cm=(fck + 8) * MPa,
            f_ctm=fctm * MPa,
            f_ctk_005=fctk * MPa,
            E_cm=ecm * GPa,
            cement_content=CEMENT_CONTENT_KG_PER_M3.get(name),
        )
    return out


EC2_CONCRETE_CLASSES: dict[str, ConcreteClass] = _ec2_classes()


class ConcreteOverride(StrictModel):
    """Per-class overrides from TOML (only the given fields change)."""

    f_ck: float | None = Field(default=None, gt=0, le=1e9, json_schema_extra={"typical": [8000000.0, 120000000.0]})
    f_ck_cube: float | None = Field(default=None, gt=0)
    f_cm: float | None = Field(default=None, gt=0)
    f_ctm: float | None = Field(default=None, gt=0, le=1e8, json_schema_extra={"typical": [1000000.0, 8000000.0]})
    f_ctk_005: float | None = Field(default=None, gt=0)
    E_cm: float | None = Field(default=None, gt=0, le=1e12, json_schema_extra={"typical": list(E_CM_TYPICAL)})
    cement_content: float | None = Field(default=None, gt=0, le=2000, json_schema_extra={"typical": [50, 600]})
    density: float | None = Field(default=None, gt=0, le=20000, json_schema_extra={"typical": [1500, 8000]})
    poisson: float | None = Field(default=None, ge=0, lt=0.5)


class RoadbedMaterial(StrictModel):
    """Hydraulically bound layer (HBL) under the panels; one material for every panel class (paper §2.2).

    The paper gives no modulus or strength for the HBL.  ``E`` and ``f_flex`` are reconstruction
    parameters [assumption], chosen as physically plausible values (not fitted per class):
    ``E`` = 10 GPa (the paper gives no value; middle of the 2–15 GPa range studied in docs/static_method.md Q2) and a static flexural strength ``f_flex`` =
    1.5 MPa, whose fatigue limit in the static check is 50 % (Goodman a = 0.5, within Leykauf's 50-60 %).
    See ``docs/static_method.md`` (Q2) for the sensitivity of the optimum to both.
    """

    name: str = "HBL"
    cement_content: float = Field(default=72.0, gt=0, description="kg/m³, 3 % of 2400 kg/m³ (EN 16432-2 min.)", le=2000, json_schema_extra={"typical": [50, 600]})
    density: float = Field(default=2400.0, gt=0, le=20000, json_schema_extra={"typical": [1500, 8000]})
    E: float = Field(default=10.0 * GPa, gt=0, description="Pa [assumption]", le=1e12, json_schema_extra={"typical": [1000000000.0, 60000000000.0]})
    f_flex: float = Field(default=1.5 * MPa, gt=0, description="flexural tensile strength, Pa [assumption]", le=1e9, json_schema_extra={"typical": [500000.0, 10000000.0]})
    poisson: float = Field(default=0.15, ge=0, lt=0.5)


class Steel(StrictModel):
    """Reinforcing steel, paper Table 4."""

    E_s: float = Field(default=210.0 * GPa, gt=0, le=1e13, json_schema_extra={"typical": [150000000000.0, 220000000000.0]})
    f_yk: float = Field(default=500.0 * MPa, gt=0, le=1e10, json_schema_extra={"typical": [200000000.0, 800000000.0]})
    f_u: float = Field(default=540.0 * MPa, gt=0, le=1e10)
    density: float = Field(default=7800.0, gt=0, le=20000, json_schema_extra={"typical": [1500, 8000]})
    alpha_s: float = Field(default=0.548, ge=0, le=10.0, json_schema_extra={"typical": [0.3, 3.0]}, description="kg CO2 per kg steel")


class MaterialsConfig(StrictModel):
    """The ``[materials]`` section: overrides of the built-in material data."""

    alpha_c: float = Field(default=0.678, ge=0, le=10.0, json_schema_extra={"typical": [0.5, 1.0]}, description="kg CO2 per kg cement (paper Eq. 1)")
    concrete: dict[str, ConcreteOverride] = Field(default_factory=dict)
    roadbed: RoadbedMaterial = RoadbedMaterial()
    steel: Steel = Steel()

    @model_validator(mode="after")
    def _known_names(self) -> MaterialsConfig:
        for name in self.concrete:
            if not _looks_like_class(name):
                raise ValueError(f"concrete class name {name!r} must look like 'C25/30'")
        return self

    def concrete_class(self, name: str, field: str = "panel_class") -> ConcreteClass:
        """The concrete class ``name`` with this config's overrides applied.

        A name that is neither an EC2 class nor given in full in ``[materials.concrete]`` raises
        :class:`SlabtrackInputError` naming ``field``."""
        base = EC2_CONCRETE_CLASSES.get(name)
        override = self.concrete.get(name)
        if base is None:
            if override is None:
                known = ", ".join(EC2_CONCRETE_CLASSES)
                raise SlabtrackInputError(field, f"unknown concrete class {name!r}; known: {known}")
            data = override.model_dump(exclude_none=True)
            missing = [k for k in ("f_ck", "f_cm", "f_ctm", "f_ctk_005", "E_cm") if k not in data]
            if missing:
                raise SlabtrackInputError(
                    f"materials.concrete.{name}", f"a new class needs {', '.join(missing)}"
                )
            data.setdefault("f_ck_cube", data["f_ck"] * 1.2)
            return ConcreteClass(name=name, **data)
        if override is None:
            return base
        return base.model_copy(update=override.model_dump(exclude_none=True))


def _looks_like_class(name: str) -> bool:
    if not name.startswith("C") or "/" not in name:
        return False
    a, _, b = name[1:].partition("/")
    return a.isdigit() and b.isdigit()


DEFAULT_MATERIALS = MaterialsConfig()

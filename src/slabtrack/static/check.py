"""One static design check (paper Fig. 1): named safety factors, the limiting check, pass/fail and CO2."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from slabtrack.config import SlabtrackConfig
from slabtrack.config.design import SlabTrackDesign
from slabtrack.errors import require_positive
from slabtrack.static.chain import CHECK_NAMES, StaticChain


def active_checks(config: SlabtrackConfig) -> tuple[str, ...]:
    """The checks of the configured method (the detailing minimum only when it is switched on)."""
    names = list(CHECK_NAMES)
    if config.static.panel_min_thickness <= 0:
        names.remove("panel_min_thickness")
    return tuple(names)


@dataclass(frozen=True)
class DesignCheck:
    """Result of :func:`check_design`.  Stresses in Pa, SFs dimensionless (docs/static_method.md, §1 fatigue and safety factors), CO2 in kg/m (Eq. 1)."""

    panel_class: str
    t1: float
    w1: float
    t2: float
    w2: float
    axle_load_kg: float
    safety_factors: dict[str, float]
    traffic_stress_Pa: dict[str, float]
    temperature_stress_Pa: dict[str, float]
    strength_limit_Pa: dict[str, float]
    co2_kg_per_m: float
    method_name: str
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def limiting(self) -> str:
        """Name of the smallest safety factor."""
        return min(self.safety_factors, key=self.safety_factors.__getitem__)

    @property
    def passed(self) -> bool:
        """Paper §2.1: the design passes iff every SF ≥ 1."""
        return all(v >= 1.0 for v in self.safety_factors.values())

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "safety_factors": dict(self.safety_factors),
            "limiting": self.limiting,
            "co2_kg_per_m": self.co2_kg_per_m,
            "panel_class": self.panel_class,
            "t1_m": self.t1,
            "w1_m": self.w1,
            "t2_m": self.t2,
            "w2_m": self.w2,
            "axle_load_kg": self.axle_load_kg,
            "traffic_stress_Pa": dict(self.traffic_stress_Pa),
            "temperature_stress_Pa": dict(self.temperature_stress_Pa),
            "strength_limit_Pa": dict(self.strength_limit_Pa),
            "method_name": self.method_name,
            **self.extra,
        }


def check_design(
    config: SlabtrackConfig,
    design: SlabTrackDesign | None = None,
    axle_load_kg: float | None = None,
    chain: StaticChain | None = None,
) -> DesignCheck:
    """Static check of ``design`` (default: ``config.design``) at ``axle_load_kg`` (default: the method's
    load model), paper Fig. 1 / docs/static_method.md, §1 calculation chain."""
    d = config.design if design is None else design
    axle = config.static.load.axle_load if axle_load_kg is None else require_positive("axle_load", axle_load_kg)
    ch = chain if chain is not None else StaticChain(config.static, config.materials, d.panel_class, axle)
    r = ch.evaluate(d.t1, d.t2, d.w1, d.w2)
    names = active_checks(config)
    f = lambda a: float(np.asarray(a).reshape(-1)[0])  # noqa: E731
    sf = {n: f(r[f"sf_{n}"]) for n in names}
    six = [n for n in names if n != "panel_min_thickness"]
    return DesignCheck(
        panel_class=d.panel_class,
        t1=d.t1,
        w1=d.w1,
        t2=d.t2,
        w2=d.w2,
        axle_load_kg=float(axle),
        safety_factors=sf,
        traffic_stress_Pa={n: f(r[f"sigma_{n}"]) for n in six},
        temperature_stress_Pa={n: f(r[f"sigmaT_{n}"]) for n in six},
        strength_limit_Pa={n: f(r[f"flim_{n}"]) for n in six},
        co2_kg_per_m=f(ch.co2(d.t1, d.t2, d.w1, d.w2)),
        method_name=config.static.method_name,
        extra={
            "design_wheel_load_N": ch.loads.Q_dyn,
            "max_seat_load_N": ch.loads.F_max,
            "EI_c_Nm2": f(r["EI_c"]),
            "L_s_m": f(r["L_s"]),
            "M_pos_Nm": f(r["M_pos"]),
            "M_neg_Nm": f(r["M_neg"]),
        },
    )

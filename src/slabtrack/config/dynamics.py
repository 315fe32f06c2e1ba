"""``[vehicle]``, ``[irregularity]`` and ``[simulation]`` (paper §3, Table 2; docs/dynamics.md, Model)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field, field_validator, model_validator

from slabtrack.config.base import StrictModel
from slabtrack.config.wheel_defects import WheelDefectConfig, check_wheel_defects
from slabtrack.errors import SlabtrackInputError
from slabtrack.types import TRACK_CLASSES, TrackClass


class VehicleConfig(StrictModel):
    """The 11-DOF bogie of paper Table 2; the half car body is a constant load M_0 g.

    ``type = "moving_load"`` replaces the bogie by one constant vertical force per rail (no mass, no
    Hertz spring) moving at the speed of the run, for checks against closed forms."""

    NEUTRAL: ClassVar[dict[str, Any]] = {"type": "bogie", "moving_load": None, "wheel_defects": []}

    type: Literal["bogie", "moving_load"] = Field(default="bogie", description="vehicle model")
    moving_load: float | None = Field(
        default=None, gt=0, le=1e7, json_schema_extra={"typical": [1e4, 3e5]},
        description="magnitude of the constant moving load per rail, N; None: the static wheel load P_0 of the bogie",
    )

    bogie_mass: float = Field(default=2600.0, gt=0, description="M_b, kg", le=1e5, json_schema_extra={"typical": [500, 10000]})
    wheelset_mass: float = Field(default=1800.0, gt=0, description="M_w, kg", le=1e5, json_schema_extra={"typical": [300, 5000]})
    car_body_mass: float = Field(default=28000.0, ge=0, description="M_0 (half car body), kg", le=1e6, json_schema_extra={"typical": [5000, 60000]})
    axle_load: float | None = Field(
        default=None, description="kg; if given, M_0 is set so that (M_0 + M_b + 2 M_w)/2 equals it",
        ge=100, le=1e6, json_schema_extra={"typical": [5000, 40000]},
    )
    bogie_roll_inertia: float = Field(default=1700.0, gt=0, le=1e6, description="J_br, kg·m²")
    bogie_pitch_inertia: float = Field(default=1500.0, gt=0, le=1e6, description="J_bp, kg·m²")
    wheelset_roll_inertia: float = Field(default=1100.0, gt=0, le=1e6, description="J_wr, kg·m²")
    half_gauge: float = Field(default=0.75, gt=0, description="L, track centre to running circle, m", le=5, json_schema_extra={"typical": [0.5, 1.0]})
    half_wheelbase: float = Field(default=1.28, gt=0, description="d, m", le=20, json_schema_extra={"typical": [0.8, 2.0]})
    suspension_half_span: float = Field(default=1.00, gt=0, le=5.0, description="Δ, lateral, m")
    primary_stiffness: float = Field(default=1.2e6, gt=0, description="k per spring, N/m", le=1e12, json_schema_extra={"typical": [100000.0, 100000000.0]})
    primary_damping: float = Field(default=4.0e3, ge=0, description="c per spring, N·s/m", le=1e9, json_schema_extra={"typical": [0, 100000.0]})
    hertz_constant: float = Field(default=93.7e9, gt=0, description="C_H, N/m^1.5 [assumption]", le=1e14, json_schema_extra={"typical": [10000000000.0, 1000000000000.0]})
    gravity: float = Field(default=9.81, ge=9.7, description="m/s²", le=10.0, json_schema_extra={"typical": [9.78, 10.0]})

    # wheel tread defects (docs/dynamics.md, "Wheel defects"); key-neutral at their defaults
    wheel_radius: float = Field(
        default=0.46, gt=0.1, le=1.5, json_schema_extra={"typical": [0.3, 0.6], "key_neutral": 0.46},
        description="nominal rolling radius R of every wheel, m (D = 2R; the circumference πD is the defect period)")
    wheel_defects: list[WheelDefectConfig] = Field(
        default_factory=list,
        description="wheel flats, polygons or measured wheel roughness ([[vehicle.wheel_defects]])")
    defect_phases: int = Field(
        default=4, ge=1, le=64, json_schema_extra={"key_neutral": 4},
        description="positions of the defects over one seat spacing swept by contact-study and design (worst per realisation)")

    @model_validator(mode="after")
    def _wheel_defects_fit(self) -> VehicleConfig:
        if self.wheel_defects:
            check_wheel_defects(self.wheel_defects, self.wheel_radius, 1 if self.type == "moving_load" else 2)
        return self


class SineConfig(StrictModel):
    """One deterministic component r(x) = amplitude · sin(2πx/wavelength + phase) (r > 0 is a dip)."""

    amplitude: float = Field(ge=-0.05, le=0.05, json_schema_extra={"typical": [-0.005, 0.005]}, description="m")
    wavelength: float = Field(gt=0, le=1e4, json_schema_extra={"typical": [0.03, 200.0]}, description="m")
    phase: float = Field(default=0.0, ge=-100.0, le=100.0, description="rad")


class DipConfig(StrictModel):
    """A local dip (depth > 0) or bump (depth < 0) of cosine shape:
    r = depth · ½(1 + cos(2π(x − position)/length)) for |x − position| < length/2, else 0."""

    position: float = Field(ge=-1e5, le=1e5, description="centre of the dip along the track, m")
    depth: float = Field(ge=-0.05, le=0.05, json_schema_extra={"typical": [-0.01, 0.01]}, description="m")
    length: float = Field(gt=0, le=1e3, json_schema_extra={"typical": [0.05, 50.0]}, description="m")
    shape: Literal["cosine"] = "cosine"


class IrregularityConfig(StrictModel):
    """Vertical track irregularity (longitudinal level): a random sum of sines scaled to a track class,
    or a measured profile (``file``), plus deterministic ``sines`` and ``dips``.

    ``scaling`` (docs/dynamics.md, "Irregularity scaling"): ``psd`` — the PSD amplitudes are scaled so
    that the process SD over the wavelength band equals the class value; ``long`` — one realisation of
    ``long_length`` is scaled to exactly the class SD and the simulated stretch is cut from it at a
    seed-dependent offset; ``sample`` — each simulated sample is scaled to its own SD (earlier default)."""

    NEUTRAL: ClassVar[dict[str, Any]] = {"long_length": 1000.0, "random": True, "file": None,
                                         "file_bandpass": True, "file_scale_to_class": False,
                                         "sines": [], "dips": []}

    psd: Literal["claus_schiehlen", "fra"] = "claus_schiehlen"
    A_v: float = Field(default=4.032e-7, gt=0, description="m·rad (drops out after scaling)")
    Omega_r: float = Field(default=0.0206, gt=0, description="rad/m")
    Omega_c: float = Field(default=0.8246, gt=0, description="rad/m")
    wavelength_min: float = Field(default=1.0, gt=0, description="m", le=1000, json_schema_extra={"typical": [0.1, 5]})
    wavelength_max: float = Field(default=25.0, gt=0, description="m", le=1e4, json_schema_extra={"typical": [5, 200]})
    n_components: int = Field(default=2000, ge=10, le=1000000, json_schema_extra={"typical": [100, 20000]})
    track_class: TrackClass = "C"
    class_sd: dict[str, float] | None = Field(
        default=None, description="SD per class A–E, m; None: the documented default for the speed range",
        json_schema_extra={"items_gt": 0, "typical": [1e-5, 0.02]},
    )
    scaling: Literal["psd", "long", "sample"] = Field(
        default="psd", description="how a random realisation is scaled to the class SD (docs/dynamics.md)"
    )
    long_length: float = Field(
        default=1000.0, gt=0, le=1e5, json_schema_extra={"typical": [1000.0, 10000.0]},
        description="length of the long realisation of scaling = 'long', m",
    )
    random: bool = Field(default=True, description="include the random PSD realisation (if no file is given)")
    file: str | None = Field(
        default=None, description="measured profile: CSV (x_m,left_m[,right_m]) or netCDF; replaces the random part"
    )
    file_bandpass: bool = Field(
        default=True, description="band-pass the measured profile to [wavelength_min, wavelength_max]"
    )
    file_scale_to_class: bool = Field(
        default=False, description="rescale the measured profile so its SD over the model equals the class SD"
    )
    sines: list[SineConfig] = Field(default_factory=list, description="deterministic sine components (all rails)")
    dips: list[DipConfig] = Field(default_factory=list, description="local dips or bumps (all rails)")

    def cross_check(self) -> None:
        """The wavelength band is ordered; ``class_sd`` names track classes only and holds the class used."""
        if not self.wavelength_min < self.wavelength_max:
            raise SlabtrackInputError("wavelength_min", f"must be < wavelength_max = {self.wavelength_max:g} m, "
                                      f"got {self.wavelength_min:g} m")
        if self.class_sd is not None:
            for key in self.class_sd:
                if key not in TRACK_CLASSES:
                    raise SlabtrackInputError(f"class_sd.{key}", f"unknown track class {key!r} (expected one of "
                                              f"{', '.join(TRACK_CLASSES)})")
            if self.track_class not in self.class_sd:
                raise SlabtrackInputError("class_sd", f"has no value for track_class = {self.track_class!r} "
                                          f"(given for {', '.join(sorted(self.class_sd))})")


class SimulationConfig(StrictModel):
    """Coupled vehicle–track time integration (docs/dynamics.md, Model; interaction.py).

    The bogie centre starts ``run_in`` before the evaluation zone (the shell zone of the 3D model, the
    middle third of the 2D one) and the run ends when the last wheel leaves the zone [assumption]."""

    speed: float = Field(default=250.0 / 3.6, gt=0, description="m/s", le=200.0, json_schema_extra={"typical": [5.0, 111.2]})
    seed: int = Field(default=1, ge=0, le=2**32 - 1)
    time_step: float = Field(default=2.0e-5, gt=0, description="s (convergence study: docs/dynamics.md)", le=0.01, json_schema_extra={"typical": [1e-06, 0.0002]})
    model: Literal["3d", "2d"] = "3d"
    run_in: float = Field(default=6.0, ge=0, description="bogie-centre distance before the evaluation zone, m", le=1e4, json_schema_extra={"typical": [0, 100]})
    duration: float | None = Field(default=None, gt=0, description="s; None: until the last wheel leaves the zone", le=3600)
    eta_stride: int = Field(default=5, ge=1, description="store the modal coordinates every this many steps")
    t_eval_min: float = Field(default=0.0, ge=0, description="ignore samples before this time, s", le=3600)
    max_time_step_fraction: float = Field(
        default=0.1, gt=0, le=1.0,
        description="refuse h above this fraction of the period of the highest retained mode (1/modal.fmax)",
    )
    backend: Literal["numba", "numpy"] = "numba"
    evaluation: Literal["shell_zone", "middle", "whole"] = Field(
        default="shell_zone",
        description="samples of the statistics: contacts over the shell zone (3D; the same x-range in 2D), "
                    "over the middle third of the model, or the whole simulated history (docs/dynamics.md)",
    )

    receivers: list[Any] = Field(
        default_factory=list, description="moved to [[output.receivers]]: any entry here is an error",
    )

    @field_validator("receivers")
    @classmethod
    def _receivers_moved(cls, value: list[Any]) -> list[Any]:
        # the earlier spelling: one home for receivers, so it is refused with the new place named
        if value:
            raise ValueError("receivers moved to [[output.receivers]] (same keys)")
        return value

    NEUTRAL: ClassVar[dict[str, Any]] = {"evaluation": "shell_zone", "receivers": []}

"""``[stress]``: stress recovery and thickness-study options (docs/stress.md, Model; paper §5.2).

Defaults marked [assumption] are reconstruction choices the paper does not state.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field, field_validator

from slabtrack.config.base import StrictModel
from slabtrack.types import TrackClass


class StressConfig(StrictModel):
    # the refine options leave the keys alone at their defaults; ``maxima_method`` does not: its default
    # moved from the brute force to "refine" (equal maxima to ~1e-7), which changes the stress run keys
    # ``coarse_rank_tol`` likewise: the low-rank coarse pass widens its estimates by its error bound, so the
    # exactly evaluated intervals contain those of the full operator (maxima equal or closer to the brute force)
    NEUTRAL: ClassVar[dict[str, Any]] = {"coarse_stride": 4, "refine_safety": 2.0, "coarse_rank_tol": 1e-6,
                                         "dead_weight": "auto"}

    points: Literal["nodes", "gauss"] = Field(
        default="nodes",
        description="output points: element-node values averaged per part, or the 2 × 2 Gauss points",
    )
    parts: tuple[Literal["panel", "roadbed"], ...] = Field(
        default=("panel", "roadbed"), min_length=1, description="shell parts whose fields are recovered"
    )
    output_stride: int = Field(
        default=1, ge=1, description="use every n-th saved modal-coordinate sample of the passage"
    )
    time_window_margin: float | None = Field(
        default=3.0, ge=0,
        description="m; evaluate a point only while a wheel is within this distance of its panel "
        "(x-bin of one panel length); None: every point at every saved step [assumption]",
    )
    static_correction: bool = Field(
        default=False, description="add the residual static response of the truncated modes (off = paper)"
    )
    static_correction_margin: float = Field(
        default=2.0, ge=0, description="m; rail nodes within this distance of the shell zone carry load cases"
    )
    dead_weight: Literal["auto"] | bool = Field(
        default="auto",
        description="superpose the static dead-weight state (rails, panels, roadbed; g = vehicle.gravity) on "
        "the dynamic resultants: 'auto' when the support is non-uniform (zones, map, field, voids), true/false "
        "force it (docs/fe_model.md, Dead weight)",
    )
    # -- curling as a static FE load case (docs/design.md, Temperature: Bradbury bound or FE load case)
    curling: bool = Field(
        default=False, json_schema_extra={"key_neutral": False},
        description="superpose the panel's curling under the linear temperature differences of "
        "[static.temperature] (warm and cool top, each a static FE load case on the actual support) on the "
        "dynamic resultants point by point; the maxima are the larger of the two combinations",
    )
    chunk_size: int = Field(default=512, ge=1, description="time steps per BLAS block")
    maxima_method: Literal["refine", "brute", "headline"] = Field(
        default="refine",
        description="maxima over time: 'refine' evaluates every coarse_stride-th saved step, then exactly only "
        "the coarse intervals that can hold a peak (upper estimate from the coarse curvature); 'headline' "
        "likewise, but only the intervals that can hold the panel's or the roadbed's maximum (exact summary "
        "maxima, coarse-sampled maps; the dynamic design's passages); 'brute' every saved step (the reference)",
    )
    coarse_stride: int = Field(
        default=4, ge=2, le=32, json_schema_extra={"typical": [2, 5]},
        description="refine: saved steps per coarse sample; keep the coarse rate above 2·modal.fmax (the "
        "Nyquist rate of the modal band: 5 at the default 10 kHz output and 1000 Hz)",
    )
    refine_safety: float = Field(
        default=2.0, ge=1.0, le=100.0, json_schema_extra={"typical": [1.5, 10.0]},
        description="refine: factor on the parabolic peak excess |Δ²q|/8 of the coarse samples in the upper "
        "estimate of a coarse interval",
    )
    coarse_rank_tol: float = Field(
        default=1e-6, ge=0.0, le=1e-2,
        description="headline: the coarse pass uses a low-rank operator per point group (singular "
        "values above this fraction of the largest; cached next to the stress resultants) and widens its "
        "interval estimates by the bound of its error; 0: the full operator",
    )
    precision: Literal["float32", "float64"] = Field(
        default="float32", description="arithmetic of the superposition matmuls (maxima are float64)"
    )
    vtk_frames: int = Field(default=40, ge=0, description="frames of the VTK time series (0: none)")
    realisations: int = Field(default=5, ge=2, description="Table 8: realisations (seeds seed … seed+n−1)")
    thicknesses: tuple[float, ...] = Field(
        default=(0.08, 0.10, 0.12, 0.14, 0.16, 0.18, 0.20), min_length=2,
        description="Fig. 12: panel thicknesses t1, m",
    )
    bed_moduli: tuple[float, ...] = Field(
        default=(50e6, 100e6, 200e6), min_length=1,
        description="Fig. 12: foundation bed moduli k_f, N/m³ (not stated in the paper) [assumption]",
    )
    scale_foundation_damping: bool = Field(
        default=True, description="Fig. 12: keep c_f/k_f of [track.foundation] when k_f changes [assumption]"
    )
    study_element_size: float | None = Field(
        default=0.26, gt=0,
        description="Fig. 12: shell element size of the thickness study, m; None: track.mesh.element_size "
        "(one modal basis per thickness and bed modulus) [assumption: cost]",
    )
    study_n_seats: int | None = Field(
        default=72, ge=8,
        description="Fig. 12: rail seats of the study model (None: track.layout.n_seats) [assumption: cost]",
    )
    study_shell_panels: int | None = Field(
        default=3, ge=1,
        description="Fig. 12: shell panels of the study model (None: track.layout.shell_panels) [assumption: cost]",
    )
    study_track_class: TrackClass = "C"

    @field_validator("thicknesses")
    @classmethod
    def _thicknesses(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if any(not (0.02 <= t <= 1.0) for t in v):
            raise ValueError("every thickness must lie in [0.02, 1.0] m")
        if len(set(v)) != len(v):
            raise ValueError("thicknesses must be distinct")
        return tuple(sorted(v))

    @field_validator("bed_moduli")
    @classmethod
    def _moduli(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if any(not (k > 0) for k in v):
            raise ValueError("every bed modulus must be > 0 N/m³")
        return tuple(v)

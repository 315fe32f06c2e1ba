"""``[output]``: what a run saves beyond its standard results (docs/dynamics.md, Receivers)."""

from __future__ import annotations

from typing import Literal, get_args

from pydantic import Field, field_validator

from slabtrack.config.base import StrictModel

#: Quantities a receiver can record (docs/dynamics.md, Receivers).  Rail: deflection (m, downward
#: positive), velocity (m/s), acceleration (m/s²) of the rail at the receiver.  Panel / roadbed:
#: vertical displacement (m, downward positive) and the bending moments M_x, M_y per unit width
#: (N·m/m, sagging positive); in 2D the beam's moment divided by its width, and no M_y.
ReceiverQuantity = Literal[
    "rail_displacement", "rail_velocity", "rail_acceleration",
    "panel_displacement", "panel_moment_x", "panel_moment_y",
    "roadbed_displacement", "roadbed_moment_x", "roadbed_moment_y",
]
RECEIVER_QUANTITIES: tuple[str, ...] = get_args(ReceiverQuantity)


class ReceiverConfig(StrictModel):
    """A fixed sensor at ``x`` (and ``y`` in 3D): rail quantities on the rail nearest ``y`` (None: the
    first rail), panel and roadbed quantities at the point (x, y) of that layer (y None: the track
    centre line y = 0)."""

    x: float = Field(ge=-1e5, le=1e5, description="position along the track, m")
    y: float | None = Field(default=None, ge=-10.0, le=10.0, json_schema_extra={"typical": [-2.0, 2.0]},
                            description="lateral position (3D), m; None: the first rail / the centre line")
    name: str | None = Field(default=None, max_length=64, description="label in the output; None: x (and y)")
    quantities: list[ReceiverQuantity] = Field(
        default_factory=lambda: ["rail_displacement", "rail_velocity", "rail_acceleration"], min_length=1,
        description="recorded quantities: rail_displacement/velocity/acceleration, panel_ and roadbed_ "
                    "displacement, moment_x, moment_y (docs/dynamics.md, Receivers)",
    )


def receiver_name(r: ReceiverConfig) -> str:
    """The label of a receiver in the output: its ``name``, else ``x=…`` (and ``,y=…``)."""
    return r.name or (f"x={r.x:g}" + ("" if r.y is None else f",y={r.y:g}"))


class OutputConfig(StrictModel):
    """Extra output of a passage: receivers whose time histories are saved in the run's netCDF and
    plotted by ``slabtrack simulate --plot``; whether the passage file keeps the modal coordinates."""

    save_modal_coordinates: bool = Field(
        default=False, json_schema_extra={"key_neutral": False},
        description="keep the complex modal coordinates (eta, every simulation.eta_stride steps) and the "
                    "eigenvalues in the passage's netCDF: what a later stress recovery from the file needs, "
                    "and most of its size (a 2D passage: ~1 MB without, tens of MB with); off by default",
    )

    receivers: list[ReceiverConfig] = Field(
        default_factory=list, max_length=100,
        description="fixed sensors ([[output.receivers]]); their time histories are saved with the passage",
    )

    @field_validator("receivers")
    @classmethod
    def _unique_names(cls, value: list[ReceiverConfig]) -> list[ReceiverConfig]:
        names = [receiver_name(r) for r in value]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"two receivers are labelled {dup[0]!r} (give each its own name)")
        return value

"""The assembled track model handed from the FE builders (``fe.track3d``, ``fe.track2d``) to the
modal analysis, the interaction and the stress recovery.

Conventions shared by every builder:
* DOF numbers in ``K``, ``C``, ``M`` are the *reduced* numbering (after boundary conditions and the
  master–slave MPC elimination); ``T`` maps reduced to full DOFs (``q_full = T q``).
* z (vertical displacement w) is positive **downward**, x along the track, y lateral; wheel loads are
  positive downward.
* Each rail is a line of Rayleigh–Timoshenko beam nodes with DOFs (w, θ); ``RailLine`` gives, per
  node, its x and the reduced DOF numbers of w and θ (-1 where a DOF was eliminated, e.g. clamped).
  The same ``N_w`` shape functions (``fe.elements.beam``) interpolate the contact point.

The model parts are typed: :class:`Track3DParts` (rails, beam zones, shell zone, pads, layout and
DOF maps of the 3D builder, all DOF numbers in the *full* numbering unless stated) or
:class:`Track2DParts` (the beam stack of the 2D builder).  Code that works on either asks the
:class:`TrackModel` (``layout``, ``shell``, ``dof_x``, ``rail_section``), never the builder.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.foundation import FoundationSupport


@dataclass(frozen=True)
class RailLine:
    """One rail: node coordinates and the reduced DOF numbers of its vertical deflection and rotation."""

    y: float
    x: np.ndarray  # (n_nodes,) ascending
    w_dofs: np.ndarray  # (n_nodes,) reduced DOF of w, -1 if eliminated
    theta_dofs: np.ndarray  # (n_nodes,) reduced DOF of θ, -1 if eliminated


@dataclass(frozen=True)
class RailSection:
    """Bending and shear stiffness of the rail, the two numbers its RT shape functions need."""

    EI: float  # N·m²
    kappa_GA: float  # N


# ----------------------------------------------------------------------------------------------------
# 3D parts (``fe.track3d``)
# ----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Rails:
    """Both rails in full numbering: ``x`` (n_rn,), ``y`` (2,), ``node_dofs`` (2, n_rn, 2) of (w, θ)."""

    x: np.ndarray
    y: np.ndarray
    node_dofs: np.ndarray


@dataclass(frozen=True)
class BeamZone:
    """3D beams of the outer zones: ``nodes`` (n_bn, 3), ``elements`` (n_be, 2), ``node_dofs``
    (n_bn, 6) of (u, v, w, φx, θy, θz), ``is_panel`` (n_be,) and ``panel_id`` (n_be,, −1: roadbed)."""

    nodes: np.ndarray
    elements: np.ndarray
    node_dofs: np.ndarray
    is_panel: np.ndarray
    panel_id: np.ndarray


@dataclass(frozen=True)
class ShellZone:
    """Shell mesh of the shell zone, panel elements first (in x order), then the roadbed.

    ``nodes`` (n_sn, 3) mid-surface x, y, z; ``elements`` (n_se, 8) shell8 node order (= VTK quad8);
    ``node_dofs`` (n_sn, 5) of (u, v, w, θx, θy); ``element_dofs`` (n_se, 40) node-major;
    ``thickness``, ``E``, ``nu``, ``density`` (n_se,) section data (``density`` is the mass density
    used: ρ·t_gross/t for a cracked panel with gross mass); ``is_panel``, ``panel_id`` (n_se,, −1:
    roadbed); the panel elements are rows [0, ``n_panel_elements``)."""

    nodes: np.ndarray
    elements: np.ndarray
    node_dofs: np.ndarray
    element_dofs: np.ndarray
    thickness: np.ndarray
    E: np.ndarray
    nu: np.ndarray
    density: np.ndarray
    is_panel: np.ndarray
    panel_id: np.ndarray
    n_panel_elements: int


@dataclass(frozen=True)
class Pads:
    """Rail seats: ``seat_x`` (n_seats,), ``in_shell`` (n_seats,) bool, spring ``offsets`` (n_springs, 2)
    of one footprint from the seat centre."""

    seat_x: np.ndarray
    in_shell: np.ndarray
    offsets: np.ndarray


@dataclass(frozen=True)
class ModelLayout:
    """Track layout of a built model (m): the shell zone ``shell_x`` = (x0, x1) starts and ends on
    panel joints; ``panel_x0`` the start of every panel."""

    length: float
    panel_length: float
    seat_spacing: float
    n_panels: int
    shell_x: tuple[float, float]
    shell_panel_ids: tuple[int, ...]
    panel_x0: tuple[float, ...]


@dataclass(frozen=True)
class DofMap:
    """Full ↔ reduced numbering: ``retained`` (n_dofs,) full DOF of each reduced DOF; ``dof_x``
    (n_dofs,) x of the node of each reduced DOF (substructuring, ``modal.cms``)."""

    n_full_dofs: int
    retained: np.ndarray
    dof_x: np.ndarray

    def reduced_index(self) -> np.ndarray:
        """(n_full_dofs,) reduced DOF of each full DOF, −1 where eliminated."""
        red = -np.ones(self.n_full_dofs, dtype=np.int64)
        red[self.retained] = np.arange(self.retained.size)
        return red


@dataclass(frozen=True)
class Track3DParts:
    """Everything downstream needs of a ``fe.track3d`` model besides K, C, M, T.

    ``shell`` is None when the layout has no shell panels; ``sizes`` records counts and the memory
    estimate (JSON-able)."""

    rails: Rails
    beams: BeamZone
    shell: ShellZone | None
    pads: Pads
    layout: ModelLayout
    dofs: DofMap
    sizes: dict[str, Any]
    foundation: FoundationSupport | None = None  # the non-uniform bed (None: uniform k_f, c_f)


# ----------------------------------------------------------------------------------------------------
# 2D parts (``fe.track2d``)
# ----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BeamLine2D:
    """One beam of the 2D stack: node id per x position (the left node at a joint), element nodes,
    reduced DOFs of w and θ per x position, the reduced w DOFs of all its nodes, its EI and κGA."""

    node_at_x: np.ndarray
    element_nodes: np.ndarray
    w_dofs: np.ndarray
    theta_dofs: np.ndarray
    all_w_dofs: np.ndarray
    EI: float
    kappa_GA: float


@dataclass(frozen=True)
class Track2DParts:
    """The 2D beam stack: node positions ``x``, ``seat_x``, the beams by name (rail first) and the
    full → reduced DOF map."""

    x: np.ndarray
    seat_x: np.ndarray
    beams: dict[str, BeamLine2D]
    full_dof_map: np.ndarray


@dataclass(frozen=True)
class RigidBaseParts:
    """The rail on pads on a rigid base (``fe.rigid_base``): node positions ``x`` and pad positions
    ``seat_x`` along the rail, m."""

    x: np.ndarray
    seat_x: np.ndarray


# ----------------------------------------------------------------------------------------------------

@runtime_checkable
class ShiftFactorisation(Protocol):
    """A factorised ``K − σM`` as the modal solvers use it (``modal.real``, ``modal.cms``).

    ``nu`` is its Sturm count (number of eigenvalues below σ), ``nnz`` the size of the factor,
    ``backend`` a name for the records; ``solve`` applies ``(K − σM)⁻¹`` to one or more columns and
    ``free`` releases the factor."""

    backend: str
    nu: int
    nnz: int

    def solve(self, b: np.ndarray) -> np.ndarray: ...

    def free(self) -> None: ...


@dataclass(frozen=True)
class TrackModel:
    """Sparse track matrices plus the maps needed downstream.

    ``parts`` holds the builder's typed model parts (:class:`Track3DParts` or :class:`Track2DParts`;
    None for a bare matrix model).  ``rail_section`` the rail's EI and κGA (needed to interpolate the
    rail between nodes).  ``inputs`` is the JSON-able description from which the model was built; its
    hash keys the modal-basis cache."""

    K: sp.csr_matrix
    C: sp.csr_matrix
    M: sp.csr_matrix
    rails: tuple[RailLine, ...]
    T: sp.csr_matrix | None = None
    parts: Track3DParts | Track2DParts | RigidBaseParts | None = None
    inputs: dict[str, Any] = field(default_factory=dict)
    rail_section: RailSection | None = None

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]

    @property
    def parts3d(self) -> Track3DParts | None:
        """The 3D parts, None for other builders."""
        return self.parts if isinstance(self.parts, Track3DParts) else None

    @property
    def layout(self) -> ModelLayout | None:
        """Panel and shell-zone layout of a 3D model; None for 2D models."""
        p = self.parts3d
        return p.layout if p is not None else None

    @property
    def shell(self) -> ShellZone | None:
        """The shell zone of a 3D model; None otherwise."""
        p = self.parts3d
        return p.shell if p is not None else None

    @property
    def dof_x(self) -> np.ndarray | None:
        """x of the node of each reduced DOF (3D models), else None."""
        p = self.parts3d
        return p.dofs.dof_x if p is not None else None


def rail_section(model: TrackModel, config: Any = None) -> RailSection | None:
    """EI and κGA of the rail of ``model``: as recorded by its builder, else from ``config.track.rail``
    (a :class:`slabtrack.config.SlabtrackConfig`), else from ``model.inputs["track"]["rail"]``; None
    if none of them has it (a bare matrix model)."""
    if model.rail_section is not None:
        return model.rail_section
    if config is not None:
        return RailSection(EI=float(config.track.rail.EI), kappa_GA=float(config.track.rail.kappa_GA))
    t = model.inputs.get("track")
    r = t.get("rail") if isinstance(t, dict) else None
    if isinstance(r, dict) and r.get("EI") is not None:
        return RailSection(EI=float(r["EI"]), kappa_GA=float(r["kappa_GA"]))
    return None


def resolve_rail_section(rail_section: RailSection | None, rail_EI: float | None, rail_kappa_GA: float | None,
                         recorded: RailSection | None) -> RailSection:
    """The rail section an integrator uses: ``rail_section`` if given, else the deprecated pair
    ``rail_EI``/``rail_kappa_GA`` (with a :class:`DeprecationWarning`), else ``recorded`` (the model's).

    Raises
    ------
    SlabtrackInputError
        If none of them gives a section (a bare matrix model without a rail section).
    """
    if rail_EI is not None or rail_kappa_GA is not None:
        warnings.warn("rail_EI/rail_kappa_GA are deprecated: the rail section comes from the model "
                      "(TrackModel.rail_section); pass rail_section=RailSection(EI, kappa_GA) to override",
                      DeprecationWarning, stacklevel=3)
        if rail_section is None and rail_EI is not None and rail_kappa_GA is not None:
            rail_section = RailSection(float(rail_EI), float(rail_kappa_GA))
    rs = rail_section if rail_section is not None else recorded
    if rs is None:
        raise SlabtrackInputError("rail_section", "the model records no rail section; pass rail_section=")
    return rs

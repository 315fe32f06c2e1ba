"""Modal analysis: real modes by spectrum slicing, complex modes by projection, cache, receptances.

Entry point: :func:`modal_basis` (TrackModel + ``config.modal`` → cached :class:`ModalBasis`); the contract
it builds and hands to the class stage and the solvers: :mod:`slabtrack.modal.request`."""

from slabtrack.modal.basis import ModalBasis
from slabtrack.modal.request import ClassSolver, ModalRequest
from slabtrack.modal.solve import modal_basis, rail_dofs

__all__ = ["ClassSolver", "ModalBasis", "ModalRequest", "modal_basis", "rail_dofs"]

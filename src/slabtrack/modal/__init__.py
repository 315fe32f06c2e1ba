"""Modal analysis: real modes by spectrum slicing, complex modes by projection, cache, receptances.

Entry point: :func:`modal_basis` (TrackModel + ``config.modal`` → cached :class:`ModalBasis`)."""

from slabtrack.modal.basis import ModalBasis
from slabtrack.modal.solve import modal_basis, rail_dofs

__all__ = ["ModalBasis", "modal_basis", "rail_dofs"]

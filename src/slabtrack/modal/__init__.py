"""Modal analysis: real modes by spectrum slicing, complex modes by projection, cache, receptances."""

from slabtrack.modal.basis import ModalBasis

__all__ = ["ModalBasis"]

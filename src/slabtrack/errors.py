"""Error types raised at the package boundary.

The CLI maps :class:`SlabtrackInputError` to a one-line message naming the offending field and exit
code 2.  :class:`NumericalCheckError` signals that one of our own numerical self-checks (mode
completeness, orthogonality, equilibrium ...) failed; it names the failing quantity.
"""

from __future__ import annotations


class SlabtrackInputError(ValueError):
    """Invalid user input. ``field`` is the dotted name of the offending input (e.g. ``design.t1``)."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")

    def __reduce__(self):  # picklable (raised in worker processes, re-raised in the parent)
        return (type(self), (self.field, self.message))


class NumericalCheckError(RuntimeError):
    """A numerical self-check failed; ``quantity`` names what was checked."""

    def __init__(self, quantity: str, message: str):
        self.quantity = quantity
        self.message = message
        super().__init__(f"numerical check failed for {quantity}: {message}")

    def __reduce__(self):
        return (type(self), (self.quantity, self.message))


def require_positive(field: str, value: float) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`SlabtrackInputError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SlabtrackInputError(field, f"must be a number, got {value!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise SlabtrackInputError(field, f"must be a finite number > 0, got {value!r}")
    return v

"""Error types raised at the package boundary.

The CLI maps :class:`SlabtrackInputError` to a one-line message naming the offending field and exit
code 2.  :class:`NumericalCheckError` signals that one of our own numerical self-checks (mode
completeness, orthogonality, equilibrium ...) failed; it names the failing quantity.
"""

from __future__ import annotations

import os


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


# ------------------------------------------------------------------------------- work stages
#: Environment variable naming a file to which every :func:`enter_stage` appends one line (a subprocess
#: or a Dask worker reports its stages there too).
STAGE_LOG_ENV = "SLABTRACK_STAGE_LOG"
_stages: list[str] = []


def enter_stage(name: str) -> None:
    """Mark the start of an expensive stage of work (building a track model, running a study's runs).

    The input contract is that every input error is raised before the first such stage; the marks make
    that observable: :func:`stages_entered` in this process, and one line per stage appended to the file
    named by :data:`STAGE_LOG_ENV` if it is set."""
    _stages.append(name)
    log = os.environ.get(STAGE_LOG_ENV)
    if log:
        try:
            with open(log, "a", encoding="utf-8") as fh:
                fh.write(f"{os.getpid()} {name}\n")
        except OSError:
            pass  # an observation aid only: never a reason for the work to fail


def stages_entered() -> list[str]:
    """The stages :func:`enter_stage` marked in this process since the last :func:`reset_stages`."""
    return list(_stages)


def reset_stages() -> None:
    """Forget the stages marked so far (a test starts each case afresh)."""
    _stages.clear()

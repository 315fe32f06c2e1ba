"""The offline step of a reduced basis over the design parameters: training designs chosen greedily
by the certificate of ``modal.online`` (docs/modal.md "Parameter dependence of the operators",
"Offline training").

Start from the fresh class bases at the first candidate; then, in each round, certify every
candidate design online and add the fresh class bases of the worst one (a failed certificate first,
then the largest energy-norm residual η) to the snapshots of every class, re-forming the class
spaces; stop when every candidate is certified with η ≤ ``target`` or after ``max_designs`` designs.
This is the weak greedy of reduced-basis methods (Hesthaven, Rozza & Stamm, *Certified Reduced
Basis Methods for Parametrized PDEs*, §3.2) with the certificate as its error indicator; each round
certifies on the full class models (two factorisations per class and candidate), so the candidate
set is meant to be small.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slabtrack.fe.affine import AffineOperators, TrackParameters
from slabtrack.fe.symmetry import ParityClass
from slabtrack.modal.online import ClassSpace, class_space, online_class_modes

#: fresh(class index, class, μ) → the class's mode shapes at μ in class coordinates (n_χ × m).
FreshBasis = Callable[[int, ParityClass, TrackParameters], np.ndarray]


@dataclass(frozen=True)
class TrainingRound:
    """One greedy round: the design added (index into the candidates), the worst certificate before
    it (η max over classes, whether every class passed) and the round's seconds."""

    added: int
    worst_residual: float
    worst_passed: bool
    time_s: float


@dataclass(frozen=True)
class TrainedSpaces:
    """The class spaces, the training designs in the order added, the rounds and the seconds spent in
    fresh bases and in certifying."""

    spaces: tuple[ClassSpace, ...]
    designs: tuple[TrackParameters, ...]
    rounds: tuple[TrainingRound, ...]
    converged: bool
    time_fresh_s: float
    time_certify_s: float


def _score(spaces: list[ClassSpace], mu: TrackParameters, f_max_hz: float, residual_tol: float
           ) -> tuple[bool, float]:
    res = [online_class_modes(s, mu, f_max_hz, residual_tol=residual_tol).certificate for s in spaces]
    return all(c.passed for c in res), max(c.residual_max for c in res)


def greedy_training(
    ops: AffineOperators, classes: list[ParityClass], candidates: list[TrackParameters], fresh: FreshBasis,
    f_max_hz: float, *, target: float = 0.005, max_designs: int = 8,
) -> TrainedSpaces:
    """Greedy training designs and the class spaces they give (module doc).

    Parameters
    ----------
    ops : AffineOperators
        The model's affine decomposition.
    classes : list of ParityClass
        The parity classes of its verified reflections.
    candidates : list of TrackParameters
        The candidate designs (a stated sampling of the box); the first is the start.
    fresh : callable
        ``fresh(k, class, μ)``: the fresh class basis (mode shapes up to a frequency above
        ``f_max_hz``, class coordinates) — the offline solver.
    f_max_hz : float
        The certificate's frequency, Hz.
    target : float
        The bound on η every candidate must meet (also the certificate's residual tolerance).
    max_designs : int
        At most this many training designs.

    Returns
    -------
    TrainedSpaces
        ``converged`` says whether every candidate was certified within ``target``."""
    if not candidates:
        raise ValueError("greedy_training needs at least one candidate design")
    snaps: list[list[np.ndarray]] = [[] for _ in classes]
    t_fresh = t_cert = 0.0
    added, rounds, converged = [0], [], False

    def add(j: int) -> list[ClassSpace]:
        nonlocal t_fresh
        t0 = time.perf_counter()
        for k, c in enumerate(classes):
            snaps[k].append(np.asarray(fresh(k, c, candidates[j])))
        t_fresh += time.perf_counter() - t0
        return [class_space(ops, c, s) for c, s in zip(classes, snaps, strict=True)]

    spaces = add(0)
    while True:
        t0 = time.perf_counter()
        scores = [(np.inf, False) if j in added else _score(spaces, mu, f_max_hz, target)[::-1]
                  for j, mu in enumerate(candidates)]
        t_cert += time.perf_counter() - t0
        open_ = [j for j in range(len(candidates)) if j not in added]
        if not open_:
            converged = True
            break
        # the worst: a failed certificate before any passed one, then the largest η
        worst = max(open_, key=lambda j: (not scores[j][1], scores[j][0]))
        eta, passed = scores[worst]
        if passed and eta <= target:
            converged = True
            break
        if len(added) >= max_designs:
            break
        t1 = time.perf_counter()
        spaces = add(worst)
        added.append(worst)
        rounds.append(TrainingRound(worst, float(eta), bool(passed), time.perf_counter() - t1))
    return TrainedSpaces(tuple(spaces), tuple(candidates[j] for j in added), tuple(rounds), converged, t_fresh, t_cert)

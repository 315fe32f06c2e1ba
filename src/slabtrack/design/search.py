"""The frugal search of the dynamic design (docs/design.md, "Search").

Every design point costs a 3D modal basis per bed modulus plus its passages, so the search uses the
mechanics instead of a grid:

1. at fixed roadbed thickness t2, the panel stresses fall monotonically with the panel thickness t1, so
   the smallest feasible t1 on the ``t1_step`` grid is *bracketed and bisected*, with the next trial
   predicted from a power law σ ∝ t1^−p fitted through the two nearest trials (with one or none: the
   response model fitted to every design so far, :mod:`slabtrack.design.predict`) and safeguarded by
   plain bisection whenever the bracket did not halve;
2. the cheap constraints (static check, reinforcement fit and EC2 minimum) give the lower end of the
   bracket without any dynamic run;
3. monotonicity is checked on every trial, plus one check trial above the boundary that holds a class's
   CO2 optimum (:func:`_confirm_best`); where it fails, a coarse scan of the whole t1 range is
   evaluated in one batch and the smallest t1 above which every trial is feasible is bisected;
4. with ``dynamic_rc`` the steel falls as t1 grows, so the CO2 is followed upwards from the boundary
   (doubling steps) while it falls;
5. the boundary t1*(t2) is found on the ``t2_values`` first, then the CO2 along it is minimised by
   zooming on the best t2 (the Fig. 6 kink logic of ``slabtrack.static.optimise``) down to ``t2_step``,
   each new t2 warm-started between its neighbours' t1*.

The search functions are generators: they *yield* a batch of :class:`~slabtrack.design.evaluate.
PassageRequest` and receive the results, so independent searches (roadbed thicknesses, classes) are
advanced in lockstep by :func:`gather` and every batch runs in parallel on the evaluator.

One design point (the problem, its result, its closed-form and dynamic evaluation) lives in
:mod:`slabtrack.design.point`; the power-law predictor of step 1 in :mod:`slabtrack.design.predict`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slabtrack.design.evaluate import PassageRequest
from slabtrack.design.point import PointResult, Problem, Search, cheap_point, evaluate_point
from slabtrack.design.predict import predict_index, predict_t1

#: Margins are compared with this slack only in the monotonicity check (float noise of the superposition).
_MONO_TOL = 1e-6


# ----------------------------------------------------------------------------------------- plumbing
def gather(searches: Sequence[Search]) -> Search:
    """Advance independent searches in lockstep; each round's requests form one batch.  Returns their
    results in order."""
    gens = list(searches)
    results: list[Any] = [None] * len(gens)
    sends: dict[int, Any] = {i: None for i in range(len(gens))}
    active = list(range(len(gens)))
    while active:
        batch: list[PassageRequest] = []
        spans = []
        for i in active:
            try:
                req = gens[i].send(sends[i])
            except StopIteration as stop:
                results[i] = stop.value
                continue
            spans.append((i, len(batch), len(req)))
            batch.extend(req)
        if not spans:
            break
        out = yield batch
        active = []
        for i, a, n in spans:
            sends[i] = out[a:a + n]
            active.append(i)
    return results


def drive(search: Search, evaluator: Callable[[list[PassageRequest]], list[dict[str, float]]],
          budget: int | None = None) -> Any:
    """Run a search generator to completion on ``evaluator``; ``budget`` caps the design points computed."""
    send = None
    while True:
        try:
            reqs = search.send(send)
        except StopIteration as stop:
            return stop.value
        send = evaluator(reqs)
        stats = getattr(evaluator, "stats", None)
        if budget is not None and stats is not None and len(stats.points_computed) > budget:
            raise RuntimeError(f"dynamic_design.max_evaluations: more than {budget} design points needed")


# ----------------------------------------------------------------------------------------- t1 boundary
@dataclass
class Boundary:
    """Smallest feasible t1 on the grid at one t2 (``point`` None: none up to t1_max)."""

    t2: float
    point: PointResult | None
    trials: list[PointResult]
    monotone: bool
    fallback: bool
    lower_bound_t1: float | None  #: the closed-form constraints' smallest t1
    critical_t1: float | None = None  #: smallest feasible grid t1 (the boundary; ``point`` may lie above it)

    @property
    def t1(self) -> float | None:
        return None if self.point is None else self.point.t1


def cheap_lower_index(prob: Problem, cls: str, t2: float) -> int | None:
    """Smallest grid index above which every t1 passes the closed-form constraints (None: none does)."""
    grid = prob.t1_grid
    key = ("lower", prob.constraints, cls, round(float(t2), 9))
    if key in prob.memo:
        return prob.memo[key]
    ok = np.array([cheap_point(prob, cls, t, t2).feasible for t in grid])
    i = grid.size - 1
    if not ok[-1]:
        i = None
    else:
        while i > 0 and ok[i - 1]:
            i -= 1
    prob.memo[key] = None if i is None else int(i)
    return prob.memo[key]


def _monotone(prob: Problem, known: dict[int, PointResult]) -> bool:
    idx = sorted(known)
    feas = [known[i].feasible for i in idx]
    if any(feas[j] and not feas[j + 1] for j in range(len(feas) - 1)):
        return False
    m = [known[i].dynamic_margin() for i in idx]
    m = [v for v in m if v is not None]
    return all(m[j + 1] >= m[j] - _MONO_TOL for j in range(len(m) - 1))


def boundary_search(prob: Problem, cls: str, t2: float, guess_t1: float | None = None,
                    hints: Sequence[float] = (), confirm: bool = True) -> Search:
    """Bracket and bisect the smallest feasible grid t1 at ``t2`` (module docstring, steps 1–3).

    The first trial is the response model's predicted crossing (:mod:`slabtrack.design.predict`), else
    ``guess_t1``, else the closed-form lower bound.  ``hints``: t1 values whose passages are already known
    (e.g. from the search with the static constraint at the same t2); they are evaluated first, in one
    batch, to start from their bracket.  ``confirm``: run the monotonicity check trial above a dynamic
    boundary (:func:`class_search` runs it only at the boundary that holds the optimum)."""
    grid = prob.t1_grid
    n = grid.size
    i0 = cheap_lower_index(prob, cls, t2)
    if i0 is None:
        trial = cheap_point(prob, cls, float(grid[-1]), t2)
        return Boundary(t2, None, [trial], True, False, None)
    known: dict[int, PointResult] = {}

    def ev(i: int) -> Search:
        if i not in known:
            known[i] = yield from evaluate_point(prob, cls, float(grid[i]), t2)
        return known[i]

    lo, hi = i0 - 1, None  # lo: infeasible (i0 − 1 by the closed-form constraints, virtual)
    i = predict_index(prob, cls, t2, known, None, None, i0, n - 1)
    if i is None:
        i = i0 if guess_t1 is None else int(np.clip(np.searchsorted(grid, guess_t1 - 1e-9), i0, n - 1))
    hinted = sorted({int(np.searchsorted(grid, t - 1e-9)) for t in hints} & set(range(i0, n)))
    if hinted:
        yield from gather([ev(j) for j in hinted])
        feas = [j for j in hinted if known[j].feasible]
        infeas = [j for j in hinted if not known[j].feasible and (not feas or j < min(feas))]
        if feas:
            hi = min(feas)
        if infeas:
            lo = max(infeas)
        i = hi if hi is not None else lo
        if hi is not None and hi == lo + 1 or (hi is None and lo >= n - 1):
            i = None
    step, down, last_width = 1, 1, None
    predicted, misses = None, 0  # the trial the predictor chose while expanding; how often it fell short
    while i is not None:
        r = yield from ev(i)
        if r.feasible:
            hi = i if hi is None else min(hi, i)
        else:
            lo = max(lo, i)
            misses += i == predicted
        if not _monotone(prob, known):
            break
        if hi is not None and hi == lo + 1:
            break
        if hi is None and lo >= n - 1:
            break
        lo_k = lo if lo >= i0 else None
        if hi is None:  # expand upwards: the predicted crossing; at least doubling the step once the
            # predictor has fallen short twice (one miss is usually the response model's first guess, and
            # the fit through that trial then lands on the crossing)
            j = predict_index(prob, cls, t2, known, lo_k, None, lo + 1, n - 1)
            if j is None:
                t_pred = predict_t1(prob, known, lo_k, None)
                j = lo + step if t_pred is None else int(np.searchsorted(grid, t_pred - 1e-9)) + 1
            j = max(j, lo + 1)
            if misses >= 2 and j <= lo + step // 2:
                j = lo + step
            step *= 2
            i = predicted = int(min(j, n - 1))
            continue
        width = hi - lo
        j = predict_index(prob, cls, t2, known, lo_k, hi, lo + 1, hi - 1)
        if j is None:
            t_pred = predict_t1(prob, known, lo_k, hi)
            j = None if t_pred is None else int(np.searchsorted(grid, t_pred - 1e-9))
        if lo_k is None and hi - lo > 2:
            # no dynamic trial below yet (lo is the closed-form bound): step down from hi at least
            # ``down`` grid steps, doubling, so that a prediction that keeps landing on the feasible side
            # brackets the crossing in a few trials (mirror of the upward expansion)
            j = hi - down if j is None else min(j, hi - down)
            down *= 2
        elif j is None or (last_width is not None and width > last_width / 2):
            j = (lo + hi) // 2
        i = int(np.clip(j, lo + 1, hi - 1))
        last_width = width
    if confirm and hi is not None and hi > i0 and prob.confirm_step > 0:
        # one trial above the boundary, so that a margin falling again with t1 is seen
        j = min(n - 1, hi + prob.confirm_step)
        if j not in known:
            yield from ev(j)
    mono = _monotone(prob, known)
    fallback = False
    if not mono:
        fallback = True
        stride = max(1, (n - i0) // 8)
        scan = [j for j in range(i0, n, stride)] + [n - 1]
        yield from gather([ev(j) for j in dict.fromkeys(scan) if j not in known])
        while True:
            hi = _lowest_all_feasible_above(known)
            if hi is None:
                break
            below = [j for j in sorted(known) if j < hi]
            lo = below[-1] if below else i0 - 1
            if hi == lo + 1:
                break
            yield from ev((lo + hi) // 2)
    if hi is not None and "dynamic_rc" in prob.dynamic:
        # the steel of a cracked panel falls with t1: follow the CO2 upwards while it falls
        step, cur = 1, hi
        while cur < n - 1:
            j = min(n - 1, cur + step)
            r = yield from ev(j)
            if not r.feasible or r.co2_total >= known[cur].co2_total:
                break
            cur, step = j, step * 2
    point = None
    if hi is not None and hi in known:
        point = min((known[j] for j in known if j >= hi and known[j].feasible), key=lambda p: p.co2_total)
    return Boundary(t2, point, [known[i] for i in sorted(known)], mono, fallback, float(grid[i0]),
                    None if hi is None else float(grid[hi]))


def _lowest_all_feasible_above(known: dict[int, PointResult]) -> int | None:
    hi = None
    for j in sorted(known, reverse=True):
        if not known[j].feasible:
            break
        hi = j
    return hi


# ----------------------------------------------------------------------------------------- CO2 along t2
@dataclass
class ClassSearch:
    panel_class: str
    constraints: tuple[str, ...]
    boundaries: dict[float, Boundary]
    best: PointResult | None

    def trials(self) -> list[PointResult]:
        return [p for b in self.boundaries.values() for p in b.trials]

    def least_violated(self) -> PointResult | None:
        """The evaluated design closest to feasibility (largest worst margin)."""
        pts = self.trials()
        return max(pts, key=lambda p: p.worst_margin) if pts else None


def _confirm_best(prob: Problem, cls: str, bounds: dict[float, Boundary]) -> Search:
    """The monotonicity check (module docstring, step 3) at the boundary holding the CO2 optimum, again
    at the next best while a check moves the optimum (a fallback scan can only raise a boundary's t1)."""
    confirmed: set[float] = set()
    while True:
        feas = [b for b in bounds.values() if b.point is not None]
        if not feas:
            return
        best = min(feas, key=lambda b: b.point.co2_total)
        if best.t2 in confirmed:
            return
        confirmed.add(best.t2)
        known_t1 = [p.t1 for p in best.trials if p.dynamic_evaluated]
        bounds[best.t2] = yield from boundary_search(prob, cls, best.t2, hints=known_t1, confirm=True)


def _snap(t2: float, step: float) -> float:
    return float(np.round(round(t2 / step) * step, 10))


def class_search(prob: Problem, cls: str, extra_t2: Sequence[float] = (),
                 hints: dict[float, Sequence[float]] | None = None) -> Search:
    """CO2 optimum of one class along the critical t1(t2) boundary (module docstring, step 5).

    ``extra_t2``: further first nodes, e.g. the static optimum's t2 (the kink of the static boundary);
    ``hints``: t2 → t1 values already run (see :func:`boundary_search`), used where a node or a zoom step
    meets their t2.  They do not add nodes: without the static bound a hinted t2's boundary lies lower
    and costs new trials, so only the nodes of the search itself are bracketed."""
    bounds: dict[float, Boundary] = {}
    hints = dict(hints or {})
    first = sorted({float(np.round(t, 10)) for t in (*prob.t2_values, *extra_t2)})
    found = yield from gather([boundary_search(prob, cls, t2, hints=hints.get(t2, ()), confirm=False)
                               for t2 in first])
    bounds.update({b.t2: b for b in found})
    while True:
        feas = [b for b in bounds.values() if b.point is not None]
        if not feas:
            break
        best = min(feas, key=lambda b: b.point.co2_total)
        order = sorted(bounds)
        k = order.index(best.t2)
        new: list[tuple[float, float | None]] = []
        for nb in (k - 1, k + 1):
            if not 0 <= nb < len(order):
                continue
            a, b = sorted((best.t2, order[nb]))
            if b - a <= prob.t2_step * (1 + 1e-9):
                continue
            mid = _snap(0.5 * (a + b), prob.t2_step)
            if mid in bounds or not a < mid < b:
                continue
            ts = [bounds[x].t1 for x in (a, b) if bounds[x].t1 is not None]
            new.append((mid, float(np.mean(ts)) if ts else None))
        if not new:
            break
        found = yield from gather([boundary_search(prob, cls, t2, g, hints.get(t2, ()), confirm=False)
                                   for t2, g in new])
        bounds.update({b.t2: b for b in found})
    yield from _confirm_best(prob, cls, bounds)
    feas = [b.point for b in bounds.values() if b.point is not None]
    best_point = min(feas, key=lambda p: p.co2_total) if feas else None
    return ClassSearch(cls, prob.constraints, dict(sorted(bounds.items())), best_point)

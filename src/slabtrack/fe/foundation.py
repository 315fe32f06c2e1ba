"""Non-uniform Winkler foundation under the roadbed: the bed modulus k_f(x, y) and damping c_f(x, y)
per area at any point of the model frame (docs/fe_model.md, Non-uniform support).

The effective bed is built in this order, each step overriding the previous one where it applies:

1. the deterministic modulus: ``track.foundation.map`` (bilinear on its grid) or the uniform
   ``stiffness``; damping from the map's column or the uniform ratio c_f/k_f;
2. ``zones``: rectangles with their own modulus (and damping, or the uniform ratio), later zones last;
3. ``field``: a lognormal factor exp(σ g − σ²/2) with g a zero-mean, unit-variance Gaussian field
   (gstools, randomisation method), so E[k_f] is the deterministic modulus and the CoV is ``cov``
   (σ² = ln(1 + CoV²)); the damping is multiplied by the same factor (c_f/k_f kept);
4. ``voids``: k_f = c_f = 0 (washouts).

The correlation lengths ℓ_x, ℓ_y are the gstools ``len_scale`` of the *Gaussian* field g = ln k_f
(standardised): ρ_g(r) = exp(−r/ℓ) (exponential) or exp(−π r²/(4ℓ²)) (gaussian) along each axis,
so ℓ is the integral scale ∫₀^∞ ρ_g dr of ln k_f and its scale of fluctuation (Vanmarcke,
*Random Fields*, 1983) is θ = ∫_{−∞}^{∞} ρ_g dr = 2ℓ.  The lognormal field k_f itself has the
correlation ρ_k = (exp(σ²ρ_g) − 1)/(exp(σ²) − 1) (tests/test_foundation.py checks both).

Bad input (zones or voids outside the model, an unreadable, gappy, non-finite or negative map, a map
that misses the model) raises :class:`slabtrack.errors.SlabtrackInputError` naming the field, before
anything is assembled.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slabtrack.errors import SlabtrackInputError

#: Version of the foundation sampling (Gauss points, section rule); part of the builders' inputs.
FOUNDATION_VERSION = 1
_TOL = 1e-9  # m


@dataclass(frozen=True)
class FoundationMap:
    """A bed-modulus map on a rectangular grid (``x`` (n_x,), ``y`` (n_y,), ``k``, ``c`` (n_x, n_y));
    ``c`` is None when the file has no damping column.  A single y (or x) means constant across."""

    x: np.ndarray
    y: np.ndarray
    k: np.ndarray
    c: np.ndarray | None

    def at(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Bilinear values at points (any shape), N/m³ and N·s/m³."""
        return self._interp(self.k, x, y), None if self.c is None else self._interp(self.c, x, y)

    def _interp(self, v: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        if self.x.size == 1 and self.y.size == 1:
            return np.full(x.shape, float(v[0, 0]))
        if self.y.size == 1:
            return np.interp(x, self.x, v[:, 0])
        if self.x.size == 1:
            return np.interp(y, self.y, v[0, :])
        from scipy.interpolate import RegularGridInterpolator

        # coverage of the model is checked when the map is read; clip round-off at the edges
        pts = np.stack([np.clip(x, self.x[0], self.x[-1]).ravel(), np.clip(y, self.y[0], self.y[-1]).ravel()], axis=-1)
        return RegularGridInterpolator((self.x, self.y), v, method="linear")(pts).reshape(x.shape)


def _map_error(path, message: str) -> SlabtrackInputError:
    return SlabtrackInputError("track.foundation.map", f"{path}: {message}")


def read_foundation_map(path: str | Path, length: float, width: float) -> FoundationMap:
    """Read and check a bed-modulus map (CSV ``x_m,y_m,stiffness_N_per_m3[,damping]``) for a model of
    ``length`` × ``width`` m (x ∈ [0, L], y ∈ [−w/2, w/2]); one-line errors for a missing file, a wrong
    header, NaN or negative values, a grid with gaps or duplicates, or a field that misses the model."""
    p = Path(path)
    if not p.is_file():
        raise _map_error(p, "file not found")
    try:
        data = np.genfromtxt(p, delimiter=",", names=True, dtype=float, encoding="utf-8")
    except ValueError as exc:
        raise _map_error(p, f"not a numeric CSV ({exc})") from None
    names = tuple(n.lower() for n in (data.dtype.names or ()))
    need = ("x_m", "y_m", "stiffness_n_per_m3")
    if names[:3] != need or len(names) > 4:
        raise _map_error(p, f"columns must be x_m,y_m,stiffness_N_per_m3[,damping], got {','.join(names)}")
    data = np.atleast_1d(data)
    cols = [np.asarray(data[n], dtype=float) for n in data.dtype.names]
    if any(~np.isfinite(c).all() for c in cols):
        raise _map_error(p, "NaN or missing values")
    if np.any(cols[2] < 0) or (len(cols) == 4 and np.any(cols[3] < 0)):
        raise _map_error(p, "negative stiffness or damping")
    x, y = cols[0], cols[1]
    ux, uy = np.unique(x), np.unique(y)
    if ux.size * uy.size != x.size:
        raise _map_error(p, f"not a complete grid: {x.size} rows for {ux.size} x × {uy.size} y values (gaps or duplicates)")
    ix, iy = np.searchsorted(ux, x), np.searchsorted(uy, y)
    filled = np.zeros((ux.size, uy.size), dtype=bool)
    filled[ix, iy] = True
    if not filled.all():
        i, j = np.argwhere(~filled)[0]
        raise _map_error(p, f"gap in the grid at x = {ux[i]} m, y = {uy[j]} m")
    if ux.size > 1 and (ux[0] > _TOL or ux[-1] < length - _TOL):
        raise _map_error(p, f"x covers {ux[0]}…{ux[-1]} m, the model 0…{length} m")
    if uy.size > 1 and (uy[0] > -0.5 * width + _TOL or uy[-1] < 0.5 * width - _TOL):
        raise _map_error(p, f"y covers {uy[0]}…{uy[-1]} m, the roadbed {-0.5 * width}…{0.5 * width} m")
    grid = [np.zeros((ux.size, uy.size)) for _ in cols[2:]]
    for g, c in zip(grid, cols[2:], strict=True):
        g[ix, iy] = c
    return FoundationMap(ux, uy, grid[0], grid[1] if len(grid) > 1 else None)


@dataclass(frozen=True)
class FoundationSupport:
    """The effective bed of one model: ``at(x, y)`` gives (k_f, c_f) per area (module doc)."""

    stiffness: float
    damping: float
    zones: tuple[tuple[float, float, float, float, float, float], ...]  # x0, x1, y0, y1, k, c
    voids: tuple[tuple[float, float, float, float], ...]
    map: FoundationMap | None = None
    field: object | None = None  # FoundationFieldConfig

    def at(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """k_f (N/m³) and c_f (N·s/m³) at points ``x``, ``y`` (m, any equal shapes)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        ratio = self.damping / self.stiffness
        if self.map is not None:
            k, c = self.map.at(x, y)
            c = ratio * k if c is None else c
        else:
            k, c = np.full(x.shape, self.stiffness), np.full(x.shape, self.damping)
        for x0, x1, y0, y1, kz, cz in self.zones:
            inside = _inside(x, y, x0, x1, y0, y1)
            k = np.where(inside, kz, k)
            c = np.where(inside, cz, c)
        if self.field is not None:
            factor = lognormal_factor(self.field, x, y)
            k, c = k * factor, c * factor
        for x0, x1, y0, y1 in self.voids:
            inside = _inside(x, y, x0, x1, y0, y1)
            k = np.where(inside, 0.0, k)
            c = np.where(inside, 0.0, c)
        return k, c

    def in_void(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Index of the void containing each point (−1: supported)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        out = np.full(x.shape, -1, dtype=np.int64)
        for i, (x0, x1, y0, y1) in enumerate(self.voids):
            out = np.where(_inside(x, y, x0, x1, y0, y1), i, out)
        return out


def _inside(x, y, x0, x1, y0, y1) -> np.ndarray:
    return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


def lognormal_factor(field, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """exp(σ g(x, y) − σ²/2), σ² = ln(1 + CoV²): mean 1, CoV ``field.cov`` (module doc).

    ``field`` a :class:`slabtrack.config.track.FoundationFieldConfig`; g is the gstools spatial random
    field (randomisation method, a continuous function of position for one seed, so any set of points
    samples the same realisation)."""
    import gstools as gs

    model_cls = {"gaussian": gs.Gaussian, "exponential": gs.Exponential}[field.model]
    model = model_cls(dim=2, var=1.0, len_scale=[field.correlation_length_x, field.correlation_length_y])
    srf = gs.SRF(model, mean=0.0, seed=int(field.seed))
    g = srf((np.ravel(x), np.ravel(y))).reshape(np.shape(x))
    s2 = np.log1p(field.cov**2)
    return np.exp(np.sqrt(s2) * g - 0.5 * s2)


def _check_rect(name: str, r, length: float, width: float) -> None:
    for attr, lo, hi in (("x_min", 0, length), ("x_max", 0, length), ("y_min", -0.5 * width, 0.5 * width),
                         ("y_max", -0.5 * width, 0.5 * width)):
        v = getattr(r, attr)
        if v < lo - _TOL or v > hi + _TOL:
            raise SlabtrackInputError(f"{name}.{attr}", f"{v} m is outside the model ({lo}…{hi} m)")


def foundation_support(foundation, length: float, width: float) -> FoundationSupport | None:
    """The checked non-uniform bed of ``track.foundation`` under a roadbed of ``length`` × ``width`` m,
    or None for the uniform bed (the builders then keep their uniform assembly unchanged)."""
    if foundation.uniform_bed:
        return None
    k0, c0 = float(foundation.stiffness), float(foundation.damping)
    zones = []
    for i, z in enumerate(foundation.zones):
        _check_rect(f"track.foundation.zones.{i}", z, length, width)
        c = c0 / k0 * z.stiffness if z.damping is None else z.damping
        zones.append((z.x_min, z.x_max, z.y_min, z.y_max, float(z.stiffness), float(c)))
    voids = []
    for i, v in enumerate(foundation.voids):
        _check_rect(f"track.foundation.voids.{i}", v, length, width)
        voids.append((v.x_min, v.x_max, v.y_min, v.y_max))
    fmap = None if foundation.map is None else read_foundation_map(foundation.map, length, width)
    return FoundationSupport(k0, c0, tuple(zones), tuple(voids), fmap, foundation.field)


#: Lateral segment of the beam zones' section rule, m (2-point Gauss on each): fine against the roadbed
#: width and the correlation lengths, and the beam zones are an approximation of the slab anyway.
SECTION_SEGMENT = 0.2


def section_points(width: float, segment: float = SECTION_SEGMENT) -> tuple[np.ndarray, np.ndarray]:
    """Lateral points and weights across a section of ``width`` (2-point Gauss on segments ≤ ``segment``),
    exact for ∫ (1, y, y²) dy; the rule the beam zones integrate the bed with."""
    n = max(2, int(np.ceil(width / segment - 1e-9)))
    edges = np.linspace(-0.5 * width, 0.5 * width, n + 1)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    a = 1.0 / np.sqrt(3.0)
    y = np.concatenate([mid - a * half, mid + a * half])
    w = np.concatenate([half, half])
    return y, w


def section_moments(support: FoundationSupport, x: np.ndarray, width: float):
    """∫ k_f (1, y, y²) dy and ∫ c_f (1, y, y²) dy over the section at each ``x`` (any shape):
    two tuples of three arrays shaped like ``x`` (N/m², N/m, N and the damping alike)."""
    y, w = section_points(width)
    X = np.asarray(x, dtype=float)[..., None]
    k, c = support.at(np.broadcast_to(X, X.shape[:-1] + y.shape), np.broadcast_to(y, X.shape[:-1] + y.shape))
    mk = tuple(np.sum(k * w * y**p, axis=-1) for p in range(3))
    mc = tuple(np.sum(c * w * y**p, axis=-1) for p in range(3))
    return mk, mc


def foundation_inputs(support: FoundationSupport) -> dict:
    """JSON-able fingerprint of a non-uniform bed for the builders' ``inputs`` (the modal-cache key):
    the sampling version, the map's values (not only its path) and the random-field library version."""
    import hashlib

    out: dict = {"version": FOUNDATION_VERSION}
    if support.map is not None:
        h = hashlib.sha256()
        for a in (support.map.x, support.map.y, support.map.k, support.map.c):
            if a is not None:
                h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        out["map_sha256"] = h.hexdigest()
    if support.field is not None:
        import gstools

        out["gstools"] = gstools.__version__
    return out

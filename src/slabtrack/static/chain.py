"""The calculation chain of paper Fig. 1, vectorised over designs (docs/static_method.md, §1 calculation chain).

:class:`StaticChain` is built once per (method, materials, panel class, axle load): it fixes the design wheel
load, the rail seat loads and the strengths.  :meth:`StaticChain.evaluate` then maps arrays of (t1, t2, w1,
w2) — scalars or a 200 × 200 grid alike — to the stresses and named safety factors of every check.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slabtrack.caches import register
from slabtrack.codes import en16432 as en
from slabtrack.config.materials import ConcreteClass, MaterialsConfig
from slabtrack.config.static import StaticConfig
from slabtrack.errors import SlabtrackInputError

Array = NDArray[np.float64]

#: Names of the checks, in report order (docs/static_method.md, §1 and the check list below it, j = 1..6, plus the optional detailing minimum).
CHECK_NAMES: tuple[str, ...] = (
    "roadbed_bottom_longitudinal",
    "panel_bottom_longitudinal",
    "panel_top_longitudinal",
    "roadbed_bottom_lateral",
    "panel_bottom_lateral",
    "panel_top_lateral",
    "panel_min_thickness",
)

#: SF reported for a check whose fibre is never in tension (it cannot govern).
SF_CAP = 99.0

_N_X_DIRECT = 301
_L_TABLE = np.geomspace(0.15, 40.0, 800)


def _beam_moment_at(P: Array, xj: Array, L: Array, x: Array) -> Array:
    """M(x) = L/4 Σ P_j μ(|x − x_j|/L) for x of shape (n_L, m) and L of shape (n_L,)."""
    M = np.zeros_like(x)
    for Pj, xjj in zip(P, xj, strict=True):  # loop over the few loads only; designs and x are vectorised
        M += Pj * en.zimmermann_mu((x - xjj) / L[:, None])
    return M * L[:, None] / 4.0


def _beam_extremes(P: Array, xj: Array, L: Array) -> tuple[Array, Array]:
    """(max sagging, min hogging) of M(x) over x (docs/static_method.md, §1 beam model): a coarse x grid, then bracket shrinking with
    exact evaluations (6 × factor 3), plus the exact values at the load points."""
    L = np.atleast_1d(np.asarray(L, dtype=float))
    lo, hi = xj.min() - 5.0 * L, xj.max() + 5.0 * L
    s = np.linspace(0.0, 1.0, _N_X_DIRECT)
    x = lo[:, None] + (hi - lo)[:, None] * s[None, :]
    M = _beam_moment_at(P, xj, L, x)
    r = np.arange(L.size)
    h = (hi - lo) / (_N_X_DIRECT - 1)
    Mj = _beam_moment_at(P, xj, L, np.broadcast_to(xj, (L.size, xj.size)).copy())
    out = []
    for sign in (1.0, -1.0):
        xc = x[r, np.argmax(sign * M, axis=1)]
        best = (sign * M).max(axis=1)
        half = h.copy()
        for _ in range(6):
            xs = xc[:, None] + half[:, None] * np.linspace(-1.0, 1.0, 7)[None, :]
            Ms = sign * _beam_moment_at(P, xj, L, xs)
            k = np.argmax(Ms, axis=1)
            xc = xs[r, k]
            best = np.maximum(best, Ms[r, k])
            half = half / 3.0
        out.append(sign * np.maximum(best, (sign * Mj).max(axis=1)))
    return out[0], out[1]


@lru_cache(maxsize=32)
def _beam_table(P_key: tuple[float, ...], x_key: tuple[float, ...]) -> tuple[Array, Array]:
    """M+ and M− per unit load scale on the uniform ln-L grid ``_L_TABLE`` (built once per load pattern)."""
    return _beam_extremes(np.asarray(P_key), np.asarray(x_key), _L_TABLE)


register(_beam_table.cache_clear)


def _interp_cubic(lg: Array, table: Array) -> Array:
    """Catmull-Rom cubic interpolation of ``table`` (on the uniform grid ln ``_L_TABLE``) at ln L = ``lg``."""
    lt0 = np.log(_L_TABLE[0])
    h = (np.log(_L_TABLE[-1]) - lt0) / (_L_TABLE.size - 1)
    u = (lg - lt0) / h
    i = np.clip(np.floor(u).astype(int), 1, _L_TABLE.size - 3)
    t = u - i
    p0, p1, p2, p3 = table[i - 1], table[i], table[i + 1], table[i + 2]
    return p1 + 0.5 * t * (p2 - p0 + t * (2 * p0 - 5 * p1 + 4 * p2 - p3 + t * (3 * (p1 - p2) + p3 - p0)))


def _slab_neighbours(F: Array, dx: Array, dy: Array, ell: Array, nu: float) -> tuple[Array, Array]:
    """Σ over the other seat loads of the plate moments (m_xx, m_yy) at the evaluated seat (docs/static_method.md, §1 slab model)."""
    ell = np.atleast_1d(np.asarray(ell, dtype=float))
    mx, my = en.plate_point_load_moments(F[None, :], dx[None, :], dy[None, :], ell[:, None], nu)
    return mx.sum(axis=1), my.sum(axis=1)


@lru_cache(maxsize=32)
def _slab_table(F_key: tuple[float, ...], dx_key: tuple[float, ...], dy_key: tuple[float, ...], nu: float):
    """Neighbour plate moments per unit load scale on the log grid ``_L_TABLE`` of ℓ."""
    return _slab_neighbours(np.asarray(F_key), np.asarray(dx_key), np.asarray(dy_key), _L_TABLE, nu)


register(_slab_table.cache_clear)


@dataclass(frozen=True)
class LoadState:
    """Loads that do not depend on the concrete dimensions (docs/static_method.md, §1 design wheel load and rail seat loads)."""

    Q_dyn: float
    L_r: float
    seat_x: Array
    seat_loads: Array
    wheel_x: Array
    eval_seat: int = field(default=0)

    @property
    def F_max(self) -> float:
        return float(self.seat_loads[self.eval_seat])


def load_state(cfg: StaticConfig, axle_load_kg: float) -> LoadState:
    """Design wheel load and Zimmermann seat loads of the configured load group (docs/static_method.md, §1 design wheel load / §2 load)."""
    axle = en16432_positive("axle_load", axle_load_kg)
    L, R = cfg.load, cfg.rail
    Q = float(en.design_wheel_load(axle, L.g, L.daf))
    k_seat = en.rail_support_stiffness(R.pad_stiffness, R.support_stiffness)
    L_r = en.rail_characteristic_length(R.EI, R.seat_spacing, k_seat)
    a = R.seat_spacing
    wheel_x = np.array([0.0]) if L.wheels == "wheelset" else np.array([0.0, L.wheelbase])
    offset = 0.0 if L.wheel_position == "above_seat" else 0.5 * a
    n_extra = int(np.ceil(wheel_x.max() / a))
    j = np.arange(-R.seats_each_side, R.seats_each_side + n_extra + 1)
    seat_x = j * a + offset
    F = en.rail_seat_loads(np.full(wheel_x.shape, Q), wheel_x, seat_x, L_r, a)
    return LoadState(Q, L_r, seat_x, F, wheel_x, int(np.argmax(F)))


def en16432_positive(field_name: str, value: float) -> float:
    from slabtrack.errors import require_positive

    return require_positive(field_name, value)


def panel_strength(cfg: StaticConfig, cls: ConcreteClass) -> float:
    """Reference panel strength f of the fatigue rule (docs/static_method.md, §1 strength), Pa (size effect applied per design)."""
    basis = cfg.strength.panel_basis
    if basis == "f_ctm":
        return cls.f_ctm_formula() if cfg.strength.use_formula_f_ctm else cls.f_ctm
    if basis == "f_ctk_005":
        return cls.f_ctk_005
    return cls.f_ctk_005 / cfg.strength.gamma_c


class StaticChain:
    """Vectorised static check of one panel class at one axle load (paper Fig. 1; docs/static_method.md, §1 calculation chain)."""

    def __init__(
        self,
        cfg: StaticConfig,
        materials: MaterialsConfig,
        panel_class: str,
        axle_load_kg: float | None = None,
    ):
        self.cfg = cfg
        self.panel_class = panel_class
        self.cls = materials.concrete_class(panel_class)
        self.axle_load_kg = float(cfg.load.axle_load if axle_load_kg is None else axle_load_kg)
        self.loads = load_state(cfg, self.axle_load_kg)
        S = cfg.strength
        self.nu = S.poisson
        self.E1 = self.cls.E_cm_formula() if S.use_formula_modulus else self.cls.E_cm
        self.f1 = panel_strength(cfg, self.cls)
        if S.roadbed_from_panel_class:
            self.E2, self.f2 = self.E1, self.f1
        else:
            self.E2, self.f2 = materials.roadbed.E, materials.roadbed.f_flex
        self.c1 = self.cls.require_cement_content()
        self.c2 = materials.roadbed.cement_content
        self.alpha_c = materials.alpha_c
        ld = self.loads
        self._P_beam = 2.0 * ld.seat_loads  # both rails in one cross-section (docs/static_method.md, §2 load)
        scale = float(np.max(self._P_beam))
        self._beam_key = (tuple(np.round(self._P_beam / scale, 12)), tuple(np.round(ld.seat_x, 12)), scale)

    # ------------------------------------------------------------------------------------------- pieces
    def beam_moments(self, L_s: ArrayLike) -> tuple[Array, Array]:
        """(M+, M−) of the longitudinal beam for characteristic lengths L_s (docs/static_method.md, §1 beam model), N·m."""
        L_s = np.asarray(L_s, dtype=float)
        P_key, x_key, scale = self._beam_key
        if L_s.size == 0 or L_s.min() < _L_TABLE[1] or L_s.max() > _L_TABLE[-2]:
            Mp, Mm = _beam_extremes(np.asarray(P_key) * scale, np.asarray(x_key), L_s.ravel())
            return Mp.reshape(L_s.shape), Mm.reshape(L_s.shape)
        Tp, Tm = _beam_table(P_key, x_key)
        lg = np.log(L_s)
        return scale * _interp_cubic(lg, Tp), scale * _interp_cubic(lg, Tm)

    def slab_neighbour_moments(self, ell: ArrayLike) -> tuple[Array, Array]:
        """Plate moments (m_xx, m_yy) at the most loaded seat from all other seat loads of the wheelset
        (both rails), by kei superposition (docs/static_method.md, §1 slab model), N·m/m; tabulated in log ℓ."""
        ell = np.asarray(ell, dtype=float)
        ld = self.loads
        sg = self.cfg.load.gauge_load_spacing
        n = ld.seat_x.size
        F = np.concatenate([ld.seat_loads, ld.seat_loads])
        dx = np.concatenate([ld.seat_x, ld.seat_x]) - ld.seat_x[ld.eval_seat]
        dy = np.concatenate([np.zeros(n), np.full(n, sg)])
        keep = ~(np.arange(2 * n) == ld.eval_seat)
        F, dx, dy = F[keep], dx[keep], dy[keep]
        scale = float(np.max(np.abs(F)))
        if ell.size == 0 or ell.min() < _L_TABLE[0] or ell.max() > _L_TABLE[-1]:
            mx, my = _slab_neighbours(F, dx, dy, ell.ravel(), self.nu)
            return mx.reshape(ell.shape), my.reshape(ell.shape)
        key = (tuple(np.round(F / scale, 12)), tuple(np.round(dx, 12)), tuple(np.round(dy, 12)), self.nu)
        tx, ty = _slab_table(*key)
        lg, lt = np.log(ell), np.log(_L_TABLE)
        return scale * np.interp(lg, lt, tx), scale * np.interp(lg, lt, ty)

    def _temperature(self, E, t_layer, length, width, ell, direction: str, gradient: float) -> Array:
        T = self.cfg.temperature
        dT = gradient * t_layer if T.load == "gradient" else gradient * np.ones_like(np.asarray(t_layer, float))
        if T.model == "restrained":
            return en.curling_stress(E, T.alpha_T, dT, self.nu)
        Cl = en.bradbury_coefficient(en.bradbury_lambda(length, ell))
        Cw = en.bradbury_coefficient(en.bradbury_lambda(width, ell))
        main, cross = (Cl, Cw) if direction == "longitudinal" else (Cw, Cl)
        return en.curling_stress(E, T.alpha_T, dT, self.nu, main, cross)

    # ------------------------------------------------------------------------------------------ evaluate
    def evaluate(
        self, t1: ArrayLike, t2: ArrayLike, w1: ArrayLike = 2.6, w2: ArrayLike = 3.2
    ) -> dict[str, Array]:
        """Stresses (``sigma_*``, Pa), temperature stresses (``sigmaT_*``), limits and safety factors
        (``sf_<check>``) for designs broadcast from the inputs (docs/static_method.md, §1 calculation chain)."""
        cfg = self.cfg
        t1, t2, w1, w2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (t1, t2, w1, w2)))
        nu, k = self.nu, cfg.bed_modulus
        E1, E2 = self.E1, self.E2
        single = t2 <= 0.0
        t2s = np.where(single, 0.0, t2)
        wb = np.where(single, w1, w2)  # width on the soil
        h = t1 + t2s
        full = cfg.bond == "full"
        # --- section (full width for the beam, unit width for slab and lateral models)
        if full:
            EI = en.composite_bending_stiffness(E1, w1, t1, E2, w2, t2s)
            z_na = en.composite_neutral_axis(E1, w1, t1, E2, w2, t2s)
            EI_u = en.composite_bending_stiffness(E1, 1.0, t1, E2, 1.0, t2s)
            z_na_u = en.composite_neutral_axis(E1, 1.0, t1, E2, 1.0, t2s)
            zr2, zr1 = z_na, z_na  # reference axis of each layer's fibres
            zr2_u, zr1_u = z_na_u, z_na_u
        else:
            EI = en.unbonded_bending_stiffness(E1, w1, t1, E2, w2, t2s)
            EI_u = en.unbonded_bending_stiffness(E1, 1.0, t1, E2, 1.0, t2s)
            zr2 = zr2_u = t2s / 2.0
            zr1 = zr1_u = t2s + t1 / 2.0
        out: dict[str, Array] = {"EI_c": EI, "z_na": zr1 if not full else z_na}
        # --- longitudinal beam (docs/static_method.md, §1 beam model)
        L_s = en.beam_characteristic_length(EI, k, wb)
        Mp, Mm = self.beam_moments(L_s)
        out.update(L_s=L_s, M_pos=Mp, M_neg=Mm)
        sb_rb = en.fibre_stress(Mp, zr2, 0.0, E2, EI)
        sb_pb = en.fibre_stress(Mp, zr1, t2s, E1, EI)
        sb_pt = en.fibre_stress(Mm, zr1, h, E1, EI)
        # --- slab model (docs/static_method.md, §1 slab model) at the most loaded seat of one rail
        ld = self.loads
        sg = cfg.load.gauge_load_spacing
        if cfg.slab.enabled:
            if cfg.slab.plate == "composite":
                D = EI_u / (1.0 - nu**2)
                k_plate, h_plate = k, h
            else:  # panel alone on the roadbed (docs/static_method.md Q1 (a))
                D = E1 * t1**3 / (12.0 * (1.0 - nu**2))
                k_plate, h_plate = k * cfg.slab.support_factor, t1
            ell = en.plate_radius_of_stiffness(D, k_plate)
            b = en.westergaard_equivalent_radius(cfg.slab.pad_length, cfg.slab.pad_width, h_plate)
            F = ld.seat_loads
            own = en.westergaard_interior_moment(F[ld.eval_seat], ell, b, nu)
            nx, ny = self.slab_neighbour_moments(ell)
            mxx, myy = own + nx, own + ny
            out.update(ell=ell, m_xx=mxx, m_yy=myy)
            if cfg.slab.plate == "composite":
                ss_rb = en.fibre_stress(mxx, zr2_u, 0.0, E2, EI_u)
                ss_pb = en.fibre_stress(mxx, zr1_u, t2s, E1, EI_u)
                sl_rb = en.fibre_stress(myy, zr2_u, 0.0, E2, EI_u)
                sl_pb = en.fibre_stress(myy, zr1_u, t2s, E1, EI_u)
            else:
                ss_rb = sl_rb = np.zeros_like(t1)
                ss_pb, sl_pb = 6.0 * mxx / t1**2, 6.0 * myy / t1**2
        else:
            ss_rb = ss_pb = sl_rb = sl_pb = np.zeros_like(t1)
        # --- lateral beam (docs/static_method.md, §1 lateral model)
        if cfg.lateral.enabled:
            bw = {"seat_spacing": cfg.rail.seat_spacing, "beam_length": L_s, "fixed": cfg.lateral.fixed_width}[
                cfg.lateral.effective_width
            ]
            bw = np.broadcast_to(np.asarray(bw, dtype=float), t1.shape)
            EI_in = EI_u
            EI_out = np.where(single, EI_in, E2 * np.maximum(t2s, 1e-9) ** 3 / 12.0)
            half_out = np.where(single, w1 / 2.0, w2 / 2.0)
            if np.any(w1 < sg):
                raise SlabtrackInputError("design.w1", f"panel width must be at least the rail-seat spacing {sg:g} m")
            if np.any(half_out < w1 / 2.0):
                raise SlabtrackInputError("design.w2", "roadbed width must not be smaller than the panel width")
            M_load, M_c = en.lateral_beam_moments(ld.F_max / bw, k, EI_in, EI_out, sg / 2.0, w1 / 2.0, half_out)
            out.update(M_lat_load=M_load, M_lat_centre=M_c)
            lb_rb = en.fibre_stress(M_load, zr2_u, 0.0, E2, EI_in)
            lb_pb = en.fibre_stress(M_load, zr1_u, t2s, E1, EI_in)
            lb_pt = en.fibre_stress(M_c, zr1_u, h, E1, EI_in)
        else:
            lb_rb = lb_pb = lb_pt = np.zeros_like(t1)
        sig = {
            "roadbed_bottom_longitudinal": np.maximum(sb_rb, ss_rb),
            "panel_bottom_longitudinal": np.maximum(sb_pb, ss_pb),
            "panel_top_longitudinal": sb_pt,
            "roadbed_bottom_lateral": np.maximum(lb_rb, sl_rb),
            "panel_bottom_lateral": np.maximum(lb_pb, sl_pb),
            "panel_top_lateral": lb_pt,
        }
        sigT = self.temperature_stresses(t1, t2s, w1, w2, EI_u, z_na_u if full else None)
        f_panel = self.f1
        if cfg.strength.panel_size_effect:
            f_panel = en.size_effect_flexural_strength(self.f1, t1)
        F = cfg.fatigue
        for name in sig:
            f = self.f2 if name.startswith("roadbed") else f_panel
            f = np.broadcast_to(np.asarray(f, dtype=float), t1.shape)
            sT = np.maximum(sigT[name], 0.0)
            s_max = np.maximum(sig[name], 0.0) + sT
            if F.rule == "goodman":
                f_lim = en.goodman_fatigue_limit(f, sT, F.a, F.b, F.c)
            else:
                f_lim = F.constant * f
            sf = en.safety_factor(f_lim, s_max, SF_CAP)
            if name.startswith("roadbed"):
                sf = np.where(single, SF_CAP, sf)
            out[f"sigma_{name}"] = sig[name]
            out[f"sigmaT_{name}"] = sT
            out[f"flim_{name}"] = f_lim
            out[f"sf_{name}"] = sf
        tmin = cfg.panel_min_thickness
        out["sf_panel_min_thickness"] = np.minimum(t1 / tmin, SF_CAP) if tmin > 0 else np.full(t1.shape, SF_CAP)
        return out

    def temperature_stresses(self, t1, t2, w1, w2, EI_u, z_na_u) -> dict[str, Array]:
        """Tensile temperature stress on each checked fibre (docs/static_method.md, §1 temperature), with the gradient sign that puts
        that fibre in tension: positive gradient (top warmer) for bottom fibres, negative for top fibres."""
        T = self.cfg.temperature
        nu, k = self.nu, self.cfg.bed_modulus
        zero = np.zeros_like(t1)
        res = {n: zero for n in CHECK_NAMES[:6]}
        if T.acts_on == "none":
            return res
        if T.load == "gradient":
            gp, gn = T.positive_gradient, T.negative_gradient
        else:
            gp, gn = T.positive_difference, T.negative_difference
        if T.acts_on == "composite":
            if T.load == "difference":  # a difference ΔT over the full depth h is a gradient ΔT/h
                gp, gn = gp / (t1 + t2), gn / (t1 + t2)
            if z_na_u is None:
                raise SlabtrackInputError("static.temperature.acts_on", "'composite' needs bond = 'full'")
            h = t1 + t2
            ell = en.plate_radius_of_stiffness(EI_u / (1 - nu**2), k)
            for d in ("longitudinal", "lateral"):
                fac = 1.0
                if T.model == "bradbury":  # Bradbury factor relative to the restrained plate
                    Cl = en.bradbury_coefficient(en.bradbury_lambda(T.panel_length, ell))
                    Cw = en.bradbury_coefficient(en.bradbury_lambda(w1, ell))
                    main, cross = (Cl, Cw) if d == "longitudinal" else (Cw, Cl)
                    fac = (main + nu * cross) / (1.0 + nu)
                for fibre, z, E in (("roadbed_bottom", 0.0, self.E2), ("panel_bottom", t2, self.E1), ("panel_top", h, self.E1)):
                    s_pos = en.composite_restrained_temperature_stress(E, T.alpha_T, gp, z_na_u, z, nu)
                    s_neg = en.composite_restrained_temperature_stress(E, T.alpha_T, -gn, z_na_u, z, nu)
                    res[f"{fibre}_{d}"] = np.maximum(np.maximum(s_pos, s_neg), 0.0) * fac
            return res
        layers = []
        if T.acts_on in ("panel", "panel_and_roadbed"):
            layers.append(("panel", self.E1, t1, T.panel_length, w1))
        if T.acts_on in ("roadbed", "panel_and_roadbed"):
            layers.append(("roadbed", self.E2, t2, T.roadbed_length, w2))
        ell_c = en.plate_radius_of_stiffness(EI_u / (1 - nu**2), k)
        for name, E, t, length, width in layers:
            tt = np.maximum(t, 1e-6)
            if T.bradbury_stiffness == "composite":
                ell = ell_c
            else:
                ell = en.plate_radius_of_stiffness(E * tt**3 / (12 * (1 - nu**2)), k)
            for d in ("longitudinal", "lateral"):
                res[f"{name}_bottom_{d}"] = np.where(t > 0, self._temperature(E, t, length, width, ell, d, gp), 0.0)
                if name == "panel":
                    res[f"panel_top_{d}"] = self._temperature(E, t, length, width, ell, d, gn)
        return res

    def co2(self, t1: ArrayLike, t2: ArrayLike, w1: ArrayLike = 2.6, w2: ArrayLike = 3.2) -> Array:
        """Paper Eq. 1, kg CO2 per metre."""
        from slabtrack.codes.co2 import concrete_co2_per_m

        return np.asarray(concrete_co2_per_m(self.alpha_c, self.c1, w1, t1, self.c2, w2, t2))

    def min_sf(self, t1: ArrayLike, t2: ArrayLike, w1: ArrayLike = 2.6, w2: ArrayLike = 3.2) -> Array:
        """The smallest SF over all checks (pass iff ≥ 1)."""
        r = self.evaluate(t1, t2, w1, w2)
        return np.min(np.stack([r[f"sf_{n}"] for n in CHECK_NAMES]), axis=0)

"""Paper §5.3 studies of the reinforced-concrete model: Table 9 and Figs. 13–17 (CSV + PNG).

Library functions (used by ``slabtrack rc studies`` and the reproduction report):

* :func:`table9` → list of :class:`Table9Row` (stiffness per metre of the Table 5 panels);
* :func:`cover_study` → :class:`CoverStudy` (Figs. 13–14: steel stress and crack width vs cover);
* :func:`ratio_study` → :class:`RatioStudy` (Figs. 15–16: vs steel ratio for several spacings);
* :func:`min_steel_study` → dict restraint → list of :class:`MinSteelResult` (Fig. 17);
* :func:`plot_fig13` … :func:`plot_fig17` → matplotlib ``Figure`` (Agg canvas, no pyplot state);
* :func:`write_studies` (config, out_dir, moment_per_m) → list of written paths.

The bending moment is an input per metre; by default the paper's maximum lateral moment
9.72 kNm/m (Fig. 10, labelled as the paper's value) is used for every cover, class and steel
configuration (paper §5.3 reuses the c = 20 mm moment for all covers; reusing it for all steel
configurations and states is an [assumption], docs/rc_model.md, Model and equations).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from slabtrack import paper
from slabtrack.config import SlabtrackConfig
from slabtrack.io.atomic import write_text_atomic
from slabtrack.io.figures import save_png
from slabtrack.io.results import provenance
from slabtrack.io.tables import write_csv
from slabtrack.rc.check import evaluate
from slabtrack.rc.fatigue import swt_max_stress_limit
from slabtrack.rc.materials import panel_materials
from slabtrack.rc.min_steel import MinSteelResult, min_steel_search, steel_ratio
from slabtrack.rc.section import PanelGeometry, section_stiffness

# --------------------------------------------------------------------------------------------------
# Table 9
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Table9Row:
    panel_class: str
    t1_m: float
    EI_state1: float  #: N·m²/m, short term
    EI_state2_short: float
    EI_state2_long: float
    ratio_short: float
    ratio_long: float
    paper_ratio_short: float | None
    paper_ratio_long: float | None
    phi_creep: float
    eps_cs: float
    h0_m: float


def table9(config: SlabtrackConfig) -> list[Table9Row]:
    """Bending stiffness per metre of the panels in ``config.rc.study_classes`` (class → t1; paper
    Table 5) with the reinforcement of ``config.design`` (c = 20 mm, φ20/140 by default)."""
    rows = []
    for name, t1 in config.rc.study_classes.items():
        config.materials.concrete_class(name, field="rc.study_classes")
        s = section_stiffness(config, name, t1)
        paper_ratios = paper.TABLE9.get(name, (None, None))
        rows.append(
            Table9Row(
                name, float(t1), s.EI_state1, s.EI_state2_short, s.EI_state2_long, s.ratio_short, s.ratio_long,
                paper_ratios[0], paper_ratios[1], s.phi_creep, s.eps_cs, s.h0,
            )
        )
    return rows


# --------------------------------------------------------------------------------------------------
# Figs. 13–14: cover
# --------------------------------------------------------------------------------------------------

#: (key, label, state, term, restraint) of paper Fig. 13 (a)–(d); Fig. 14 uses the last three.
FIG13_CASES = (
    ("state1_short_none", "(a) State I, short term, no restraint", "I", "short", "none"),
    ("state2_short_none", "(b) State II, short term, no restraint", "II", "short", "none"),
    ("state2_long_none", "(c) State II, long term, no restraint", "II", "long", "none"),
    ("state2_long_full", "(d) State II, long term, full restraint", "II", "long", "full"),
)
FIG14_CASES = FIG13_CASES[1:]


def _grid(start: float, stop: float, step: float) -> np.ndarray:
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    return start + step * np.arange(n)


@dataclass(frozen=True)
class CoverStudy:
    covers: np.ndarray  #: m
    classes: tuple[str, ...]
    thicknesses: tuple[float, ...]
    steel_stress: dict[str, np.ndarray]  #: case → (n_class, n_cover), Pa
    crack_width: dict[str, np.ndarray]  #: case → (n_class, n_cover), m
    moment_per_m: float
    yield_stress: float
    crack_width_limit: float


def cover_study(config: SlabtrackConfig, moment_per_m: float | None = None) -> CoverStudy:
    """Maximum steel stress and crack width against cover for the Table 5 panels (Figs. 13–14).

    Covers that do not fit the bars (c + φ ≥ t1/2) are NaN."""
    rc = config.rc
    M = float(rc.moment_per_m if moment_per_m is None else moment_per_m)
    covers = _grid(*rc.cover_range)
    r = config.design.reinforcement
    names = tuple(rc.study_classes)
    sig = {k: np.full((len(names), covers.size), np.nan) for k, *_ in FIG13_CASES}
    wk = {k: np.full((len(names), covers.size), np.nan) for k, *_ in FIG13_CASES}
    for i, name in enumerate(names):
        config.materials.concrete_class(name, field="rc.study_classes")
        t1 = float(rc.study_classes[name])
        mat = panel_materials(config, name, t1)
        geom = PanelGeometry(t1, covers, r.bar_diameter, r.spacing, rc.bar_layer)
        fits = (geom.d1 < t1 / 2) & (covers < t1 / 2)
        for key, _label, state, term, restraint in FIG13_CASES:
            res = evaluate(geom, mat, rc, M, restraint, term, state)
            sig[key][i] = np.where(fits, res.sigma_s_max, np.nan)
            wk[key][i] = np.where(fits, res.w, np.nan)
    steel = config.materials.steel
    return CoverStudy(covers, names, tuple(float(rc.study_classes[n]) for n in names), sig, wk, M, steel.f_yk, rc.crack_width_limit)


# --------------------------------------------------------------------------------------------------
# Figs. 15–16: steel ratio
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RatioStudy:
    panel_class: str
    t1: float
    spacings: np.ndarray  #: m
    bar_diameters: np.ndarray  #: m
    steel_ratio: np.ndarray  #: (n_spacing, n_phi)
    steel_stress: dict[str, np.ndarray]  #: restraint → (n_spacing, n_phi), Pa
    crack_width: dict[str, np.ndarray]  #: restraint → (n_spacing, n_phi), m
    fatigue_stress_line: float  #: σ_max at which the fatigue check is just met (pulsating), Pa
    crack_width_limit: float
    moment_per_m: float


def fatigue_max_stress_line(config: SlabtrackConfig) -> float:
    """Maximum steel stress of a pulsating cycle that just meets the configured fatigue check
    (Fig. 15 horizontal line): √2 k_tot f_u/2 for SWT, Δσ limit/γ_F,fat for the EC2 checks."""
    rc, steel = config.rc, config.materials.steel
    if rc.fatigue_check == "swt":
        return swt_max_stress_limit(steel.f_u, rc.fatigue_k_tot, rc.fatigue_limit_ratio)
    if rc.fatigue_check == "ec2_6_8_4":
        return rc.fatigue_delta_sigma_Rsk / rc.fatigue_gamma_s_fat / rc.fatigue_gamma_F_fat
    return rc.fatigue_simplified_range


def ratio_study(config: SlabtrackConfig, moment_per_m: float | None = None) -> RatioStudy:
    """Steel stress and crack width against steel ratio for ``rc.fig15_spacings`` (bar diameter swept),
    State II long term, no and full restraint; panel class and t1 of ``config.design`` (C25/30)."""
    rc = config.rc
    M = float(rc.moment_per_m if moment_per_m is None else moment_per_m)
    design = config.design
    t1 = float(design.t1)
    phis = _grid(*rc.fig15_bar_diameters)
    s = np.asarray(rc.fig15_spacings, dtype=float)
    geom = PanelGeometry(t1, design.reinforcement.cover, phis[None, :], s[:, None], rc.bar_layer)
    fits = (geom.d1 < t1 / 2) & (s[:, None] > phis[None, :])
    mat = panel_materials(config)
    sig, wk = {}, {}
    for restraint in ("none", "full"):
        res = evaluate(geom, mat, rc, M, restraint, "long", "II")
        sig[restraint] = np.where(fits, res.sigma_s_max, np.nan)
        wk[restraint] = np.where(fits, res.w, np.nan)
    rho = np.broadcast_to(steel_ratio(phis[None, :], s[:, None], t1, rc.steel_ratio_layers), fits.shape)
    return RatioStudy(
        design.panel_class, t1, s, phis, rho, sig, wk, fatigue_max_stress_line(config), rc.crack_width_limit, M
    )


# --------------------------------------------------------------------------------------------------
# Fig. 17
# --------------------------------------------------------------------------------------------------


def min_steel_study(config: SlabtrackConfig, moment_per_m: float | None = None) -> dict[str, list[MinSteelResult]]:
    """Fig. 17: minimum steel and CO2 per panel against bar diameter, no and full restraint."""
    return {r: min_steel_search(config, moment_per_m, r) for r in ("none", "full")}


# --------------------------------------------------------------------------------------------------
# Plots (object-oriented matplotlib with the Agg canvas: no global backend or pyplot state)
# --------------------------------------------------------------------------------------------------


def _figure(ncols: int, nrows: int = 1, width: float = 4.0, height: float = 3.2, axes=None):
    """A new figure of ``nrows`` × ``ncols`` panels, or the given ``axes`` (as many) and their figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if axes is not None:
        axes = np.ravel(np.asarray(axes, dtype=object))
        if axes.size != nrows * ncols:
            raise ValueError(f"axes: {nrows * ncols} axes needed (one per panel), got {axes.size}")
        return axes[0].figure, axes

    fig = Figure(figsize=(width * ncols, height * nrows))
    fig.subplots_adjust(left=0.08, right=0.92, bottom=0.17, top=0.82, wspace=0.45)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    return fig, axes


def _label(ax, title: str, xlabel: str, ylabel: str) -> None:
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def _titled(fig, axes, title: str):
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return fig


def _moment_label(M: float, config: SlabtrackConfig | None) -> str:

    tag = " (paper's max. lateral moment)" if abs(M - paper.FIG10_MAX_MOMENT_LATERAL_NM_PER_M) < 1e-9 else ""
    return f"M = {M / 1e3:.2f} kNm/m{tag}"


def _plot_cover(study: CoverStudy, cases, values: dict, scale: float, ylabel: str, title: str,
                config: SlabtrackConfig | None, labels, limit: float | None = None, strip: int = 0, axes=None):
    """Figs. 13–14: one panel per case, one line per class against the cover (mm)."""
    fig, axes = _figure(len(cases), axes=axes)
    for ax, (key, label, *_rest) in zip(axes, cases, strict=True):
        for i in range(len(study.classes)):
            ax.plot(study.covers * 1e3, values[key][i] * scale, label=labels[i])
        if limit is not None:
            ax.axhline(limit * scale, color="k", ls="--", lw=1, label="limit")
        _label(ax, label[strip:], "concrete cover c [mm]", ylabel)
    return _titled(fig, axes, f"{title}, {_moment_label(study.moment_per_m, config)}")


def plot_fig13(study: CoverStudy, config: SlabtrackConfig | None = None, *, axes=None):
    """Paper Fig. 13: maximum steel stress against cover, four cases.

    ``axes``: the panels to draw into (e.g. ``plt.subplots(1, 4)[1]`` in a notebook), else a new
    figure; returns the figure (``axes[0].figure``), never writes a file or switches the backend."""
    labels = [f"{name}, t1 = {study.thicknesses[i] * 100:.0f} cm" for i, name in enumerate(study.classes)]
    return _plot_cover(study, FIG13_CASES, study.steel_stress, 1e-6, "max. steel stress [MPa]",
                       "Fig. 13 reproduction: steel stress vs cover", config, labels, axes=axes)


def plot_fig14(study: CoverStudy, config: SlabtrackConfig | None = None, *, axes=None):
    """Paper Fig. 14: crack width against cover, with the 0.3 mm limit.

    ``axes``: the panels to draw into (e.g. ``plt.subplots(1, 3)[1]`` in a notebook), else a new
    figure; returns the figure (``axes[0].figure``), never writes a file or switches the backend."""
    return _plot_cover(study, FIG14_CASES, study.crack_width, 1e3, "crack width w [mm]",
                       "Fig. 14 reproduction: crack width vs cover", config, list(study.classes),
                       limit=study.crack_width_limit, strip=4, axes=axes)


def _plot_ratio(study: RatioStudy, data: dict, line: float, ylabel: str, scale: float, title: str,
                config: SlabtrackConfig | None, axes=None):
    fig, axes = _figure(2, axes=axes)
    for ax, restraint in zip(axes, ("none", "full"), strict=True):
        styles = ("-", "--", ":", "-.")
        for k, s in enumerate(study.spacings):
            ax.plot(study.steel_ratio[k] * 100, data[restraint][k] * scale, ls=styles[k % 4], label=f"s = {s * 1e3:.0f} mm")
        ax.axhline(line * scale, color="k", ls="--", lw=1, label="limit")
        top = np.nanmax(data[restraint]) * scale
        ax.set_ylim(0, max(min(top, 2.5 * line * scale), line * scale) * 1.1)
        _label(ax, f"({'a' if restraint == 'none' else 'b'}) {'no' if restraint == 'none' else 'full'} restraint",
               "steel ratio [%]", ylabel)
    return _titled(fig, axes, f"{title}, {study.panel_class} long term, {_moment_label(study.moment_per_m, config)}")


def plot_fig15(study: RatioStudy, config: SlabtrackConfig | None = None, *, axes=None):
    """Paper Fig. 15: steel stress against steel ratio, fatigue line.

    ``axes``: the panels to draw into (e.g. ``plt.subplots(1, 2)[1]`` in a notebook), else a new
    figure; returns the figure (``axes[0].figure``), never writes a file or switches the backend."""
    return _plot_ratio(study, study.steel_stress, study.fatigue_stress_line, "steel stress [MPa]", 1e-6, "Fig. 15 reproduction", config, axes=axes)


def plot_fig16(study: RatioStudy, config: SlabtrackConfig | None = None, *, axes=None):
    """Paper Fig. 16: crack width against steel ratio, 0.3 mm line.

    ``axes``: the panels to draw into (e.g. ``plt.subplots(1, 2)[1]`` in a notebook), else a new
    figure; returns the figure (``axes[0].figure``), never writes a file or switches the backend."""
    return _plot_ratio(study, study.crack_width, study.crack_width_limit, "crack width [mm]", 1e3, "Fig. 16 reproduction", config, axes=axes)


def plot_fig17(results: dict[str, list[MinSteelResult]], config: SlabtrackConfig | None = None, *, axes=None):
    """Paper Fig. 17: minimum steel mass and CO2 per panel against bar diameter, with φ20/140.

    ``axes``: the panels to draw into (e.g. ``plt.subplots(1, 2)[1]`` in a notebook), else a new
    figure; returns the figure (``axes[0].figure``), never writes a file or switches the backend."""
    fig, axes = _figure(2, axes=axes)
    for ax, restraint in zip(axes, ("none", "full"), strict=True):
        rows = results[restraint]
        phi = np.array([r.bar_diameter_m for r in rows]) * 1e3
        mass = np.array([np.nan if r.steel_kg_per_panel is None else r.steel_kg_per_panel for r in rows])
        ax.plot(phi, mass, "o-", label="minimum steel")
        ax.axhline(rows[0].reference_steel_kg_per_panel, color="k", ls="--", lw=1, label="φ20/140")
        for p, m, r in zip(phi, mass, rows, strict=True):
            if np.isfinite(m):
                ax.annotate(r.governing.replace("_", " "), (p, m), fontsize=6, textcoords="offset points", xytext=(2, 4))
        ax.set_xlabel("bar diameter φ [mm]")
        ax.set_ylabel("steel per panel [kg]")
        ax.set_title(f"({'a' if restraint == 'none' else 'b'}) {'no' if restraint == 'none' else 'full'} restraint", fontsize=9)
        ax.grid(True, alpha=0.3)
        alpha = config.materials.steel.alpha_s if config is not None else 0.548
        sec = ax.secondary_yaxis("right", functions=(lambda m, a=alpha: m * a, lambda c, a=alpha: c / a))
        sec.set_ylabel("CO2 per panel [kg]")
    axes[0].legend(fontsize=7)
    M = results["none"][0].moment_Nm_per_m if results["none"] else float("nan")
    fig.suptitle(f"Fig. 17 reproduction: minimum steel per panel, {_moment_label(M, config)}", fontsize=10)
    return fig


# --------------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------------


def write_studies(config: SlabtrackConfig, out_dir: str | Path, moment_per_m: float | None = None, plots: bool = True) -> list[Path]:
    """Compute Table 9 and Figs. 13–17 and write CSV (+ PNG) files and a provenance JSON to ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    M = float(config.rc.moment_per_m if moment_per_m is None else moment_per_m)
    paths: list[Path] = []

    t9 = table9(config)
    paths.append(write_csv(out / "table9.csv", list(asdict(t9[0]).keys()), [list(asdict(r).values()) for r in t9]))

    cs = cover_study(config, M)
    rows13 = [
        (float(c), name, key, float(cs.steel_stress[key][i, j]), float(cs.crack_width[key][i, j]))
        for key, *_ in FIG13_CASES
        for i, name in enumerate(cs.classes)
        for j, c in enumerate(cs.covers)
    ]
    paths.append(write_csv(out / "fig13_steel_stress_vs_cover.csv", ["cover_m", "panel_class", "case", "steel_stress_Pa", "crack_width_m"], [r for r in rows13]))
    paths.append(
        write_csv(
            out / "fig14_crack_width_vs_cover.csv",
            ["cover_m", "panel_class", "case", "crack_width_m", "crack_width_limit_m"],
            [(r[0], r[1], r[2], r[4], cs.crack_width_limit) for r in rows13 if r[2] != "state1_short_none"],
        )
    )

    rs = ratio_study(config, M)
    rows15 = [
        (restraint, float(s), float(phi), float(rs.steel_ratio[k, j]), float(rs.steel_stress[restraint][k, j]), float(rs.crack_width[restraint][k, j]))
        for restraint in ("none", "full")
        for k, s in enumerate(rs.spacings)
        for j, phi in enumerate(rs.bar_diameters)
    ]
    paths.append(
        write_csv(
            out / "fig15_steel_stress_vs_ratio.csv",
            ["restraint", "spacing_m", "bar_diameter_m", "steel_ratio", "steel_stress_Pa", "fatigue_stress_line_Pa"],
            [(*r[:5], rs.fatigue_stress_line) for r in rows15],
        )
    )
    paths.append(
        write_csv(
            out / "fig16_crack_width_vs_ratio.csv",
            ["restraint", "spacing_m", "bar_diameter_m", "steel_ratio", "crack_width_m", "crack_width_limit_m"],
            [(*r[:4], r[5], rs.crack_width_limit) for r in rows15],
        )
    )

    ms = min_steel_study(config, M)
    fields = list(MinSteelResult.__dataclass_fields__)
    paths.append(write_csv(out / "fig17_min_steel.csv", fields, [list(r.to_dict().values()) for k in ("none", "full") for r in ms[k]]))

    if plots:
        for name, fig in (
            ("fig13_steel_stress_vs_cover.png", plot_fig13(cs, config)),
            ("fig14_crack_width_vs_cover.png", plot_fig14(cs, config)),
            ("fig15_steel_stress_vs_ratio.png", plot_fig15(rs, config)),
            ("fig16_crack_width_vs_ratio.png", plot_fig16(rs, config)),
            ("fig17_min_steel.png", plot_fig17(ms, config)),
        ):
            paths.append(save_png(fig, out / name, tight=False))

    meta = provenance(inputs={"rc": config.rc, "design": config.design, "materials": config.materials}, moment_per_m=M)
    paths.append(write_text_atomic(out / "rc_studies_provenance.json", json.dumps(meta, indent=1)))
    return paths

"""CLI commands of the track model and its modal analysis: ``modes`` and ``receptance``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from slabtrack.cli.common import (
    ConfigOption,
    ElementSizeOption,
    FmaxOption,
    JsonOption,
    JsonSummaryOption,
    ModelOption,
    OutOverwriteOption,
    PanelClassOption,
    T1Option,
    T2Option,
    check_cache_dir,
    check_finite,
    check_model,
    check_output_dir,
    check_run_inputs,
    claim_run_output,
    config_from_options,
    conflict,
    console,
    design_overrides,
    emit,
    emit_json,
    progress_bar,
)
from slabtrack.errors import SlabtrackInputError


def _build_model(cfg: Any, model: str, regression: bool = False) -> Any:
    """The TrackModel of ``cfg``: the 2D beam variant, the 3D model, or the 2D regression track."""
    if regression:
        from slabtrack.fe.track2d import build_regression_track2d

        return build_regression_track2d()
    if model == "2d":
        from slabtrack.fe.track2d import build_track2d

        return build_track2d(cfg)
    if model == "3d":
        h = cfg.track.mesh.element_size
        panel_len = cfg.track.layout.seat_spacing * cfg.track.layout.seats_per_panel
        if h > min(cfg.design.w1, panel_len):
            raise SlabtrackInputError(
                "track.mesh.element_size", f"{h} m is larger than the panel ({cfg.design.w1} × {panel_len} m)"
            )
        from slabtrack.fe.track3d import build_track3d

        return build_track3d(cfg)
    raise SlabtrackInputError("--model", f"must be 2d or 3d, got {model!r}")


def _config(config: Path | None, panel_class, t1, t2, element_size, fmax) -> Any:
    cfg = config_from_options(config, **design_overrides(panel_class, t1, t2, element_size), modal={"fmax": fmax})
    check_run_inputs(cfg, None, cache=False)
    return cfg


def _regression_conflicts(regression: bool, model: str | None, **given: Any) -> None:
    """The regression track is fixed: options that describe another track cannot go with it."""
    check_model(model)
    if not regression:
        return
    if model is not None and model.lower() == "3d":
        raise conflict("--regression", "--model 3d", "the regression track is a 2D model")
    for flag, value in given.items():
        if value is not None:
            raise conflict("--regression", flag, "the regression track is fixed")


def _solve(cfg: Any, model: Any, show: bool = True) -> Any:
    from slabtrack.modal import modal_basis

    check_cache_dir(cfg)
    with progress_bar("modal basis (real modes)", None) as advance:
        return modal_basis(model, cfg.modal, cache=True, progress=advance)


def modes_cmd(
    config: ConfigOption = None,
    panel_class: PanelClassOption = None, t1: T1Option = None, t2: T2Option = None,
    element_size: ElementSizeOption = None,
    fmax: FmaxOption = None,
    model: ModelOption = None,
    regression: Annotated[bool, typer.Option("--regression", help="Use the 2D regression track of docs/verification.md.")] = False,
    json_out: JsonOption = False,
) -> int:
    """Complex modal basis of the track below fmax (cached): counts, frequencies, damping ratios.

    Model: simulation.model, 3d unless --model or the config says 2d. The 3d basis of the paper's track
    takes a few minutes and ≈ 7.5 GiB on a 2-core machine (2 min 20 s idle), once: it is cached (see
    slabtrack cache). --model 2d needs about a minute."""
    t0 = time.perf_counter()
    _regression_conflicts(regression, model, **{"--element-size": element_size, "--panel-class": panel_class,
                                                "--t1": t1, "--t2": t2})
    check_finite("--fmax", fmax, unit="Hz")
    cfg = _config(config, panel_class, t1, t2, element_size, fmax)
    model = "2d" if regression else (model or cfg.simulation.model)
    track = _build_model(cfg, model.lower(), regression)
    basis = _solve(cfg, track)
    f = basis.frequencies_hz
    out = {
        "n_dofs": int(track.n_dofs),
        "n_modes": int(basis.n_modes),
        "frequencies_hz": [float(v) for v in f[:50]],
        "damping_ratios": [float(v) for v in basis.damping_ratios[:50]],
        "wall_time_s": time.perf_counter() - t0,
        "cache_hit": bool(basis.meta.get("cache_hit", False)),
        "n_real_modes": int(basis.meta.get("n_real", 0)),
        "n_eigenvalues_below_fmax": int(basis.meta.get("n_eigenvalues_below_fmax", 2 * basis.n_modes)),
        "model": "2d-regression" if regression else model.lower(),
    }
    if json_out:
        emit_json(out)
    else:
        console.print(
            f"{out['model']} model: {out['n_dofs']} DOFs, {out['n_real_modes']} real modes, "
            f"{out['n_modes']} complex modes (pairs stored once) below {cfg.modal.fmax:g} Hz "
            f"({'cached' if out['cache_hit'] else 'computed'}, {out['wall_time_s']:.1f} s)"
        )
        for i, (fr, z) in enumerate(zip(f[:10], basis.damping_ratios[:10], strict=False)):
            console.print(f"  mode {i + 1:3d}: |λ|/2π = {fr:8.2f} Hz, ζ = {z:.4f}")
    return 0

def receptance_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder for receptance.csv and receptance.png.")],
    config: ConfigOption = None,
    model: ModelOption = None,
    regression: Annotated[bool, typer.Option("--regression", help="Use the 2D regression track of docs/verification.md.")] = False,
    x: Annotated[list[float] | None, typer.Option("--x", help="Response point(s) on rail 0, m (repeatable).")] = None,
    x_force: Annotated[float | None, typer.Option("--x-force", help="Force point, m (default: each --x, point FRF).")] = None,
    f_min: Annotated[float, typer.Option("--f-min", show_default=False, help="Lowest frequency, Hz (default 10 Hz).")] = 10.0,
    f_max: Annotated[float, typer.Option("--f-max", show_default=False, help="Highest frequency, Hz (default 1500 Hz).")] = 1500.0,
    n_freq: Annotated[int, typer.Option("--n-freq", help="Number of log-spaced frequencies.")] = 200,
    direct: Annotated[bool | None, typer.Option(
        "--direct/--no-direct", show_default=False,
        help="Also solve (K − ω²M + iωC)⁻¹ directly (default: on for 2d, off for 3d, where each frequency "
             "is one sparse complex LU of the whole shell track: over 10 min on the coarse 0.22 m mesh).")] = None,
    element_size: ElementSizeOption = None,
    fmax: FmaxOption = None,
    json_out: JsonSummaryOption = False,
    overwrite: OutOverwriteOption = False,
) -> int:
    """Rail point/transfer receptances by complex modal superposition (and direct solve): CSV + PNG.

    Model: simulation.model, 3d unless --model or the config says 2d. On 3d the modal basis takes a few
    minutes and ≈ 7.5 GiB once (cached); the direct solve, one sparse complex LU of the whole track per
    frequency, is therefore off on 3d unless --direct is given. For a quick look: --model 2d."""
    from slabtrack.io.results import provenance, to_json
    from slabtrack.modal.receptance import receptance_direct, receptance_modal, write_receptance

    _regression_conflicts(regression, model, **{"--element-size": element_size})
    check_finite("--f-min", f_min, positive=True, unit="Hz")
    check_finite("--f-max", f_max, maximum=1e6, unit="Hz")
    if not f_max > f_min:
        raise SlabtrackInputError("--f-max", f"must be > --f-min ({f_min:g} Hz), got {f_max:g} Hz")
    if n_freq < 2 or n_freq > 100_000:
        raise SlabtrackInputError("--n-freq", f"must be between 2 and 100000, got {n_freq}")
    check_finite("--fmax", fmax, unit="Hz")
    check_finite("--x-force", x_force, unit="m")
    for xv in x or []:
        check_finite("--x", xv, unit="m")
    cfg = _config(config, None, None, None, element_size, fmax)
    model = "2d" if regression else (model or cfg.simulation.model)
    direct = model.lower() == "2d" if direct is None else direct  # a 3d LU per frequency takes minutes
    check_output_dir(out, "--out")
    claim_run_output(out, "receptance", cfg, overwrite=overwrite, model=model, regression=regression, x=x,
                     x_force=x_force, f_min_hz=f_min, f_max_hz=f_max, n_freq=n_freq, direct=direct)
    track = _build_model(cfg, model.lower(), regression)
    rail = track.rails[0]
    if not x:
        mid = 0.5 * (rail.x[0] + rail.x[-1])
        l = cfg.track.layout.seat_spacing
        seat = (np.floor(mid / l) + 0.5) * l
        x = [float(seat), float(seat + 0.5 * l)]
    for xv in [*x, *([x_force] if x_force is not None else [])]:
        if not rail.x[0] <= xv <= rail.x[-1]:
            raise SlabtrackInputError("--x", f"{xv} m is outside the rail ({rail.x[0]:g}–{rail.x[-1]:g} m)")
    basis = _solve(cfg, track)
    freqs = np.geomspace(f_min, f_max, n_freq)
    curves = {}
    for xv in x:
        xf = xv if x_force is None else x_force
        tag = f"x{xv:g}" if x_force is None else f"x{xv:g}_f{xf:g}"
        curves[f"modal_{tag}"] = receptance_modal(basis, xv, xf, freqs)
        if direct:
            curves[f"direct_{tag}"] = receptance_direct(track, xv, xf, freqs)
    header = "slabtrack rail receptance (m/N)\n" + to_json(
        provenance({"model": "2d-regression" if regression else model, "x": x, "x_force": x_force,
                    "fmax": cfg.modal.fmax, "config": cfg.model_dump()})
    )
    csv_path, png_path = write_receptance(out, freqs, curves, title=f"rail receptance ({model})", header=header)
    summary = {"csv": str(csv_path), "png": str(png_path), "n_modes": basis.n_modes, "curves": list(curves)}
    emit(summary, json_out, f"receptance written to {csv_path} and {png_path}")
    return 0


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("modes")(modes_cmd)
    app.command("receptance")(receptance_cmd)

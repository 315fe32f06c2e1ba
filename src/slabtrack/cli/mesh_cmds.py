"""CLI commands: mesh and VTK export (``export-vtk``)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from slabtrack.cli.common import (
    ConfigOption,
    ElementSizeOption,
    JsonSummaryOption,
    OutOverwriteOption,
    PanelClassOption,
    T1Option,
    T2Option,
    check_run_inputs,
    claim_run_output,
    config_from_options,
    design_overrides,
    emit,
    progress_bar,
)
from slabtrack.errors import SlabtrackInputError


def _parse_modes(text: str | None) -> list[int]:
    if not text:
        return []
    try:
        modes = sorted({int(v) for v in text.replace(" ", "").split(",") if v})
    except ValueError:
        raise SlabtrackInputError("--modes", f"must be a comma-separated list of mode numbers, got {text!r}") from None
    if not modes or modes[0] < 1:
        raise SlabtrackInputError("--modes", f"mode numbers start at 1, got {text!r}")
    if modes[-1] > 500:
        raise SlabtrackInputError("--modes", "at most mode 500 can be exported")
    return modes


def lowest_real_modes(K, M, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` lowest undamped modes (frequencies in Hz, shapes (n, k)) by shift-invert Lanczos at
    a small negative shift, on the modal engineer's factorisation (``modal.real.ShiftFactor``)."""
    import scipy.sparse.linalg as sla

    from slabtrack.modal.real import ShiftFactor

    d = K.diagonal() / np.maximum(M.diagonal(), 1e-300)
    sigma = -1e-3 * float(np.median(d[d > 0]))
    fac = ShiftFactor(K, M, sigma)
    vals, vecs = sla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", OPinv=fac.operator())
    order = np.argsort(vals)
    return np.sqrt(np.maximum(vals[order], 0.0)) / (2 * np.pi), vecs[:, order]


def export_vtk_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder for track_mesh.vtu (and track_modes.vtu).")],
    config: ConfigOption = None,
    element_size: ElementSizeOption = None,
    panel_class: PanelClassOption = None, t1: T1Option = None, t2: T2Option = None,
    modes: Annotated[str | None, typer.Option("--modes", help="Mode numbers to export, e.g. 1,2,3.")] = None,
    json_out: JsonSummaryOption = False,
    overwrite: OutOverwriteOption = False,
) -> int:
    """Write the 3D track mesh (and chosen undamped mode shapes) as .vtu files for ParaView."""
    from slabtrack.fe.track3d import build_track3d
    from slabtrack.io import vtk

    t0 = time.perf_counter()
    wanted = _parse_modes(modes)
    if element_size is not None and not element_size > 0:
        raise SlabtrackInputError("track.mesh.element_size", f"must be > 0 m, got {element_size:g} m")
    cfg = config_from_options(config, **design_overrides(panel_class, t1, t2, element_size))
    check_run_inputs(cfg, out, cache=False)
    claim_run_output(out, "export-vtk", cfg, overwrite=overwrite, modes=wanted)
    with progress_bar("export-vtk: building the 3D track model", None):
        model = build_track3d(cfg)
    files = [str(vtk.write_mesh(out / "track_mesh.vtu", model))]
    summary: dict = {"n_dofs": int(model.n_dofs), "files": files}
    if wanted:
        freqs, shapes = lowest_real_modes(model.K, model.M, max(wanted))
        idx = np.array(wanted) - 1
        files.append(str(vtk.write_modes(out / "track_modes.vtu", model, shapes[:, idx],
                                         labels=[str(m) for m in wanted])))
        summary["modes"] = wanted
        summary["frequencies_hz"] = [float(f) for f in freqs[idx]]
    summary["wall_time_s"] = time.perf_counter() - t0
    emit(summary, json_out, f"3D track: {model.n_dofs} DOFs; wrote {', '.join(files)}",
         *(f"  mode {m}: {f:.2f} Hz" for m, f in zip(summary.get("modes", []), summary.get("frequencies_hz", []),
                                                     strict=True)))
    return 0


def register(app: typer.Typer) -> None:
    """Add this module's commands to ``app``."""
    app.command("export-vtk")(export_vtk_cmd)

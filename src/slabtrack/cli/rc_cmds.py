"""CLI commands: ``slabtrack rc …`` — the reinforced-concrete panel model (Eurocode 2).

Parse options → build a validated config → call :mod:`slabtrack.rc` → print or emit JSON.  No
physics here.  Moments are per metre width, N·m/m; the default is the paper's maximum lateral
moment 9.72 kNm/m.
"""

from __future__ import annotations

import math
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any

import typer

from slabtrack.cli.common import (
    DEFAULTS,
    ConfigOption,
    JsonOption,
    OutOverwriteOption,
    PanelClassOption,
    T1Option,
    check_output_dir,
    claim_run_output,
    conflict,
    console,
    emit,
    emit_json,
    progress_bar,
)
from slabtrack.cli.exit_codes import EXIT_CHECK_FAILED, EXIT_OK
from slabtrack.config import SlabtrackConfig, load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.types import PANEL_STATES
from slabtrack.units import kNm

#: |moment| accepted, N·m/m (as the hard limit of ``rc.moment_per_m``).
MAX_MOMENT = 1e7
#: Usual |moment| per metre of a slab-track panel, N·m/m (the typical range of ``rc.moment_per_m`` is
#: ±100 kNm/m; below 100 N·m/m the number was most likely meant in kNm/m: the paper's is 9.72 kNm/m).
MIN_USUAL_MOMENT = 100.0
MAX_USUAL_MOMENT = 1e5


class RestraintOpt(StrEnum):
    none = "none"
    full = "full"


class TermOpt(StrEnum):
    short = "short"
    long = "long"


class StateOpt(StrEnum):
    auto = "auto"
    I = "I"  # noqa: E741
    II = "II"


_R = DEFAULTS.design.reinforcement
#: Options shared by the ``rc`` subcommands (the ones shared with other commands are in cli/common.py).
CoverOption = Annotated[float | None, typer.Option("--cover", help=f"Concrete cover to the outer bars, m (default: design.reinforcement.cover, {_R.cover:g} m).")]
BarDiameterOption = Annotated[float | None, typer.Option("--bar-diameter", help=f"Bar diameter, m (default: design.reinforcement.bar_diameter, {_R.bar_diameter:g} m).")]
SpacingOption = Annotated[float | None, typer.Option("--spacing", help=f"Bar spacing, m (default: design.reinforcement.spacing, {_R.spacing:g} m).")]
RestraintOption = Annotated[RestraintOpt, typer.Option("--restraint", help="External restraint bound.")]
TermOption = Annotated[TermOpt, typer.Option("--term", help="Short- or long-term (creep, shrinkage, k_t).")]
StateOption = Annotated[StateOpt, typer.Option("--state", help="auto (cracks if f_ctm,fl is reached), I or II.")]
OutOption = Annotated[Path, typer.Option(
    "--out", show_default=False, help="Output directory for CSV and PNG files (default: ./rc_studies).")]
NoPlotsOption = Annotated[bool, typer.Option("--no-plots", help="Write the CSV files only.")]
MomentOption = Annotated[float | None, typer.Option(
    "--moment", help="Bending moment per metre width, N·m/m (SI; default: rc.moment_per_m, 9720 N·m/m, the paper's "
    "maximum lateral moment).")]
MomentKNmOption = Annotated[float | None, typer.Option(
    "--moment-kNm", help="The same moment in kNm/m (e.g. 9.72); give --moment or --moment-kNm.")]



def _config(
    config: Path | None,
    panel_class: str | None = None,
    t1: float | None = None,
    cover: float | None = None,
    bar_diameter: float | None = None,
    spacing: float | None = None,
) -> SlabtrackConfig:
    design: dict[str, Any] = {k: v for k, v in (("panel_class", panel_class), ("t1", t1)) if v is not None}
    reinf = {k: v for k, v in (("cover", cover), ("bar_diameter", bar_diameter), ("spacing", spacing)) if v is not None}
    if reinf:
        design["reinforcement"] = reinf
    cfg = load_config(config, {"design": design} if design else None)
    cfg.materials.concrete_class(cfg.design.panel_class, field="design.panel_class")
    from slabtrack.rc.section import PanelGeometry

    PanelGeometry.from_design(cfg.design, cfg.rc.bar_layer)
    return cfg


def _moment(value: float | None, cfg: SlabtrackConfig, value_knm: float | None = None) -> float:
    """The moment of ``--moment`` (N·m/m), ``--moment-kNm`` (kNm/m) or ``rc.moment_per_m`` (N·m/m), in
    N·m/m, checked.  A number plausible only in the other unit is refused where out of range and warned
    about (held back until the input is accepted) where in range, naming what was probably meant."""
    if value is not None and value_knm is not None:
        raise conflict("--moment", "--moment-kNm", "give the moment once, in N·m/m or in kNm/m")
    if value_knm is not None:
        field, unit, scale, given = "--moment-kNm", "kNm/m", kNm, value_knm
    else:
        field, unit, scale = ("--moment", "N·m/m", 1.0) if value is not None else ("rc.moment_per_m", "N·m/m", 1.0)
        given = cfg.rc.moment_per_m if value is None else value
    if not math.isfinite(given):
        raise SlabtrackInputError(field, f"must be a finite number of {unit}, got {given!r}")
    M = given * scale
    other_scale = 1.0 if scale == kNm else kNm  # the number read in the other unit, N·m/m
    if MIN_USUAL_MOMENT <= abs(given * other_scale) <= MAX_USUAL_MOMENT:
        meant = {"--moment-kNm": f"--moment {given:g}", "--moment": f"--moment-kNm {given:g}",
                 "rc.moment_per_m": f"rc.moment_per_m = {given * kNm:g}"}[field]
        hint = f"; did you mean {meant} ({given * other_scale:g} N·m/m)?"
    else:
        hint = ""
    if abs(M) > MAX_MOMENT:
        raise SlabtrackInputError(field, f"must be within ±{MAX_MOMENT / scale:g} {unit}, got {given:g} {unit}{hint}")
    if 0 < abs(M) < MIN_USUAL_MOMENT or abs(M) > MAX_USUAL_MOMENT:
        from slabtrack.config.base import warn_input

        side, bound = ("below", MIN_USUAL_MOMENT) if abs(M) < MIN_USUAL_MOMENT else ("above", MAX_USUAL_MOMENT)
        warn_input(field, f"|{given:g}| {unit} is {side} the usual {bound / scale:g} {unit}"
                   + (hint or "; check the value and unit"))
    return float(M)


def stiffness_cmd(
    panel_class: PanelClassOption = None, t1: T1Option = None,
    cover: CoverOption = None, bar_diameter: BarDiameterOption = None, spacing: SpacingOption = None,
    config: ConfigOption = None,
    json_out: JsonOption = False,
) -> None:
    """Bending stiffness per metre, State I and State II short/long term (paper Table 9)."""
    from slabtrack.rc.section import section_stiffness

    cfg = _config(config, panel_class, t1, cover, bar_diameter, spacing)
    s = section_stiffness(cfg)
    out = {
        "panel_class": s.panel_class,
        "t1_m": s.t1,
        "EI_state1_Nm2_per_m": s.EI_state1,
        "EI_state2_short_Nm2_per_m": s.EI_state2_short,
        "EI_state2_long_Nm2_per_m": s.EI_state2_long,
        "ratio_short": s.ratio_short,
        "ratio_long": s.ratio_long,
        "EI_state1_long_Nm2_per_m": s.EI_state1_long,
        "phi_creep": s.phi_creep,
        "eps_cs": s.eps_cs,
        "h0_m": s.h0,
        "E_c_Pa": s.E_c,
        "E_c_eff_long_Pa": s.E_c_eff_long,
        "beta_short": s.beta_short,
        "beta_long": s.beta_long,
        "units": "every key carries its unit (EI in N·m²/m); ratios are fractions of EI_state1 (short term)",
    }
    emit(out, json_out,
         f"[bold]{s.panel_class}, t1 = {s.t1:.3f} m[/bold]  (φ(∞,t0) = {s.phi_creep:.4f}, ε_cs = {s.eps_cs:.4e}, "
         f"h0 = {s.h0 * 1e3:.1f} mm)",
         f"  EI State I            {s.EI_state1 / 1e6:8.3f} MN·m²/m",
         f"  EI State II short     {s.EI_state2_short / 1e6:8.3f} MN·m²/m  ({s.ratio_short * 100:.1f} %)",
         f"  EI State II long      {s.EI_state2_long / 1e6:8.3f} MN·m²/m  ({s.ratio_long * 100:.1f} %)")


def check_cmd(
    panel_class: PanelClassOption = None, t1: T1Option = None,
    moment: MomentOption = None, moment_knm: MomentKNmOption = None,
    restraint: RestraintOption = RestraintOpt.none,
    term: TermOption = TermOpt.long,
    state: StateOption = StateOpt.auto,
    cover: CoverOption = None, bar_diameter: BarDiameterOption = None, spacing: SpacingOption = None,
    config: ConfigOption = None,
    json_out: JsonOption = False,
) -> int:
    """Steel stress, crack width, restraint and fatigue of the panel for one moment per metre.

    Exits 0 if every check passes, 1 if one fails (the verdict is printed, also with --json)."""
    from slabtrack.rc.check import check_panel

    cfg = _config(config, panel_class, t1, cover, bar_diameter, spacing)
    r = check_panel(cfg, _moment(moment, cfg, moment_knm), restraint.value, term.value, state.value)
    code = EXIT_OK if r.passed else EXIT_CHECK_FAILED
    if json_out:
        emit_json(r.to_dict())
        return code
    verdict = "[green]passed[/green]" if r.passed else "[red]failed[/red]"
    console.print(
        f"[bold]{r.panel_class}, t1 = {r.t1_m:.3f} m, M = {r.moment_Nm_per_m / 1e3:.2f} kNm/m, "
        f"{'no' if r.restraint == 'none' else 'full'} restraint, {r.term} term[/bold]: State {r.state}, {verdict}"
    )
    console.print(f"  steel stress         {r.steel_stress_Pa / 1e6:8.2f} MPa (f_yk {r.yield_stress_Pa / 1e6:.0f})")
    console.print(f"  crack width          {r.crack_width_m * 1e3:8.4f} mm (limit {r.crack_width_limit_m * 1e3:.2f})")
    console.print(f"  cracks over l_res    {'-' if r.n_cracks is None else r.n_cracks}")
    console.print(
        f"  fatigue ({r.fatigue_method})     {r.fatigue_equivalent_stress_Pa / 1e6:8.2f} MPa (limit {r.fatigue_limit_Pa / 1e6:.1f})"
    )
    return code


def min_steel_cmd(
    panel_class: PanelClassOption = None, t1: T1Option = None,
    moment: MomentOption = None, moment_knm: MomentKNmOption = None,
    restraint: RestraintOption = RestraintOpt.none,
    cover: CoverOption = None,
    config: ConfigOption = None,
    json_out: JsonOption = False,
) -> None:
    """Minimum steel per panel and its CO2 for each bar diameter (paper Fig. 17)."""
    from slabtrack.rc.min_steel import min_steel_search

    cfg = _config(config, panel_class, t1, cover)
    rows = min_steel_search(cfg, _moment(moment, cfg, moment_knm), restraint.value)
    if json_out:
        emit_json([r.to_dict() for r in rows])
        return
    ref = rows[0]
    console.print(
        f"[bold]Minimum steel, {'no' if restraint.value == 'none' else 'full'} restraint, M = {rows[0].moment_Nm_per_m / 1e3:.2f} kNm/m[/bold] "
        f"(φ20/140: {ref.reference_steel_kg_per_panel:.1f} kg, {ref.reference_co2_kg_per_panel:.1f} kg CO2 per panel)"
    )
    for r in rows:
        if r.max_spacing_m is None:
            console.print(f"  φ{r.bar_diameter_m * 1e3:4.0f}: no spacing passes ({r.governing})")
        else:
            console.print(
                f"  φ{r.bar_diameter_m * 1e3:4.0f}/{r.max_spacing_m * 1e3:4.0f}: {r.steel_kg_per_panel:7.1f} kg, "
                f"{r.co2_kg_per_panel:6.1f} kg CO2, governed by {r.governing}"
            )


def equivalent_cmd(
    panel_class: PanelClassOption = None, t1: T1Option = None,
    config: ConfigOption = None,
    json_out: JsonOption = False,
) -> None:
    """Equivalent homogeneous panel (E, t) for the dynamic model: uncracked, cracked short/long term."""
    from slabtrack.rc.equivalent import equivalent_panel_properties

    cfg = _config(config, panel_class, t1)
    rows = [equivalent_panel_properties(cfg, s) for s in PANEL_STATES]
    if json_out:
        emit_json({r.state: {"E_Pa": r.E, "t_m": r.t, "density_kg_per_m3": r.density, "EI_Nm2_per_m": r.EI_per_m}
                   for r in rows})
        return
    for r in rows:
        console.print(f"  {r.state:14s} E = {r.E / 1e9:6.2f} GPa, t = {r.t:.4f} m, ρ = {r.density:.0f} kg/m³")


def studies_cmd(
    out: OutOption = Path("rc_studies"),
    moment: MomentOption = None, moment_knm: MomentKNmOption = None,
    no_plots: NoPlotsOption = False,
    config: ConfigOption = None,
    json_out: JsonOption = False,
    overwrite: OutOverwriteOption = False,
) -> None:
    """Table 9 and Figs. 13–17 of the paper as CSV + PNG."""
    from slabtrack.rc.parametric import write_studies

    cfg = _config(config)
    m = _moment(moment, cfg, moment_knm)
    check_output_dir(out, "--out")
    claim_run_output(out, "rc studies", cfg, overwrite=overwrite, moment_Nm_per_m=m, plots=not no_plots)
    with progress_bar("rc studies: Table 9 and Figs 13–17", None):
        paths = write_studies(cfg, out, m, plots=not no_plots)
    if json_out:
        emit_json({"files": [str(p) for p in paths]})
        return
    for p in paths:
        console.print(f"  wrote {p}")


def register(app: typer.Typer) -> None:
    """Add the ``rc`` sub-app and its commands to the root app."""
    rc_app = typer.Typer(
        help="Reinforced-concrete panel (Eurocode 2): cracked stiffness, steel stress, crack width, restraint, "
        "fatigue, minimum steel and its CO2 (paper §4, §5.3).",
        no_args_is_help=True,
    )
    rc_app.command("stiffness")(stiffness_cmd)
    rc_app.command("check")(check_cmd)
    rc_app.command("min-steel")(min_steel_cmd)
    rc_app.command("equivalent")(equivalent_cmd)
    rc_app.command("studies")(studies_cmd)
    app.add_typer(rc_app, name="rc")

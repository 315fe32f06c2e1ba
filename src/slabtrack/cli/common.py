"""Helpers shared by the CLI command modules: JSON output, config loading from options, up-front checks of
output paths and option combinations, progress on stderr, and the options that several commands share
(``Annotated`` aliases: a command declares ``config: ConfigOption = None``; the flag, its help and its
type are written once here).

Errors name the field one way per source: a CLI option that is not a config field by the flag as typed
(``--realisations``), a value checked by the config schema by its dotted path (``design.t1``)."""

from __future__ import annotations

import json
import math
import os
import re
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from slabtrack.cli.out_rule import (  # noqa: F401 — the --out rule, named here with the other shared options
    OutOverwriteOption,
    OutputClaim,
    begin_output,
    claim_run_output,
    read_output_record,
    record_text,
    reset_claim,
    set_claim,
)
from slabtrack.config import SlabtrackConfig, load_config
from slabtrack.config.base import flush_warnings, set_quiet, warn_input
from slabtrack.errors import NumericalCheckError, SlabtrackInputError
from slabtrack.io.results import finite_json_data, plain_data
from slabtrack.types import PANEL_STATES, TRACK_CLASSES
from slabtrack.units import kmh_to_ms, ms_to_kmh

#: Human-readable output goes to stdout; progress and diagnostics to stderr so that --json stays clean.
console = Console()
err_console = Console(stderr=True)

_state: dict[str, Any] = {"quiet": False}


def set_cli_quiet(quiet: bool) -> None:
    """``slabtrack --quiet``: no warnings and no progress on stderr (errors are always printed)."""
    _state["quiet"] = bool(quiet)
    _state.pop("cache_dir", None)  # set at the start of every command: nothing left from an earlier one
    reset_claim()
    set_quiet(quiet)


def is_quiet() -> bool:
    return _state["quiet"]


def note_args(args: list[str]) -> None:
    """The command line as typed (the entry point records it), so that an option with an alias is
    named in messages the way the user spelt it (:func:`as_typed`)."""
    _state["args"] = list(args)


def as_typed(main: str, *aliases: str) -> str:
    """``main``, or the alias of it that the command line used (``--speed`` for ``--speed-kmh``)."""
    for arg in _state.get("args", ()):
        for alias in aliases:
            if arg == alias or arg.startswith(alias + "="):
                return alias
    return main


# ---------------------------------------------------------------------------------- shared options
#: The built-in config, whose values the help texts name as the defaults (one home: the config schema).
DEFAULTS = _D = SlabtrackConfig()
ConfigOption = Annotated[Path | None, typer.Option(
    "--config", help="TOML configuration file (see docs/config_reference.md; default: the paper's case).")]
JsonOption = Annotated[bool, typer.Option("--json", help="Print the result as JSON.")]
JsonSummaryOption = Annotated[bool, typer.Option("--json", help="Print a JSON summary.")]
PanelClassOption = Annotated[str | None, typer.Option(
    "--panel-class", help=f"Panel concrete class, e.g. C40/50 (default: design.panel_class, {_D.design.panel_class}).")]
T1Option = Annotated[float | None, typer.Option("--t1", help=f"Panel thickness, m (default: design.t1, {_D.design.t1:g} m).")]
T2Option = Annotated[float | None, typer.Option("--t2", help=f"Roadbed thickness, m (default: design.t2, {_D.design.t2:g} m).")]
ElementSizeOption = Annotated[float | None, typer.Option(
    "--element-size", help=f"Shell element size, m (default: track.mesh.element_size, {_D.track.mesh.element_size:g} m).")]
FmaxOption = Annotated[float | None, typer.Option(
    "--fmax", help=f"Cutoff of the complex modes, Hz (default: modal.fmax, {_D.modal.fmax:g} Hz).")]
TrackClassOption = Annotated[str | None, typer.Option(
    "--track-class", help=f"Track class A–E (EN 13848-6; default: irregularity.track_class, {_D.irregularity.track_class}).")]
SpeedOption = Annotated[float | None, typer.Option(
    "--speed-kmh", "--speed",
    help=f"Vehicle speed, km/h (--speed: the same; default: simulation.speed, {ms_to_kmh(_D.simulation.speed):.6g} km/h).")]
SeedOption = Annotated[int | None, typer.Option(
    "--seed", help=f"Seed of the irregularity realisation, an integer (default: simulation.seed, {_D.simulation.seed}).")]
PanelStateOption = Annotated[str, typer.Option("--panel-state", help="uncracked, cracked_short or cracked_long.")]
#: The one default track model of the dynamic commands and the API: ``simulation.model`` of the config,
#: 3d (the paper's reference model) unless the config says 2d.
MODEL_HELP = (f"Track model: 3d or 2d (default: simulation.model, {_D.simulation.model} — 3d is the paper's shell "
              "model, 2d quick beams).")
ModelOption = Annotated[str | None, typer.Option("--model", help=MODEL_HELP)]

#: Largest speed accepted at the CLI, km/h (the config's hard limit is 200 m/s = 720 km/h).
MAX_SPEED_KMH = 720.0
#: Below this a speed in km/h is more likely a speed in m/s (a warning says so), km/h.
LOW_SPEED_KMH = 30.0
#: Fastest usual speed in m/s (as the typical range of ``simulation.speed``, 400 km/h): a number given
#: with the unit-less alias ``--speed`` up to this is plausible in m/s too, and a warning names the unit.
MAX_USUAL_SPEED_M_S = 111.2


def design_overrides(panel_class: str | None = None, t1: float | None = None, t2: float | None = None,
                     element_size: float | None = None) -> dict[str, dict[str, Any] | None]:
    """The ``design`` and ``track.mesh`` overrides of the shared design options, as keyword arguments of
    :func:`config_from_options` (options not given are left out)."""
    return {"design": {"panel_class": panel_class, "t1": t1, "t2": t2},
            "track": {"mesh": {"element_size": element_size}} if element_size is not None else None}


def passage_overrides(track_class: str | None = None, speed: float | None = None, seed: int | None = None, *,
                      normalise_class: bool = True) -> dict[str, dict[str, Any]]:
    """The ``simulation`` and ``irregularity`` overrides of the shared passage options, checked: the
    track class (A–E), the speed (km/h here, m/s in the config) and the seed."""
    cls = None if track_class is None else check_track_class(track_class, normalise=normalise_class)
    v = None if speed is None else check_speed_kmh(speed)
    return {"simulation": {"speed": v, "seed": check_seed(seed)}, "irregularity": {"track_class": cls}}


def check_run_inputs(cfg: SlabtrackConfig, out: Path | None, *, cache: bool = True) -> None:
    """The checks every analysis command makes before any work: the panel class exists, ``--out`` is a
    writable folder and (``cache``) the modal cache folder is writable."""
    cfg.materials.concrete_class(cfg.design.panel_class, field="design.panel_class")
    check_output_dir(out, "--out")
    if cache:
        check_cache_dir(cfg)


def check_classes_configured(cfg: SlabtrackConfig, classes: list[str], flag: str) -> None:
    """Every track class a command runs has an SD in ``irregularity.class_sd`` (when the config gives
    that table): checked before any work, not when the class's first passage starts."""
    table = cfg.irregularity.class_sd
    missing = [c for c in classes if table is not None and c not in table]
    if missing:
        raise SlabtrackInputError(flag, f"class {missing[0]} has no value in irregularity.class_sd (given for "
                                  f"{', '.join(sorted(table or {}))})")


def check_speed_kmh(v: float, flag: str | None = None) -> float:
    """A speed option in km/h: finite, > 0 and ≤ ``MAX_SPEED_KMH``; returned in m/s.  Below
    ``LOW_SPEED_KMH`` a held-back warning asks whether m/s was meant, and so it does for the alias
    ``--speed`` (its name gives no unit) up to ``MAX_USUAL_SPEED_M_S``."""
    flag = flag or as_typed("--speed-kmh", "--speed")
    if not (math.isfinite(v) and v > 0):
        raise SlabtrackInputError(flag, f"must be a finite speed > 0 km/h, got {v}")
    if v > MAX_SPEED_KMH:
        raise SlabtrackInputError(flag, f"must be ≤ {MAX_SPEED_KMH:g} km/h, got {v:g}")
    if v < LOW_SPEED_KMH:
        warn_input(flag, f"{v:g} km/h is below {LOW_SPEED_KMH:g} km/h; did you mean {ms_to_kmh(v):.6g} km/h "
                   f"({v:g} m/s)?")
    elif flag in ("--speed", "--speeds") and v <= MAX_USUAL_SPEED_M_S:
        warn_input(flag, f"{v:g} is read as km/h ({kmh_to_ms(v):.4g} m/s); if m/s was meant, that is "
                   f"{flag}-kmh {ms_to_kmh(v):.6g} (write {flag}-kmh to name the unit)")
    return kmh_to_ms(v)


def speed_kmh(v_m_s: float) -> float:
    """A speed in m/s as km/h for output, rounded to 1e-6 km/h so that 250 km/h prints as 250."""
    return round(ms_to_kmh(v_m_s), 6)


def check_seed(seed: int | None, flag: str = "--seed") -> int | None:
    """An irregularity seed: an integer NumPy accepts (0 … 2**32 − 1)."""
    if seed is not None and not 0 <= seed <= 2**32 - 1:
        raise SlabtrackInputError(flag, f"must be an integer between 0 and 2**32 - 1, got {seed}")
    return seed


def check_track_class(c: str, flag: str = "--track-class", *, normalise: bool = True) -> str:
    """A track class A–E; ``normalise`` accepts surrounding blanks and lower case."""
    if normalise:
        c = c.strip().upper()
    if c not in TRACK_CLASSES:
        raise SlabtrackInputError(flag, f"unknown track class {c!r} (expected {', '.join(TRACK_CLASSES)})")
    return c


def check_panel_state(s: str, flag: str = "--panel-state") -> str:
    if s not in PANEL_STATES:
        raise SlabtrackInputError(flag, f"must be one of {', '.join(PANEL_STATES)}, got {s!r}")
    return s


def check_model(m: str | None, flag: str = "--model") -> str | None:
    """A track model option, ``2d`` or ``3d`` (any case); ``None`` stays ``None``."""
    if m is None:
        return None
    if m.lower() not in ("2d", "3d"):
        raise SlabtrackInputError(flag, f"must be 2d or 3d, got {m!r}")
    return m.lower()


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one valid JSON document on stdout: a non-finite number becomes ``null`` with a
    ``<key>_reason`` beside it; a non-finite top-level value is a numerical-check error (exit 3)."""
    data = plain_data(obj)
    if isinstance(data, float) and not math.isfinite(data):
        raise NumericalCheckError("result", f"the result is not a finite number ({data})")
    if isinstance(data, list) and any(isinstance(v, float) and not math.isfinite(v) for v in data):
        raise NumericalCheckError("result", "the result list contains non-finite numbers")
    text = json.dumps(finite_json_data(data), indent=None, allow_nan=False)
    flush_warnings()
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def emit(result: Any, json_out: bool, *lines: str) -> None:
    """The end of a command: ``result`` as one JSON document with ``--json``, else the human-readable
    ``lines`` on stdout."""
    if json_out:
        emit_json(result)
        return
    for line in lines:
        console.print(line)


def config_from_options(config: Path | None, **overrides: dict[str, Any] | None) -> SlabtrackConfig:
    """Load ``config`` (or the defaults) and apply per-section overrides from CLI options.

    ``overrides`` maps a section name to a dict of the options the user gave (``None`` values, i.e.
    options not given, are dropped)."""
    changes: dict[str, Any] = {}
    for section, values in overrides.items():
        if not values:
            continue
        given = {k: v for k, v in values.items() if v is not None}
        if given:
            changes[section] = given
    return load_config(config, changes)


# ------------------------------------------------------------------------ field names as typed
#: Config fields set by a CLI option, named by that option in errors (the dotted path is for config
#: files).  Per command where one flag sets different fields.
OPTION_FIELDS: dict[str, str] = {
    "design.t1": "--t1", "design.t2": "--t2", "design.w1": "--w1", "design.w2": "--w2",
    "design.panel_class": "--panel-class", "design.reinforcement.cover": "--cover",
    "design.reinforcement.bar_diameter": "--bar-diameter", "design.reinforcement.spacing": "--spacing",
    "modal.fmax": "--fmax",
}
_PASSAGE_FIELDS = {"simulation.speed": "--speed", "simulation.seed": "--seed",
                   "irregularity.track_class": "--track-class"}
COMMAND_OPTION_FIELDS: dict[str, dict[str, str]] = {
    "thickness-study": {"stress.study_element_size": "--element-size"},
    "simulate": {**_PASSAGE_FIELDS, "simulation.model": "--model", "simulation.time_step": "--time-step",
                 "irregularity.file": "--irregularity"},
    "stress": {**_PASSAGE_FIELDS, "track.mesh.element_size": "--element-size"},
    **{cmd: {"track.mesh.element_size": "--element-size"} for cmd in ("modes", "receptance", "export-vtk")},
}


def field_as_typed(field: str, args: list[str]) -> str:
    """The name of ``field`` as the user gave it: the option (``--t1``) if the command line set that
    config field through it, else the dotted path (the value came from the config file)."""
    command = next((a for a in args if not a.startswith("-")), "")
    flag = COMMAND_OPTION_FIELDS.get(command, {}).get(field) or OPTION_FIELDS.get(field)
    if flag is not None and any(a == flag or a.startswith(flag + "=") for a in args):
        return flag
    return field


_PARSE_WORDING = (("valid number", "must be a number"), ("valid integer", "must be an integer"),
                  ("valid boolean", "must be true or false"))


def option_parse_message(flag: str, message: str, args: list[str]) -> str:
    """The message of an option value the parser refused, in the user's terms (``must be a number, got
    'abc'``) instead of the parser's wording."""
    message = message.removeprefix("Value error, ").strip()
    choice = re.match(r"^(.*) is not one of (.*?)\.?$", message)
    if choice:
        return f"must be one of {choice.group(2)}, got {choice.group(1)}"
    for needle, text in _PARSE_WORDING:
        if needle in message:
            value = None
            for i, a in enumerate(args):
                if a == flag and i + 1 < len(args):
                    value = args[i + 1]
                elif a.startswith(flag + "="):
                    value = a[len(flag) + 1:]
            return text + (f", got {value!r}" if value is not None else "")
    return message


# ---------------------------------------------------------------------------------- option checks
def conflict(first: str, second: str, why: str = "") -> SlabtrackInputError:
    """The error of two options that cannot be combined (names both)."""
    return SlabtrackInputError(first, f"cannot be combined with {second}" + (f" ({why})" if why else ""))


def check_finite(flag: str, value: float | None, *, positive: bool = False, minimum: float | None = None,
                 maximum: float | None = None, unit: str = "") -> float | None:
    """A CLI number that is not a config field: finite, optionally > 0 and within [minimum, maximum]."""
    if value is None:
        return None
    u = f" {unit}" if unit else ""
    if not math.isfinite(value):
        raise SlabtrackInputError(flag, f"must be a finite number{' of ' + unit if unit else ''}, got {value}")
    if positive and not value > 0:
        raise SlabtrackInputError(flag, f"must be > 0{u}, got {value:g}")
    if minimum is not None and value < minimum:
        raise SlabtrackInputError(flag, f"must be ≥ {minimum:g}{u}, got {value:g}")
    if maximum is not None and value > maximum:
        raise SlabtrackInputError(flag, f"must be ≤ {maximum:g}{u}, got {value:g}")
    return float(value)


def check_count(flag: str, value: int, low: int, high: int, hint: str = "") -> int:
    """An integer option within [low, high]; above ``high`` the hint (e.g. ``pass --yes``) is named."""
    if value < low:
        raise SlabtrackInputError(flag, f"must be ≥ {low}, got {value}")
    if value > high:
        raise SlabtrackInputError(flag, f"must be ≤ {high}, got {value}" + (f"; {hint}" if hint else ""))
    return value


def _probe_writable_dir(path: Path, flag: str) -> None:
    """Create ``path`` (and missing parents) and a file in it, then remove what was created: the file
    system is left as it was, and an unwritable target fails before any work."""
    created: list[Path] = []
    p = path
    while not p.exists():
        created.append(p)
        if p.parent == p:
            break
        p = p.parent
    if p.exists() and not p.is_dir():
        raise SlabtrackInputError(flag, f"cannot create {path}: {p} is a file, not a folder")
    try:
        for d in reversed(created):
            d.mkdir()
        fd, probe = tempfile.mkstemp(prefix=".slabtrack-probe.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise SlabtrackInputError(flag, f"cannot write to {path}: {err.strerror or err}") from None
    finally:
        for d in created:
            try:
                d.rmdir()
            except OSError:
                pass


def check_output_dir(path: Path | str | None, flag: str = "--out") -> Path | None:
    """An output folder that exists as a folder or can be created, and is writable; checked up front
    (nothing is left behind by the check).  Whether it already holds another run's results is the
    claim's question: :func:`claim_run_output` (a command), :func:`claim_output_dir` (a study)."""
    return _writable_output_dir(path, flag)


def _writable_output_dir(path: Path | str | None, flag: str) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    if str(path).strip() == "":
        raise SlabtrackInputError(flag, "must name a folder")
    if p.exists() and not p.is_dir():
        raise SlabtrackInputError(flag, f"{p} exists and is not a folder")
    _probe_writable_dir(p, flag)
    return p


def claim_output_dir(path: Path | str, flag: str = "--out", *, plan: str | tuple[str, ...] | None, overwrite: bool = False,
                     append: bool = False, replaceable: bool = True, known_plan: bool = True) -> str:
    """The ``--out`` rule of ``study`` and ``reproduce`` (the other commands': :func:`claim_run_output`,
    cli/out_rule.py): a folder holding the runs of a study (``study.json``) belongs to that study, and
    one holding a command's results (its record) is refused unless ``--overwrite`` (moved aside when the
    work starts, never appended to).  A run of another plan (``plan``, :func:`slabtrack.study.spec.plan_fingerprint`;
    ``None``: a command that is no study) into it is refused with one line, unless ``--append`` (a
    declared extension: both kept, manifests merged) or ``--overwrite`` (the old folder moved aside in one
    atomic rename, never deleted).  Returns the mode for :func:`slabtrack.study.run_study` (``refuse``,
    ``append``, ``overwrite``).  ``known_plan=False``: the plan is made later (``reproduce``); the
    library applies the same rule then.  ``replaceable``: the command has ``--overwrite``/``--append``."""
    if overwrite and append:
        raise conflict("--overwrite", "--append", "one moves the folder's study aside, the other adds to it")
    mode = "overwrite" if overwrite else ("append" if append else "refuse")
    p = _writable_output_dir(path, flag)
    if p is None:
        return mode
    record = read_output_record(p)
    if record is not None:  # a command's results, not a study's: moved aside on --overwrite, never appended to
        if mode != "overwrite":
            raise SlabtrackInputError(flag, f"{p} holds {record_text(record)}; pass --overwrite to move it aside "
                                      "first, or choose another folder")
        set_claim(OutputClaim(p, move_aside=True, record=None))
        return mode
    if not known_plan or mode != "refuse":
        return mode
    from slabtrack.study.store import other_study

    doc = other_study(p, plan)
    if doc is not None:
        n = len(doc.get("runs") or [])
        if replaceable:
            raise SlabtrackInputError(flag, f"{p} holds the {n} runs of another study (a different plan); pass "
                                      "--append to add this study's runs to it, --overwrite to move it aside "
                                      "first, or choose another folder")
        raise SlabtrackInputError(flag, f"{p} holds the {n} runs of a study (study.json); choose another folder")
    return mode


def check_output_file(path: Path | str | None, flag: str) -> Path | None:
    """An output file whose folder is writable and that is not itself a folder."""
    if path is None:
        return None
    p = Path(path)
    if str(path).strip() == "" or p.name in ("", ".", ".."):
        raise SlabtrackInputError(flag, "must name a file")
    if p.is_dir():
        raise SlabtrackInputError(flag, f"{p} is a folder; name a file")
    if p.exists() and not os.access(p, os.W_OK):
        raise SlabtrackInputError(flag, f"{p} is not writable")
    _probe_writable_dir(p.parent if str(p.parent) else Path("."), flag)
    return p


def check_cache_dir(cfg: SlabtrackConfig) -> None:
    """``modal.cache_dir`` (or ``SLABTRACK_CACHE_DIR``) must be a writable folder: checked before the
    basis is computed rather than after."""
    from slabtrack.modal.cache import default_cache_dir

    target = Path(cfg.modal.cache_dir) if cfg.modal.cache_dir else default_cache_dir()
    field = "modal.cache_dir" if cfg.modal.cache_dir else "SLABTRACK_CACHE_DIR"
    if target.exists() and not target.is_dir():
        raise SlabtrackInputError(field, f"{target} exists and is not a folder")
    _probe_writable_dir(target, field)
    # an entry the cache would write over (modal-<key>.npz and its side files) that is a folder: the
    # basis would be computed and then fail to be stored
    for entry in target.glob("modal-*") if target.is_dir() else ():
        if entry.is_dir():
            raise SlabtrackInputError(field, f"{entry} is a folder where the modal cache keeps a file; "
                                      "remove it or choose another cache folder")
    _state["cache_dir"] = target  # named once the work starts, if it holds no basis yet


def _announce_cache() -> None:
    if _state.get("cache_dir") is not None:
        from slabtrack.cli.cache_cmds import announce_new_cache

        announce_new_cache(_state.pop("cache_dir"))


# ---------------------------------------------------------------------------------------- progress
def status(message: str) -> None:
    """One progress line on stderr (not with --quiet); the input is accepted by then, so the warnings
    held back during validation are printed first."""
    flush_warnings()
    begin_output()
    _announce_cache()
    if not is_quiet():
        sys.stderr.write(f"{message}\n")
        sys.stderr.flush()


@contextmanager
def progress_bar(description: str, total: int | None, enabled: bool = True) -> Iterator[Any]:
    """A rich progress bar on stderr; yields ``advance(n=1)``.  Disabled output (or --quiet) yields a
    no-op.  On a stderr that is not a terminal (a log, CI) it prints plain lines instead
    (:class:`slabtrack.cli.progress.LogProgress`): started, k/N with elapsed time and ETA at least every
    10 s, and "done in X s"."""
    flush_warnings()
    begin_output()
    _announce_cache()
    if not enabled or is_quiet():
        yield lambda n=1: None
        return
    if not sys.stderr.isatty():  # a log: k/N, elapsed and ETA at least every 10 s, then "done in" (cli.progress)
        from slabtrack.cli.progress import LogProgress

        log = LogProgress(description, total, write=lambda line: (sys.stderr.write(line + "\n"), sys.stderr.flush()))
        try:
            yield log.advance
        except BaseException:
            log.stop()
            raise
        log.close()
        return
    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    with Progress(*columns, console=err_console, transient=True) as prog:
        task = prog.add_task(description, total=total)
        yield lambda n=1: prog.advance(task, n)

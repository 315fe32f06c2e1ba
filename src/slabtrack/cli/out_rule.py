"""The ``--out`` rule of every command (docs/user_guide.md, "A results folder belongs to one run"): a
folder that already holds another run's results is refused with one line before any work, unless
``--overwrite``, which moves the old folder aside in one atomic rename
(:func:`slabtrack.study.store.move_aside`, never a deletion) — the rule of the study folders
(:func:`slabtrack.cli.common.claim_output_dir`), with the same helper.

"Another run's results" is decided here, once for every command:

- the runs of a study (a ``study.json`` listing runs);
- the record (:data:`OUTPUT_RECORD`) of another command, or of the same command with other inputs
  (:func:`inputs_fingerprint`); the same command with the same inputs writes the folder again (a rerun
  or a resume, e.g. ``design`` resuming its evaluation store);
- in a folder without a record (written before the record existed), a file this command writes
  (:data:`COMMAND_OUTPUTS`): an earlier run whose inputs are unknown.

The check changes nothing on disk; the claim is acted on when the work starts (the first progress
line, :func:`begin_output`), when every input has been accepted: only then is an old folder moved
aside and the record written."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer

from slabtrack.config import SlabtrackConfig
from slabtrack.config.base import flush_warnings, warn_input
from slabtrack.errors import SlabtrackInputError
from slabtrack.io.results import plain_data

#: The record a command writes into its ``--out`` (hidden, JSON): the command and its inputs' fingerprint.
OUTPUT_RECORD = ".slabtrack-output.json"
#: What each command writes into its ``--out`` (glob patterns), for folders written before the record.
COMMAND_OUTPUTS: dict[str, tuple[str, ...]] = {
    "simulate": ("passage.nc",),
    "contact-study": ("contact_study_*.csv", "fig8_contact_force.png"),
    "stress": ("stress_field.nc", "fig9_*.png", "fig10_*.png", "fig11_*.png", "vtk"),
    "thickness-study": ("thickness_study.*", "fig12_thickness_study.png"),
    "design": ("design.json", "design.csv", "design.html", "design.md", "evaluations"),
    "export-vtk": ("track_mesh.vtu", "track_modes.vtu"),
    "receptance": ("receptance.csv", "receptance.png"),
    "rc studies": ("table9.csv", "fig1[3-7]_*", "rc_studies_provenance.json"),
    "feasibility-map": ("fig6_feasibility_*",),
    "axle-load-study": ("fig7_axle_load_study.*",),
}
#: Config entries that say where or how a command works, not what it computes: not in the fingerprint.
NOT_INPUTS: dict[str, tuple[str, ...] | None] = {"study": None, "modal": ("cache_dir",)}

OutOverwriteOption = Annotated[bool, typer.Option(
    "--overwrite", help="--out holds another run's results: move that folder aside (renamed, never deleted) first.")]


@dataclass(frozen=True)
class OutputClaim:
    """A claimed ``--out``, acted on when the work starts: the folder moved aside (``move_aside``) and
    the ``record`` written (``None``: a study's folder, whose manifest the study writes)."""

    path: Path
    move_aside: bool
    record: dict[str, Any] | None


_pending: dict[str, OutputClaim] = {}


def reset_claim() -> None:
    """Forget a claim left by an earlier command of this process (each command starts clean)."""
    _pending.clear()


def set_claim(claim: OutputClaim) -> None:
    """Hold ``claim`` until the work starts (:func:`begin_output`)."""
    _pending["out"] = claim


def inputs_fingerprint(cfg: SlabtrackConfig, **options: Any) -> str:
    """The fingerprint of a command's inputs: 16 hex digits of the SHA-256 of the whole effective config
    (its key-neutral dump, as for the run keys, less :data:`NOT_INPUTS`) and of the command's own options
    that change what it writes (``options``, JSON-able values).

    Parameters
    ----------
    cfg
        The validated effective config (SI units, as everywhere inside).
    **options
        The command's own options, in the units of their names (``axle_load_kg``, ``speeds_kmh``).

    Returns
    -------
    str
        16 hexadecimal digits; equal inputs give equal fingerprints in any process and release whose
        config dump is unchanged (new fields are key-neutral at their defaults).
    """
    from slabtrack.study.spec import content_hash

    data = cfg.model_dump(mode="json")
    for section, fields in NOT_INPUTS.items():
        if fields is None:
            data.pop(section, None)
        else:
            for name in fields:
                data.get(section, {}).pop(name, None)
    return content_hash({"config": data, "options": plain_data(options)}, 16)


def read_output_record(folder: Path) -> dict[str, Any] | None:
    """The record of ``folder``, ``None`` if it has none; an unreadable record is a record of unknown
    command and inputs (it matches no run)."""
    path = Path(folder) / OUTPUT_RECORD
    if not path.exists():
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        doc = None
    return doc if isinstance(doc, dict) else {"command": None, "inputs": None}


def record_text(record: dict[str, Any]) -> str:
    """What a record says the folder holds, for an error line."""
    cmd = record.get("command")
    return f"the results of a `{cmd}` run" if cmd else "the results of an earlier run (its record is unreadable)"


def held_results(folder: Path, command: str, fingerprint: str) -> str | None:
    """What ``folder`` holds that is another run's results, as a phrase for the error line; ``None``
    if nothing (no folder, an empty or unrelated one, or this command's own run with these inputs)."""
    if not folder.is_dir():
        return None
    from slabtrack.study.store import read_manifest

    doc = read_manifest(folder)
    if doc is not None and doc.get("runs"):
        return f"the {len(doc['runs'])} runs of a study (study.json)"
    record = read_output_record(folder)
    if record is not None:
        if record.get("command") == command and record.get("inputs") == fingerprint:
            return None
        if record.get("command") == command:
            return f"the results of a `{command}` run with other inputs"
        return record_text(record)
    found = sorted(q.name for pattern in COMMAND_OUTPUTS.get(command, ()) for q in folder.glob(pattern))
    if found:
        return f"{found[0]} of an earlier `{command}` run whose inputs are not recorded"
    return None


def claim_run_output(out: Path | str | None, command: str, cfg: SlabtrackConfig, *, overwrite: bool = False,
                     flag: str = "--out", **options: Any) -> Path | None:
    """Claim ``out`` for one run of ``command``: the folder must be writable, and one that holds another
    run's results (:func:`held_results`) is refused unless ``overwrite``.

    Parameters
    ----------
    out
        The ``--out`` folder (``None``: the command writes no folder; nothing is checked).
    command
        The command as typed (``simulate``, ``rc studies``), recorded in the folder.
    cfg
        The validated effective config of the run.
    overwrite
        ``--overwrite``: a folder holding another run's results is moved aside when the work starts.
    flag
        The option named in errors.
    **options
        The command's own options that change what it writes (JSON-able), fingerprinted with ``cfg``.

    Returns
    -------
    Path or None
        The folder.  Nothing is changed on disk here (:func:`begin_output` acts on the claim).

    Raises
    ------
    SlabtrackInputError
        ``flag``: not a writable folder, or it holds another run's results and ``overwrite`` is off.
    """
    from slabtrack import __version__
    from slabtrack.cli.common import check_output_dir

    p = check_output_dir(out, flag)
    if p is None:
        return None
    fingerprint = inputs_fingerprint(cfg, **options)
    held = held_results(p, command, fingerprint)
    if held is not None and not overwrite:
        raise SlabtrackInputError(flag, f"{p} holds {held}; pass --overwrite to move it aside first, or "
                                  "choose another folder")
    record = {"command": command, "inputs": fingerprint, "slabtrack_version": __version__,
              "options": plain_data(options)}
    set_claim(OutputClaim(p, move_aside=held is not None, record=record))
    return p


def begin_output() -> None:
    """Act on the pending claim: the input is accepted and the work starts.  An old folder is moved aside
    (one atomic rename; a warning names where it went) and the record written (atomically)."""
    claim = _pending.pop("out", None)
    if claim is None:
        return
    if claim.move_aside and claim.path.exists():
        from slabtrack.study.store import move_aside

        aside = move_aside(claim.path)
        warn_input("--out", f"the earlier results in {claim.path} were moved to {aside}")
        flush_warnings()
    if claim.record is not None:
        from slabtrack.io.atomic import write_text_atomic

        claim.path.mkdir(parents=True, exist_ok=True)
        write_text_atomic(claim.path / OUTPUT_RECORD, json.dumps(claim.record, indent=1) + "\n")

"""CLI commands: ``reproduce`` (the paper reproduction report), ``study`` (parameter sweeps on Dask) and
``results`` (list a study's runs, export a summary CSV)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from slabtrack.cli.common import (
    JsonSummaryOption,
    check_cache_dir,
    check_classes_configured,
    check_output_file,
    claim_output_dir,
    conflict,
    console,
    emit_json,
    err_console,
    progress_bar,
    status,
)
from slabtrack.cli.exit_codes import EXIT_OK, EXIT_RUNS_FAILED
from slabtrack.config import load_config
from slabtrack.config.base import warn_input
from slabtrack.errors import SlabtrackInputError


class _Bar:
    """Connects ``run_study``'s ``on_start``/``progress`` callbacks to one rich progress bar."""

    def __init__(self, description: str, enabled: bool = True):
        self.description = description
        self.enabled = enabled
        self._cm: Any = None
        self._advance: Any = None

    def start(self, total: int) -> None:
        self.close()
        self._cm = progress_bar(self.description, total, enabled=self.enabled and total > 0)
        self._advance = self._cm.__enter__()

    def advance(self, n: int = 1) -> None:
        if self._advance is not None:
            self._advance(n)

    def close(self) -> None:
        if self._cm is not None:
            self._cm.__exit__(None, None, None)
            self._cm = None
            self._advance = None


def _check_free(out: Path, wait: bool) -> None:
    """Fail at once (before any progress output) if another process writes to ``out``."""
    from slabtrack.study.store import FolderLock

    holder = None if wait else FolderLock.holder(out)
    if holder is not None:
        who = f"PID {holder.get('pid', '?')} on {holder.get('host', '?')} since {holder.get('started', '?')}"
        raise SlabtrackInputError("--out", f"{out} is in use by another slabtrack process ({who}); "
                                  "wait for it to finish or pass --wait")


def _executor(serial: bool, scheduler: str | None) -> str | None:
    if serial and scheduler is not None:
        raise conflict("--serial", "--scheduler", "one runs in this process, the other on a cluster")
    if scheduler is not None:
        from slabtrack.study.executor import check_scheduler_address

        check_scheduler_address(scheduler)
    return "serial" if serial else None


#: Options shared by ``study`` and ``reproduce`` (the ones shared more widely are in cli/common.py).
SchedulerOption = Annotated[str | None, typer.Option("--scheduler", help="Address of an existing Dask scheduler.")]
SerialOption = Annotated[bool, typer.Option("--serial", help="Run in this process instead of on Dask.")]
WaitOption = Annotated[bool, typer.Option("--wait", help="If another process writes to --out, wait for it instead of failing.")]
OverwriteOption = Annotated[bool, typer.Option(
    "--overwrite", help="--out holds another study: move that folder aside (renamed, never deleted) and start afresh.")]
AppendOption = Annotated[bool, typer.Option(
    "--append", help="--out holds another study: add this study's runs to it (both kept, manifests merged).")]


def study_cmd(
    config: Annotated[Path, typer.Option("--config", help="TOML file with study.sweeps tables.")],
    out: Annotated[Path | None, typer.Option("--out", help="Output folder (default: study.output_dir).")] = None,
    scheduler: SchedulerOption = None,
    serial: SerialOption = False,
    allow_plugin_tasks: Annotated[bool, typer.Option(
        "--allow-plugin-tasks", help="Allow sweep tasks named 'package.module:function' (runs that code).")] = False,
    yes: Annotated[bool, typer.Option("--yes", help="Run a study larger than study.max_runs.")] = False,
    wait: WaitOption = False,
    overwrite: OverwriteOption = False,
    append: AppendOption = False,
    json_out: JsonSummaryOption = False,
) -> int:
    """Run the parameter sweeps of a config; completed runs are verified and skipped (resumable)."""
    from slabtrack.study import expand_study, run_config_study
    from slabtrack.study.spec import plan_fingerprints

    executor = _executor(serial, scheduler)
    cfg = load_config(config)
    runs = expand_study(cfg, allow_plugin_tasks=allow_plugin_tasks, confirm_large=yes)
    target = Path(out) if out is not None else Path(cfg.study.output_dir)
    existing = claim_output_dir(target, "--out", plan=plan_fingerprints(runs), overwrite=overwrite, append=append)
    if cfg.study.scheduler_address is not None and scheduler is None:
        from slabtrack.study.executor import check_scheduler_address

        check_scheduler_address(cfg.study.scheduler_address, "study.scheduler_address")
    if any(r.task in ("simulate", "stress") for r in runs):
        check_cache_dir(cfg)
    _check_free(target, wait)
    status(f"study: {len(runs)} runs into {target}")
    bar = _Bar(f"study ({len(runs)} runs)")
    try:
        res = run_config_study(
            cfg, target, scheduler_address=scheduler, executor=executor,
            progress=bar.advance, on_start=bar.start, allow_plugin_tasks=allow_plugin_tasks,
            confirm_large=yes, wait=wait, existing=existing,
        )
    finally:
        bar.close()
    summary = {
        "out_dir": str(res.out_dir),
        "n_runs": len(res.runs),
        "n_computed": len(res.computed),
        "n_skipped": len(res.skipped),
        "n_failed": len(res.failed),
        "failed": res.failed,
        "recomputed_corrupt": res.recomputed_corrupt,
        "bases_computed": res.bases_computed,
        "executor": res.executor,
        "wall_time_s": res.wall_time_s,
    }
    if json_out:
        emit_json(summary)
    else:
        console.print(
            f"{len(res.runs)} runs: {len(res.computed)} computed, {len(res.skipped)} already complete, "
            f"{len(res.failed)} failed — {res.wall_time_s:.1f} s on {res.executor}; results in {res.out_dir}"
        )
        for name, msg in res.failed.items():
            err_console.print(f"failed: {name}: {msg}")
    return EXIT_OK if res.ok else EXIT_RUNS_FAILED

def results_cmd(
    directory: Annotated[Path, typer.Argument(help="A study (or reproduce) output folder.", metavar="DIR")],
    csv: Annotated[Path | None, typer.Option("--csv", help="Write a summary table (one row per run) here.")] = None,
    strict: Annotated[bool, typer.Option("--strict", help="Exit 2 if any run file is corrupt.")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print the runs as a JSON list.")] = False,
    where: Annotated[list[str] | None, typer.Option(
        "--where", help="Keep the runs whose KEY equals VALUE, e.g. design.t1=0.19 or task=simulate (repeatable).")] = None,
) -> int:
    """List the runs stored in a study folder with their swept parameters; export a summary CSV.

    Corrupt files are listed as such; --where filters the runs (list and CSV)."""
    from slabtrack.cli.results_filter import cell, filter_rows, parameter_columns, parse_where
    from slabtrack.study import list_runs, write_summary_csv
    from slabtrack.study.store import manifest_status

    if not directory.is_dir():
        raise SlabtrackInputError("DIR", f"not a folder: {directory}")
    check_output_file(csv, "--csv")
    conditions = parse_where(where)
    rows = list_runs(directory)
    corrupt = [r["name"] for r in rows if r.get("status") == "corrupt"]
    if corrupt and strict:
        raise SlabtrackInputError("DIR", f"{len(corrupt)} corrupt run file(s): {', '.join(corrupt[:5])}"
                                  + (" …" if len(corrupt) > 5 else ""))
    if corrupt:
        warn_input("DIR", f"{len(corrupt)} corrupt run file(s), listed with status 'corrupt': "
                   f"{', '.join(corrupt[:5])}" + (" …" if len(corrupt) > 5 else ""))
    state = manifest_status(directory)
    if state == "interrupted":
        warn_input("DIR", "the study writing this folder was interrupted; run it again to complete it")
    rows = filter_rows(rows, conditions)
    if csv is not None:
        write_summary_csv(rows, csv)
    if json_out:
        emit_json(rows)
        return 0
    from rich.table import Table

    table = Table(title=f"{len(rows)} runs in {directory}" + (f" ({state})" if state else ""))
    params = parameter_columns(rows)
    for col in ("name", "task", *params, "seed", "wall_time_s", "status"):
        table.add_column(col)
    for row in rows:
        wt = row.get("wall_time_s")
        table.add_row(str(row["name"]), str(row.get("task", "")), *(cell(row.get(p)) for p in params),
                      str(row.get("seed") or ""), f"{float(wt):.2f}" if wt is not None else "", str(row.get("status", "")))
    console.print(table)
    if csv is not None:
        console.print(f"summary written to {csv}")
    return 0

def reproduce_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (report, figures, run files).")],
    config: Annotated[Path | None, typer.Option("--config", help="TOML config (default: the built-in paper case = examples/paper.toml).")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Reduced plan (the study.quick table): ≤ 10 min on 2 cores.")] = False,
    scheduler: SchedulerOption = None,
    serial: SerialOption = False,
    wait: WaitOption = False,
    overwrite: OverwriteOption = False,
    append: AppendOption = False,
    json_out: JsonSummaryOption = False,
) -> int:
    """Run the paper's whole chain and write the reproduction report (HTML + Markdown)."""
    from slabtrack.report import reproduce
    from slabtrack.study.store import FolderLock

    executor = _executor(serial, scheduler)
    cfg = load_config(config)
    existing = claim_output_dir(out, "--out", plan=None, overwrite=overwrite, append=append, known_plan=False)
    plan_name = "quick" if quick else "reproduce"
    check_classes_configured(cfg, list(getattr(cfg.study, plan_name).track_classes), f"study.{plan_name}.track_classes")
    check_cache_dir(cfg)
    _check_free(out, wait)
    status(f"reproduce{' --quick' if quick else ''}: writing to {out}")
    bar = _Bar("reproduce: runs")
    with FolderLock(out, wait=wait):
        try:
            rep = reproduce(
                cfg, out, quick=quick, scheduler_address=scheduler, executor=executor,
                progress=bar.advance, on_start=bar.start, config_path=config, existing=existing,
            )
        finally:
            bar.close()
    summary = rep.summary()
    if json_out:
        emit_json(summary)
    else:
        for sec in rep.sections:
            state = "ok" if sec.available else f"not available: {sec.reason}"
            console.print(f"  {sec.title}: {state}")
        console.print(f"report: {', '.join(str(p) for p in rep.files)} ({rep.wall_time_s:.0f} s)")
    return 0


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("study")(study_cmd)
    app.command("results")(results_cmd)
    app.command("reproduce")(reproduce_cmd)

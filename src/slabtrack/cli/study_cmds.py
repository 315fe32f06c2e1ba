"""CLI commands: ``reproduce`` (the paper reproduction report), ``study`` (parameter sweeps on Dask) and
``results`` (list a study's runs, export a summary CSV)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from slabtrack.cli.common import console, emit_json, err_console, progress_bar
from slabtrack.config import load_config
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


def _executor(serial: bool) -> str | None:
    return "serial" if serial else None


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""

    @app.command("study")
    def study_cmd(
        config: Annotated[Path, typer.Option("--config", help="TOML file with study.sweeps tables.")],
        out: Annotated[Path | None, typer.Option("--out", help="Output folder (default: study.output_dir).")] = None,
        scheduler: Annotated[str | None, typer.Option("--scheduler", help="Address of an existing Dask scheduler.")] = None,
        serial: Annotated[bool, typer.Option("--serial", help="Run in this process instead of on Dask.")] = False,
        json_out: Annotated[bool, typer.Option("--json", help="Print a JSON summary.")] = False,
    ) -> int:
        """Run the parameter sweeps of a config; completed runs are skipped (resumable)."""
        from slabtrack.study import expand_study, run_config_study

        cfg = load_config(config)
        n_runs = len(expand_study(cfg))
        bar = _Bar(f"study ({n_runs} runs)", enabled=not json_out)
        try:
            res = run_config_study(
                cfg, out, scheduler_address=scheduler, executor=_executor(serial),
                progress=bar.advance, on_start=bar.start,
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
        return 0 if res.ok else 1

    @app.command("results")
    def results_cmd(
        directory: Annotated[Path, typer.Argument(help="A study (or reproduce) output folder.")],
        csv: Annotated[Path | None, typer.Option("--csv", help="Write a summary table (one row per run) here.")] = None,
        json_out: Annotated[bool, typer.Option("--json", help="Print the runs as a JSON list.")] = False,
    ) -> int:
        """List the runs stored in a study folder and export a summary CSV."""
        from slabtrack.study import list_runs, write_summary_csv

        if not directory.is_dir():
            raise SlabtrackInputError("DIR", f"not a folder: {directory}")
        rows = list_runs(directory)
        if csv is not None:
            write_summary_csv(rows, csv)
        if json_out:
            emit_json(rows)
            return 0
        from rich.table import Table

        table = Table(title=f"{len(rows)} runs in {directory}")
        for col in ("name", "task", "seed", "wall_time_s"):
            table.add_column(col)
        for row in rows:
            wt = row.get("wall_time_s")
            table.add_row(str(row["name"]), str(row.get("task", "")), str(row.get("seed") or ""),
                          f"{float(wt):.2f}" if wt is not None else "")
        console.print(table)
        if csv is not None:
            console.print(f"summary written to {csv}")
        return 0

    @app.command("reproduce")
    def reproduce_cmd(
        out: Annotated[Path, typer.Option("--out", help="Output folder (report, figures, run files).")],
        config: Annotated[Path | None, typer.Option("--config", help="TOML config (default: the built-in paper case = examples/paper.toml).")] = None,
        quick: Annotated[bool, typer.Option("--quick", help="Reduced plan (the study.quick table): ≤ 10 min on 2 cores.")] = False,
        scheduler: Annotated[str | None, typer.Option("--scheduler", help="Address of an existing Dask scheduler.")] = None,
        serial: Annotated[bool, typer.Option("--serial", help="Run in this process instead of on Dask.")] = False,
        json_out: Annotated[bool, typer.Option("--json", help="Print a JSON summary.")] = False,
    ) -> int:
        """Run the paper's whole chain and write the reproduction report (HTML + Markdown)."""
        from slabtrack.report import reproduce

        cfg = load_config(config)
        bar = _Bar("reproduce: runs", enabled=not json_out)
        try:
            rep = reproduce(
                cfg, out, quick=quick, scheduler_address=scheduler, executor=_executor(serial),
                progress=bar.advance, on_start=bar.start, config_path=config,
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

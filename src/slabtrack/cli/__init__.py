"""The ``slabtrack`` command line.  Each command parses options, calls the library and formats the
result; no physics here.  Bad input becomes one line on stderr and exit code 2, never a traceback."""

from __future__ import annotations

import sys

import click
import typer

from slabtrack import __version__
from slabtrack.cli import (
    design_cmds,
    dynamics_cmds,
    mesh_cmds,
    rc_cmds,
    static_cmds,
    stress_cmds,
    study_cmds,
    track_cmds,
)
from slabtrack.errors import NumericalCheckError, SlabtrackInputError

try:  # typer >= 0.2x vendors its own click: catch its exception classes as well as click's.
    from typer._click import exceptions as _tclick
except ImportError:  # pragma: no cover
    _tclick = click.exceptions


def _exc(name: str) -> tuple[type[BaseException], ...]:
    return tuple({getattr(click.exceptions, name), getattr(_tclick, name, getattr(click.exceptions, name))})

app = typer.Typer(
    name="slabtrack",
    help="Low-carbon design of concrete slab track: static check and CO2 optimisation, RC panel, "
    "3D vehicle–track dynamics, stresses and the paper reproduction report.",
    add_completion=False,
    pretty_exceptions_enable=False,
    no_args_is_help=True,
)


@app.callback(invoke_without_command=True)
def _root(
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    if version:
        typer.echo(__version__)
        raise typer.Exit()


for _module in (static_cmds, rc_cmds, track_cmds, mesh_cmds, dynamics_cmds, stress_cmds, study_cmds, design_cmds):
    _module.register(app)


def _fail(message: str, code: int = 2) -> int:
    sys.stderr.write(f"error: {' '.join(message.split())}\n")
    return code


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    command = typer.main.get_command(app)
    args = sys.argv[1:] if argv is None else argv
    if not args:
        args = ["--help"]
    try:
        result = command.main(args=args, prog_name="slabtrack", standalone_mode=False)
    except SlabtrackInputError as err:
        return _fail(f"{err.field}: {err.message}")
    except _exc("NoSuchOption") as err:
        return _fail(err.format_message())
    except _exc("BadParameter") as err:
        name = err.param.opts[0] if err.param is not None and err.param.opts else (err.param_hint or "")
        return _fail(f"{name}: {err.message}" if name else err.format_message())
    except _exc("UsageError") as err:
        return _fail(err.format_message())
    except _exc("Abort"):
        return _fail("aborted", 130)
    except _exc("Exit") as err:
        return err.exit_code
    except NumericalCheckError as err:
        return _fail(str(err), 3)
    if isinstance(result, int):
        return result
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""The ``slabtrack`` command line.  Each command parses options, calls the library and formats the
result; no physics here.  Exit codes (``cli.exit_codes``, docs/user_guide.md): 0 done, 1 a check that
ran and failed, 2 bad input (one line on stderr), 3 a failed numerical self-check, 4 an infeasible design,
70 an internal error (one line; ``slabtrack --debug`` or ``SLABTRACK_DEBUG=1`` shows the traceback).  Every command uses one idiom: a module-level function per command whose options are
``Annotated[..., typer.Option(...)]`` parameters (the shared ones are the aliases of ``cli.common``),
added to the app by its module's ``register(app)``."""

from __future__ import annotations

import os
import sys
import traceback
from typing import Annotated

import click
import typer

from slabtrack import __version__
from slabtrack.cli import (
    cache_cmds,
    design_cmds,
    dynamics_cmds,
    mesh_cmds,
    rc_cmds,
    static_cmds,
    stress_cmds,
    study_cmds,
    track_cmds,
)
from slabtrack.cli.common import field_as_typed, note_args, option_parse_message, set_cli_quiet
from slabtrack.cli.examples import polish
from slabtrack.cli.exit_codes import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_NUMERICAL
from slabtrack.cli.unit_hints import explain as explain_units
from slabtrack.config.base import buffer_warnings, flush_warnings
from slabtrack.errors import NumericalCheckError, SlabtrackInputError
from slabtrack.io.atomic import is_disk_full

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
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.", is_eager=True)] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No warnings or progress on stderr.")] = False,
    debug: Annotated[bool, typer.Option(
        "--debug", help="On an internal error (exit 70) print the Python traceback, not one line.")] = False,
) -> None:
    if quiet:
        set_cli_quiet(True)
    if version:
        typer.echo(__version__)
        raise typer.Exit()


for _module in (static_cmds, rc_cmds, track_cmds, mesh_cmds, dynamics_cmds, stress_cmds, study_cmds, design_cmds,
                cache_cmds):
    _module.register(app)


def _fail(message: str, code: int = EXIT_BAD_INPUT) -> int:
    _failed[0] = code in (EXIT_BAD_INPUT, EXIT_NUMERICAL)
    sys.stderr.write(f"error: {' '.join(message.split())}\n")
    return code


def _repeated_option(command: click.Command, args: list[str]) -> str | None:
    """The first option given twice that takes one value (click would silently keep the last)."""
    ctx_cmd = command
    seen: set[str] = set()
    for arg in args:
        if arg == "--":
            break
        if hasattr(ctx_cmd, "commands") and not arg.startswith("-"):
            sub = ctx_cmd.commands.get(arg)
            if sub is not None:
                ctx_cmd, seen = sub, set()
                continue
        if not arg.startswith("--"):
            continue
        name = arg.split("=", 1)[0]
        param = next((p for p in ctx_cmd.params if name in getattr(p, "opts", ()) + getattr(p, "secondary_opts", ())), None)
        if param is None or getattr(param, "multiple", False):
            continue
        if param.name in seen:
            return name
        seen.add(param.name)
    return None


def _missing_message(err: click.exceptions.MissingParameter) -> str:
    param = err.param
    if param is None:
        return err.format_message()
    if getattr(param, "param_type_name", "") == "argument":
        name = (param.metavar or param.name or "argument").upper()
        return f"{name}: missing argument; pass {name}"
    flag = param.opts[0]
    meta = "FOLDER" if flag == "--out" else ("FILE" if flag == "--config" else "VALUE")
    return f"{flag}: is required; pass {flag} {meta}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code.  Warnings about unusual values are
    held back until the input is accepted (a rejected input prints its error line only)."""
    buffer_warnings(True)
    try:
        code = _main(argv)
    finally:
        if _failed[0]:
            flush_warnings(discard=True)
        buffer_warnings(False)
    return code


_failed = [False]


_command: list[click.Command] = []


def _click_command() -> click.Command:
    """The click command of ``app``, built once per process (typer rebuilds it from the signatures
    on every call, ≈ 0.1–0.3 s)."""
    if not _command:
        _command.append(polish(typer.main.get_command(app)))
    return _command[0]


def _main(argv: list[str] | None) -> int:
    command = _click_command()
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        args = ["--help"]
    # --quiet is accepted after the command name too (it is an option of the root command)
    head, sep, tail = (args[: args.index("--")], ["--"], args[args.index("--") + 1:]) if "--" in args else (args, [], [])
    quiet = "--quiet" in head
    # --debug too: the traceback of an internal error is printed here, outside click
    debug = "--debug" in head or bool(os.environ.get("SLABTRACK_DEBUG"))
    args = [a for a in head if a not in ("--quiet", "--debug")] + sep + tail
    set_cli_quiet(quiet)
    note_args(args)
    _failed[0] = False
    if not args:  # only --quiet / --debug given
        args = ["--help"]
    try:
        twice = _repeated_option(command, args)
        if twice is not None:
            return _fail(f"{twice}: given more than once")
        result = command.main(args=args, prog_name="slabtrack", standalone_mode=False)
    except SlabtrackInputError as err:
        err = explain_units(err)
        return _fail(f"{field_as_typed(err.field, args)}: {err.message}")
    except _exc("NoSuchOption") as err:
        return _fail(err.format_message())
    except _exc("MissingParameter") as err:
        return _fail(_missing_message(err))
    except _exc("BadParameter") as err:
        name = err.param.opts[0] if err.param is not None and err.param.opts else (err.param_hint or "")
        return _fail(f"{name}: {option_parse_message(name, err.message, args)}" if name else err.format_message())
    except _exc("UsageError") as err:
        return _fail(err.format_message())
    except _exc("Abort"):
        return _fail("aborted", EXIT_INTERRUPTED)
    except _exc("Exit") as err:
        return err.exit_code
    except NumericalCheckError as err:
        return _fail(str(err), EXIT_NUMERICAL)
    except KeyboardInterrupt:
        return _fail("interrupted", EXIT_INTERRUPTED)
    except OSError as err:  # a file system problem met while writing results (disk full, permissions)
        if debug:
            traceback.print_exc()
        where = err.filename or "output"
        hint = "; free space and run the command again (finished results are kept)" if is_disk_full(err) else ""
        return _fail(f"{where}: {err.strerror or err}{hint}")
    except Exception as err:  # noqa: BLE001 — a bug: one line, the traceback on request
        if debug:
            traceback.print_exc()
            return _fail(f"internal error ({type(err).__name__}: {err})", EXIT_INTERNAL)
        return _fail(f"internal error ({type(err).__name__}: {err}); rerun with slabtrack --debug for the traceback",
                     EXIT_INTERNAL)
    if isinstance(result, int):
        return result
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

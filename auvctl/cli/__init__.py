"""The ``auvctl`` command line: thin wiring of the library, one module per command group.

Heavy modules (rerun, mcap, matplotlib, numba) are imported inside the commands that use them,
so that ``auvctl --help`` stays fast.
"""

from __future__ import annotations

from collections.abc import Callable

import typer

from auvctl.cli import analyze as _analyze
from auvctl.cli import compare as _compare
from auvctl.cli import controllers as _controllers
from auvctl.cli import export as _export
from auvctl.cli import league as _league
from auvctl.cli import report as _report
from auvctl.cli import run as _run
from auvctl.cli import scenarios as _scenarios
from auvctl.cli import sweep as _sweep
from auvctl.cli import tune as _tune
from auvctl.cli import vehicles as _vehicles

app = typer.Typer(
    name="auvctl",
    help="Experiments with the underactuated 4-DOF AUV of Vu et al. (2024): run, analyse, compare, report.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        typer.echo(f"auvctl {version('auvctl')}")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="print the version and exit"
    ),
) -> None:
    """Experiments with the underactuated 4-DOF AUV of Vu et al. (2024): run, analyse, compare, report."""


# The commands, in the order `auvctl --help` lists them (one module each; scenarios holds three).
COMMANDS: dict[str, Callable[..., None]] = {
    "run": _run.run,
    "scenarios": _scenarios.scenarios,
    "validate": _scenarios.validate,
    "schema": _scenarios.schema,
    "controllers": _controllers.controllers,
    "vehicles": _vehicles.vehicles,
    "analyze": _analyze.analyze,
    "compare": _compare.compare,
    "sweep": _sweep.sweep,
    "tune": _tune.tune,
    "league": _league.league,
    "report": _report.report,
    "export": _export.export,
}
for _name, _command in COMMANDS.items():
    app.command(_name)(_command)


def main() -> None:
    """The console script: an unexpected exception is one line and exit 1, not a traceback
    (set AUVCTL_DEBUG=1 to see it; a run writes its own into the run directory)."""
    import atexit
    import gc
    import os
    import sys

    # Exit promptly (a signal's promise is "within about a second"): the interpreter's last garbage
    # collections walk numba's compiled objects for 1-3 s; registered first, this runs last of the
    # exit handlers, when every file is closed, and leaves those objects to the process's end.
    atexit.register(gc.freeze)
    from auvctl.app.libraries import FloatingPointWarnings, describe, library_of
    from auvctl.app.signals import hold_after_stop, ignore_from_now

    hold_after_stop()  # this process ends with the command: a late Ctrl-C cannot turn 130 into SIGINT

    try:
        with FloatingPointWarnings():  # numpy's overflow warnings: one clean line, not source lines
            app()
    except SystemExit as exc:
        if exc.code == 130:  # stopped by a signal: none can change how it ends, finalization included
            ignore_from_now()
        raise
    except Exception as exc:
        if os.environ.get("AUVCTL_DEBUG"):
            raise
        what = describe(exc) if library_of(exc) else f"internal error: {describe(exc)}"  # one paragraph
        typer.echo(f"error: {what} (set AUVCTL_DEBUG=1 for the traceback)", err=True)
        sys.exit(1)

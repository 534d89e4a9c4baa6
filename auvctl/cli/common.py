"""What every command shares: turning the project's errors into one paragraph and an exit code."""

from __future__ import annotations

import sys
from contextlib import contextmanager

import typer


def fail(message: str, code: int = 2) -> None:
    """Print ``error: message`` to stderr and exit with ``code`` (2: invalid input)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


@contextmanager
def user_errors():
    """Map bad-input exceptions to exit 2 with their message, never a traceback."""
    from auvctl.app.files import OutputError
    from auvctl.app.manifest import ManifestError
    from auvctl.app.recorded import CompareError
    from auvctl.scenario import ScenarioError

    try:
        yield
    except (ScenarioError, OutputError, ManifestError, CompareError) as exc:
        fail(str(exc), 2)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None


def stdout_is_tty() -> bool:
    return sys.stdout.isatty()

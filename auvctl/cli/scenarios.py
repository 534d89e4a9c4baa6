"""``auvctl scenarios``, ``auvctl validate``, ``auvctl schema``: working with scenario files."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from auvctl.cli.common import user_errors


def register(app: typer.Typer) -> None:
    app.command("scenarios")(scenarios)
    app.command("validate")(validate)
    app.command("schema")(schema)


def scenarios() -> None:
    """List the scenarios found (./scenarios, $AUVCTL_SCENARIOS, the project's own) with their descriptions."""
    from rich.console import Console
    from rich.table import Table

    from auvctl.scenario import ScenarioError, available, load

    table = Table(box=None, padding=(0, 2))
    for col in ("name", "actuated", "description"):
        table.add_column(col)
    for name, path in available().items():
        try:
            sc = load(path).scenario
            table.add_row(name, ",".join(sc.actuated), sc.description)
        except ScenarioError as exc:
            table.add_row(name, "?", f"[red]invalid: {exc}[/]")
    Console().print(table)


def validate(
    files: Annotated[list[str], typer.Argument(help="scenario files or names")],
    set_: Annotated[list[str] | None, typer.Option("--set", "-s", help="override: dotted.path=value")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the resolved scenario as JSON")] = False,
) -> None:
    """Check scenario files; print each one's resolved form (--json) or a one-line verdict."""
    from auvctl.app.plan import build, resolve_controller
    from auvctl.scenario import load

    for item in files:
        with user_errors():
            loaded = load(item, set_ or [])
            sc = loaded.scenario
            # gains valid and preconditions met for every configured controller (and the default one);
            # openloop when there is none, so the vehicle and the split are built either way
            names = dict.fromkeys([*sc.controllers, *([sc.controller] if sc.controller else [])]) or {"openloop": None}
            for name in names:
                if name == sc.controller:
                    resolve_controller(sc, None, loaded.file, loaded.text)
                build(sc, name, loaded.file, loaded.text)
        if as_json:
            typer.echo(json.dumps(sc.model_dump(mode="json"), indent=2))
        else:
            typer.echo(f"{loaded.file}: ok ({sc.name}: {sc.steps} steps, actuated {', '.join(sc.actuated)})")


def schema(
    out: Annotated[Path | None, typer.Option("--out", "-o", help="write to this file instead of stdout")] = None,
) -> None:
    """Print the JSON Schema of scenario files (for editors: e.g. Taplo/Even Better TOML)."""
    from auvctl.app.schema import scenario_schema

    text = json.dumps(scenario_schema(), indent=2)
    if out:
        if out.exists():
            typer.echo(f"error: {out} exists; auvctl does not overwrite files", err=True)
            raise typer.Exit(2)
        out.write_text(text + "\n", encoding="utf-8")
    else:
        typer.echo(text)

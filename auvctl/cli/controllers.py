"""``auvctl controllers``: the controllers available (built in and installed), and their gains."""

from __future__ import annotations

from typing import Annotated

import typer

from auvctl.cli.common import fail


def register(app: typer.Typer) -> None:
    app.command("controllers")(controllers)


def controllers(
    name: Annotated[str | None, typer.Argument(help="a controller: list its gains, defaults and meaning")] = None,
) -> None:
    """List the controllers (built in, and installed through the `auvctl.controllers` entry points),
    or the gains of one: their defaults and what each means, as a scenario's [controllers.NAME] sets them."""
    from rich.console import Console
    from rich.table import Table

    from auvctl import controllers as registry

    console = Console()
    if name is None:
        table = Table(box=None, padding=(0, 2))
        for col in ("name", "summary", "from"):
            table.add_column(col)
        for n in registry.names():
            try:
                cls = registry.get(n)
                table.add_row(n, cls.summary, registry.origin(n))
            except Exception as exc:  # a broken plugin is listed, not fatal
                table.add_row(n, f"[red]cannot be loaded: {type(exc).__name__}: {exc}[/]", registry.origin(n))
        console.print(table)
        return
    try:
        cls = registry.get(name)
    except registry.UnknownController as exc:
        fail(str(exc), 2)
    console.print(f"[bold]{name}[/]: {cls.summary}")
    table = Table(box=None, padding=(0, 2))
    for col in ("gain", "default", "meaning"):
        table.add_column(col)
    for field_name, info in cls.Params.model_fields.items():
        default = info.get_default(call_default_factory=True)
        table.add_row(field_name, str(getattr(default, "value", default)), info.description or "")
    console.print(table)

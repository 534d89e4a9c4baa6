"""``auvctl report``: Markdown/HTML report with the paper's figures, from recorded runs' MCAP files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from auvctl.cli.common import fail, user_errors


def register(app: typer.Typer) -> None:
    app.command("report")(report)


def report(
    run_dirs: Annotated[
        list[Path], typer.Argument(help="one or more run directories (with run.json and run.mcap)", show_default=False)
    ],
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="report directory (default <first run dir>/report/)")
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="replace the report's files in an existing report directory")
    ] = False,
    band: Annotated[
        float,
        typer.Option("--band", min=0.0, max=1.0, help="settling band as a fraction (default 0.05, the paper's 5 %)"),
    ] = 0.05,
    no_html: Annotated[bool, typer.Option("--no-html", help="write report.md only")] = False,
) -> None:
    """Write report.md, report.html and PNG figures mirroring the paper's Figs. 5-18 for RUN_DIRs.

    For case1/case2 (and -quv) the paper's claimed settling times, overshoots and error ratios are
    set beside the measured ones. Exit codes: 0 written, 2 invalid input (or the report exists).
    """
    from auvctl.app.recorded import CompareError
    from auvctl.report.build import build_report

    with user_errors():
        try:
            res = build_report(run_dirs, out=out, force=force, band=band, html_too=not no_html)
        except CompareError as exc:
            fail(str(exc), 2)
    typer.echo(f"report: {res.out_dir / 'report.md'}")
    for name in res.files:
        if name != "report.md":
            typer.echo(f"  {name}")
    for w in res.comparison.warnings:
        typer.echo(f"warning: {w}", err=True)
    if res.claims:
        counts: dict[str, int] = {}
        for c in res.claims:
            key = c["verdict"].split(":")[0].split(" (")[0]
            counts[key] = counts.get(key, 0) + 1
        typer.echo("  paper claims: " + ", ".join(f"{n} {k}" for k, n in counts.items()) + " (see report.md)")

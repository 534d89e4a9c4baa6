"""``auvctl compare``: several controllers on one scenario, or runs already recorded, side by side."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from auvctl.cli.common import ForceOpt, OverridesOpt, fail, user_errors
from auvctl.metrics.defaults import DEFAULT_BAND


def _fmt(v: float | None) -> str:
    if v is None:
        return "-"
    return f"{v:.4g}"


def print_comparison(comp, out_dir: Path | None, console=None) -> None:
    """Print the comparison table: one column per run, the better value of each row marked ``*``.

    Parameters
    ----------
    comp : auvctl.app.recorded.Comparison
        The runs and their metrics (from ``run_controllers`` or ``load_recorded``).
    out_dir : Path or None
        The comparison directory, listed under the table with each run's directory (None: not printed).
    console : rich.console.Console, optional
        Where to print (default: :func:`auvctl.cli.output.console` on stdout).
    """
    from auvctl.cli.output import console as make_console
    from auvctl.cli.output import table as make_table
    from auvctl.report.bands import band_label
    from auvctl.report.summary import STATUS_STYLE
    from auvctl.report.table import format_row, table_data

    console = console or make_console()
    data = table_data(comp)
    title = f"compare: {comp.scenario_name} (settling band {100 * comp.band:g} %)"
    table = make_table(console, title=title, title_justify="left", padding=(0, 1))
    table.add_column("metric")
    table.add_column("unit")
    for lab in data["columns"]:
        table.add_column(lab, justify="right")
    table.add_row(
        "status",
        "",
        *(f"[{STATUS_STYLE.get(s, 'white')}]{s}[/]" for s in data["status"]),
    )
    table.add_row("metrics up to t", "s", *(_fmt(t) for t in data["metrics_t_end"]))
    group = None
    for row in data["rows"]:
        g = row["key"].split(".")[1] if row["key"].startswith(("dofs.", "control.")) else row["key"].split(".")[0]
        if group is not None and g != group:
            table.add_section()
        group = g
        cells = []
        texts = format_row(row["values"], row["best"])
        for i, v in enumerate(row["values"]):
            text = texts[i]
            if i in row["best"]:
                text = f"[bold green]*{text}[/]"
            elif not data["eligible"][i] and v is not None:
                text = f"[dim]{text}[/]"
            cells.append(text)
        label = f"{row['label']} ({band_label(comp.band)})" if row["key"].endswith(".settling_time") else row["label"]
        table.add_row(label, row["unit"], *cells)
    console.print(table)
    console.print(
        "  * better value (lower is better; '-' = not settled / undefined, worse than any number;"
        " runs that did not complete are shown dim and never marked)"
    )
    for w in comp.warnings:
        console.print(f"  [yellow]warning:[/] {w}")
    if out_dir is not None:
        console.print(f"  comparison directory: {out_dir}")
        for r in comp.runs:
            if r.run_dir is not None:
                console.print(f"    {r.label}: {r.run_dir}")


def compare(
    targets: Annotated[
        list[str],
        typer.Argument(
            metavar="SCENARIO | RUN_DIR...",
            help="a scenario (name or .toml), or two or more run directories",
            show_default=False,
        ),
    ],
    controllers: Annotated[
        str | None,
        typer.Option(
            "--controllers",
            metavar="NAME,NAME,...",
            help="comma-separated controller names (default: those the scenario configures)",
        ),
    ] = None,
    band: Annotated[
        float,
        typer.Option(
            "--band",
            min=0.0,
            max=1.0,
            help="settling band as a fraction (0.02 = 2 %, as `auvctl run`; the paper's 5 % = 0.05)",
        ),
    ] = DEFAULT_BAND,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", metavar="DIR", help="comparison directory (default logs/compare-<scenario>-<UTC time>/)"
        ),
    ] = None,
    set_: OverridesOpt = None,
    force: ForceOpt = False,
    no_rerun: Annotated[
        bool, typer.Option("--no-rerun", help="write no .rrd files (no run.rrd, no compare.rrd)")
    ] = False,
    no_mcap: Annotated[
        bool, typer.Option("--no-mcap", help="write no run.mcap (the runs then cannot be reported or re-compared)")
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print compare.json to stdout instead of the table")] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="print only the comparison directory (warnings still go to stderr)")
    ] = False,
) -> None:
    """Compare controllers on SCENARIO, or compare recorded RUN_DIRs (metrics recomputed from run.mcap).

    Writes one run directory per controller, compare.rrd (overlay) and compare.json. Exit codes:
    0 when every run completed or diverged (divergence is a result), 2 invalid input, 1 a run failed.
    """
    from auvctl.app.compare import COMPARE_FILES, parse_controllers, run_controllers, write_outputs
    from auvctl.app.files import output_dir, release
    from auvctl.app.manifest import utc_stamp
    from auvctl.app.recorded import CompareError, is_run_dir, load_recorded
    from auvctl.app.run import SinkOptions

    dirs = [t for t in targets if is_run_dir(Path(t))]
    with user_errors():
        try:
            if dirs:
                if len(dirs) != len(targets):
                    others = [t for t in targets if t not in dirs]
                    fail(
                        f"{', '.join(others)}: not a run directory (no run.json); "
                        "give either one scenario or run directories",
                        2,
                    )
                if controllers is not None or set_:
                    fail("--controllers and --set apply to a scenario, not to recorded run directories", 2)
                if len(dirs) < 2:
                    fail(f"{dirs[0]}: give at least two run directories to compare (or a scenario)", 2)
                comp = load_recorded([Path(d) for d in dirs], band=band)
                name = f"compare-{comp.scenario_name}-recorded-{utc_stamp()}"
                out_dir = output_dir(out, name, None, force, "comparison", COMPARE_FILES)
                try:
                    write_outputs(comp, out_dir, overlay=not no_rerun)
                finally:
                    release(out_dir)
            else:
                if len(targets) != 1:
                    missing = [t for t in targets if not Path(t).is_dir()]
                    fail(
                        "give one scenario, or two or more run directories "
                        f"({', '.join(missing or targets)}: not a run directory)",
                        2,
                    )
                from auvctl.scenario import load

                loaded = load(targets[0], set_ or [])
                comp, out_dir = run_controllers(
                    loaded,
                    parse_controllers(controllers),
                    out=out,
                    band=band,
                    force=force,
                    sinks=SinkOptions(rerun=not no_rerun, mcap=not no_mcap),
                )
        except CompareError as exc:
            fail(str(exc), 2)
    if quiet:
        for w in comp.warnings:
            typer.echo(f"warning: {w}", err=True)
        typer.echo(str(out_dir))
    elif as_json:
        typer.echo((out_dir / "compare.json").read_text(encoding="utf-8").rstrip())
    else:
        print_comparison(comp, out_dir)
    raise typer.Exit(comp.exit_code)

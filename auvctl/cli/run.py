"""``auvctl run``: one scenario, one controller, one run directory."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from auvctl.cli.common import ControllerOpt, ForceOpt, OverridesOpt, ScenarioArg, user_errors
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.vocab import Engine, McapProfile


def run(
    scenario: ScenarioArg,
    controller: ControllerOpt = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", metavar="DIR", help="run directory (default logs/<scenario>-<controller>-<UTC time>/)"
        ),
    ] = None,
    set_: OverridesOpt = None,
    force: ForceOpt = False,
    no_rerun: Annotated[bool, typer.Option("--no-rerun", help="do not write run.rrd")] = False,
    no_mcap: Annotated[bool, typer.Option("--no-mcap", help="do not write run.mcap")] = False,
    log_every: Annotated[int, typer.Option("--log-every", min=1, help="log every N-th step")] = 1,
    live: Annotated[bool, typer.Option("--live", help="also stream to a Rerun viewer while running")] = False,
    live_url: Annotated[
        str | None,
        typer.Option(
            "--live-url",
            metavar="URL",
            help="the viewer's address (default: spawn one), e.g. rerun+http://127.0.0.1:9876/proxy",
        ),
    ] = None,
    live_timeout: Annotated[
        float,
        typer.Option("--live-timeout", min=0.1, help="[s] at most this long to reach the viewer, and per block"),
    ] = 2.0,
    mcap_profile: Annotated[
        McapProfile,
        typer.Option("--mcap-profile", help="json (Foxglove's schemas) or ros2 (CDR, ROS 2 message types)"),
    ] = McapProfile.JSON,
    band: Annotated[
        float,
        typer.Option(
            "--band", min=0.0, max=1.0, help="settling band as a fraction (0.02 = 2 %, the paper's 5 % = 0.05)"
        ),
    ] = DEFAULT_BAND,
    engine: Annotated[
        Engine,
        typer.Option(
            "--engine",
            help=(
                "where the control law runs: auto (compiled when numba can compile it), compiled, "
                "or python (the interpreter, for debugging)"
            ),
        ),
    ] = Engine.AUTO,
    as_json: Annotated[bool, typer.Option("--json", help="print run.json to stdout instead of the summary")] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="print only the run directory (warnings still go to stderr)")
    ] = False,
) -> None:
    """Run SCENARIO with a controller; write run.json, run.rrd and run.mcap into a run directory.

    Exit codes: 0 ok, 2 invalid input, 3 diverged, 130 interrupted, 1 internal error.
    """
    from auvctl.app.run import RunOptions, SinkOptions, execute
    from auvctl.scenario import load

    with user_errors():
        loaded = load(scenario, set_ or [])
        sinks = SinkOptions(rerun=not no_rerun, mcap=not no_mcap, log_every=log_every, live=live, live_url=live_url,
                            live_timeout_s=live_timeout, mcap_profile=mcap_profile)  # fmt: skip
        result = execute(loaded, controller, RunOptions(out=out, force=force, sinks=sinks, band=band, engine=engine))
    for notice in result.notices:
        typer.echo(notice, err=True)
    if quiet:
        typer.echo(str(result.run_dir))
    elif as_json:
        typer.echo(json.dumps(result.manifest, indent=2))
    else:
        from auvctl.cli.output import console
        from auvctl.report.summary import print_run_summary

        assert result.run_dir is not None  # execute always writes a run directory (None: in-memory runs only)
        print_run_summary(result.manifest, result.run_dir, console())
    raise typer.Exit(result.exit_code)

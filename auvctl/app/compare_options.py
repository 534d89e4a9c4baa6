"""What a comparison is asked: :class:`CompareOptions` (``auvctl compare``'s options), in a module
of their own so that the command line builds its options without importing the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

from auvctl.app.options import FORCE, Nested, Opt, band_opt
from auvctl.app.run_options import ENGINE
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.sinks.options import SinkOptions
from auvctl.vocab import Engine


@dataclass(frozen=True)
class CompareOptions:
    """How :func:`run_controllers` compares (the options of ``auvctl compare SCENARIO``).

    ``controllers`` empty: those the scenario configures (:func:`default_controllers`). ``force``
    replaces the files auvctl writes in an existing ``out`` (``compare.*``, and each run's files in
    ``out/<controller>/``); ``compare.rrd`` is written when ``overlay`` is on and the runs write
    Rerun files.
    """

    controllers: Annotated[
        tuple[str, ...],
        Opt("--controller", "-c", "--controllers", metavar="NAME", split=",",
            help="a controller to compare, repeatable: -c hsmc -c backstepping -c pd ... (or --controllers "
            "hsmc,backstepping); default: those the scenario configures"),
    ] = ()  # fmt: skip
    band: Annotated[float, band_opt(", as `auvctl run`; the paper's 5 % = 0.05")] = DEFAULT_BAND
    out: Annotated[
        Path | None,
        Opt("--out", "-o", metavar="DIR", help="comparison directory (default logs/compare-<scenario>-<UTC time>/)"),
    ] = None
    force: Annotated[bool, FORCE] = False
    sinks: Annotated[
        SinkOptions,
        Nested(
            rerun=Opt("--no-rerun", negate=True, help="write no .rrd files (no run.rrd, no compare.rrd)"),
            mcap=Opt(
                "--no-mcap", negate=True, help="write no run.mcap (the runs then cannot be reported or re-compared)"
            ),
        ),
    ] = field(default_factory=SinkOptions)
    engine: Annotated[Engine, ENGINE] = Engine.AUTO
    overlay: bool = True


__all__ = ["CompareOptions"]

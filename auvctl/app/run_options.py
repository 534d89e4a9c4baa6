"""What one run is asked: :class:`RunOptions` (``auvctl run``'s options), :class:`Keep` and the
log files' flags, in a module of their own so that the command line builds its options without
importing the simulation (``auvctl --help`` stays fast).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Annotated

from auvctl.app.options import FORCE, Nested, Opt, band_opt
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.sinks.options import SinkOptions
from auvctl.vocab import Engine


class Keep(StrEnum):
    """What a finished run keeps in memory: the arrays its metrics need, or every array."""

    METRICS = "metrics"
    ALL = "all"


# The log files' options as the command line writes them (fields of SinkOptions; run and compare).
SINK_FLAGS = Nested(
    rerun=Opt("--no-rerun", negate=True, help="do not write run.rrd"),
    mcap=Opt("--no-mcap", negate=True, help="do not write run.mcap"),
    log_every=Opt("--log-every", min=1, help="keep sample 0 and every N-th sample in run.rrd and run.mcap (the "
                  "metrics use every sample)"),
    live=Opt("--live", help="also stream to a Rerun viewer while running"),
    live_url=Opt("--live-url", metavar="URL",
                 help="the viewer's address (default: spawn one), e.g. rerun+http://127.0.0.1:9876/proxy"),
    live_timeout_s=Opt("--live-timeout", min=0.1, help="[s] at most this long to reach the viewer, and per block"),
    mcap_profile=Opt("--mcap-profile", help="json (Foxglove's schemas) or ros2 (CDR, ROS 2 message types)"),
)  # fmt: skip
ENGINE = Opt(
    "--engine",
    help="where the control law runs: auto (compiled when numba can compile it), compiled, "
    "or python (the interpreter, for debugging)",
)


@dataclass(frozen=True)
class RunOptions:
    """How :func:`execute` runs: where to, which files, which engine, the settling band.

    The fields with an :class:`~auvctl.app.options.Opt` are ``auvctl run``'s options as well
    (:mod:`auvctl.app.options`). ``force`` clears an existing ``out`` of the files a run writes
    (:data:`RUN_FILES`) instead of refusing it; ``keep`` is what the result keeps in memory: the
    arrays the metrics need, or every array (the controller's diagnostics included).
    """

    out: Annotated[
        Path | None,
        Opt("--out", "-o", metavar="DIR", help="run directory (default logs/<scenario>-<controller>-<UTC time>/)"),
    ] = None
    force: Annotated[bool, FORCE] = False
    sinks: Annotated[SinkOptions, SINK_FLAGS] = field(default_factory=SinkOptions)
    band: Annotated[float, band_opt(", the paper's 5 % = 0.05")] = DEFAULT_BAND
    engine: Annotated[Engine, ENGINE] = Engine.AUTO
    root: Path | None = None  # where run directories go without --out (./logs)
    keep: Keep = Keep.METRICS


__all__ = ["ENGINE", "SINK_FLAGS", "Keep", "RunOptions"]

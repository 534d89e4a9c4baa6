"""Log sinks: stream a run into a Rerun ``.rrd`` and an MCAP file while it is simulated.

``RerunSink`` and ``McapSink`` follow the :class:`~auvctl.sinks.base.Sink` protocol
(``open(meta)``, ``write(block)`` many times, ``close(status, message)`` always, idempotent;
``warnings``). :func:`make_sinks` builds them from :class:`SinkOptions`; :func:`prestart`
starts the Rerun worker early. ``write_overlay`` writes several finished runs into one
``.rrd``; ``read_mcap`` and ``read_rrd`` read our files back into arrays. See ``docs/logs.md``.

Names are loaded lazily: importing the MCAP side imports no rerun, and the Rerun sink imports
it only in its worker process.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from auvctl.sinks.base import RunMeta, Sink
from auvctl.sinks.options import SinkOptions, make_sinks, prestart
from auvctl.vocab import McapProfile

if TYPE_CHECKING:
    from auvctl.sinks.mcap.reader import read_mcap
    from auvctl.sinks.mcap.sink import McapSink
    from auvctl.sinks.rerun.overlay import write_overlay
    from auvctl.sinks.rerun.reader import read_rrd
    from auvctl.sinks.rerun.sink import RerunSink

_LAZY = {
    "McapSink": "auvctl.sinks.mcap.sink",
    "RerunSink": "auvctl.sinks.rerun.sink",
    "write_overlay": "auvctl.sinks.rerun.overlay",
    "read_mcap": "auvctl.sinks.mcap.reader",
    "read_rrd": "auvctl.sinks.rerun.reader",
}

__all__ = [
    "McapProfile",
    "McapSink",
    "RerunSink",
    "RunMeta",
    "Sink",
    "SinkOptions",
    "make_sinks",
    "prestart",
    "read_mcap",
    "read_rrd",
    "write_overlay",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

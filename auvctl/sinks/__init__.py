"""Log sinks: stream a run into a Rerun ``.rrd`` and an MCAP file while it is simulated.

``RerunSink`` and ``McapSink`` follow the :class:`~auvctl.sinks.base.Sink` protocol
(``open(meta)``, ``write(block)`` many times, ``close(status, message)`` always, idempotent).
``write_overlay`` writes several finished runs into one ``.rrd`` for comparison; ``read_mcap``
and ``read_rrd`` read our files back into arrays. See ``docs/logs.md``.

Names are loaded lazily, so importing the MCAP side does not import rerun.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from auvctl.sinks.base import RunMeta, Sink

if TYPE_CHECKING:
    from auvctl.sinks.mcap_sink import McapSink
    from auvctl.sinks.overlay import write_overlay
    from auvctl.sinks.readers import read_mcap, read_rrd
    from auvctl.sinks.rerun_sink import RerunSink

_LAZY = {
    "McapSink": "auvctl.sinks.mcap_sink",
    "RerunSink": "auvctl.sinks.rerun_sink",
    "write_overlay": "auvctl.sinks.overlay",
    "read_mcap": "auvctl.sinks.readers",
    "read_rrd": "auvctl.sinks.readers",
}

__all__ = ["McapSink", "RerunSink", "RunMeta", "Sink", "read_mcap", "read_rrd", "write_overlay"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

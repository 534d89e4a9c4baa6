"""Kept for callers outside ``auvctl.sinks`` (compare.py): use ``auvctl.sinks.read_mcap``/``read_rrd``.

``read_rrd`` is loaded on use, so importing ``read_mcap`` from here imports no rerun.
"""

from typing import Any

from auvctl.sinks.mcap.reader import read_mcap

__all__ = ["read_mcap", "read_rrd"]


def read_rrd(path: Any) -> dict[str, Any]:
    """See :func:`auvctl.sinks.rerun.reader.read_rrd`."""
    from auvctl.sinks.rerun.reader import read_rrd as _read_rrd

    return _read_rrd(path)

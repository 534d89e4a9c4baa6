"""Kept for callers outside ``auvctl.sinks`` (the runner, bench.py): use ``auvctl.sinks.McapSink``."""

from auvctl.sinks.mcap.sink import McapSink

__all__ = ["McapSink"]

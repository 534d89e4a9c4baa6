"""Kept for callers outside ``auvctl.sinks`` (the runner, bench.py): use ``auvctl.sinks.RerunSink``."""

from auvctl.sinks.rerun.sink import RerunSink

__all__ = ["RerunSink"]

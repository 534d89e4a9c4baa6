"""Kept for callers outside ``auvctl.sinks`` (compare.py): use ``auvctl.sinks.write_overlay``."""

from auvctl.sinks.rerun.overlay import write_overlay

__all__ = ["write_overlay"]

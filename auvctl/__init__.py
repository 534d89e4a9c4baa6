"""auvctl: experiments with the underactuated 4-DOF AUV of Vu et al. (2024).

The Python API (:mod:`auvctl.api`, docs/api.md)::

    import auvctl
    run = auvctl.run("case1", "hsmc")              # in memory; out=PATH writes a run directory
    df = run.to_pandas()                           # one row per sample, units in df.attrs["units"]
    back = auvctl.load_run("logs/case1-hsmc-...")  # a run directory, read back from run.mcap
    rows = auvctl.sweep("case1", "hsmc", vary={"vehicle.m": "10%"}, runs=100)

The names are imported on first use, so ``import auvctl`` (and ``auvctl --help``) loads
neither numba nor pandas.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:
    from auvctl.api import Run, load_run, run, sweep

_API = ("Run", "load_run", "run", "sweep")


def __getattr__(name: str) -> Any:
    if name in _API:
        from auvctl import api

        return getattr(api, name)
    raise AttributeError(f"module 'auvctl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])


__all__ = ["Run", "__version__", "load_run", "run", "sweep"]

"""The app-layer helpers ``auvctl tune`` uses, imported in one place.

They live in :mod:`auvctl.manifest` and :mod:`auvctl.sweep` on the branch tune was written on;
when those move into :mod:`auvctl.app` (``app.manifest``: software, utc_iso, utc_stamp;
``app.files``: write_json_atomic, output_dir; ``app.sweep.plan``: VarySpec, resolve_vary,
split_values, plan_runs; ``app.sweep.files``: json_safe), only this module changes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def software() -> dict[str, str]:
    """Versions of auvctl, Python and the packages a run depends on."""
    from auvctl.manifest import software as _software

    return _software()


def utc_iso() -> str:
    """Now, UTC, ISO 8601 to the millisecond."""
    from auvctl.manifest import utc_iso as _utc_iso

    return _utc_iso()


def utc_stamp() -> str:
    """Now, UTC, as ``YYYYMMDDTHHMMSSZ`` (for directory names)."""
    from auvctl.manifest import utc_stamp as _utc_stamp

    return _utc_stamp()


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON atomically (temporary file, fsync, rename)."""
    from auvctl.manifest import write_json_atomic as _write

    _write(path, data)


def tune_dir(out: Path | None, default_name: str, force: bool = False) -> Path:
    """Create the tune directory: ``out`` (empty, or with ``force``), or ``logs/default_name``
    (``-2``, ``-3``... if taken); never over earlier work.

    Raises
    ------
    OutputError
        ``out`` exists and is not empty, or cannot be written (exit 2).
    """
    from auvctl.manifest import make_run_dir, prepare_output_dir

    if out is None:
        return make_run_dir(None, default_name)
    return prepare_output_dir(out, force, what="tune directory")


def json_safe(obj: Any) -> Any:
    """Non-finite floats replaced by None, recursively (JSON has no nan/inf)."""
    from auvctl.sweep import json_safe as _json_safe

    return _json_safe(obj)


def split_values(raw: str) -> list[str]:
    """``1,2,[3, 4]`` split at its top-level commas (the ``--grid`` syntax)."""
    from auvctl.sweep import split_values as _split

    return _split(raw)


def vary_specs(texts: list[str] | tuple[str, ...], nominal_doc: dict[str, Any]) -> list[Any]:
    """``--vary``-style specs (``PATH=10%``, ``PATH=0.5``) with their nominal values attached.

    Raises
    ------
    ScenarioError
        A malformed spec, or a path that is not a number of the scenario (naming ``--vary``).
    """
    from auvctl import sweep

    return sweep.resolve_vary([sweep.VarySpec.parse(t) for t in texts], nominal_doc)


def draw_plan(
    nominal_doc: dict[str, Any], k: int, seed: int, vary: list[Any], distribution: str, noise_seed: str | int
) -> list[Any]:
    """The K draws of ``auvctl sweep --runs K --seed SEED`` (each with ``draw``, ``seed``,
    ``drawn``, ``noise_seed``)."""
    from auvctl import sweep

    return sweep.plan(nominal_doc, k, seed, vary, (), distribution, noise_seed)


__all__ = [
    "draw_plan",
    "json_safe",
    "software",
    "split_values",
    "tune_dir",
    "utc_iso",
    "utc_stamp",
    "vary_specs",
    "write_json_atomic",
]

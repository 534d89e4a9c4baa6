"""Where scenario and vehicle files are found: by path, or by name in the libraries.

The scenarios and vehicles that ship with auvctl are package data (``auvctl.scenarios``, whose
source is the project's top-level ``scenarios/`` directory; pyproject.toml maps one to the
other), so they are there in an installed wheel as in a checkout.

- A scenario name (``case1``) is looked up in ``$AUVCTL_SCENARIOS`` (directories separated by
  ``os.pathsep``), then ``./scenarios``, then the package's: a scenario of your own shadows a
  shipped one of the same name.
- A vehicle name (``vehicle = "paper-table2"``) is looked up in the package's ``vehicles/``,
  then ``./scenarios/vehicles``, then each ``$AUVCTL_SCENARIOS/vehicles``: the shipped names
  always mean the shipped files (``paper-table2`` is the paper's Table 2 wherever the scenario
  was copied to); give a path to use another file. A vehicle path (anything ending in
  ``.toml`` or holding a ``/``) is relative to the scenario file that names it.

The file a name resolved to is recorded (``vehicle.source``; the scenario's path in the run's
manifest), so a run always says which file it read.
"""

from __future__ import annotations

import difflib
import importlib.util
import os
from functools import lru_cache
from pathlib import Path

from auvctl.scenario.errors import ScenarioError
from auvctl.scenario.files import check_regular

_CHECKOUT = Path(__file__).resolve().parents[2] / "scenarios"  # a source tree run without installing


@lru_cache(maxsize=1)
def package_dir() -> Path:
    """The directory of the scenarios shipped with auvctl (the package data ``auvctl.scenarios``;
    found once per process, as installed packages do not move)."""
    try:
        spec = importlib.util.find_spec("auvctl.scenarios")
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations)))
    return _CHECKOUT


def _user_dirs() -> list[Path]:
    return [Path(p) for p in os.environ.get("AUVCTL_SCENARIOS", "").split(os.pathsep) if p]


def _existing(dirs: list[Path]) -> list[Path]:
    seen, out = set(), []
    for d in dirs:
        try:
            key = d.resolve()
            if key in seen or not d.is_dir():
                continue
        except (OSError, ValueError):
            continue
        seen.add(key)
        out.append(d)
    return out


def scenario_dirs() -> list[Path]:
    """Where scenario names are looked up, in order: $AUVCTL_SCENARIOS, ./scenarios, the package's."""
    return _existing([*_user_dirs(), Path.cwd() / "scenarios", package_dir()])


def vehicle_dirs() -> list[Path]:
    """Where vehicle names are looked up, in order: the package's vehicles, ./scenarios/vehicles,
    $AUVCTL_SCENARIOS/vehicles."""
    return _existing(
        [package_dir() / "vehicles", Path.cwd() / "scenarios" / "vehicles", *(d / "vehicles" for d in _user_dirs())]
    )


def _names(dirs: list[Path]) -> dict[str, Path]:
    found: dict[str, Path] = {}
    for d in dirs:
        for path in sorted(d.glob("*.toml")):
            found.setdefault(path.stem, path)
    return found


def available() -> dict[str, Path]:
    """Scenario name -> file, for every ``*.toml`` directly in the scenario directories."""
    return _names(scenario_dirs())


def vehicles() -> dict[str, Path]:
    """Vehicle name -> file, for every ``*.toml`` directly in the vehicle directories."""
    return _names(vehicle_dirs())


def is_path(text: str) -> bool:
    """Whether a scenario or vehicle reference is a path (ends in .toml or holds a separator), not a name.

    Parameters
    ----------
    text : str
        The reference as written (``case1``, ``my.toml``, ``../vehicles/v``).

    Returns
    -------
    bool
        True when ``text`` ends in ``.toml`` or holds ``os.sep`` (or ``os.altsep``).
    """
    return text.endswith(".toml") or os.sep in text or (os.altsep is not None and os.altsep in text)


def find(name_or_path: str | Path) -> Path:
    """A scenario file from a path or a name in :func:`scenario_dirs`.

    Parameters
    ----------
    name_or_path : str or Path
        A :class:`~pathlib.Path` (always a path), a path text (:func:`is_path`), or a name; a
        name that is no scenario's but exists in the working directory is taken as a path.

    Returns
    -------
    Path
        The scenario file (a regular file; a name's file from :func:`available`).

    Raises
    ------
    ScenarioError
        No scenario of that name (with the nearest one and where it looked), or a path that is
        not a regular file (saying what it is).
    """
    text = str(name_or_path)
    known = available()
    if isinstance(name_or_path, Path) or is_path(text) or (text not in known and os.path.lexists(text)):
        path = Path(name_or_path)
        check_regular(path, "scenario file")
        return path
    if text in known:
        return known[text]
    near = difflib.get_close_matches(text, list(known), n=1)
    hint = f" (did you mean `{near[0]}`?)" if near else ""
    raise ScenarioError(
        f"no scenario named `{text}`{hint}; available: {', '.join(known) or 'none'} "
        f"(looked in {', '.join(str(d) for d in scenario_dirs())}); a path to a .toml file works too"
    )


def find_vehicle(reference: str, base: Path, owner: Path | str, field: str = "vehicle") -> Path:
    """The vehicle file a scenario's ``vehicle = "..."`` names.

    Parameters
    ----------
    reference : str
        A name in :func:`vehicle_dirs` (``paper-table2``) or a path (relative to ``base``).
    base : Path
        The directory of the scenario file (the working directory for ``--set vehicle=...``).
    owner : Path or str
        The scenario file, for errors.
    field : str
        The field that names it (``vehicle``, or ``model``), for errors.

    Returns
    -------
    Path
        The vehicle file: ``base / reference`` for a relative path, else the library's file.

    Raises
    ------
    ScenarioError
        An unknown name (with the nearest and where it looked), or a path that is not a regular
        file (saying what it is).
    """
    if "\x00" in reference or not reference.strip():
        raise ScenarioError(
            f"{reference!r} is neither a vehicle name nor a path to a vehicle file", file=owner, field=field
        )
    if is_path(reference):
        path = Path(reference)
        path = path if path.is_absolute() else base / path
        check_regular(path, "vehicle file", owner, field)
        return path
    known = vehicles()
    if reference in known:
        return known[reference]
    near = difflib.get_close_matches(reference, list(known), n=1)
    hint = f" (did you mean `{near[0]}`?)" if near else ""
    raise ScenarioError(
        f"no vehicle named `{reference}`{hint}; available: {', '.join(known) or 'none'} "
        f"(looked in {', '.join(str(d) for d in vehicle_dirs())}); a path to a .toml file "
        "(relative to the scenario file) works too",
        file=owner,
        field=field,
    )


__all__ = ["available", "find", "find_vehicle", "is_path", "package_dir", "scenario_dirs", "vehicle_dirs", "vehicles"]

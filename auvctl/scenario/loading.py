"""Finding, reading, overriding and validating scenario files.

Order: read the TOML (safe: ``tomllib``, data only) -> inline the vehicle file it names (paths
resolve relative to the scenario file) -> apply ``--set dotted.path=value`` overrides -> validate
with :class:`~auvctl.scenario.models.Scenario`. Every failure is a :class:`ScenarioError`.
"""

from __future__ import annotations

import copy
import difflib
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from auvctl.scenario.errors import ScenarioError, describe
from auvctl.scenario.models import Scenario

PACKAGE_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def scenario_dirs() -> list[Path]:
    """Where scenario names are looked up: $AUVCTL_SCENARIOS, ./scenarios, the project's own."""
    dirs = [Path(p) for p in os.environ.get("AUVCTL_SCENARIOS", "").split(os.pathsep) if p]
    dirs += [Path.cwd() / "scenarios", PACKAGE_SCENARIOS]
    seen, out = set(), []
    for d in dirs:
        key = d.resolve()
        if key not in seen and d.is_dir():
            seen.add(key)
            out.append(d)
    return out


def available() -> dict[str, Path]:
    """Scenario name -> file, for every ``*.toml`` directly in the scenario directories."""
    found: dict[str, Path] = {}
    for d in scenario_dirs():
        for path in sorted(d.glob("*.toml")):
            found.setdefault(path.stem, path)
    return found


def find(name_or_path: str | Path) -> Path:
    """A scenario file from a path or a name in :func:`scenario_dirs`."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or os.sep in str(name_or_path):
        if not path.is_file():
            raise ScenarioError("no such scenario file", file=path)
        return path
    known = available()
    if str(name_or_path) in known:
        return known[str(name_or_path)]
    near = difflib.get_close_matches(str(name_or_path), list(known), n=1)
    hint = f" (did you mean `{near[0]}`?)" if near else ""
    raise ScenarioError(
        f"no scenario named `{name_or_path}`{hint}; available: {', '.join(known) or 'none'} "
        f"(looked in {', '.join(str(d) for d in scenario_dirs())}); a path to a .toml file works too"
    )


def read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("no such file", file=path) from None
    except IsADirectoryError:
        raise ScenarioError("is a directory, not a scenario file", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read the file ({exc})", file=path) from None


def read_toml(path: Path, text: str | None = None) -> dict[str, Any]:
    text = read_text(path) if text is None else text
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # tomllib's message ends with "(at line L, column C)".
        line = getattr(exc, "lineno", None)
        raise ScenarioError(f"TOML syntax error: {exc}", file=path, line=line) from None


def _resolve_vehicle(doc: dict[str, Any], base: Path, file: Path) -> Path | None:
    """Inline the vehicle file ``doc["vehicle"]`` names (relative to ``base``); return its path."""
    vehicle = doc.get("vehicle")
    if isinstance(vehicle, str):
        vpath = (base / vehicle).resolve() if not Path(vehicle).is_absolute() else Path(vehicle)
        if not vpath.is_file():
            raise ScenarioError(f"vehicle file {vehicle!r} not found (looked at {vpath})", file=file, field="vehicle")
        params = read_toml(vpath)
        params.setdefault("source", str(vpath))
        doc["vehicle"] = params
        return vpath
    return None


def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML value (``1.5``, ``[1, 2]``, ``{kind = "sine"}``, ``true``), else a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_override(doc: dict[str, Any], assignment: str) -> None:
    """Apply one ``dotted.path=value`` to the raw document (validation comes after)."""
    path, sep, raw = assignment.partition("=")
    path = path.strip()
    if not sep or not path or any(not p for p in path.split(".")):
        raise ScenarioError(
            f"--set {assignment!r}: expected dotted.path=value, e.g. --set dt=0.005 or --set controllers.hsmc.k=2",
            field=path or None,
        )
    keys = path.split(".")
    node: Any = doc
    for i, key in enumerate(keys[:-1]):
        if isinstance(node, list):
            node = _list_item(node, key, keys[: i + 1])
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"--set {assignment!r}: `{'.'.join(keys[:i])}` is not a table", field=path)
        if key not in node or not isinstance(node[key], (dict, list)):
            node[key] = {}
        node = node[key]
    value = parse_value(raw.strip())
    last = keys[-1]
    if isinstance(node, list):
        idx = int(last) if last.isdigit() else None
        if idx is None or idx >= len(node):
            raise ScenarioError(f"--set {assignment!r}: no item {last} in a list of {len(node)}", field=path)
        node[idx] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError(f"--set {assignment!r}: `{'.'.join(keys[:-1])}` is not a table", field=path)


def _list_item(node: list, key: str, keys: list[str]):
    if not key.isdigit() or int(key) >= len(node):
        raise ScenarioError(
            f"no item {key} in the list at `{'.'.join(keys[:-1])}` ({len(node)} items)", field=".".join(keys)
        )
    return node[int(key)]


@dataclass(frozen=True)
class Loaded:
    """A validated scenario with where it came from (``text``: the file's source, for line numbers)."""

    scenario: Scenario
    file: Path | None
    overrides: tuple[str, ...]
    text: str | None = None


def load(name_or_path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Loaded:
    """Find, read, override and validate a scenario."""
    file = find(name_or_path)
    text = read_text(file)
    doc = read_toml(file, text)
    return Loaded(from_document(doc, file=file, overrides=overrides, text=text), file, tuple(overrides), text)


def from_document(doc: dict[str, Any], file: Path | None = None, overrides=(), text: str | None = None) -> Scenario:
    """Validate a raw scenario document (a dict as read from TOML; ``text`` for line numbers)."""
    if not isinstance(doc, dict):
        raise ScenarioError(f"a scenario is a table of fields, got {type(doc).__name__}", file=file)
    doc = copy.deepcopy(doc)
    base = file.resolve().parent if file else Path.cwd()
    vfile = _resolve_vehicle(doc, base, file or Path("<document>"))
    for assignment in overrides:
        apply_override(doc, assignment)
    vfile = _resolve_vehicle(doc, Path.cwd(), file or Path("<document>")) or vfile  # --set vehicle=path
    try:
        return Scenario.model_validate(doc)
    except ValidationError as exc:
        vtext = read_text(vfile) if vfile else None
        err = describe(exc, file, Scenario, text=None if overrides else text, vehicle_file=vfile, vehicle_text=vtext)
        if overrides:
            err.args = (err.args[0] + f" (after the overrides {', '.join('--set ' + o for o in overrides)})",)
        raise err from None

"""Reading, overriding and validating scenario files.

Order: find the file (:mod:`auvctl.scenario.library`: a path, or a name) -> read the TOML
(:mod:`auvctl.scenario.files`: regular files only, size and depth capped; ``tomllib``, data
only) -> inline the vehicle file it names (a name from the vehicle library, or a path relative
to the scenario file) -> apply ``--set dotted.path=value`` overrides -> validate with
:class:`~auvctl.scenario.models.Scenario`. Every failure is a :class:`ScenarioError`.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from auvctl.scenario.errors import ScenarioError, describe
from auvctl.scenario.files import MAX_DEPTH, copy_document, read_text, read_toml, too_deep
from auvctl.scenario.library import available, find, find_vehicle, package_dir, scenario_dirs, vehicle_dirs
from auvctl.scenario.models import Scenario


def _resolve_vehicle(
    doc: dict[str, Any], base: Path, file: Path | str, key: str = "vehicle"
) -> tuple[Path, str] | None:
    """Inline the vehicle file ``doc[key]`` names (a name, or a path relative to ``base``);
    return its path and text (for errors in its coefficients). ``key``: ``vehicle`` or ``model``."""
    vehicle = doc.get(key)
    if not isinstance(vehicle, str):
        return None
    vpath = find_vehicle(vehicle, base, file, key)
    params, text = read_toml(vpath, "vehicle file", file, key)
    params.setdefault("source", str(vpath))
    doc[key] = params
    return vpath, text


def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML value (``1.5``, ``[1, 2]``, ``{kind = "sine"}``, ``true``), else a string.

    Parameters
    ----------
    text : str
        The text after ``=`` (stripped).

    Returns
    -------
    Any
        The TOML value it parses as (a float, int, bool, str, list or dict); ``text`` itself when
        it is not TOML (``--set name=case9`` needs no quotes).

    Raises
    ------
    ScenarioError
        The value nests deeper than the files may (:data:`~auvctl.scenario.files.MAX_DEPTH`).
    """
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        value = None
    if value is None or too_deep(value):
        raise ScenarioError(f"--set value {text[:40]!r}...: nests more than {MAX_DEPTH} levels deep (the limit)")
    return value


def apply_override(doc: dict[str, Any], assignment: str) -> None:
    """Apply one ``dotted.path=value`` to the raw document (validation comes after).

    Missing tables on the path are created (and a non-table there is replaced by one); an
    integer key indexes an existing list (``reference.x.terms.0.amplitude=2``).

    Parameters
    ----------
    doc : dict of str to Any
        The raw document, changed in place.
    assignment : str
        ``dotted.path=value``; the value is read by :func:`parse_value`.

    Raises
    ------
    ScenarioError
        Not ``path=value``; a line break in it (it would hide a second assignment); a path
        through something that is not a table or a list.
    """
    if "\n" in assignment or "\r" in assignment:
        raise ScenarioError(
            f"--set {assignment!r}: a --set is one line, dotted.path=value (a line break would hide a second "
            "assignment); give each assignment its own --set",
            field=assignment.partition("=")[0].strip() or None,
        )
    path, sep, raw = assignment.partition("=")
    path = path.strip()
    if not sep or not path or any(not p for p in path.split(".")):
        raise ScenarioError(
            f"--set {assignment!r}: expected dotted.path=value, e.g. --set dt=0.005 or --set controllers.hsmc.k=2",
            field=path or None,
        )
    keys = path.split(".")
    if len(keys) > MAX_DEPTH:
        raise ScenarioError(f"--set {assignment[:60]!r}...: a path deeper than {MAX_DEPTH} keys (the limit)")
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
    # the value sits len(keys) levels down: together they must stay within the limit (the rest of
    # the document was checked when it was copied, so this keeps the whole within it)
    if too_deep(value, MAX_DEPTH - len(keys)):
        raise ScenarioError(
            f"--set {assignment[:60]!r}...: the path and its value nest more than {MAX_DEPTH} levels deep (the limit)",
            field=path,
        )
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
    """A validated scenario with where it came from (``text``: the file's source, for line numbers).

    Attributes
    ----------
    scenario : Scenario
        The validated scenario, overrides applied.
    file : Path or None
        The scenario file; None for a scenario built in memory.
    overrides : tuple of str
        The ``dotted.path=value`` assignments applied, in order.
    text : str or None
        The file's TOML source (before the overrides), for line numbers in later errors.
    """

    scenario: Scenario
    file: Path | None
    overrides: tuple[str, ...]
    text: str | None = None


def load(name_or_path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Loaded:
    """Find, read, override and validate a scenario.

    Parameters
    ----------
    name_or_path : str or Path
        A scenario name (see :func:`~auvctl.scenario.library.scenario_dirs`) or a path to a file.
    overrides : sequence of str
        ``dotted.path=value`` assignments applied before validation (``--set``).

    Returns
    -------
    Loaded

    Raises
    ------
    ScenarioError
        Anything wrong with the file, its vehicle, the overrides or the scenario they make.
    """
    file = find(name_or_path)
    doc, text = read_toml(file, "scenario file")
    return Loaded(from_document(doc, file=file, overrides=overrides, text=text), file, tuple(overrides), text)


def from_document(doc: dict[str, Any], file: Path | None = None, overrides=(), text: str | None = None) -> Scenario:
    """Validate a raw scenario document (a dict as read from TOML; ``text`` for line numbers).

    A vehicle given as a string is read first (a name, or a path relative to ``file``'s
    directory); a ``--set vehicle=...`` names one relative to the working directory.

    Parameters
    ----------
    doc : dict of str to Any
        The raw document; not changed (a deep copy is overridden and validated).
    file : Path, optional
        The file it was read from: the base of a relative vehicle path, and named in errors.
        None: the working directory is the base.
    overrides : sequence of str
        ``dotted.path=value`` assignments applied before validation (:func:`apply_override`).
    text : str, optional
        The file's source, for line numbers (not used once there are overrides: the lines would
        no longer match).

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        The first problem found, as one paragraph naming the file, the field and the line.
    """
    where = file or "<document>"
    if not isinstance(doc, dict):
        raise ScenarioError(f"a scenario is a table of fields, got {type(doc).__name__}", file=file)
    doc = copy_document(doc, file, "the scenario")  # the caller's document is never changed
    base = file.resolve().parent if file else Path.cwd()
    vehicle = _resolve_vehicle(doc, base, where)
    _resolve_vehicle(doc, base, where, "model")
    for assignment in overrides:
        apply_override(doc, assignment)
    vehicle = _resolve_vehicle(doc, Path.cwd(), where) or vehicle  # --set vehicle=name-or-path
    _resolve_vehicle(doc, Path.cwd(), where, "model")  # --set model=name-or-path
    try:
        return Scenario.model_validate(doc)
    except ValidationError as exc:
        vfile, vtext = vehicle if vehicle else (None, None)
        err = describe(exc, file, Scenario, text=None if overrides else text, vehicle_file=vfile, vehicle_text=vtext)
        if overrides:
            err.args = (err.args[0] + f" (after the overrides {', '.join('--set ' + o for o in overrides)})",)
        raise err from None


__all__ = [
    "Loaded",
    "apply_override",
    "available",
    "find",
    "from_document",
    "load",
    "package_dir",
    "parse_value",
    "read_text",
    "scenario_dirs",
    "vehicle_dirs",
]

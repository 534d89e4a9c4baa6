"""Python values as scenario input: ``{"dt": 0.005}`` as the ``--set`` assignment ``dt=0.005``,
a scenario given as a name, a path or a :class:`~auvctl.scenario.Scenario`, sweep specs as dicts."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from auvctl.scenario import Loaded, Scenario

Overrides = Mapping[str, Any] | Sequence[str] | None


def toml_value(value: Any) -> str:
    """A Python value as the TOML text ``--set`` reads (numbers, booleans, strings, lists, tables).

    Parameters
    ----------
    value : Any
        A bool, int, float (``nan`` and ``inf`` included), str, mapping, list or tuple of these
        (nested), or a numpy scalar (taken through ``.item()``).

    Returns
    -------
    str
        Its TOML form: ``true``, ``0.005`` (``repr``, so floats round-trip), ``"text"``,
        ``[1, 2]``, ``{"k" = 1}``.

    Raises
    ------
    ScenarioError
        A value of any other type (None, a set, an object): it has no TOML form.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if hasattr(value, "item"):  # a numpy scalar
        return toml_value(value.item())
    from auvctl.scenario import ScenarioError

    raise ScenarioError(f"override value {value!r}: a {type(value).__name__} has no TOML form (numbers, booleans, "
                        "strings, lists and tables do)")  # fmt: skip


def assignments(overrides: Overrides) -> list[str]:
    """``{"dt": 0.005}`` or ``["dt=0.005"]`` as the ``--set`` assignments they stand for.

    Parameters
    ----------
    overrides : mapping of str to Any, sequence of str, str or None
        A mapping of dotted paths to Python values (each value through :func:`toml_value`),
        ``path=value`` texts taken as given (one string is one assignment), or None for none.

    Returns
    -------
    list of str
        The ``dotted.path=value`` assignments, in the given order.

    Raises
    ------
    ScenarioError
        A mapping value with no TOML form (:func:`toml_value`).
    """
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        return [f"{k}={toml_value(v)}" for k, v in overrides.items()]
    return [str(o) for o in overrides]


def load_scenario(scenario: str | Path | Scenario, overrides: Overrides) -> Loaded:
    """A scenario name, path or :class:`~auvctl.scenario.Scenario`, validated with the overrides.

    Parameters
    ----------
    scenario : str, Path or Scenario
        A library name or a file path (read by :func:`~auvctl.scenario.load`), or a scenario
        already built: without overrides it is used as is; with them, its JSON dump is
        overridden and validated again.
    overrides : Overrides
        The ``--set`` assignments to apply (see :func:`assignments`).

    Returns
    -------
    Loaded
        The validated scenario; ``file`` and ``text`` are None when ``scenario`` was a
        :class:`~auvctl.scenario.Scenario`.

    Raises
    ------
    ScenarioError
        An unknown name, an unreadable or invalid file, a bad override.
    """
    from auvctl.scenario import Loaded, Scenario, from_document, load

    sets = assignments(overrides)
    if isinstance(scenario, Scenario):
        doc = scenario.model_dump(mode="json")
        return Loaded(from_document(doc, overrides=sets) if sets else scenario, None, tuple(sets))
    return load(scenario, sets)


def sweep_specs(items: Mapping[str, Any] | Sequence[str] | str | None, grid: bool) -> tuple[str, ...]:
    """``{"vehicle.m": "10%"}`` / ``{"controllers.hsmc.k": [1, 2]}`` or their ``PATH=...`` texts.

    Parameters
    ----------
    items : mapping of str to Any, sequence of str, str or None
        A mapping of dotted paths to specs, ``PATH=...`` texts taken as given (one string is one
        spec), or None for none.
    grid : bool
        True for ``--grid`` specs: a mapping value is a list of grid values (a scalar is a list of
        one), written comma-separated in TOML form. False for ``--vary`` specs (a spread, absolute or
        relative): a string value (``"10%"``) is kept verbatim, a number (``0.5``) goes through
        :func:`toml_value`.

    Returns
    -------
    tuple of str
        The ``PATH=SPEC`` texts, in the given order (parsed later by the sweep planner).

    Raises
    ------
    ScenarioError
        A value with no TOML form (:func:`toml_value`).
    """
    if items is None:
        return ()
    if isinstance(items, str):
        return (items,)
    if isinstance(items, Mapping):
        out = []
        for k, v in items.items():
            if grid:
                values = v if isinstance(v, (list, tuple)) else [v]
                out.append(f"{k}={','.join(toml_value(x) for x in values)}")
            else:
                out.append(f"{k}={v}" if isinstance(v, str) else f"{k}={toml_value(v)}")
        return tuple(out)
    return tuple(str(i) for i in items)


__all__ = ["Overrides", "assignments", "load_scenario", "sweep_specs", "toml_value"]

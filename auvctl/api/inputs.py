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
    """A Python value as the TOML text ``--set`` reads (numbers, booleans, strings, lists, tables)."""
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
    """``{"dt": 0.005}`` or ``["dt=0.005"]`` as the ``--set`` assignments they stand for."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        return [f"{k}={toml_value(v)}" for k, v in overrides.items()]
    return [str(o) for o in overrides]


def load_scenario(scenario: str | Path | Scenario, overrides: Overrides) -> Loaded:
    """A scenario name, path or :class:`~auvctl.scenario.Scenario`, validated with the overrides."""
    from auvctl.scenario import Loaded, Scenario, from_document, load

    sets = assignments(overrides)
    if isinstance(scenario, Scenario):
        doc = scenario.model_dump(mode="json")
        return Loaded(from_document(doc, overrides=sets) if sets else scenario, None, tuple(sets))
    return load(scenario, sets)


def sweep_specs(items: Mapping[str, Any] | Sequence[str] | str | None, grid: bool) -> tuple[str, ...]:
    """``{"vehicle.m": "10%"}`` / ``{"controllers.hsmc.k": [1, 2]}`` or their ``PATH=...`` texts."""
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

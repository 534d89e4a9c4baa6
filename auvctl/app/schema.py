"""The JSON Schema of scenario files, with each built-in controller's gains spelled out."""

from __future__ import annotations

from typing import Any

from auvctl import controllers
from auvctl.scenario.models import Scenario


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) a scenario file is validated against (``auvctl scenarios schema``).

    Built from the :class:`~auvctl.scenario.models.Scenario` model, with ``controllers`` spelled out
    as one object per built-in controller (its ``Params`` gains, no other key allowed), and
    ``vehicle`` and ``model`` also accepting a vehicle-library name or a path to a vehicle file.
    """
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "auvctl scenario"
    props = {}
    defs = schema.setdefault("$defs", {})
    for name in controllers.names():
        params = controllers.get(name).Params.model_json_schema(ref_template="#/$defs/{model}")
        defs.update(params.pop("$defs", {}))
        props[name] = params
    schema["properties"]["controllers"] = {
        "type": "object",
        "description": "gains per controller name",
        "properties": props,
        "additionalProperties": False,
    }
    # A vehicle (and the controller's model) may also be a name from the vehicle library or a path.
    by_name = {
        "type": "string",
        "description": "a vehicle name from the library (e.g. paper-table2) or a path to a vehicle file, "
        "relative to the scenario file",
    }
    schema["properties"]["vehicle"] = {"anyOf": [schema["properties"]["vehicle"], by_name]}
    model = schema["properties"]["model"]
    schema["properties"]["model"] = {**model, "anyOf": [*model["anyOf"], by_name]}
    return schema

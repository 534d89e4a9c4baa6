"""The JSON profile's schemas: ours built from ``CHANNELS``, Foxglove's shipped as files.

Our messages (``auvctl.State``, ``auvctl.Reference``, ``auvctl.Error``, ``auvctl.Control``,
``auvctl.Current``, ``auvctl.Info``) are described by jsonschema documents built here from
:data:`auvctl.sim.trajectory.CHANNELS` (field names, units, descriptions), so the schema and the
messages cannot disagree. Foxglove's message types (``foxglove.FrameTransform``,
``foxglove.PoseInFrame``, ``foxglove.SceneUpdate``) are files under ``schemas/`` written to
Foxglove's layout (tests/sinks/test_foxglove.py checks them against ``foxglove-schemas-protobuf``).
Every number may be ``null``: a non-finite value (a diverged run).
"""

from __future__ import annotations

from importlib import resources

import orjson

from auvctl.sim.trajectory import CHANNELS
from auvctl.sinks.base import CONTROL_KINDS

NUMBER = ["number", "null"]
FOXGLOVE = ("foxglove.FrameTransform", "foxglove.PoseInFrame", "foxglove.SceneUpdate")


def foxglove_schema(name: str) -> bytes:
    """The bytes of a Foxglove schema file (``auvctl/sinks/mcap/schemas/<name>.json``).

    Parameters
    ----------
    name : str
        One of :data:`FOXGLOVE`, e.g. ``foxglove.SceneUpdate``.

    Returns
    -------
    bytes
        The file's JSON Schema text.

    Raises
    ------
    FileNotFoundError
        No such file shipped.
    """
    return resources.files("auvctl.sinks.mcap").joinpath("schemas", f"{name}.json").read_bytes()


def _fields(array: str) -> dict[str, dict]:
    ch = CHANNELS[array]
    return {
        label: {"type": NUMBER, "description": f"{ch.description}: {label} [{unit}]"}
        for label, unit in zip(ch.labels, ch.units)
    }


def _object(title: str, description: str, properties: dict[str, dict]) -> dict:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": list(properties),
    }


def _nested(description: str, properties: dict[str, dict]) -> dict:
    return {"type": "object", "description": description, "properties": properties, "required": list(properties)}


def auvctl_schema(name: str, info_labels: dict[str, tuple[str, ...]] | None = None) -> dict:
    """The jsonschema document of one of our message types (``auvctl.State``, ...).

    Parameters
    ----------
    name : str
        The type's name.
    info_labels : dict, optional
        For ``auvctl.Info``: the controller's diagnostics, name -> column labels.

    Returns
    -------
    dict
        The JSON Schema (draft 2020-12) document; every field required, numbers nullable.

    Raises
    ------
    KeyError
        An unknown name.
    """
    if name == "auvctl.State":
        props = {
            "t": {"type": "number", "description": "sim time [s]"},
            "step": {"type": "integer", "description": "sample index k (t = k dt)"},
            **_fields("eta"),
            **_fields("nu"),
        }
        return _object(name, "The true state at one sample: eta (world frame, z up) and nu (body frame).", props)
    if name == "auvctl.Reference":
        return _object(name, "The reference eta_d at one sample.", _fields("ref"))
    if name == "auvctl.Error":
        return _object(name, "The tracking error eta - eta_d at one sample.", _fields("error"))
    if name == "auvctl.Control":
        props = {kind: _nested(CHANNELS[arr].description, _fields(arr)) for kind, arr in CONTROL_KINDS.items()}
        return _object(name, "Forces and moments per DOF along the actuator chain, at one sample.", props)
    if name == "auvctl.Current":
        return _object(name, "The ocean current at one sample.", _fields("current"))
    if name == "auvctl.Info":
        props = {
            str(k): _nested(f"controller diagnostic {k}", {str(lab): {"type": NUMBER} for lab in labels})
            for k, labels in (info_labels or {}).items()
        }
        return _object(name, "The controller's diagnostics at one sample: {name: {label: value}}.", props)
    raise KeyError(name)


def schema_bytes(name: str, info_labels: dict[str, tuple[str, ...]] | None = None) -> bytes:
    """The schema record's data for ``name``: ours built, Foxglove's read from its file.

    Parameters
    ----------
    name : str
        The schema's name: ``auvctl.State``, ... or one of :data:`FOXGLOVE`.
    info_labels : dict of str to tuple of str, optional
        For ``auvctl.Info``: the controller's diagnostics, name -> column labels.

    Returns
    -------
    bytes
        The JSON Schema text (ours indented, with a final newline).

    Raises
    ------
    KeyError
        An unknown name.
    """
    if name in FOXGLOVE:
        return foxglove_schema(name)
    return orjson.dumps(auvctl_schema(name, info_labels), option=orjson.OPT_INDENT_2) + b"\n"

"""The MCAP's Foxglove messages against Foxglove's own layout: the message descriptors of the
``foxglove-schemas-protobuf`` package (PyPI, published by Foxglove).

Foxglove's JSON encoding of a schema is its protobuf layout with two conventions
(docs.foxglove.dev, "Message schemas" and "JSON" encoding): times and durations are
``{"sec": int, "nsec": int}`` (not protobuf's ``seconds``/``nanos``), and enums are their
numbers. Our schema files (``auvctl/sinks/mcap/schemas/foxglove.*.json``) and every /tf,
/auv/pose and scene message of a real run are checked against that layout, field by field.
"""

from __future__ import annotations

import json
from importlib import resources

import pytest
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.descriptor import Descriptor, FieldDescriptor
from mcap.reader import make_reader
from typer.testing import CliRunner

from auvctl.cli import app

DESCRIPTORS: dict[str, Descriptor] = {
    "foxglove.FrameTransform": FrameTransform.DESCRIPTOR,
    "foxglove.PoseInFrame": PoseInFrame.DESCRIPTOR,
    "foxglove.SceneUpdate": SceneUpdate.DESCRIPTOR,
}
TIME_TYPES = ("google.protobuf.Timestamp", "google.protobuf.Duration")
NUMBER = {FieldDescriptor.TYPE_DOUBLE, FieldDescriptor.TYPE_FLOAT}
INTEGER = {
    FieldDescriptor.TYPE_INT32,
    FieldDescriptor.TYPE_INT64,
    FieldDescriptor.TYPE_UINT32,
    FieldDescriptor.TYPE_UINT64,
    FieldDescriptor.TYPE_FIXED32,
    FieldDescriptor.TYPE_FIXED64,
    FieldDescriptor.TYPE_SINT32,
    FieldDescriptor.TYPE_SINT64,
    FieldDescriptor.TYPE_ENUM,
}


def json_type(field: FieldDescriptor) -> str:
    """The JSON type of one value of a (non-repeated view of a) protobuf field."""
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        return "object"
    if field.type in NUMBER:
        return "number"
    if field.type in INTEGER:
        return "integer"
    if field.type == FieldDescriptor.TYPE_BOOL:
        return "boolean"
    return "string"  # string, and bytes (base64)


def fields_of(desc: Descriptor) -> dict[str, FieldDescriptor] | None:
    """Field name -> descriptor; None for a time type (``{sec, nsec}`` in JSON)."""
    if desc.full_name in TIME_TYPES:
        return None
    return {f.name: f for f in desc.fields}


def _ours(name: str) -> dict:
    return json.loads(resources.files("auvctl.sinks.mcap").joinpath("schemas", f"{name}.json").read_text())


def check_schema(schema: dict, desc: Descriptor, path: str) -> None:
    """Our jsonschema object against a protobuf message: the same fields, each of its JSON type."""
    assert schema.get("type") == "object", path
    props = schema.get("properties", {})
    fields = fields_of(desc)
    if fields is None:
        assert set(props) == {"sec", "nsec"}, path
        return
    if not props:  # a primitive we never write (its arrays stay empty): named, not laid out
        assert schema.get("title") == desc.full_name, (path, schema.get("title"))
        return
    assert set(props) == set(fields), (path, set(props) ^ set(fields))
    assert set(schema.get("required", [])) == set(fields), path  # we write every field
    for name, f in fields.items():
        sub = props[name]
        if f.is_repeated:
            assert sub.get("type") == "array", f"{path}.{name}"
            sub = sub["items"]
        if f.type == FieldDescriptor.TYPE_MESSAGE:
            check_schema(sub, f.message_type, f"{path}.{name}")
        elif f.type == FieldDescriptor.TYPE_ENUM:
            assert set(sub["enum"]) <= {v.number for v in f.enum_type.values}, f"{path}.{name}"
        else:
            allowed = {json_type(f)} | ({"integer"} if json_type(f) == "number" else set())
            assert sub.get("type") in allowed, (f"{path}.{name}", sub.get("type"))


def check_message(msg, desc: Descriptor, path: str) -> None:
    """One JSON value against a protobuf message: every field present, none other, types right."""
    assert isinstance(msg, dict), path
    fields = fields_of(desc)
    if fields is None:
        assert set(msg) == {"sec", "nsec"} and all(type(v) is int for v in msg.values()), (path, msg)
        assert 0 <= msg["nsec"] < 10**9 and msg["sec"] >= 0, (path, msg)
        return
    assert set(msg) == set(fields), (path, set(msg) ^ set(fields))
    for name, f in fields.items():
        values = msg[name]
        if f.is_repeated:
            assert isinstance(values, list), f"{path}.{name}"
        else:
            values = [values]
        for v in values:
            where = f"{path}.{name}"
            if f.type == FieldDescriptor.TYPE_MESSAGE:
                check_message(v, f.message_type, where)
            elif json_type(f) == "number":
                assert type(v) in (int, float), (where, v)
            elif json_type(f) == "integer":
                assert type(v) is int, (where, v)
                if f.type == FieldDescriptor.TYPE_ENUM:
                    assert v in {e.number for e in f.enum_type.values}, (where, v)
            elif json_type(f) == "boolean":
                assert type(v) is bool, (where, v)
            else:
                assert isinstance(v, str), (where, v)


@pytest.mark.parametrize("name", list(DESCRIPTORS))
def test_our_schema_files_have_foxgloves_layout(name):
    ours = _ours(name)
    assert ours["title"] == name == DESCRIPTORS[name].full_name
    check_schema(ours, DESCRIPTORS[name], name)


@pytest.fixture(scope="module")
def messages(tmp_path_factory):
    """Every Foxglove-typed message of a real 12 s run of case 1, with a current."""
    out = tmp_path_factory.mktemp("fox") / "run"
    args = ["run", "case1", "-c", "hsmc", "--out", str(out), "--set", "duration=12", "--no-rerun"]
    result = CliRunner().invoke(app, [*args, "--set", "current.speed=0.3", "--set", "current.direction=30"])
    assert result.exit_code == 0, result.output
    by_topic: dict[str, tuple[str, list]] = {}
    with open(out / "run.mcap", "rb") as f:
        for schema, channel, message in make_reader(f, validate_crcs=True).iter_messages():
            if schema.name in DESCRIPTORS:
                by_topic.setdefault(channel.topic, (schema.name, []))[1].append(json.loads(message.data))
    return by_topic


def test_the_foxglove_topics(messages):
    assert {t: s for t, (s, _) in messages.items()} == {
        "/tf": "foxglove.FrameTransform",
        "/auv/pose": "foxglove.PoseInFrame",
        "/scene": "foxglove.SceneUpdate",
        "/scene/whole_path": "foxglove.SceneUpdate",
        "/scene/current": "foxglove.SceneUpdate",
    }
    assert len(messages["/tf"][1]) == len(messages["/auv/pose"][1]) == len(messages["/scene/current"][1]) == 1201


@pytest.mark.parametrize("topic", ["/tf", "/auv/pose", "/scene", "/scene/whole_path", "/scene/current"])
def test_every_foxglove_message_has_foxgloves_layout(messages, topic):
    name, batch = messages[topic]
    for msg in batch:
        check_message(msg, DESCRIPTORS[name], topic)

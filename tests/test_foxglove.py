"""The MCAP's Foxglove messages against Foxglove's own JSON schemas (shared/reference-foxglove-schemas).

Our schema files are our own; this checks that their layout, and every message written under
them, is what Foxglove's Plot and 3D panels expect.
"""

from __future__ import annotations

import json
from importlib import resources

import pytest
from typer.testing import CliRunner

from auvctl.cli import app
from tests.conftest import FOXGLOVE_SCHEMAS

jsonschema = pytest.importorskip("jsonschema")
NAMES = ("FrameTransform", "PoseInFrame", "SceneUpdate")
pytestmark = pytest.mark.skipif(
    not FOXGLOVE_SCHEMAS.is_dir(), reason="shared/reference-foxglove-schemas not beside the checkout"
)


def _reference(name: str) -> dict:
    return json.loads((FOXGLOVE_SCHEMAS / f"{name}.json").read_text())


def _ours(name: str) -> dict:
    return json.loads(resources.files("auvctl.sinks").joinpath("schemas", f"foxglove.{name}.json").read_text())


def _layout(schema: dict):
    """Property names and types, recursively (descriptions and required lists left out)."""
    out = {"type": schema.get("type")}
    if "properties" in schema:
        out["properties"] = {k: _layout(v) for k, v in schema["properties"].items()}
    if "items" in schema:
        out["items"] = _layout(schema["items"])
    return out


def _assert_within(ours: dict, ref: dict, path: str) -> None:
    """Every field our schema declares is Foxglove's, with Foxglove's type (we may leave out
    primitives we never write, e.g. SceneUpdate's spheres)."""
    assert ours.get("type") == ref.get("type"), path
    for key, sub in ours.get("properties", {}).items():
        assert key in ref.get("properties", {}), f"{path}.{key} is not a Foxglove field"
        _assert_within(sub, ref["properties"][key], f"{path}.{key}")
    if "items" in ours:
        _assert_within(ours["items"], ref["items"], f"{path}[]")


def _required(schema: dict, path: str = "") -> dict[str, set[str]]:
    out = {path: set(schema.get("required", []))} if "properties" in schema else {}
    for k, v in schema.get("properties", {}).items():
        out.update(_required(v, f"{path}.{k}"))
    if "items" in schema:
        out.update(_required(schema["items"], f"{path}[]"))
    return out


@pytest.mark.parametrize("name", NAMES)
def test_our_schema_files_have_foxgloves_layout(name):
    ours, ref = _ours(name), _reference(name)
    assert ours["title"] == ref["title"] == f"foxglove.{name}"
    _assert_within(_layout(ours), _layout(ref), name)
    # ours may require more (we always write every field), never less
    mine = _required(ours)
    for path, needed in _required(ref).items():
        if path in mine:
            assert needed <= mine[path], (path, needed - mine[path])


@pytest.fixture(scope="module")
def messages(tmp_path_factory):
    from mcap.reader import make_reader

    out = tmp_path_factory.mktemp("fox") / "run"
    result = CliRunner().invoke(
        app, ["run", "case1", "-c", "hsmc", "--out", str(out), "--set", "duration=12", "--no-rerun"]
    )
    assert result.exit_code == 0, result.stderr
    by_schema: dict[str, list[dict]] = {}
    with open(out / "run.mcap", "rb") as f:
        for schema, _channel, message in make_reader(f, validate_crcs=True).iter_messages():
            by_schema.setdefault(schema.name, []).append(json.loads(message.data))
    return by_schema


@pytest.mark.parametrize("name", NAMES)
def test_every_foxglove_message_validates_against_foxgloves_schema(messages, name):
    validator = jsonschema.Draft7Validator(_reference(name))
    batch = messages[f"foxglove.{name}"]
    assert batch
    for msg in batch:
        errors = list(validator.iter_errors(msg))
        assert not errors, [e.message for e in errors[:3]]

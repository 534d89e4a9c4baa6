"""MCAP sink: checked through the mcap package's reader (CRCs validated) and `rerun mcap check`."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from auvctl.sim.trajectory import Trajectory
from auvctl.sinks.base import RunMeta
from auvctl.sinks.mcap_sink import McapSink
from auvctl.sinks.readers import read_mcap
from tests.synthetic import make_blocks, make_meta

RERUN = shutil.which("rerun") or str(Path(__file__).resolve().parents[1] / ".venv" / "bin" / "rerun")
PER_STEP = ("/auv/state", "/auv/reference", "/auv/error", "/auv/control", "/tf", "/auv/pose", "/auv/info")
FOXGLOVE = {"/tf": "foxglove.FrameTransform", "/auv/pose": "foxglove.PoseInFrame", "/scene": "foxglove.SceneUpdate"}


def write_file(path: Path, blocks, log_every: int = 1, meta: RunMeta | None = None, status: str = "ok") -> McapSink:
    sink = McapSink(path, log_every=log_every)
    sink.open(meta or make_meta())
    for b in blocks:
        sink.write(b)
    sink.close(status)
    return sink


def read_raw(path: Path):
    """Everything through mcap's own reader, with CRC validation."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        msgs = [(ch.topic, sc.name, m) for sc, ch, m in reader.iter_messages(log_time_order=True)]
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        att = {a.name: bytes(a.data) for a in reader.iter_attachments()}
    return summary, msgs, meta, att


def mcap_check(path: Path) -> str:
    env = dict(os.environ, CI="1")  # rerun's analytics are off when CI is set
    out = subprocess.run([RERUN, "mcap", "check", str(path)], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def blocks():
    return make_blocks()


@pytest.fixture(scope="module")
def traj(blocks):
    return Trajectory.concat(blocks)


@pytest.mark.parametrize("log_every", [1, 3, 1000])
def test_counts_and_values(tmp_path, blocks, traj, log_every):
    path = tmp_path / "run.mcap"
    write_file(path, blocks, log_every)
    keep = np.arange(len(traj)) % log_every == 0
    n = int(keep.sum())
    summary, msgs, _, _ = read_raw(path)
    counts = {summary.channels[c].topic: k for c, k in summary.statistics.channel_message_counts.items()}
    for topic in PER_STEP:
        assert counts[topic] == n
        assert sum(1 for tp, _, _ in msgs if tp == topic) == n
    assert 1 <= counts["/scene"] <= len(blocks) + 1
    state = [json.loads(m.data) for tp, _, m in msgs if tp == "/auv/state"]
    t = traj.t[keep]
    assert [d["t"] for d in state] == t.tolist()
    assert [d["step"] for d in state] == np.flatnonzero(keep).tolist()
    ns = np.rint(t * 1e9).astype(np.int64).tolist()
    for topic in PER_STEP:
        times = [(m.log_time, m.publish_time) for tp, _, m in msgs if tp == topic]
        assert times == list(zip(ns, ns))
    np.testing.assert_array_equal([[d[k] for k in ("x", "y", "z", "psi")] for d in state], traj.eta[keep])
    np.testing.assert_array_equal([[d[k] for k in ("u", "v", "w", "r")] for d in state], traj.nu[keep])
    ctl = [json.loads(m.data) for tp, _, m in msgs if tp == "/auv/control"]
    np.testing.assert_array_equal(
        [[d["applied"][k] for k in ("surge", "sway", "heave", "yaw")] for d in ctl], traj.tau[keep]
    )
    np.testing.assert_array_equal(
        [[d["disturbance"][k] for k in ("surge", "sway", "heave", "yaw")] for d in ctl], traj.tau_dist[keep]
    )
    ref = [json.loads(m.data) for tp, _, m in msgs if tp == "/auv/reference"]
    np.testing.assert_array_equal([[d[k] for k in ("x", "y", "z", "psi")] for d in ref], traj.ref[keep])
    info = [json.loads(m.data) for tp, _, m in msgs if tp == "/auv/info"]
    np.testing.assert_array_equal([[d["S"]["s1"], d["S"]["s2"]] for d in info], traj.info["S"][keep])
    mcap_check(path)


def test_reader_roundtrip(tmp_path, blocks, traj):
    path = tmp_path / "run.mcap"
    write_file(path, blocks, 2)
    d = read_mcap(path)
    keep = slice(0, None, 2)
    for name in ("t", "eta", "nu", "ref", "error", "tau_cmd", "tau_dist", "tau"):
        np.testing.assert_array_equal(d[name], getattr(traj, name)[keep], err_msg=name)
    np.testing.assert_array_equal(d["info"]["S"], traj.info["S"][keep])
    assert d["info_labels"] == {"S": ("s1", "s2")}
    assert d["scenario"] == make_meta().scenario
    assert d["metadata"]["run"]["run_id"] == "case1-hsmc-20261213T010203Z"
    assert d["metadata"]["run"]["controller"] == "hsmc"
    assert json.loads(d["metadata"]["run"]["software"])["auvctl"] == "0.1.0"
    assert d["status"]["status"] == "ok"


def test_foxglove_messages(tmp_path, blocks, traj):
    path = tmp_path / "run.mcap"
    write_file(path, blocks)
    summary, msgs, _, _ = read_raw(path)
    by_topic = {summary.channels[c].topic: summary.schemas[summary.channels[c].schema_id] for c in summary.channels}
    for topic, schema in by_topic.items():
        assert (
            schema.encoding == "jsonschema"
            and summary.channels[
                next(c for c in summary.channels if summary.channels[c].topic == topic)
            ].message_encoding
            == "json"
        )
        js = json.loads(schema.data)
        first = json.loads(next(m.data for tp, _, m in msgs if tp == topic))
        assert set(js.get("required", [])) <= set(first), topic
    for topic, name in FOXGLOVE.items():
        assert by_topic[topic].name == name
    tf = [json.loads(m.data) for tp, _, m in msgs if tp == "/tf"]
    psi = traj.eta[:, 3]
    assert tf[0]["parent_frame_id"] == "world" and tf[0]["child_frame_id"] == "base_link"
    q = np.array([[d["rotation"][k] for k in "xyzw"] for d in tf])
    np.testing.assert_allclose(q[:, 2], np.sin(psi / 2), atol=1e-15)
    np.testing.assert_allclose(q[:, 3], np.cos(psi / 2), atol=1e-15)
    np.testing.assert_array_equal([[d["translation"][k] for k in "xyz"] for d in tf], traj.eta[:, :3])
    stamp = np.array([d["timestamp"]["sec"] * 10**9 + d["timestamp"]["nsec"] for d in tf])
    np.testing.assert_array_equal(stamp, np.rint(traj.t * 1e9).astype(np.int64))
    pose = json.loads(next(m.data for tp, _, m in msgs if tp == "/auv/pose"))
    assert pose["frame_id"] == "world" and set(pose["pose"]) == {"position", "orientation"}
    scenes = [json.loads(m.data) for tp, _, m in msgs if tp == "/scene"]
    ids = [e["id"] for e in scenes[-1]["entities"]]
    assert ids == ["hull", "reference_path", "travelled_path"]
    hull = scenes[0]["entities"][0]
    assert hull["frame_id"] == "base_link" and hull["frame_locked"] and len(hull["cubes"]) == 1
    assert len(scenes[-1]["entities"][1]["lines"][0]["points"]) == len(range(0, len(traj), 10))


def test_deterministic_payloads(tmp_path, blocks):
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    write_file(a, blocks)
    write_file(b, blocks)
    pa = [(tp, m.log_time, m.data) for tp, _, m in read_raw(a)[1]]
    pb = [(tp, m.log_time, m.data) for tp, _, m in read_raw(b)[1]]
    assert pa == pb
    assert a.read_bytes() == b.read_bytes()  # nothing from the wall clock anywhere in the file


def test_non_finite_values_are_null(tmp_path):
    blocks = make_blocks(n=500, size=250)
    blocks[1].eta[100:, 0] = np.nan
    blocks[1].tau[100:, 1] = np.inf
    path = tmp_path / "diverged.mcap"
    write_file(path, blocks, status="diverged")
    _, msgs, meta, _ = read_raw(path)
    for _, _, m in msgs:
        json.loads(m.data)  # strict JSON: no NaN / Infinity tokens
        assert b"NaN" not in m.data and b"Infinity" not in m.data
    d = read_mcap(path)
    assert np.isnan(d["eta"][350:, 0]).all() and np.isfinite(d["eta"][:350, 0]).all()
    assert np.isnan(d["tau"][350:, 1]).all()
    assert meta["status"]["status"] == "diverged"
    mcap_check(path)


def test_close_after_exception_leaves_valid_file(tmp_path, blocks):
    path = tmp_path / "crash.mcap"
    sink = McapSink(path)
    sink.open(make_meta())
    sink.write(blocks[0])
    bad = make_blocks(n=1400, size=700)[1]
    bad.eta = bad.eta[:10]  # wrong shape: fails inside write
    with pytest.raises(Exception):
        sink.write(bad)
    sink.close("error", "IndexError in the simulation")
    sink.close("error", "again")  # idempotent
    _summary, msgs, meta, _ = read_raw(path)
    assert sum(1 for tp, _, _ in msgs if tp == "/auv/state") == len(blocks[0])
    assert meta["status"] == {
        "status": "error",
        "message": "IndexError in the simulation",
        "steps_logged": str(len(blocks[0])),
        "last_log_time_ns": str(round(blocks[0].t[-1] * 1e9)),
    }
    mcap_check(path)


def test_close_before_any_block_and_without_open(tmp_path):
    path = tmp_path / "empty.mcap"
    sink = McapSink(path)
    sink.open(make_meta(info=False))
    sink.close("interrupted", "SIGINT")
    _summary, msgs, meta, att = read_raw(path)
    assert msgs == [] and meta["status"]["status"] == "interrupted" and "scenario.json" in att
    McapSink(tmp_path / "never.mcap").close("error")  # no open: nothing to do, no error
    assert not (tmp_path / "never.mcap").exists()


def test_info_without_labels_in_meta(tmp_path):
    blocks = make_blocks(n=300, size=100)
    path = tmp_path / "x.mcap"
    write_file(path, blocks, meta=make_meta(info=False))
    d = read_mcap(path)
    assert d["info_labels"] == {"S": ("0", "1")}
    assert d["info"]["S"].shape == (300, 2)


def test_schema_files_are_packaged():
    from auvctl.sinks.mcap_sink import SCHEMA_OF, load_schema

    for name in set(SCHEMA_OF.values()):
        d = json.loads(load_schema(name))
        assert d["title"] == name and d["type"] == "object"

"""Rerun sink and overlay: checked with `rerun rrd verify` and rerun's own RrdReader."""

from __future__ import annotations

import os

os.environ.setdefault("CI", "1")  # Rerun's analytics are disabled whenever CI is set (no RERUN_ANALYTICS var)

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from auvctl.sim.trajectory import Trajectory
from auvctl.sinks.overlay import write_overlay
from auvctl.sinks.readers import read_rrd
from auvctl.sinks.rerun_sink import RerunSink
from tests.synthetic import make_blocks, make_meta

RERUN = shutil.which("rerun") or str(Path(__file__).resolve().parents[1] / ".venv" / "bin" / "rerun")


def verify(path: Path) -> None:
    env = dict(os.environ, CI="1")
    out = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, env=env, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "1 file verified without error." in text, text  # rerun 0.41 prints this on stderr


def scalars(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """entity -> (step, sim_time ns, value), straight from rerun's reader."""
    reader = RrdReader(str(path))
    parts: dict[str, list] = {}
    for chunk in reader.stream():
        if chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if "Scalars:scalars" not in rb.schema.names:
            continue
        parts.setdefault(chunk.entity_path, []).append(
            (
                rb.column("step").to_numpy(zero_copy_only=False),
                rb.column("sim_time").cast("int64").to_numpy(zero_copy_only=False),
                rb.column("Scalars:scalars").flatten().to_numpy(zero_copy_only=False),
            )
        )
    out = {}
    for ent, ps in parts.items():
        step, ns, val = (np.concatenate([p[i] for p in ps]) for i in range(3))
        o = np.argsort(step, kind="stable")
        out[ent] = (step[o], ns[o], val[o])
    return out


def blueprint_views(path: Path) -> tuple[set[str], set[str]]:
    reader = RrdReader(str(path))
    bps = reader.blueprints()
    assert bps, "no blueprint in the file"
    kinds, names = set(), set()
    for chunk in reader.stream(store=bps[0]):
        rb = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in rb.schema.names:
            kinds.update(x for x in rb.column("ViewBlueprint:class_identifier").flatten().to_pylist())
            if "ViewBlueprint:display_name" in rb.schema.names:
                names.update(rb.column("ViewBlueprint:display_name").flatten().to_pylist())
    return kinds, names


def write_run(path: Path, blocks, log_every: int = 1) -> RerunSink:
    sink = RerunSink(path, log_every=log_every)
    sink.open(make_meta())
    for b in blocks:
        sink.write(b)
    sink.close("ok")
    return sink


@pytest.fixture(scope="module")
def blocks():
    return make_blocks()


@pytest.fixture(scope="module")
def traj(blocks):
    return Trajectory.concat(blocks)


@pytest.mark.parametrize("log_every", [1, 4])
def test_values_and_counts(tmp_path, blocks, traj, log_every):
    path = tmp_path / "run.rrd"
    write_run(path, blocks, log_every)
    verify(path)
    keep = np.arange(len(traj)) % log_every == 0
    data = scalars(path)
    expect = {f"/state/{k}": traj.eta[:, i] for i, k in enumerate(["x", "y", "z", "psi"])}
    expect |= {f"/state/{k}": traj.nu[:, i] for i, k in enumerate(["u", "v", "w", "r"])}
    expect |= {f"/reference/{k}": traj.ref[:, i] for i, k in enumerate(["x", "y", "z", "psi"])}
    expect |= {f"/error/{k}": traj.error[:, i] for i, k in enumerate(["x", "y", "z", "psi"])}
    for kind, arr in (("commanded", traj.tau_cmd), ("disturbance", traj.tau_dist), ("applied", traj.tau)):
        expect |= {f"/control/{kind}/{d}": arr[:, i] for i, d in enumerate(("surge", "sway", "heave", "yaw"))}
    expect |= {"/info/S/s1": traj.info["S"][:, 0], "/info/S/s2": traj.info["S"][:, 1]}
    assert set(expect) <= set(data)
    for ent, values in expect.items():
        step, ns, val = data[ent]
        np.testing.assert_array_equal(step, np.flatnonzero(keep), err_msg=ent)
        np.testing.assert_array_equal(ns, np.rint(traj.t[keep] * 1e9).astype(np.int64), err_msg=ent)
        np.testing.assert_array_equal(val, values[keep], err_msg=ent)


def test_3d_content_and_blueprint(tmp_path, blocks, traj):
    path = tmp_path / "run.rrd"
    write_run(path, blocks)
    reader = RrdReader(str(path))
    rec = reader.recordings()[0]
    assert rec.recording_id == "case1-hsmc-20261213T010203Z" and rec.application_id == "auvctl"
    seen: dict[str, set[str]] = {}
    translation = []
    for chunk in reader.stream():
        cols = set(chunk.to_record_batch().schema.names)
        seen.setdefault(chunk.entity_path, set()).update(cols)
        if chunk.entity_path == "/world/vehicle" and not chunk.is_static:
            rb = chunk.to_record_batch()
            translation.extend(rb.column("Transform3D:translation").flatten().to_pylist())
    assert "ViewCoordinates:xyz" in seen["/world"]
    assert "Boxes3D:half_sizes" in seen["/world/vehicle/hull"]
    assert {"Transform3D:translation", "Transform3D:quaternion"} <= seen["/world/vehicle"]
    assert "LineStrips3D:strips" in seen["/world/travelled_path"]
    assert "LineStrips3D:strips" in seen["/world/reference_path"]
    assert "/run/scenario" in seen and "/run/status" in seen
    np.testing.assert_allclose(np.array(translation, dtype=float), traj.eta[:, :3], rtol=1e-6)  # stored as f32
    kinds, names = blueprint_views(path)
    assert {"3D", "TimeSeries"} <= kinds
    assert {"x vs reference", "y vs reference", "z vs reference", "psi vs reference", "errors"} <= names


def test_close_after_exception_leaves_valid_file(tmp_path, blocks):
    path = tmp_path / "crash.rrd"
    sink = RerunSink(path)
    sink.open(make_meta())
    sink.write(blocks[0])
    bad = make_blocks(n=1400, size=700)[1]
    bad.eta = bad.eta[:10]
    with pytest.raises(Exception):
        sink.write(bad)
    sink.close("error", "boom")
    sink.close("error", "boom")  # idempotent
    verify(path)
    d = read_rrd(path)
    assert d["step"].tolist() == list(range(len(blocks[0])))
    assert d["has_blueprint"]
    RerunSink(tmp_path / "never.rrd").close("error")  # never opened: no error


def test_read_rrd(tmp_path, blocks, traj):
    path = tmp_path / "run.rrd"
    write_run(path, blocks, 3)
    d = read_rrd(path)
    for name in ("eta", "nu", "ref", "error", "tau_cmd", "tau_dist", "tau"):
        np.testing.assert_array_equal(d[name], getattr(traj, name)[::3], err_msg=name)
    np.testing.assert_array_equal(d["info"]["S"], traj.info["S"][::3])


def test_overlay(tmp_path, traj):
    other = Trajectory.concat(make_blocks())
    other.eta = other.eta + 0.2
    path = tmp_path / "overlay.rrd"
    write_overlay(path, [("hsmc", traj), ("pid", other)])
    verify(path)
    data = scalars(path)
    np.testing.assert_array_equal(data["/runs/hsmc/state/x"][2], traj.eta[:, 0])
    np.testing.assert_array_equal(data["/runs/pid/state/x"][2], other.eta[:, 0])
    np.testing.assert_array_equal(data["/runs/pid/reference/z"][2], traj.ref[:, 2])
    kinds, names = blueprint_views(path)
    assert {"3D", "TimeSeries"} <= kinds
    assert {"x: runs vs reference", "psi: runs vs reference", "error x"} <= names
    ents = set(RrdReader(str(path)).store().summary().split())
    assert "/world/runs/hsmc/path" in ents and "/world/runs/pid/path" in ents


def test_live_streams_to_a_viewer_server(tmp_path, blocks):
    """live=True with a URL: data goes to a (headless) gRPC server and to the file."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = dict(os.environ, CI="1")
    server = subprocess.Popen(
        [RERUN, "--serve-grpc", "--port", str(port), "--headless"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        path = tmp_path / "live.rrd"
        sink = RerunSink(path, live=True, live_url=f"rerun+http://127.0.0.1:{port}/proxy")
        sink.open(make_meta())
        for b in blocks:
            sink.write(b)
        sink.close("ok")
        verify(path)
        assert read_rrd(path)["step"].size == sum(len(b) for b in blocks)
    finally:
        server.terminate()
        server.wait(timeout=30)

"""A real run's log files, however it ends: normal, diverged, SIGINT, SIGTERM, SIGKILL, a failing sink.

Checked through the formats' own tools (``rerun rrd verify``, ``rerun mcap check``, the mcap
reader with CRCs), never through our writers.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from auvctl.cli import app
from auvctl.sinks import read_mcap, read_rrd
from tests.readers import mcap_check, verify

runner = CliRunner()


def _run(out: Path, *args: str) -> tuple[int, dict]:
    args = args if "-c" in args else ("-c", "openloop", *args)
    result = runner.invoke(app, ["run", "case1", "--out", str(out), *args])
    return result.exit_code, json.loads((out / "run.json").read_text())


def _check_files(out: Path, manifest: dict, log_every: int = 1) -> dict:
    verify(out / "run.rrd")
    mcap_check(out / "run.mcap")
    data = read_mcap(out / "run.mcap")  # CRCs validated
    expected = len(range(0, manifest["samples"], log_every))
    assert data["message_counts"]["/auv/state"] == expected
    assert data["status"].get("status") == manifest["status"]
    assert set(manifest["files"]) >= {"run.rrd", "run.mcap"}
    return data


def test_a_normal_run_leaves_valid_files_equal_to_the_manifest(tmp_path):
    code, manifest = _run(tmp_path / "r", "-c", "hsmc", "--set", "duration=3")
    assert code == 0 and manifest["status"] == "ok"
    data = _check_files(tmp_path / "r", manifest)
    assert len(data["t"]) == 301
    rrd = read_rrd(tmp_path / "r" / "run.rrd")
    for name in ("eta", "tau_cmd", "tau_act", "tau", "current"):  # the two files hold the same samples
        np.testing.assert_allclose(rrd[name], data[name], rtol=1e-15, err_msg=name)
    # the final error recorded in the file is the manifest's
    for i, axis in enumerate(("x", "y", "z", "psi")):
        assert abs(data["error"][-1, i]) == pytest.approx(
            manifest["metrics"]["dofs"][axis]["final_abs_error"], rel=1e-12
        )


def test_log_every_decimates_both_files(tmp_path):
    code, manifest = _run(tmp_path / "r", "--set", "duration=2", "--log-every", "7")
    assert code == 0
    data = _check_files(tmp_path / "r", manifest, log_every=7)
    np.testing.assert_array_equal(data["step"], np.arange(0, 201, 7))


def test_a_diverged_run_leaves_valid_files(tmp_path):
    code, manifest = _run(
        tmp_path / "r", "--set", "controllers.openloop.force.surge=1e6", "--set", "limits.max_velocity=50"
    )
    assert code == 3 and manifest["status"] == "diverged"
    _check_files(tmp_path / "r", manifest)


def test_a_failing_sink_is_an_error_and_the_other_files_stay_valid(tmp_path, monkeypatch):
    """The MCAP sink hits a full disk on its second block: status error, exit 1; both files valid."""
    from auvctl.sim.engine import BLOCK_SIZE
    from auvctl.sinks.mcap.sink import McapSink

    real_write = McapSink.write
    calls = {"n": 0}

    def full_disk(self, block):
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(self, block)

    monkeypatch.setattr(McapSink, "write", full_disk)
    earlier = tmp_path / "earlier"
    code, _ = _run(earlier, "--set", "duration=1")
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in earlier.iterdir()}
    calls["n"] = 0
    code, manifest = _run(tmp_path / "r", "--set", f"duration={1.5 * BLOCK_SIZE * 0.01:g}")  # two blocks
    assert code == 1 and manifest["status"] == "error"
    assert "no space left on device" in manifest["message"].lower()
    verify(tmp_path / "r" / "run.rrd")
    mcap_check(tmp_path / "r" / "run.mcap")
    data = read_mcap(tmp_path / "r" / "run.mcap")
    assert data["message_counts"]["/auv/state"] == BLOCK_SIZE  # the first block only
    after = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in earlier.iterdir()}
    assert after == before  # earlier runs untouched


def test_same_scenario_and_seed_give_identical_payloads_and_metrics(tmp_path):
    args = [
        "-c",
        "hsmc",
        "--set",
        "duration=2",
        "--set",
        "noise.seed=5",
        "--set",
        "noise.std.x=0.01",
        "--set",
        "noise.std.r=0.001",
    ]
    _, m1 = _run(tmp_path / "a", *args)
    _, m2 = _run(tmp_path / "b", *args)
    assert m1["metrics"] == m2["metrics"]

    def payloads(path):
        from mcap.reader import make_reader

        with open(path, "rb") as f:
            return [
                (c.topic, m.log_time, m.data)
                for _, c, m in make_reader(f, validate_crcs=True).iter_messages(log_time_order=True)
            ]

    p1, p2 = payloads(tmp_path / "a" / "run.mcap"), payloads(tmp_path / "b" / "run.mcap")
    assert len(p1) > 1000 and p1 == p2
    _, m3 = _run(tmp_path / "c", *args[:-4], "--set", "noise.seed=6", *args[-4:])
    assert m3["metrics"] != m1["metrics"]  # the seed matters


@pytest.mark.parametrize(
    "sig,engine",
    [(signal.SIGINT, "auto"), (signal.SIGTERM, "auto"), (signal.SIGINT, "python")],
    ids=["SIGINT", "SIGTERM", "SIGINT-python-engine"],
)
def test_an_interrupted_run_leaves_valid_files(tmp_path, sig, engine):
    """The compiled law is interrupted while the sinks write; the Python one inside a block."""
    out = tmp_path / "r"
    cmd = [
        sys.executable,
        "-c",
        "from auvctl.cli import main; main()",
        "run",
        "case1",
        "-c",
        "hsmc",
        "--out",
        str(out),
        "--set",
        "duration=5000",
        "--engine",
        engine,
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ, CI="1"))
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (out / "run.mcap").exists():
        time.sleep(0.05)
    time.sleep(0.5)  # well inside the run (5000 s of simulated time, 500,000 samples, take seconds more)
    proc.send_signal(sig)
    _stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr.decode()
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "interrupted" and sig.name in manifest["message"]
    assert 0 < manifest["samples"] < 500001
    assert manifest["engine"] == ("compiled" if engine == "auto" else "python")
    data = _check_files(out, manifest)
    # the files hold every sample up to the last one recorded, and the manifest says which
    assert len(data["t"]) == manifest["samples"]
    assert data["t"][-1] == pytest.approx(manifest["t_end"]) == pytest.approx((manifest["samples"] - 1) * 0.01)


@pytest.mark.parametrize("window", ["unwinding", "finalizing"])
def test_a_second_ctrl_c_as_an_interrupted_run_exits_still_exits_130(tmp_path, window):
    """Once a run is stopped, the CLI keeps recording signals until the process ends
    (:func:`auvctl.app.signals.hold_after_stop`): a second SIGINT landing while the exit status
    unwinds must not turn exit 130 into a death by SIGINT (-2); it is sent from inside that window.
    Then the interpreter's finalization resets Python's handlers to the default and leaves ignored
    signals alone (CPython's ``_PySignal_Fini``): the CLI exits 130 with both signals ignored, so a
    Ctrl-C while the modules are torn down (once seen at 1 in 20 runs of a SIGTERM then SIGINT
    0.05 s apart) cannot kill it either; no Python code runs there to send one, so the handlers
    it leaves are what is checked."""
    from tests.synthetic import EXIT_HANDLERS_CLI, LATE_SIGINT_CLI

    out = tmp_path / "r"
    cli = LATE_SIGINT_CLI if window == "unwinding" else EXIT_HANDLERS_CLI
    cmd = [*cli, "run", "case1", "-c", "hsmc", "--out", str(out), "--no-rerun", "--set", "duration=5000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ, CI="1"))
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (out / "run.mcap").exists():
            time.sleep(0.05)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, stderr.decode()
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    if window == "finalizing":
        assert stdout.decode().split()[-2:] == ["True", "True"], stdout.decode()  # SIGINT, SIGTERM ignored


def test_a_run_killed_with_sigkill_leaves_readable_files(tmp_path):
    """No close at all: the MCAP holds its complete chunks (read back, flagged truncated), the
    .rrd is finalised by its worker; both hold a prefix of the run."""
    out = tmp_path / "r"
    cmd = [sys.executable, "-c", "from auvctl.cli import main; main()", "run", "case1", "-c", "hsmc", "--out",
           str(out), "--set", "duration=20000"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=dict(os.environ, CI="1"))
    try:
        deadline = time.monotonic() + 120
        mcap, rrd_path = out / "run.mcap", out / "run.rrd"

        def written(path, size):
            return path.exists() and path.stat().st_size > size

        # both files under way: the MCAP written by the run, the .rrd by its worker, which may lag behind
        while time.monotonic() < deadline and not (written(mcap, 20_000_000) and written(rrd_path, 2_000_000)):
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=60)
    data = read_mcap(mcap)
    assert data["truncated"] and "killed" in data["warnings"][0]
    n = len(data["t"])
    assert n > 0 and data["step"].tolist() == list(range(n))
    assert json.loads((out / "run.json").read_text())["status"] == "running"  # the manifest never got its end
    deadline = time.monotonic() + 120  # the worker finalises the .rrd once its input ends
    while True:
        try:
            verify(out / "run.rrd")
            break
        except AssertionError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)
    rrd = read_rrd(out / "run.rrd")
    m = min(n, rrd["step"].size)
    assert rrd["step"].tolist() == list(range(rrd["step"].size)) and m > 0
    np.testing.assert_allclose(rrd["eta"][:m], data["eta"][:m], rtol=1e-15)
    # what report and compare recover from it: every sample the file holds, and a warning that says why
    from auvctl.app.recorded import load_recorded

    comp = load_recorded([out])
    (rec,) = comp.runs
    assert rec.status == "running" and len(rec.trajectory.t) == n
    assert rec.metrics_t_end == pytest.approx(data["t"][-1])
    assert any("was killed" in w for w in comp.warnings), comp.warnings

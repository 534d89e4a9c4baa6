"""Faults mid-run: a controller that raises, a sink that fails, signals; earlier runs untouched."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from auvctl import controllers
from auvctl.cli import app

runner = CliRunner()


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_controller_that_raises_leaves_a_truthful_manifest(tmp_path, monkeypatch, engine):
    monkeypatch.setitem(controllers._BUILTIN, "boom", "tests.synthetic:Boom")
    out = tmp_path / "run"
    result = runner.invoke(
        app,
        [
            "run",
            "case1",
            "-c",
            "boom",
            "--out",
            str(out),
            "--no-rerun",
            "--no-mcap",
            "--set",
            "duration=2",
            "--engine",
            engine,
        ],
    )
    assert result.exit_code == 1
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "error" and "controller bug" in manifest["message"]
    assert "t = 0.5 s" in manifest["message"]  # where it failed
    assert manifest["t_end"] == 0.49 and manifest["samples"] == 50  # the last sample recorded
    assert "RuntimeError: controller bug" in (out / "traceback.txt").read_text()
    assert "traceback.txt" in manifest["files"]


def test_library_code_loads_no_code_from_files():
    """Files are data: no eval/exec, no pickle, no unsafe YAML anywhere in the package."""
    from pathlib import Path

    import auvctl

    root = Path(auvctl.__file__).parent
    for path in root.rglob("*.py"):
        text = path.read_text()
        for bad in ("eval(", "exec(", "pickle", "yaml.load(", "marshal"):
            assert bad not in text, (path, bad)


def test_a_failing_metric_still_leaves_the_run(tmp_path, monkeypatch):
    import auvctl.app.run as runner_mod

    def broken(*a, **k):
        raise ZeroDivisionError("metrics bug")

    monkeypatch.setattr(runner_mod, "compute_metrics", broken)
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", "case1", "--out", str(out), "--no-rerun", "--set", "duration=1"])
    assert result.exit_code == 1
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "error" and "metrics bug" in manifest["message"]
    assert manifest["samples"] == 101 and "run.mcap" in manifest["files"]
    assert "ZeroDivisionError" in (out / "traceback.txt").read_text()


def test_an_internal_error_outside_a_run_is_one_line(tmp_path):
    import subprocess
    import sys

    code = (
        "import auvctl.cli.scenarios as m\n"
        "def boom(*a, **k): raise RuntimeError('bug')\n"
        "import auvctl.scenario as s; s.available = boom\n"
        "from auvctl.cli import main; import sys; sys.argv = ['auvctl', 'scenarios']; main()"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 1
    assert proc.stderr.strip().startswith("error: internal error: RuntimeError: bug")
    assert "Traceback" not in proc.stderr

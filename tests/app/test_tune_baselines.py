"""`auvctl tune -c pid` and `-c lqr` (issue 20, item 6): the ranges of ranges.py, a best.toml that runs."""

from __future__ import annotations

import json
import tomllib

import pytest
from typer.testing import CliRunner

from auvctl import controllers
from auvctl.cli import app

runner = CliRunner()


@pytest.mark.parametrize(
    ("controller", "tuned"), [("pid", {"w_n", "zeta"}), ("lqr", {"position_error", "velocity_error", "integral_error"})]
)
def test_tune_writes_a_best_toml_within_the_ranges(controller, tuned, tmp_path):
    out = tmp_path / "tune"
    args = ["tune", "bluerov2-heavy-helix", "-c", controller, "--trials", "4", "--batch", "4", "--set", "duration=2"]
    result = runner.invoke(app, [*args, "--out", str(out), "--no-plot", "-q"])
    assert result.exit_code == 0, result.stderr
    manifest = json.loads((out / "tune.json").read_text())
    assert manifest["status"] == "ok" and manifest["trials"]["by_state"]["COMPLETE"] == 4
    dims = manifest["space"]["dimensions"]
    assert {d["gain"] for d in dims} == tuned
    for d in dims:  # each dimension is the table's range, with its reason
        rule = controllers.get(controller).tuning[d["gain"]]
        assert (d["low"], d["high"], d["scale"]) == (rule.low, rule.high, "log") and d["reason"] == rule.reason
    best = manifest["best"]
    assert best["values"][0] <= manifest["start"]["values"][0]  # trial 0 is the scenario's own gains
    doc = tomllib.loads((out / "best.toml").read_text())
    for gain, value in best["gains"].items():
        assert doc["controllers"][controller][gain] == value
        for v in value if isinstance(value, list) else [value]:
            rule = controllers.get(controller).tuning[gain]
            assert rule.low <= v <= rule.high

"""auvctl compare: better-value marking, runs on one scenario, recorded runs, metrics from MCAP."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from typer.testing import CliRunner

from auvctl.app import compare as C
from auvctl.app import recorded
from auvctl.app.run import Keep, RunOptions, SinkOptions, execute
from auvctl.cli import app
from auvctl.report import comparison, table
from auvctl.scenario import load
from auvctl.sim.trajectory import Trajectory

runner = CliRunner()

DIVERGE = ["--set", "controllers.openloop.force.surge=1e6", "--set", "limits.max_velocity=50"]


def _closed_loop() -> list[str]:
    """backstepping and hsmc when they are installed (they arrive in a later issue), else openloop."""
    from auvctl import controllers

    names = []
    for n in ("backstepping", "hsmc"):
        try:
            controllers.get(n)
        except Exception:
            continue
        names.append(n)
    return names


def assert_same(a, b, path="metrics"):
    """Deep equality of metrics dicts, floats to round-trip precision (1e-12 relative)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), path
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and not isinstance(a, bool):
        assert b is not None and math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12), f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


# --------------------------------------------------------------------------------------------
# better-value marking


def test_better_lower_wins_and_ties_are_all_marked():
    assert table.better([3.0, 1.0, 2.0]) == [1]
    assert table.better([1.0, 1.0, 2.0]) == [0, 1]
    assert table.better([3.0, 1.0, 2.0], lower_is_better=False) == [0]


def test_better_none_is_worse_than_any_number():
    assert table.better([None, 1e9]) == [1]
    assert table.better([5.0, None, 7.0]) == [0]
    assert table.better([None, None]) == []


def test_better_marks_nothing_without_a_choice():
    assert table.better([]) == []
    assert table.better([2.0]) == []  # one run: nothing to compare
    assert table.better([2.0, 2.0]) == []  # all equal: none is better
    assert table.better([0.0, 0.0, None]) == [0, 1]  # equal, but better than the unsettled one


def test_better_ineligible_values_are_never_marked():
    # the second run diverged: its smaller IAE covers a shorter horizon
    assert table.better([5.0, 1.0], eligible=[True, False]) == [0]
    assert table.better([5.0, 1.0], eligible=[False, False]) == []
    with pytest.raises(ValueError):
        table.better([1.0, 2.0], eligible=[True])


def _traj(n=101, ex=0.0, settle=True, status="ok", cut=None):
    """A synthetic trajectory: position error decaying from (ex, 2, 10) (or not), zero heading."""
    t = np.linspace(0.0, 10.0, n)
    decay = np.exp(-t) if settle else np.ones_like(t)
    err = np.zeros((n, 4))
    err[:, 0] = ex * decay
    err[:, 1] = -2.0 * decay
    err[:, 2] = 10.0 * decay
    ref = np.zeros((n, 4))
    ref[:, 2] = -10.0
    eta = ref + err
    tau = np.zeros((n, 4))
    tau[:, 0] = 3.0 * decay
    if cut is not None:
        eta[cut:] = np.nan
        err[cut:] = np.nan
    z = np.zeros((n, 4))
    return Trajectory(
        start=0,
        t=t,
        eta=eta,
        nu=z,
        ref=ref,
        ref_dot=z,
        ref_ddot=z,
        error=err,
        tau_cmd=tau,
        tau_act=tau,
        tau_dist=z,
        tau=tau,
        current=np.zeros((n, 2)),
        status=status,
    )


def test_table_data_marks_settled_over_unsettled_and_skips_diverged():
    comp = comparison.comparison_from_trajectories(
        [("a", _traj(settle=True)), ("b", _traj(settle=False)), ("c", _traj(status="diverged", cut=30))]
    )
    data = table.table_data(comp)
    assert data["columns"] == ["a", "b", "c"] and data["status"] == ["ok", "ok", "diverged"]
    assert data["eligible"] == [True, True, False]
    rows = {r["key"]: r for r in data["rows"]}
    y = rows["dofs.y.settling_time"]
    assert y["values"][0] is not None and y["values"][1] is None and y["best"] == [0]
    # the diverged run: metrics over the finite prefix (30 samples), never marked
    assert comp.runs[2].metrics_samples == 30 and comp.runs[2].metrics_t_end == pytest.approx(2.9)
    iae = rows["dofs.z.iae"]
    assert iae["values"][2] < iae["values"][0] and iae["best"] == [0]
    # x starts on target in every run: overshoot undefined for all, nothing marked
    assert rows["dofs.x.overshoot"]["values"] == [None, None, None] and rows["dofs.x.overshoot"]["best"] == []
    assert comp.exit_code == 0
    assert any("c: diverged" in w for w in comp.warnings)
    json.dumps(data, allow_nan=False)


def _entering(t_in: float, n: int = 1001):
    """A 10 s run whose y error is 2 m until ``t_in``, then 0 (inside any band) to the end."""
    tr = _traj(n=n)
    err = tr.error.copy()
    err[:, 1] = np.where(tr.t < t_in, -2.0, 0.0)
    return replace(tr, error=err, eta=tr.ref + err)


def test_a_settling_time_at_the_horizons_end_is_not_settled_and_never_marked():
    """The metric is the last exit from the band (t_in, an independent reading of the signal); the
    table keeps it only when the error then stays inside for SETTLE_HOLD of the horizon."""
    from auvctl.report.bands import NOT_SETTLED, SETTLE_HOLD

    entries = {"late": 9.97, "just-late": 10.0 * (1 - SETTLE_HOLD) + 0.1, "held": 5.0, "held-too": 3.0}
    comp = comparison.comparison_from_trajectories([(k, _entering(v)) for k, v in entries.items()])
    raw = [r.metrics["dofs"]["y"]["settling_time"] for r in comp.runs]
    assert raw == pytest.approx(list(entries.values()), abs=0.011)  # the metric itself is unchanged
    row = {r["key"]: r for r in table.table_data(comp)["rows"]}["dofs.y.settling_time"]
    assert row["values"][:2] == [None, None] and row["values"][2:] == pytest.approx([5.0, 3.0], abs=0.011)
    assert row["best"] == [3]  # the earliest held one; the late ones never
    assert table.format_row(row["values"], row["best"], none=row["none"])[:2] == [NOT_SETTLED] * 2
    late = comparison.comparison_from_trajectories([("a", _entering(9.97)), ("b", _traj(settle=False))])
    row = {r["key"]: r for r in table.table_data(late)["rows"]}["dofs.y.settling_time"]
    assert row["values"] == [None, None] and row["best"] == []  # 99.7 % of the horizon is no better value


def test_the_run_summary_says_not_settled_for_a_late_settling_time():
    import io

    from rich.console import Console

    from auvctl.report.summary import print_run_summary

    comp = comparison.comparison_from_trajectories([("a", _entering(9.97))])
    metrics = comp.runs[0].metrics
    manifest = {"status": "ok", "message": "", "scenario": {"name": "s", "duration": 10.0, "dt": 0.01},
                "controller": {"name": "c"}, "samples": 1001, "t_end": 10.0, "wall_time_s": 0.1,
                "metrics": metrics, "files": {}}  # fmt: skip
    out = io.StringIO()
    print_run_summary(manifest, Path("r"), Console(file=out, width=200, no_color=True))
    y = next(line for line in out.getvalue().splitlines() if line.startswith("y "))
    assert "not settled" in y and "9.97" not in y


def test_exit_code_of_failed_runs():
    comp = comparison.comparison_from_trajectories([("a", _traj()), ("b", _traj(status="error"))])
    assert comp.exit_code == 1
    comp = comparison.comparison_from_trajectories([("a", _traj(status="interrupted")), ("b", _traj(status="error"))])
    assert comp.exit_code == 130


def test_check_names():
    assert C.check_names([" a", "b ", ""]) == ["a", "b"]
    with pytest.raises(C.CompareError):
        C.check_names(["a", "a"])
    with pytest.raises(C.CompareError):
        C.check_names([" ", ""])


def test_default_controllers_exclude_openloop_unless_alone():
    class S:
        controllers: ClassVar[dict] = {"openloop": {}, "hsmc": {}, "backstepping": {}}

    assert C.default_controllers(S) == ["hsmc", "backstepping"]
    S.controllers = {"openloop": {}}
    assert C.default_controllers(S) == ["openloop"]


# --------------------------------------------------------------------------------------------
# metrics from the MCAP equal those from memory


def test_metrics_from_mcap_equal_metrics_from_memory(tmp_path):
    names = _closed_loop() or ["openloop"]
    loaded = load("case1", ["duration=3"])
    sinks = SinkOptions(rerun=False, mcap=True)  # keep every array: they are compared with the file's below
    res = execute(loaded, names[-1], RunOptions(out=tmp_path / "run", sinks=sinks, band=0.05, keep=Keep.ALL))
    assert res.manifest["status"] == "ok"
    memory, k = comparison.metrics_of(res.trajectory, 0.05, loaded.scenario.actuated)
    assert k == len(res.trajectory.t)
    rec = recorded.load_run(tmp_path / "run", band=0.05)
    assert rec.metrics_source == "run.mcap" and rec.samples == len(res.trajectory.t)
    assert_same(memory, rec.metrics)
    assert_same(res.manifest["metrics"], rec.metrics)  # run.json agrees too (same band)
    for name in ("t", "eta", "ref", "error", "tau_cmd"):
        np.testing.assert_array_equal(getattr(rec.trajectory, name), getattr(res.trajectory, name))


def test_recorded_metrics_are_recomputed_not_read_from_run_json(tmp_path):
    loaded = load("case1", ["duration=1"])
    execute(loaded, "openloop", RunOptions(out=tmp_path / "run", sinks=SinkOptions(rerun=False, mcap=True)))
    manifest = json.loads((tmp_path / "run" / "run.json").read_text())
    manifest["metrics"] = {"dofs": {"x": {"iae": -1.0}}}  # a lie
    (tmp_path / "run" / "run.json").write_text(json.dumps(manifest))
    rec = recorded.load_run(tmp_path / "run")
    assert rec.metrics["dofs"]["x"]["iae"] >= 0.0


# --------------------------------------------------------------------------------------------
# compare on a scenario, then of the recorded runs


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp") / "case1"
    names = ["openloop", *_closed_loop()]
    result = runner.invoke(
        app,
        [
            "compare",
            "case1",
            "--controllers",
            ",".join(names),
            "--set",
            "duration=5",
            "--out",
            str(out),
            "--json",
            "--band",
            "0.05",
        ],
    )
    return out, names, result


def test_compare_scenario_writes_runs_overlay_and_json(compared):
    out, names, result = compared
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data == json.loads((out / "compare.json").read_text())
    assert (out / "compare.rrd").is_file() and (out / "compare.rrd").stat().st_size > 0
    assert (out / "compare.rrd").read_bytes()[:4] == b"RRF2"
    for n in names:
        assert (out / n / "run.json").is_file() and (out / n / "run.mcap").is_file()
    assert [r["label"] for r in data["runs"]] == names
    assert all(r["status"] == "ok" and r["metrics_source"] == "memory" for r in data["runs"])
    assert data["band"] == 0.05 and data["table"]["columns"] == names
    assert "compare.rrd" in data["files"]
    for r in data["runs"]:  # the same as each run's run.json (same band, same trajectory)
        assert_same(json.loads((out / r["label"] / "run.json").read_text())["metrics"], r["metrics"])


def test_compare_prints_a_table_with_marks(compared, tmp_path):
    out, names, _ = compared
    if len(names) < 2:
        pytest.skip("needs two controllers")
    result = runner.invoke(app, ["compare", *(str(out / n) for n in names), "--out", str(tmp_path / "t"), "--no-rerun"])
    assert result.exit_code == 0, result.output
    assert "x settling time" in result.stdout and "*" in result.stdout
    for n in names:
        assert n in result.stdout


def test_compare_recorded_runs_recomputes_from_mcap(compared, tmp_path):
    out, names, _ = compared
    first = json.loads((out / "compare.json").read_text())
    dirs = [str(out / n) for n in names] * (1 if len(names) > 1 else 2)
    result = runner.invoke(app, ["compare", *dirs, "--out", str(tmp_path / "rec"), "--json", "--band", "0.05"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert all(r["metrics_source"] == "run.mcap" for r in data["runs"])
    assert (tmp_path / "rec" / "compare.rrd").is_file()
    for r_mem, r_rec in zip(first["runs"], data["runs"]):
        assert_same(r_mem["metrics"], r_rec["metrics"])
    assert data["warnings"] == []


def test_compare_recorded_runs_of_different_scenarios_warns(compared, tmp_path):
    out, names, _ = compared
    other = tmp_path / "case2"
    execute(load("case2", ["duration=1"]), "openloop", RunOptions(out=other, sinks=SinkOptions(rerun=False, mcap=True)))
    result = runner.invoke(
        app, ["compare", str(out / names[0]), str(other), "--out", str(tmp_path / "mix"), "--no-rerun"]
    )
    assert result.exit_code == 0, result.output
    assert "different scenarios" in result.stderr and "different scenarios" not in result.stdout  # a warning
    data = json.loads((tmp_path / "mix" / "compare.json").read_text())
    assert data["scenarios"] == ["case1", "case2"] and any("different scenarios" in w for w in data["warnings"])


def test_compare_a_diverging_run_is_a_result(tmp_path):
    """One run diverges, another completes: the divergence is a result (exit 0), said on stderr."""
    out = tmp_path / "div"
    args = ["compare", "case1", "-c", "openloop", "-c", "hsmc", *DIVERGE, "--set", "duration=5"]
    result = runner.invoke(app, [*args, "--out", str(out), "--json", "--no-rerun"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    run = {r["label"]: r for r in data["runs"]}["openloop"]
    assert run["status"] == "diverged" and run["metrics"] is not None
    assert run["metrics_t_end"] < 5 and run["metrics_samples"] <= run["samples"]
    assert any("diverged" in w for w in data["warnings"]) and "diverged" in result.stderr
    assert data["status"] == "ok" and data["counts"] == {"ok": 1, "diverged": 1}
    assert (out / "openloop" / "run.json").is_file()


def test_compare_in_which_every_run_diverged_exits_3(tmp_path):
    """No run completed, each diverged: status failed, exit 3, the json still on stdout."""
    out = tmp_path / "div"
    result = runner.invoke(
        app, ["compare", "case1", "-c", "openloop", *DIVERGE, "--out", str(out), "--json", "--no-rerun"]
    )
    assert result.exit_code == 3, result.output
    data = json.loads(result.stdout)
    assert data["status"] == "failed" and data["exit_code"] == 3 and data["counts"] == {"diverged": 1}
    assert "error: comparison failed" in result.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["compare", "no-such-scenario"],
        ["compare", "case1", "--controllers", "no-such-controller", "--set", "duration=1"],
        ["compare", "case1", "--set", "duration=-1", "--controllers", "openloop"],
    ],
)
def test_compare_bad_input_exits_2(args, tmp_path):
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "o"), "--no-rerun"])
    assert result.exit_code == 2, result.output
    assert not (tmp_path / "o").exists()  # nothing written on bad input


def test_compare_bad_run_dirs_exit_2(compared, tmp_path):
    out, names, _ = compared
    run = str(out / names[0])
    assert runner.invoke(app, ["compare", run, str(tmp_path)]).exit_code == 2  # not a run dir
    assert runner.invoke(app, ["compare", run]).exit_code == 2  # a single run dir
    assert runner.invoke(app, ["compare", run, run, "--controllers", "hsmc"]).exit_code == 2
    empty = tmp_path / "nomcap"
    execute(
        load("case1", ["duration=0.1"]), "openloop", RunOptions(out=empty, sinks=SinkOptions(rerun=False, mcap=False))
    )
    result = runner.invoke(app, ["compare", run, str(empty), "--out", str(tmp_path / "x")])
    assert result.exit_code == 2 and "run.mcap" in result.output


def test_compare_refuses_an_existing_out(compared):
    out, _names, _ = compared
    result = runner.invoke(
        app, ["compare", "case1", "--controllers", "openloop", "--set", "duration=0.1", "--out", str(out), "--no-rerun"]
    )
    assert result.exit_code == 2 and "never overwrites" in result.output


def test_compare_default_controllers_need_configured_ones(tmp_path):
    from types import SimpleNamespace

    loaded = SimpleNamespace(scenario=SimpleNamespace(name="bare", controllers={}), file=None)
    with pytest.raises(C.CompareError, match="configures no controllers"):
        C.run_controllers(loaded, C.CompareOptions(out=tmp_path / "o", sinks=SinkOptions(rerun=False, mcap=False)))
    assert not (tmp_path / "o").exists()


def test_a_default_controller_that_refuses_the_split_is_skipped_an_explicit_one_is_bad_input(tmp_path):
    if _closed_loop() != ["backstepping", "hsmc"]:
        pytest.skip("needs backstepping and hsmc")
    # reading B: g2 of Eq. (17) is singular, so backstepping refuses; configure it anyway
    conf = ["--set", "duration=0.5", "--set", "controllers.backstepping.alpha=1.0"]
    result = runner.invoke(app, ["compare", "case2-quv", *conf, "--out", str(tmp_path / "d"), "--json", "--no-rerun"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert [s["controller"] for s in data["skipped"]] == ["backstepping"] and "Eq. (17)" in data["skipped"][0]["reason"]
    assert [r["label"] for r in data["runs"]] == ["hsmc"]
    assert not (tmp_path / "d" / "backstepping").exists()
    result = runner.invoke(
        app,
        [
            "compare",
            "case2-quv",
            "--controllers",
            "backstepping,hsmc",
            "--set",
            "duration=0.5",
            "--out",
            str(tmp_path / "e"),
            "--no-rerun",
        ],
    )
    assert result.exit_code == 2 and not (tmp_path / "e").exists()

"""``auvctl tune``: the objective's terms against closed forms, the space from the parameter model,
a tuned gain against its closed-form optimum, reproducibility, resuming, pruning, interruption,
robust scoring, and best.toml read back and run as is."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import tomllib
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

from auvctl.app.tune.objective import Aggregate, Objective, Terms, combine, objective_terms, reachable_axes
from auvctl.app.tune.space import SpaceError, SpaceSpec, build_space
from auvctl.app.tune.tuner import TuneSettings, prepare, run
from auvctl.cli import app
from tests.conftest import ROOT

runner = CliRunner()
ALL_AXES = ("x", "y", "z", "psi")
ALL_INPUTS = ("surge", "sway", "heave", "yaw")
CLI = [sys.executable, "-c", "from auvctl.cli import main; main()"]  # the console script, in this Python
SHORT = ("duration=10",)  # case 1 cut to 10 s (1000 steps): enough for the gains to matter, cheap to run


# -- the terms of one run ----------------------------------------------------------------------------


def _traj(t, error, tau, status="ok"):
    return SimpleNamespace(t=t, error=error, tau_cmd=tau, status=status, t_end=float(t[-1]))


def test_terms_match_closed_forms():
    # e_x = sin t over [0, 2 pi]: (1/T) int sin^2 = 1/2; tau_surge = 3 held: effort 9; tau_sway
    # alternating +-1 every step: total variation 2 per step over the n-2 applied steps
    n = 20001
    t = np.linspace(0.0, 2 * np.pi, n)
    error = np.zeros((n, 4))
    error[:, 0] = np.sin(t)
    error[:, 2] = 100.0  # z is not among the axes: it must not count
    tau = np.zeros((n, 4))
    tau[:, 0] = 3.0
    tau[:, 1] = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    T = 2 * np.pi
    terms = objective_terms(_traj(t, error, tau), ("x", "y"), ("surge", "sway"))
    assert terms.tracking == pytest.approx(0.5, rel=1e-7)
    assert terms.effort == pytest.approx(9.0 + 1.0, rel=1e-12)  # 3^2 + 1^2, every applied step
    assert terms.chattering == pytest.approx(2.0 * (n - 2) / T, rel=1e-12)
    assert terms.finished
    assert not objective_terms(_traj(t, error, tau, "diverged"), ("x",), ("surge",)).finished


def test_objective_parsing_and_robust_combination():
    assert Objective.parse("tracking=1,effort=1e-4").weights == (("tracking", 1.0), ("effort", 1e-4))
    for bad in ("tracking=x", "speed=1", "tracking=-1", "effort=0", ""):
        with pytest.raises(ValueError):
            Objective.parse(bad)
    obj = Objective.parse("tracking=2,chattering=0.5")
    draws = [Terms(1.0, 0.0, 2.0, True), Terms(3.0, 0.0, 4.0, True), Terms(5.0, 0.0, 0.0, True)]
    # values 2*1+0.5*2 = 3, 2*3+0.5*4 = 8, 2*5 = 10
    assert combine([obj], draws, Aggregate.parse("mean"), 1e6) == ([7.0], 0)
    assert combine([obj], draws, Aggregate.parse("p50"), 1e6) == ([8.0], 0)
    assert combine([obj], draws, Aggregate.parse("p100"), 1e6) == ([10.0], 0)
    failed = [*draws[:2], Terms(math.nan, math.nan, math.nan, False, "diverged")]
    assert combine([obj], failed, Aggregate.parse("mean"), 1e6) == ([5.5 + 1e6], 1)
    # a failed draw costs the penalty whatever the aggregate: p50 of 20 draws would hide one
    many = [Terms(1.0, 0.0, 0.0, True)] * 19 + [failed[-1]]
    assert combine([obj], many, Aggregate.parse("p50"), 1e6)[0][0] >= 1e6
    with pytest.raises(ValueError):
        Aggregate.parse("p120")


# -- the space and the axes --------------------------------------------------------------------------


def _space(scenario: str, controller: str, specs=()):
    from auvctl.app.plan import controller_params
    from auvctl.app.plan import vehicle_and_split as vehicle_split
    from auvctl.controllers import get
    from auvctl.scenario import load

    sc = load(scenario).scenario
    start = controller_params(sc, controller).model_dump(mode="json")
    _, split = vehicle_split(sc)
    parsed = [SpaceSpec.parse(s, controller) for s in specs]
    return build_space(controller, get(controller).Params, start, split, parsed), start


def test_space_comes_from_the_parameter_model():
    space, start = _space("case1", "hsmc")
    dims = {d.name: d for d in space.dimensions}
    # per-axis gains tuned per axis, named as Eq. (22) names their axes (eta1 = x, y; eta2 = z, psi)
    assert set(dims) == {f"{g}.{a}" for g in ("k1",) for a in "xy"} | {"k2.z", "k2.psi"} | {
        f"{g}.{a}" for g in ("beta", "k", "delta") for a in ("surge", "sway")
    }
    assert all(d.distribution.log and d.distribution.low > 0 for d in dims.values())
    assert set(space.held) == {"lam", "switching", "boundary_layer"}  # redundant, discrete, unused with sign
    gains = space.gains(space.start(start)[0])
    assert gains["k1"] == [0.5, 0.5] and gains["delta"] == [1.5, 1.5] and gains["switching"] == "sign"
    # a fully actuated split has no subsystem 2: k2 and beta are unused, hence held
    full, _ = _space("full", "hsmc")
    assert {"k2", "beta"} <= set(full.held) and "fully actuated" in full.held_reasons["k2"]
    # the Field's bounds are hard: k1 > 0 (gt), k >= 0 (ge) admits a linear range from 0
    with pytest.raises(SpaceError, match="> 0"):
        _space("case1", "hsmc", ["controllers.hsmc.k1=0:1"])
    assert {d.distribution.low for d in _space("case1", "hsmc", ["k=0:10"])[0].dimensions if d.gain == "k"} == {0.0}
    with pytest.raises(SpaceError, match="did you mean `delta`"):
        _space("case1", "hsmc", ["controllers.hsmc.delt=1:2"])
    with pytest.raises(SpaceError, match="axes x, y"):
        _space("case1", "hsmc", ["k1.z=1:2"])
    with pytest.raises(SpaceError, match="not allowed"):
        _space("case1", "hsmc", ["switching=sign,bang"])
    # discrete only when asked, and then the boundary layer it uses is tuned too
    sw, _ = _space("case1", "hsmc", ["switching=sign,sat,tanh", "lam=1.0"])
    assert {"switching", "boundary_layer"} <= {d.name for d in sw.dimensions}
    # the backstepping's start is Table 3 (not clipped: every value lies in its range)
    bs, bstart = _space("case1", "backstepping")
    assert bs.start(bstart)[1] == [] and bs.gains(bs.start(bstart)[0])["c2"] == [90.0, 90.0]


def test_a_controller_declares_its_own_ranges_in_tuning(monkeypatch):
    """The space takes each gain's range from the controller's ``tuning`` (a plugin's as a built-in's):
    changed there, the dimension and its reason follow; a gain left out falls back to the generic range."""
    from auvctl.controllers import get
    from auvctl.controllers.tuning import GainRange

    pid = get("pid")
    mine = GainRange(0.2, 2.0, True, "a range of my own")
    monkeypatch.setattr(pid, "tuning", {"w_n": mine})
    space, _ = _space("case1", "pid")
    dims = {d.gain: d for d in space.dimensions}
    assert (dims["w_n"].distribution.low, dims["w_n"].distribution.high) == (0.2, 2.0)
    assert dims["w_n"].reason == "a range of my own"
    assert "zeta" in dims and "two decades either side" in dims["zeta"].reason  # no entry: the generic range


def test_axes_are_those_the_model_can_reach():
    from auvctl.scenario import load

    # case 1: heave is unactuated with a zero Coriolis row, so M31 u + M33 w + d_w z is conserved
    # and z = -10 m cannot be held at rest (the reading note, section 4)
    axes, left = reachable_axes(load("case1").scenario)
    assert axes == ["x", "y", "psi"] and set(left) == {"z"} and "z = -10" in left["z"]
    # reading B: sway is unactuated; with the heading held, y cannot move
    axes, left = reachable_axes(load("case1-quv").scenario)
    assert "y" not in axes and "y" in left


# -- (a) a gain whose optimum is known in closed form ------------------------------------------------

# Not a vehicle of the paper: M = diag(m, m, m, I_z) (no added mass, x_g = y_g = 0) and linear damping
# only, chosen so that with all four DOFs actuated the HSMC with delta = 0 makes the surge error obey
# e'' + a e' + b e = 0 exactly (a = k + k1, b = k k1: S = k1 e + e', S' = -k S), with e(0) = -1, e'(0) = 0
# and tau_surge = m e'' + d e'. Then (Lyapunov integrals of a second-order system)
#   int e^2 = (a^2 + b) / (2 a b),  int e''^2 = b^2 / (2 a),  int e'^2 = b / (2 a),  int e' e'' = 0
# so J(k) = [ (a^2 + b)/(2ab) + w (m^2 b^2 + d^2 b)/(2a) ] / T for tracking=1,effort=w.
QUAD = """
name = "quad"
description = "closed-form test: diagonal M, linear damping, step in x, all DOFs actuated"
actuated = ["surge", "sway", "heave", "yaw"]
duration = 15.0  # s; e ~ exp(-t) at the slowest, so the integrals to 15 s equal those to infinity to 1e-13
dt = 0.002       # s; small against 1/k near the optimum (k dt < 0.01)
[vehicle]
m = 1.0
I_z = 1.0
X_u = -1.0  # SNAME signs: d = -X_u = 1
Y_v = -1.0
Z_w = -1.0
N_r = -1.0
[reference.x]
kind = "constant"
value = 1.0
"""
W = 0.1


def _closed_form_J(k: float, k1: float = 1.0, m: float = 1.0, d: float = 1.0, T: float = 15.0) -> float:
    a, b = k + k1, k * k1
    return ((a * a + b) / (2 * a * b) + W * (m * m * b * b + d * d * b) / (2 * a)) / T


def test_tune_finds_the_closed_form_optimum(tmp_path):
    from scipy.optimize import minimize_scalar

    path = tmp_path / "quad.toml"
    path.write_text(QUAD)
    opt = minimize_scalar(
        lambda lk: _closed_form_J(math.exp(lk)), bounds=(math.log(0.1), math.log(50)), method="bounded",
        options={"xatol": 1e-10},
    )  # fmt: skip
    k_star = math.exp(opt.x)
    space = ("k1=1.0", "delta=0.0", "k=1.0", "controllers.hsmc.k.surge=0.1:50:log")  # tune k on surge only
    settings = TuneSettings(str(path), "hsmc", trials=32, seed=0, objectives=(f"tracking=1,effort={W}",), space=space)
    setup = prepare(settings)
    assert [d.name for d in setup.space.dimensions] == ["k.surge"]
    res = run(setup)
    best = res.study.best_trial
    k = best.params["k.surge"]
    # stated tolerance: within 15 % of k* and within 0.5 % of the optimal cost (the cost is flat there)
    assert k == pytest.approx(k_star, rel=0.15)
    assert _closed_form_J(k) <= 1.005 * _closed_form_J(k_star)
    # and the simulated objective is the closed form's (RK4 with the force held over each step)
    assert best.value == pytest.approx(_closed_form_J(k), rel=2e-3)


# -- (b), (f) no worse than the start; best.toml runs as is and reproduces the best objective -----------


def _objective_of(scenario: str, overrides=(), axes=("x", "y", "psi"), inputs=("surge", "sway")) -> float:
    from auvctl.app.plan import build
    from auvctl.scenario import load
    from auvctl.sim.engine import Simulation

    loaded = load(scenario, list(overrides))
    traj = Simulation(build(loaded.scenario, "hsmc", loaded.file, loaded.text).spec).run()
    return objective_terms(traj, axes, inputs).tracking


def test_best_toml_runs_as_is_and_reproduces_the_best(tmp_path):
    out = tmp_path / "tune"
    args = ["tune", "case1", "-c", "hsmc", "--trials", "16", "--seed", "2", "--out", str(out)]
    result = runner.invoke(app, [*args, *(a for s in SHORT for a in ("--set", s))])
    assert result.exit_code == 0, result.stderr
    manifest = json.loads((out / "tune.json").read_text())
    assert manifest["status"] == "ok" and manifest["axes"]["used"] == ["x", "y", "psi"]
    assert "z = -10" in manifest["axes"]["left_out"]["z"]
    assert manifest["trials"]["by_state"]["COMPLETE"] == 16 and manifest["start"]["trial"] == 0
    best = manifest["best"]["values"][0]
    # (b) recomputed independently: the scenario's own gains, and the best.toml file
    start = _objective_of("case1", SHORT)
    assert start == manifest["start"]["values"][0]
    best_toml = out / "best.toml"
    again = _objective_of(str(best_toml))
    assert again == best  # the same engine on the same gains (written by repr): bit for bit
    assert best <= start
    # trials.parquet holds trials.csv's rows, typed (read back by pyarrow and the csv module)
    import csv

    import pyarrow.parquet as pq

    table = pq.read_table(out / "trials.parquet").to_pylist()
    with (out / "trials.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(table) == len(rows) == 16
    for typed, text in zip(table, rows):
        assert typed["trial"] == int(text["trial"]) and typed["state"] == text["state"]
        assert typed["value"] == float(text["value"]) and typed["start"] == (text["start"] == "True")
        assert typed["k1.x"] == float(text["k1.x"])
    text = best_toml.read_text()
    doc = tomllib.loads(text)
    assert doc["duration"] == 10.0  # the --set override is in the file
    assert isinstance(doc["vehicle"], dict) and doc["vehicle"]["m"] == 18.5  # inlined: runs from anywhere
    hsmc_table = text.split("[controllers.hsmc]")[1].splitlines()
    for gain, value in manifest["best"]["gains"].items():
        assert doc["controllers"]["hsmc"][gain] == value
        line = next(ln for ln in hsmc_table if ln.startswith(f"{gain} = "))
        assert "tuned by auvctl tune: objective tracking=1, seed 2" in line
    assert "# Table 3: c1 = diag{0.15, 0.12}" in text  # the scenario's own comments survive
    assert "# kg, Table 2" in text  # and the vehicle file's
    # (f) `auvctl run best.toml -c hsmc` from another directory; the objective recomputed from its MCAP
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    run_dir = tmp_path / "run"
    proc = subprocess.run(
        [*CLI, "run", str(best_toml), "-c", "hsmc", "--no-rerun", "--out", str(run_dir)],
        cwd=elsewhere, capture_output=True, text=True, timeout=300, env={**os.environ, "CI": "1"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    from auvctl.sinks import read_mcap

    logged = read_mcap(run_dir / "run.mcap")
    terms = objective_terms(_traj(logged["t"], logged["error"], logged["tau_cmd"]), ("x", "y", "psi"), ("surge",))
    assert terms.tracking == pytest.approx(best, rel=1e-12)


def test_a_scenario_without_gains_for_the_split_still_tunes(tmp_path):
    # QUAD has no [controllers] table: the backstepping's defaults are Table 3's two-axis c1..c4,
    # which do not fit a fully actuated split; there is no starting trial, and best.toml gets the table
    path = tmp_path / "quad.toml"
    path.write_text(QUAD)
    out = tmp_path / "t"
    result = runner.invoke(app, ["tune", str(path), "-c", "backstepping", "--trials", "4", "--out", str(out), "-q"])
    assert result.exit_code == 0, result.stderr
    m = json.loads((out / "tune.json").read_text())
    assert m["start"]["trial"] is None and "has 2 value(s), but this split has 4 axes" in m["start"]["note"]
    tuned = tomllib.loads((out / "best.toml").read_text())["controllers"]["backstepping"]
    assert tuned == m["best"]["gains"] and len(tuned["c1"]) == 4 and "c3" not in tuned  # no subsystem 2


def test_best_toml_falls_back_to_the_validated_scenario(tmp_path):
    from auvctl.app.tune.best_toml import best_text, write_best
    from auvctl.scenario.loading import from_document

    res = run(prepare(TuneSettings("case1", "hsmc", trials=4, batch=4, overrides=SHORT)))
    best = res.study.best_trial
    assert write_best(tmp_path / "best.toml", res, best)  # case 1's source edits cleanly: comments kept
    text, expected = best_text(res, best, keep_comments=False)  # the fallback: every number, no comment
    back = from_document(tomllib.loads(text), file=tmp_path / "plain.toml")
    assert back.model_dump(mode="json") == expected.model_dump(mode="json")
    assert back.controllers["hsmc"]["k1"] == res.setup.space.tuned_gains(best.params)["k1"]


# -- (c) reproducible; (d) resumable ------------------------------------------------------------------


def _trials(res):
    return [(t.number, t.state.name, t.params, t.values) for t in res.study.trials]


def test_same_seed_gives_the_same_trials_and_best():
    def once(seed):
        return run(prepare(TuneSettings("case1", "hsmc", trials=12, seed=seed, batch=4, overrides=SHORT)))

    a, b, c = once(5), once(5), once(6)
    assert _trials(a) == _trials(b)
    assert a.study.best_trial.params == b.study.best_trial.params
    assert [t.params for t in a.study.trials[1:]] != [t.params for t in c.study.trials[1:]]  # the seed matters


def test_resume_continues_the_same_study(tmp_path):
    import optuna

    url = f"sqlite:///{tmp_path / 'tune.db'}"
    base = ["tune", "case1", "-c", "hsmc", "--trials", "6", "--seed", "1", "--storage", url, "--study", "s1"]
    base += ["--set", SHORT[0], "--no-plot", "--quiet"]
    first = runner.invoke(app, [*base, "--out", str(tmp_path / "a")])
    assert first.exit_code == 0, first.stderr
    before = [(t.number, t.params) for t in optuna.load_study(study_name="s1", storage=url).trials]
    second = runner.invoke(app, [*base, "--out", str(tmp_path / "b")])
    assert second.exit_code == 0, second.stderr
    study = optuna.load_study(study_name="s1", storage=url)
    assert len(study.trials) == 12 and [t.number for t in study.trials] == list(range(12))
    assert [(t.number, t.params) for t in study.trials[:6]] == before  # the first call's trials are kept
    assert sum(bool(t.user_attrs.get("start")) for t in study.trials) == 1  # the start is enqueued once
    assert len({json.dumps(t.params, sort_keys=True) for t in study.trials}) == 12  # no replayed start-up trials
    # a call killed mid-batch leaves trials RUNNING: the next call tells them FAIL, with the reason
    optuna.load_study(study_name="s1", storage=url).ask()
    fourth = runner.invoke(app, [*base[:5], "1", *base[6:], "--out", str(tmp_path / "d")])
    assert fourth.exit_code == 0, fourth.stderr
    stale = optuna.load_study(study_name="s1", storage=url).trials[12]
    assert stale.state.name == "FAIL"  # its reason: in trials.csv (a study attribute: no private Optuna API)
    rows = {r["trial"]: r for r in __import__("csv").DictReader((tmp_path / "d" / "trials.csv").open())}
    assert rows["12"]["state"] == "fail" and "killed" in rows["12"]["reason"]
    m = json.loads((tmp_path / "b" / "tune.json").read_text())
    assert m["trials"]["before_this_call"] == 6 and m["trials"]["in_study"] == 12 and m["settings"]["study"] == "s1"
    # other settings would make incomparable trials: refused, exit 2, one paragraph
    third = runner.invoke(app, [*base, "--objective", "tracking=1,effort=1e-4", "--out", str(tmp_path / "c")])
    assert third.exit_code == 2 and "other settings" in third.stderr and "Traceback" not in third.stderr


# -- (e) pruning; interruption -------------------------------------------------------------------------


def _singular_beta() -> float:
    """beta/lambda at which G = lambda g1 + beta g2 is singular for case 1 (auvctl analyze's eigenvalues)."""
    from auvctl.analysis import analyze
    from auvctl.scenario import load

    return analyze(load("case1").scenario).controller("hsmc").G_singular_at_beta_over_lam[0]


def test_a_candidate_failing_its_preconditions_is_pruned_with_its_reason(tmp_path):
    beta = _singular_beta()
    overrides = (*SHORT, f"controllers.hsmc.beta={beta!r}", "controllers.hsmc.lam=1.0")
    res = run(prepare(TuneSettings("case1", "hsmc", trials=8, seed=0, batch=4, overrides=overrides)))
    start = res.study.trials[0]
    assert start.user_attrs["start"] and start.state.name == "PRUNED"
    assert "rank 1 of 2" in start.user_attrs["reason"] and start.values is None
    assert [t.state.name for t in res.study.trials[1:]] == ["COMPLETE"] * 7  # the study went on
    from auvctl.app.tune.outputs import write_all

    write_all(tmp_path, res, ["test"], "t0", plots=False)
    rows = (tmp_path / "trials.csv").read_text().splitlines()
    assert rows[1].startswith("0,pruned,") and "rank 1 of 2" in rows[1]
    # every candidate failing: nothing to write into best.toml, exit 1
    held = runner.invoke(
        app,
        ["tune", "case1", "-c", "hsmc", "--trials", "4", "--set", SHORT[0], "--space", f"beta={beta!r}",
         "--out", str(tmp_path / "none"), "--quiet"],
    )  # fmt: skip
    assert held.exit_code == 1 and "no trial finished" in held.stderr and "rank 1 of 2" in held.stderr
    assert not (tmp_path / "none" / "best.toml").exists()
    assert json.loads((tmp_path / "none" / "tune.json").read_text())["trials"]["by_state"]["PRUNED"] == 4


def test_stopping_keeps_every_finished_trial(tmp_path):
    url = f"sqlite:///{tmp_path / 's.db'}"
    calls = []

    def stop_after_first_batch():
        calls.append(1)
        return len(calls) > 1

    res = run(
        prepare(TuneSettings("case1", "hsmc", trials=40, batch=4, overrides=SHORT, storage=url)), stop_after_first_batch
    )
    assert res.interrupted and res.report.told == 4
    import optuna

    states = [t.state.name for t in optuna.load_study(study_name=res.setup.study_name, storage=url).trials]
    assert states == ["COMPLETE"] * 4  # told before stopping; nothing left RUNNING


def _complete_trials(db) -> int:
    """Trials told COMPLETE, read from the SQLite file read-only: optuna.load_study would create
    the schema if it is not there yet, racing the tune process that is creating it."""
    import sqlite3

    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1)) as con:
            return con.execute("SELECT count(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
    except sqlite3.Error:  # not created yet, or locked by the writer: ask again
        return 0


def test_ctrl_c_stops_after_the_batch_and_writes_the_outputs(tmp_path):
    import optuna

    db = tmp_path / "s.db"
    url = f"sqlite:///{db}"
    out = tmp_path / "tune"
    cmd = [*CLI, "tune", "case1", "-c", "hsmc", "--trials", "100000", "--batch", "2"]
    cmd += ["--set", SHORT[0], "--storage", url, "--study", "sig", "--out", str(out), "--no-plot"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "CI": "1"})  # fmt: skip
    try:
        deadline = 300  # polls of 0.2 s: a condition to wait for, not a measured time
        while deadline:
            deadline -= 1
            if db.exists() and proc.poll() is None and _complete_trials(db) >= 4:
                break
            import time

            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    manifest = json.loads((out / "tune.json").read_text())
    trials = optuna.load_study(study_name="sig", storage=url).trials
    assert manifest["status"] == "interrupted"
    assert all(t.state.name == "COMPLETE" for t in trials) and len(trials) % 2 == 0  # whole batches, all told
    assert manifest["trials"]["in_study"] == len(trials) == manifest["trials"]["by_state"]["COMPLETE"]
    assert (out / "best.toml").exists()


# -- robustness ----------------------------------------------------------------------------------------


def test_robust_score_is_the_aggregate_over_the_drawn_vehicles():
    settings = TuneSettings("case1", "hsmc", trials=4, seed=3, batch=4, overrides=SHORT,
                            robust=("vehicle.m=10%",), draws=3)  # fmt: skip
    setup = prepare(settings)
    masses = [d.values["vehicle.m"] for d in setup.problem.draws]
    assert len(masses) == 3 and all(abs(m - 18.5) <= 1.85 for m in masses) and len(set(masses)) == 3
    res = run(setup)
    t = res.study.trials[0]  # the scenario's gains, scored on the three drawn vehicles
    # each draw as a single run: the drawn plant, the controller on Table 2's vehicle (the scenario's `model`)
    per_draw = [_objective_of("case1", (*SHORT, f"vehicle.m={m!r}", "model=paper-table2", f"noise.seed={d}"))
                for d, m in enumerate(masses)]  # fmt: skip
    assert t.value == pytest.approx(np.mean(per_draw), rel=1e-12)


def test_nominal_model_keeps_the_controller_on_the_nominal_vehicle():
    setup = prepare(TuneSettings("case1", "hsmc", trials=1, overrides=SHORT, robust=("vehicle.m=10%",), draws=2))
    spec = setup.evaluator.specs(setup.space.gains(setup.start_params))[0]
    # the default: the controller keeps the nominal vehicle, the drawn one is the plant
    assert spec.model.m == 18.5 and spec.plant.m == setup.problem.draws[0].values["vehicle.m"] != 18.5
    drawn = prepare(TuneSettings("case1", "hsmc", trials=1, overrides=SHORT, robust=("vehicle.m=10%",), draws=2,
                                 model="drawn"))  # fmt: skip
    spec = drawn.evaluator.specs(drawn.space.gains(drawn.start_params))[0]
    assert spec.model.m == spec.plant.m != 18.5  # --model drawn: the controller follows the drawn plant


# -- two objectives; Dask; bad input ---------------------------------------------------------------------


def test_two_objectives_give_a_pareto_front(tmp_path):
    out = tmp_path / "t"
    result = runner.invoke(
        app,
        ["tune", "case1", "-c", "hsmc", "--trials", "24", "--seed", "1", "--set", SHORT[0], "--out", str(out),
         "--objective", "tracking=1", "--objective", "effort=1,chattering=0.01", "--quiet"],
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    m = json.loads((out / "tune.json").read_text())
    assert m["settings"]["sampler"] == "nsga2" and (out / "pareto.png").exists()
    front = {p["trial"]: p["values"] for p in m["pareto_front"]}
    assert m["best"]["trial"] in front
    rows = list(__import__("csv").DictReader((out / "trials.csv").open()))
    done = [(int(r["trial"]), float(r["value_0"]), float(r["value_1"])) for r in rows if r["state"] == "complete"]
    for n, a, b in done:  # the front is exactly the non-dominated set (checked here by brute force)
        dominated = any(x <= a and y <= b and (x < a or y < b) for _, x, y in done)
        assert (n in front) == (not dominated)


def test_dask_scores_the_same_trials_as_local():
    distributed = pytest.importorskip("dask.distributed")
    settings = TuneSettings("case1", "hsmc", trials=8, seed=4, batch=4, overrides=SHORT)
    local = run(prepare(settings))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        remote = run(prepare(TuneSettings(**{**settings.__dict__, "dask": cl.scheduler_address})))
    assert remote.executor["executor"] == "dask" and remote.executor["workers"] == 2
    assert _trials(local) == _trials(remote)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--objective", "speed=1"], "unknown term `speed`"),
        (["--space", "controllers.hsmc.k1=0:1"], "> 0"),
        (["--space", "controllers.backstepping.c1=1:2"], "the controller tuned is `hsmc`"),
        (["--sampler", "cmaes", "--objective", "tracking", "--objective", "effort"], "one objective"),
        (["--robust", "vehicle.mass=10%"], "--robust"),
        (["--aggregate", "p200"], "--aggregate"),
        (["--axes", "x,w"], "--axes"),
        (["--storage", "nosuchdb://x"], "cannot open the storage"),
    ],
)
def test_bad_input_is_one_paragraph_and_exit_2(tmp_path, args, needle):
    result = runner.invoke(app, ["tune", "case1", "-c", "hsmc", "--trials", "2", "--out", str(tmp_path / "o"), *args])
    assert result.exit_code == 2, result.stderr
    assert needle in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "o").exists()  # nothing written before the input is checked


def test_cmaes_starts_with_the_scenario_gains():
    res = run(prepare(TuneSettings("case1", "hsmc", trials=8, seed=0, batch=4, overrides=SHORT, sampler="cmaes")))
    assert res.study.trials[0].user_attrs["start"] and len(res.study.trials) == 8
    assert res.study.best_value <= res.study.trials[0].value


def test_help_lists_tune_and_the_doc_gives_every_range():
    from auvctl import controllers

    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0 and "tune" in result.stdout
    doc = (ROOT / "docs" / "tune.md").read_text()
    for table in (controllers.get(name).tuning for name in controllers.names()):
        for gain, rule in table.items():
            rows = [ln for ln in doc.splitlines() if ln.startswith(f"| `{gain}`")]
            assert any(f"{rule.low:g}:{rule.high:g} log" in ln for ln in rows), gain


def test_problem_digest_tells_every_field_apart():
    """A worker caches its evaluator under the digest: two problems that differ in any field,
    the tracking axes included, must not share one."""
    from dataclasses import replace

    from auvctl.app.tune.evaluate import Draw, Problem
    from auvctl.vocab import ModelChoice

    base = Problem({"name": "s"}, "hsmc", (Draw(0, None),), ("x", "y"), ("surge", "sway"))
    variants = [
        replace(base, nominal_doc={"name": "t"}),
        replace(base, controller="backstepping"),
        replace(base, draws=(Draw(0, 1, {"vehicle.m": 19.0}),)),
        replace(base, axes=("x",)),
        replace(base, actuated=("surge", "heave")),
        replace(base, model=ModelChoice.DRAWN),
    ]
    digests = {p.digest() for p in [base, *variants]}
    assert len(digests) == 1 + len(variants)
    assert replace(base).digest() == base.digest()  # and equal problems agree


def test_default_ranges_never_include_a_value_the_gain_refuses():
    """A Field's open bounds (gt/lt) are not values it may take: the default range stops inside
    them, and a per-axis gain reads the field's own constraints as well as its scalar type's."""
    from typing import Annotated

    from pydantic import BaseModel, Field

    from auvctl.app.tune.ranges import gain_kind, generic_range

    class P(BaseModel):
        open_: float = Field(0.5, gt=0.0, lt=1.0)
        closed: float = Field(0.5, ge=0.0, le=1.0)
        per_axis: Annotated[float, Field(gt=0.0)] | list[Annotated[float, Field(gt=0.0)]] = Field(1.0, lt=2.0)

    lo, hi, log, _ = generic_range(gain_kind(P.model_fields["open_"]), 0.5)
    assert 0.0 < lo < 1e-300 and 1.0 - 1e-15 < hi < 1.0 and not log
    P(open_=lo)
    P(open_=hi)  # both ends are valid gains
    assert generic_range(gain_kind(P.model_fields["closed"]), 0.5)[:2] == (0.0, 1.0)
    kind = gain_kind(P.model_fields["per_axis"])
    assert kind.per_axis and kind.bounds.low == 0.0 and kind.bounds.high == 2.0 and kind.bounds.high_open


def test_each_option_is_declared_once_in_the_settings():
    """The command's options and the settings model's fields both come from OPTIONS (flags, help,
    bounds from one declaration), and what pydantic refuses is one paragraph naming the option, exit 2."""
    import inspect

    from auvctl.app.tune.settings import OPTIONS, TuneSettings
    from auvctl.cli.tune import tune

    params = inspect.signature(tune).parameters
    assert list(TuneSettings.model_fields) == [o.name for o in OPTIONS]
    assert TuneSettings("case1", "hsmc", axes=["x,y", "psi"]).axes == ("x", "y", "psi")  # --axes x,y --axes psi
    assert set(params) - set(TuneSettings.model_fields) == {"out", "force", "no_plot", "quiet"}
    for o in OPTIONS:
        info = params[o.name].annotation.__metadata__[0]
        assert info.help == o.help == TuneSettings.model_fields[o.name].description
        decls = (info.default, *(getattr(info, "param_decls", None) or ()))  # Typer: the first flag is `default`
        assert [d for d in decls if isinstance(d, str) and d.startswith("-")] == o.flags.split()
    for args, needle in ((["--penalty", "0"], "--penalty"), (["--workers", "2", "--dask", "tcp://x:1"], "not both")):
        result = runner.invoke(app, ["tune", "case1", "-c", "hsmc", *args])
        assert result.exit_code == 2 and needle in result.stderr and "Traceback" not in result.stderr
    # building the command neither builds the pydantic model nor imports Optuna (--help stays fast): the
    # declarations are data (pydantic itself is imported by the other commands' modules, which the CLI loads)
    code = "import sys, auvctl.app.tune.settings as s, auvctl.cli.model_options as m; m.parameters(s.OPTIONS); "
    code += "print('optuna' in sys.modules or s._model.cache_info().currsize > 0)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120).stdout == "False\n"


def _start_tune(tmp_path, url, study, out, *extra, cli=CLI):
    cmd = [*cli, "tune", "case1", "-c", "hsmc", "--trials", "100000", "--batch", "2", "--set", SHORT[0]]
    cmd += ["--storage", url, "--study", study, "--out", str(out), "--no-plot", *extra]
    return subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "CI": "1"})  # fmt: skip


def _wait_for_trials(proc, db, n=4):
    import time

    for _ in range(600):  # polls of 0.2 s: a condition to wait for, not a measured time
        if db.exists() and proc.poll() is None and _complete_trials(db) >= n:
            return
        time.sleep(0.2)
    raise AssertionError("the tune process scored no trials")


@pytest.mark.parametrize("signals", [[signal.SIGTERM], [signal.SIGINT, signal.SIGINT]], ids=["term", "int-int"])
def test_sigterm_and_a_double_sigint_still_write_tune_json(tmp_path, signals):
    """SIGTERM is Ctrl-C (exit 130, interrupted tune.json); a second signal 0.2 s after the first
    stops the batch at once but never the final writing."""
    import time

    import optuna

    db, out = tmp_path / "s.db", tmp_path / "tune"
    proc = _start_tune(tmp_path, f"sqlite:///{db}", "sig", out)
    try:
        _wait_for_trials(proc, db)
        for sig in signals:
            proc.send_signal(sig)
            time.sleep(0.2)
        out_text, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, f"stdout: {out_text!r}\nstderr: {err}"
    manifest = json.loads((out / "tune.json").read_text())
    assert manifest["status"] == "interrupted" and not (out / ".auvctl.lock").exists()
    states = {t.state.name for t in optuna.load_study(study_name="sig", storage=f"sqlite:///{db}").trials}
    assert "RUNNING" not in states and manifest["trials"]["in_study"] >= 4


def test_a_second_ctrl_c_as_the_command_exits_still_exits_130(tmp_path):
    """Once a tune is stopping, later signals are recorded until the process ends: a second SIGINT
    that lands while the command's exit status unwinds (every file written, the result printed)
    must not turn exit 130 into a death by SIGINT (-2). The second signal is sent from inside
    that window, so the test does not depend on timing."""
    from tests.synthetic import LATE_SIGINT_CLI

    db, out = tmp_path / "s.db", tmp_path / "tune"
    proc = _start_tune(tmp_path, f"sqlite:///{db}", "late", out, cli=LATE_SIGINT_CLI)
    try:
        _wait_for_trials(proc, db)
        proc.send_signal(signal.SIGINT)
        out_text, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, f"stdout: {out_text!r}\nstderr: {err}"
    assert json.loads((out / "tune.json").read_text())["status"] == "interrupted" and "Traceback" not in err


def test_a_second_tune_on_a_study_in_use_is_refused(tmp_path):
    """One writer per study: the second call exits 2 naming the first's pid, and the first's trials
    are never marked FAIL (it then stops normally on SIGINT)."""
    import optuna

    db = tmp_path / "s.db"
    url = f"sqlite:///{db}"
    first = _start_tune(tmp_path, url, "busy", tmp_path / "a")
    try:
        _wait_for_trials(first, db)
        second = runner.invoke(app, ["tune", "case1", "-c", "hsmc", "--trials", "2", "--batch", "2",
                                     "--set", SHORT[0], "--storage", url, "--study", "busy",
                                     "--out", str(tmp_path / "b"), "--no-plot"])  # fmt: skip
        assert first.poll() is None  # the first was running all along
        first.send_signal(signal.SIGINT)
        _, err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert second.exit_code == 2 and f"in use by process {first.pid}" in second.stderr, second.stderr
    assert not (tmp_path / "b").exists()
    assert first.returncode == 130, err
    trials = optuna.load_study(study_name="busy", storage=url).trials
    assert all(t.state.name == "COMPLETE" for t in trials)  # the refused call touched none
    # the lock dies with its holder: the study continues
    again = runner.invoke(app, ["tune", "case1", "-c", "hsmc", "--trials", "2", "--batch", "2", "--set", SHORT[0],
                                "--storage", url, "--study", "busy", "--out", str(tmp_path / "c"), "-q"])  # fmt: skip
    assert again.exit_code == 0, again.stderr


def test_a_tune_in_which_every_run_diverged_fails(tmp_path):
    """Nothing succeeded: exit 3 (every run diverged), status failed, no best.toml; tune.json counts them."""
    out = tmp_path / "t"
    result = runner.invoke(app, ["tune", "case1", "-c", "hsmc", "--trials", "4", "--batch", "4", "--set", SHORT[0],
                                 "--set", "limits.max_velocity=1e-9", "--out", str(out), "-q"])  # fmt: skip
    assert result.exit_code == 3, result.stderr
    assert "status failed" in result.stderr and "diverged" in result.stderr
    m = json.loads((out / "tune.json").read_text())
    assert m["status"] == "failed" and m["best"] is None and not (out / "best.toml").exists()
    assert m["trials"]["trials_with_failed_draws"] == 4 and m["trials"]["failed_draws"] == 4


def test_without_the_writer_lock_running_trials_are_left_alone(tmp_path):
    """Where no lock can be held (a database server), a RUNNING trial may be a live call's: opening
    the study must not tell it FAIL; holding the lock (an SQLite file), it is a killed call's."""
    import optuna

    from auvctl.app.tune.study import open_study

    url = f"sqlite:///{tmp_path / 's.db'}"
    fp = {"settings": 1}
    study, _ = open_study(url, "s", 1, fp, lambda n, attrs: None, locked=True)
    study.ask()  # a trial some call is running
    for locked, state in ((False, "RUNNING"), (True, "FAIL")):
        open_study(url, "s", 1, fp, lambda n, attrs: None, locked=locked)
        assert optuna.load_study(study_name="s", storage=url).trials[0].state.name == state

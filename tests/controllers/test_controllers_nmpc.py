"""NMPC (auvctl.controllers.nmpc): its prediction is the plant, its limits hold, it says what it needs.

The oracle of the prediction is the simulation's own RK4 step (:func:`auvctl.sim.rk4.rk4_step`,
executed in the interpreter) on the same vehicle; the limits are each thruster's ``min`` and
``max`` from the vehicle file, checked on the thrusts the run recorded.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("casadi")

import auvctl
from auvctl.app.plan import build, vehicle_and_split
from auvctl.controllers import PreconditionError
from auvctl.controllers.nmpc import NMPC, NMPCParams, import_casadi
from auvctl.jit import python_function
from auvctl.model.assembly import compile_parts
from auvctl.model.parts import NoParts
from auvctl.model.plant import Actuators
from auvctl.model.vec import ZERO, vec4
from auvctl.scenario import ScenarioError, load
from auvctl.sim import rk4

rk4_step = python_function(rk4.rk4_step)
NO_LAG = Actuators(ZERO, ZERO, ZERO, ZERO, ZERO)


def _split(name, *sets):
    return vehicle_and_split(load(name, list(sets)).scenario)


@pytest.mark.parametrize("dt", [0.01, 0.1, 0.5])
def test_one_predicted_step_is_the_plants_rk4_step_with_thrusters(dt):
    vehicle, split = _split("bluerov2-heavy-helix")
    problem = NMPC(NMPCParams(), split).problem
    parts = compile_parts(vehicle.parts, np.ones(4), dt)
    rng = np.random.default_rng(7)
    for _ in range(25):
        x = rng.normal(scale=[3, 3, 3, 3, 1, 1, 1, 1])
        f = rng.uniform(problem.lo, problem.hi)  # a thrust per thruster within its limits
        stage = np.ascontiguousarray(np.tile(f, (3, 1)))  # no lag: the thrust is f over the whole step
        eta, nu, _ = rk4_step(vehicle.plant, NO_LAG, parts, stage, vec4(x[:4]), vec4(x[4:]), ZERO, ZERO, ZERO, ZERO, dt)
        predicted = np.asarray(problem.step(x, f, dt)).ravel()
        np.testing.assert_allclose(predicted, np.concatenate((eta, nu)), rtol=0, atol=1e-10)


def test_one_predicted_step_is_the_plants_rk4_step_per_dof():
    vehicle, split = _split("case1")  # the paper's vehicle, no parts: the force on surge and sway
    assert not vehicle.parts
    problem = NMPC(NMPCParams(), split).problem
    rng = np.random.default_rng(3)
    dt = 0.1
    for _ in range(25):
        x = rng.normal(scale=[3, 3, 3, 3, 1, 1, 1, 1])
        u = rng.normal(scale=50.0, size=len(split.a))
        tau = vec4(problem.B @ u)  # the per-DOF chain's output, held (no lag)
        eta, nu, _ = rk4_step(vehicle.plant, NO_LAG, NoParts(), np.zeros((3, 0)), vec4(x[:4]), vec4(x[4:]), tau,
                              tau, ZERO, ZERO, dt)  # fmt: skip
        predicted = np.asarray(problem.step(x, u, dt)).ravel()
        np.testing.assert_allclose(predicted, np.concatenate((eta, nu)), rtol=0, atol=1e-10)


def test_helix_keeps_every_thruster_within_its_limits_without_solver_failures():
    run = auvctl.run("bluerov2-heavy-helix", "nmpc", overrides={"duration": 6.0})
    assert run.status == "ok", run.message
    vehicle, _ = _split("bluerov2-heavy-helix")
    lo = np.array([p.lo for p in vehicle.parts])
    hi = np.array([p.hi for p in vehicle.parts])
    thrust = run.trajectory.actuator  # each thruster's recorded output [N]
    assert thrust.shape[1] == len(vehicle.parts) == 8
    assert np.all(thrust >= lo - 1e-9) and np.all(thrust <= hi + 1e-9)
    # the command itself is feasible: the allocation delivers it (nothing cut at a limit)
    tau_cmd, tau_act = run.trajectory.tau_cmd, run.trajectory.tau_act
    np.testing.assert_allclose(tau_act, tau_cmd, atol=1e-5 * np.max(np.abs(tau_cmd)))
    assert np.max(thrust) > 0.5 * hi[0] or np.min(thrust) < 0.5 * lo[0]  # the limits were worth checking
    m = run.metrics
    assert m["solver_failures"] == 0
    assert m["solves"] == 61  # 10 Hz over 6 s, t = 0 included
    assert 0 < m["solve_time_mean"] <= m["solve_time_max"]
    # the zero-order hold: the command changes only at solves
    changes = np.flatnonzero(np.any(np.diff(tau_cmd, axis=0) != 0, axis=1)) + 1
    assert set(np.round(run.trajectory.t[changes], 9)) <= set(np.round(np.arange(0, 6.01, 0.1), 9))


def test_design_describes_the_problem():
    plan = build(load("bluerov2-heavy-helix").scenario, "nmpc")
    design = plan.controller.design()
    assert design["solver"] == "ipopt" and design["inputs"] == "thrust"
    assert np.array(design["B"]).shape == (4, 8)
    assert design["horizon"] == plan.controller.params.horizon


def test_refuses_a_vehicle_with_fins_and_a_propeller():
    _, split = _split("case1", "vehicle=remus100")
    with pytest.raises(PreconditionError, match="not thrusters") as info:
        NMPC(NMPCParams(), split)
    assert "\n" not in str(info.value)


def test_refuses_tau_max_on_a_vehicle_with_thrusters():
    _, split = _split("bluerov2-heavy-helix")
    with pytest.raises(PreconditionError, match="tau_max"):
        NMPC(NMPCParams(tau_max=10.0), split)


def test_cli_refusal_is_one_paragraph_and_exit_2():
    proc = subprocess.run(
        [sys.executable, "-c", "from auvctl.cli import main; main()", "run", "case1", "-c", "nmpc",
         "--set", "vehicle=remus100", "--no-rerun", "--no-mcap"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "nmpc" in lines[0] and "thrusters" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_missing_casadi_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)  # import casadi now raises ImportError
    with pytest.raises(ScenarioError, match=r"pip install auvctl\[nmpc\]"):
        import_casadi()


def test_import_auvctl_does_not_import_casadi():
    code = "import sys, auvctl, auvctl.controllers as c; c.names(); c.get('nmpc'); print('casadi' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    assert out.stdout.strip() == "False"


def test_metrics_hold_the_solver_figures_when_a_run_keeps_only_what_metrics_need():
    from auvctl.app.run import Keep, RunOptions, simulate

    result = simulate(load("bluerov2-heavy-helix", ["duration=1.0"]), "nmpc", RunOptions(keep=Keep.METRICS))
    m = result.manifest["metrics"]
    assert m["solver_failures"] == 0 and m["solves"] == 11  # 10 Hz over 1 s, t = 0 included
    assert m["solve_time_max"] >= m["solve_time_mean"] > 0


def test_a_law_python_by_design_runs_there_without_a_cannot_compile_notice(monkeypatch):
    """NMPC declares ``python_path``: no compile attempt (numba would fail on its solver's cache),
    no "numba cannot compile" line, and ``--engine compiled`` refused with the declared reason."""
    from auvctl.sim import Simulation, compiled
    from auvctl.vocab import Engine

    plan = build(load("bluerov2-heavy-helix", ["duration=0.2"]).scenario, "nmpc")

    def never(law, argtys):
        raise AssertionError("a python_path law must not be handed to numba")

    monkeypatch.setattr(compiled, "_compile", never)
    monkeypatch.setattr(compiled, "_prepared", {})
    sim = Simulation(plan.spec, Engine.AUTO)
    assert sim.engine is Engine.PYTHON and "cannot compile" not in sim.notice
    assert len(sim.run().t) == plan.spec.samples
    with pytest.raises(compiled.LawError, match=r"Python path only \(CasADi"):
        Simulation(plan.spec, Engine.COMPILED)

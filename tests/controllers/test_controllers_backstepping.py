"""Backstepping, Eqs. (12)-(18): Lyapunov decrease where the law is exact, refusal where undefined."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from auvctl.app.plan import build
from auvctl.cli import app
from auvctl.controllers import PreconditionError
from auvctl.controllers.backstepping import Backstepping, BacksteppingParams
from auvctl.model import Split
from auvctl.scenario import load
from auvctl.sim import Simulation


def closed_loop(name, *sets):
    sc = load(name, list(sets)).scenario
    plan = build(sc, "backstepping")
    return plan, Simulation(plan.spec).run()


def test_fully_actuated_lyapunov_function_never_increases_and_errors_vanish():
    # Degenerate form (no subsystem 2, alpha = 1): V1 = 1/2 (e1^T e1 + e2^T e2) has
    # V1_dot = -e1^T c1 e1 - e2^T c2 e2 <= 0 in continuous time. With the force held over each
    # step (ZOH), the force applied differs from the law's by at most |tau_{k+1} - tau_k| within the
    # step, which adds at most |e2| ||g1|| |tau_{k+1} - tau_k| dt / 2 to V1 over the step
    # (V1_dot = ... + e2^T g1 (tau_k - tau(t))); that first-order bound is the tolerance.
    plan, traj = closed_loop("full")
    assert traj.status == "ok" and plan.scenario.disturbance == {}
    dt = plan.scenario.dt
    V = traj.info["V"][:, 0]
    e2 = traj.info["e2"]
    dtau = np.linalg.norm(np.diff(traj.tau, axis=0), axis=1)
    g1 = np.linalg.norm(plan.split.g1, 2)
    tol = 0.5 * dt * np.linalg.norm(e2[:-1], axis=1) * g1 * dtau + 1e-14
    assert np.all(np.diff(V) <= tol)
    # in fact the sampled V1 only ever rises by round-off, once it has reached ~1e-29
    assert np.all(V[1:][np.diff(V) > 0] < 1e-25)
    assert V[-1] < 1e-12 * V[0]
    assert np.abs(traj.error[-1]).max() < 1e-6
    assert np.abs(traj.nu[-1]).max() < 1e-6


def test_alpha1_dot_is_the_time_derivative_of_alpha1():
    # alpha1 = J11^-1(-c1 e1 + eta1d_dot) depends on psi, so alpha1_dot carries r (Eq. 2); the
    # analytic value must match a central difference of alpha1 along a run where psi moves.
    plan, traj = closed_loop("case1", "duration=10")
    dt = plan.scenario.dt
    a, ad = traj.info["alpha1"], traj.info["alpha1_dot"]
    assert np.abs(traj.nu[:, 3]).max() > 0.1  # the heading does turn
    fd = (a[2:] - a[:-2]) / (2 * dt)
    # alpha1 is smooth in the state; the central difference is exact to O(dt^2 |d^3 alpha1/dt^3|).
    # The first 0.1 s is left out: there the velocity loop (c2 = 90 /s, time constant 0.011 s ~ dt)
    # still moves on the time scale of one step, and no difference quotient resolves it.
    skip = 10
    np.testing.assert_allclose(ad[1 + skip : -1], fd[skip:], atol=2e-3 * np.abs(ad).max())


def test_case1_runs_to_an_honest_end():
    plan, traj = closed_loop("case1", "duration=20")
    assert traj.status in ("ok", "diverged")
    assert set(traj.info) >= {"e1", "e2", "e3", "e4", "tau1", "tau2", "V"}
    p = plan.controller.params
    np.testing.assert_allclose(
        traj.tau_cmd[:, :2], p.alpha * traj.info["tau1"] + p.beta * traj.info["tau2"], rtol=1e-12, atol=1e-12
    )  # Eq. (15)


def test_reading_b_is_refused_through_the_cli():
    result = CliRunner().invoke(app, ["run", "case1-quv", "--controller", "backstepping", "--no-rerun", "--no-mcap"])
    assert result.exit_code == 2
    out = " ".join((result.output + (result.stderr if result.stderr_bytes is not None else "")).split())
    assert "g2" in out and "rank 1 of 2" in out and "Eq. (17)" in out


def test_other_splits_are_refused_with_the_reason(paper_vehicle):
    with pytest.raises(PreconditionError, match="two actuated inputs"):
        Backstepping(BacksteppingParams(), Split.of(paper_vehicle, ["surge"]))
    with pytest.raises(PreconditionError, match="c1 has 2 value"):
        Backstepping(BacksteppingParams(), Split.of(paper_vehicle, ["surge", "sway", "heave", "yaw"]))
    # surge + yaw (a torpedo-like split): g2 is invertible, but J11 (rows x, psi) is singular at 90 deg
    with pytest.raises(PreconditionError, match=r"J11 .* rank 1 of 2 at psi = -90 deg, \+90 deg"):
        Backstepping(BacksteppingParams(), Split.of(paper_vehicle, ["surge", "yaw"]))

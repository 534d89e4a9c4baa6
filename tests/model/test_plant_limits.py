"""The plant beyond the paper: an ocean current and the actuator chain, checked against physics.

- A vehicle at rest relative to the water drifts with it, exactly.
- In a constant current, a run equals the still-water run from the same relative velocity,
  shifted by V_c t (Fossen 2021, Section 10.3: the kinetics see only nu_r).
- A first-order lag answers a step as 1 - exp(-t/T).
- The actuator output never exceeds ``max``, its slope never exceeds ``rate``.
- The Gauss-Markov current stays within its bounds and its sample statistics give back mu, sigma.
- Without actuators or current in the file, the plant is the paper's, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvctl.app.plan import build
from auvctl.scenario import from_document, load
from auvctl.sim import Simulation
from auvctl.sim.inputs import CurrentProcess
from auvctl.sim.spec import CurrentSpec
from tests.conftest import scenario_doc


def run_doc(doc, controller="openloop"):
    plan = build(from_document(doc), controller)
    return Simulation(plan.spec).run()


def test_a_vehicle_at_rest_in_the_water_drifts_with_it():
    V, beta = 0.3, math.radians(45.0)
    vx, vy = V * math.cos(beta), V * math.sin(beta)
    doc = scenario_doc(duration=20.0, initial={"u": vx, "v": vy}, current={"speed": V, "direction": 45.0})
    traj = run_doc(doc)
    np.testing.assert_allclose(traj.eta[:, 0], vx * traj.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.eta[:, 1], vy * traj.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.eta[:, 2:], 0.0, atol=1e-15)
    np.testing.assert_allclose(traj.nu[:, :2], [[vx, vy]] * len(traj.t), atol=1e-15)
    np.testing.assert_allclose(traj.current, [[vx, vy]] * len(traj.t), atol=1e-15)


def _shift_deviation(dt):
    """max |(run in a current) - (still-water run shifted by V_c t)| over positions and velocities."""
    force = {"surge": {"kind": "sine", "amplitude": 20.0, "omega": 0.7},
             "sway": {"kind": "step", "time": 2.0, "final": -8.0}}  # fmt: skip
    nu_r0 = {"u": 0.4, "v": -0.2, "w": 0.1, "r": 0.3}
    common = {"duration": 30.0, "dt": dt, "controllers": {"openloop": {"force": force}}}
    still = run_doc(scenario_doc(**common, initial={**nu_r0, "psi": 0.5}))
    V, beta = 0.25, math.radians(-30.0)
    Vc = np.array([V * math.cos(beta), V * math.sin(beta)])
    c, s = math.cos(0.5), math.sin(0.5)
    nu_c0 = [c * Vc[0] + s * Vc[1], -s * Vc[0] + c * Vc[1]]  # R(psi0)^T V_c
    initial = {**nu_r0, "psi": 0.5, "u": nu_r0["u"] + nu_c0[0], "v": nu_r0["v"] + nu_c0[1]}
    moving = run_doc(scenario_doc(**common, initial=initial, current={"speed": V, "direction": -30.0}))
    assert np.abs(still.nu[:, 3]).max() > 0.1  # the heading turns, so nu_c changes along the run
    psi = still.eta[:, 3]
    nu_c = np.stack([np.cos(psi) * Vc[0] + np.sin(psi) * Vc[1], -np.sin(psi) * Vc[0] + np.cos(psi) * Vc[1]], 1)
    dev = [
        np.abs(moving.eta[:, :2] - still.eta[:, :2] - np.outer(moving.t, Vc)).max(),
        np.abs(moving.eta[:, 2:] - still.eta[:, 2:]).max(),
        np.abs(moving.nu[:, :2] - still.nu[:, :2] - nu_c).max(),
        np.abs(moving.nu[:, 2:] - still.nu[:, 2:]).max(),
    ]
    return max(dev)


def test_a_constant_current_shifts_the_still_water_run_by_vc_t():
    """Same forces, same velocity relative to the water at t = 0: positions differ by V_c t and
    body velocities by nu_c(psi(t)) = R(psi)^T V_c. The two runs are integrated separately, so
    they agree to integration error: small, and shrinking as dt^4 (RK4), which a physics
    mismatch would not."""
    coarse, fine = _shift_deviation(0.02), _shift_deviation(0.01)
    assert fine < 1e-6
    assert coarse / fine > 10  # 2^4 = 16 for a fourth-order method


def test_the_lag_answers_a_step_as_one_minus_exp():
    T, F = 0.2, 15.0
    doc = scenario_doc(duration=2.0, actuators={"surge": {"time_constant": T}},
                       controllers={"openloop": {"force": {"surge": F}}})  # fmt: skip
    traj = run_doc(doc)
    np.testing.assert_allclose(traj.tau_act[:, 0], F * (1 - np.exp(-traj.t / T)), rtol=0, atol=1e-7 * F)
    np.testing.assert_allclose(traj.tau_cmd[:, 0], F)  # the command is what the controller asked
    np.testing.assert_allclose(traj.tau[:, 0], traj.tau_act[:, 0] + traj.tau_dist[:, 0])  # applied = output + Delta
    np.testing.assert_array_equal(traj.tau_act[:, 1], 0.0)  # sway has no force at all


@pytest.mark.parametrize("lag", [0.0, 0.2])
def test_the_actuator_output_respects_max_and_rate(lag):
    mx, rate = 20.0, 150.0
    sets = [f"actuators.surge={{max = {mx}, rate = {rate}, time_constant = {lag}}}",
            f"actuators.sway={{max = {mx}, rate = {rate}, time_constant = {lag}}}", "duration=30"]  # fmt: skip
    plan = build(load("case1", sets).scenario, "hsmc")
    traj = Simulation(plan.spec).run()
    assert traj.status == "ok"
    act = traj.tau_act[:, :2]
    assert np.abs(traj.tau_cmd[:, :2]).max() > mx  # the controller does ask for more
    assert np.abs(act).max() <= mx * (1 + 1e-12)
    slope = np.abs(np.diff(act, axis=0)) / np.diff(traj.t)[:, None]
    assert slope.max() <= rate * (1 + 1e-9)
    assert slope.max() > 0.5 * rate  # and the limit is reached
    if lag == 0.0:  # no lag: the output is the saturated, rate-limited command, sample by sample
        prev = np.zeros(2)
        for k in range(len(traj.t)):
            want = np.clip(np.clip(traj.tau_cmd[k, :2], -mx, mx), prev - rate * 0.01, prev + rate * 0.01)
            np.testing.assert_array_equal(act[k], want)
            prev = want


def test_without_limits_or_current_the_plant_is_the_papers_bit_for_bit():
    """Infinite bounds and a zero current enter the arithmetic as no-ops, not as approximations."""
    base = load("case1", ["duration=10"]).scenario
    a = Simulation(build(base, "hsmc").spec).run()
    wide = load("case1", ["duration=10", "actuators.surge={max = 1e300, rate = 1e300}",
                          "current={speed = 0.0, direction = 10.0}"]).scenario  # fmt: skip
    b = Simulation(build(wide, "hsmc").spec).run()
    for name in ("eta", "nu", "tau_cmd", "tau_act", "tau"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.tau_act, a.tau_cmd)


def test_the_gauss_markov_current_keeps_its_bounds_and_its_statistics():
    """x[k+1] = (1 - mu dt) x[k] + dt w[k] (Euler, as Fossen integrates it), w ~ N(0, sigma^2):
    the regression of x[k+1] on x[k] gives back mu, the residual gives back sigma."""
    mu, sigma, dt, n = 0.5, 0.05, 0.1, 200_000
    spec = CurrentSpec(speed=0.3, direction=0.0, gauss_markov=True, mu=mu, sigma=sigma, speed_min=0.0,
                       speed_max=0.6, seed=11)  # fmt: skip
    proc = CurrentProcess(spec, dt)
    V = np.concatenate([proc.speeds(n // 4) for _ in range(4)])  # drawn in pieces, as a run's blocks
    assert V.min() >= 0.0 and V.max() <= 0.6
    x = V - 0.3
    a = float(np.dot(x[1:], x[:-1]) / np.dot(x[:-1], x[:-1]))
    mu_hat = (1 - a) / dt
    sigma_hat = float(np.std(x[1:] - a * x[:-1]) / dt)
    # standard errors: a ~ sqrt((1 - a^2) / n) -> mu within 4 %; sigma within 1 %
    assert mu_hat == pytest.approx(mu, rel=0.04)
    assert sigma_hat == pytest.approx(sigma, rel=0.01)
    whole = CurrentProcess(spec, dt).speeds(n)
    np.testing.assert_array_equal(whole, V)  # the same numbers whatever the block size
    tight = CurrentProcess(CurrentSpec(0.3, 0.0, True, mu, 10 * sigma, 0.25, 0.35, seed=11), dt).speeds(20_000)
    assert tight.min() >= 0.25 and tight.max() <= 0.35  # the bounds hold when the process pushes against them


def test_a_gauss_markov_run_is_seeded_by_the_noise_seed():
    sets = ["duration=5", "current={kind = 'gauss-markov', speed = 0.3, direction = 45.0, mu = 0.1, sigma = 0.2}"]
    one = Simulation(build(load("case1", [*sets, "noise.seed=4"]).scenario, "hsmc").spec).run()
    two = Simulation(build(load("case1", [*sets, "noise.seed=4"]).scenario, "hsmc").spec).run()
    other = Simulation(build(load("case1", [*sets, "noise.seed=5"]).scenario, "hsmc").spec).run()
    np.testing.assert_array_equal(one.current, two.current)
    assert not np.array_equal(one.current, other.current)
    speed = np.hypot(one.current[:, 0], one.current[:, 1])
    np.testing.assert_allclose(one.current[:, 0], one.current[:, 1], rtol=1e-12)  # 45 deg: x = y
    assert speed.std() > 0 and speed.min() >= 0.0 and speed.max() <= 0.6

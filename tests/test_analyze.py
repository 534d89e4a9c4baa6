"""``auvctl analyze``: the structural facts of docs/reading.md (section 2), derived from the numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from auvctl.analysis import analyze, controllability, linearisation, numerical_jacobian
from auvctl.app.plan import build
from auvctl.cli import app
from auvctl.model import Split, Vehicle
from auvctl.scenario import load
from auvctl.sim import Simulation


def test_case1_heave_invariant_and_rank_deficiency():
    sc = load("case1").scenario
    rep = analyze(sc)
    assert rep["linearisation"]["kalman_rank"] == 6 and rep["linearisation"]["n"] == 8
    heave = next(i for i in rep["invariants"] if i["dof"] == "heave")
    assert heave["invariant"] and heave["quantity"] == "M31 u + M33 w + d_w z"
    v = sc.vehicle
    assert heave["coefficients"] == pytest.approx({"u": v.Z_udot, "w": v.m + v.Z_wdot, "z": abs(v.Z_w)})
    imp = heave["implication"]
    assert imp["at_rest_possible"] is False
    # -Z_w z / M31 with z = -10: 4.57 * 10 / 0.32 = 142.8 m/s (docs/reading.md, section 2)
    assert imp["steady_velocity_needed"]["u"] == pytest.approx(abs(v.Z_w) * 10.0 / v.Z_udot)
    assert 140 < imp["steady_velocity_needed"]["u"] < 145
    assert next(i for i in rep["invariants"] if i["dof"] == "yaw")["invariant"] is False  # C row 4 is not zero
    # one uncontrollable direction of the linearisation is exactly the heave invariant
    dirs = rep["linearisation"]["uncontrollable_directions"]
    heave_dir = next(d for d in dirs if "w" in d)
    assert heave_dir["z"] == pytest.approx(abs(v.Z_w) / v.m) and heave_dir["u"] == pytest.approx(v.Z_udot / v.m)
    assert rep["controllers"]["backstepping"]["ok"] and rep["controllers"]["hsmc"]["ok"]
    assert not rep["inertia"]["symmetric"] and rep["inertia"]["symmetric_part_positive_definite"]


def test_cli_prints_the_invariant_and_json_parses():
    runner = CliRunner()
    res = runner.invoke(app, ["analyze", "case1"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    assert "M31 u + M33 w + d_w z is conserved" in text and "142.8 m/s" in text
    assert "Kalman rank 6 of 8" in text
    res = runner.invoke(app, ["analyze", "case1", "--json"])
    assert res.exit_code == 0
    assert json.loads(res.output)["linearisation"]["kalman_rank"] == 6


def test_reading_b_sway_cannot_follow_y_and_backstepping_refuses():
    rep = analyze(load("case1-quv").scenario)
    assert rep["linearisation"]["kalman_rank"] == 6
    sway = rep["held_heading"][0]
    assert sway["dof"] == "sway" and sway["world_component"] == "y"
    assert sway["reference_gap_max"] == pytest.approx(2.0) and sway["reference_gap_final"] == pytest.approx(
        2 * np.cos(1.0)
    )
    bs = rep["controllers"]["backstepping"]
    assert not bs["ok"] and bs["rank_g2"] == 1 and "Eq. (17)" in bs["message"]
    assert rep["controllers"]["hsmc"]["ok"]


def test_fully_actuated_is_controllable():
    rep = analyze(load("full").scenario)
    assert rep["linearisation"]["kalman_rank"] == 8 and rep["invariants"] == [] and rep["held_heading"] == []


def test_analytic_linearisation_matches_the_numerical_jacobian(paper_vehicle):
    for actuated in (["surge", "sway"], ["surge", "heave"], ["surge", "sway", "heave", "yaw"]):
        split = Split.of(paper_vehicle, actuated)
        (A, B), (An, Bn) = linearisation(split), numerical_jacobian(split)
        # central differences of |nu| nu at 0 give d_quad h = 0.62e-7 for h = 1e-7; the rest is round-off
        np.testing.assert_allclose(An, A, atol=1e-6)
        np.testing.assert_allclose(Bn, B, atol=1e-6)
    A, B = linearisation(Split.of(paper_vehicle, ["surge", "sway"]))
    assert controllability(A, B)["kalman_rank"] == 6


def invariant_along(traj, vehicle: Vehicle) -> np.ndarray:
    """I = M31 u + M33 w + d_w z along a trajectory (row 3 of Eq. 1, integrated)."""
    M = vehicle.M
    return M[2] @ traj.nu.T + vehicle.d_lin[2] * traj.eta[:, 2]


@pytest.mark.parametrize("quadratic", [False, True])
def test_heave_invariant_is_conserved_along_an_openloop_run(quadratic):
    sets = [
        "duration=30",
        'controllers.openloop.force.surge={kind = "sine", amplitude = 40.0, omega = 0.7}',
        'controllers.openloop.force.sway={kind = "cosine", amplitude = 20.0, omega = 0.3}',
    ]
    if not quadratic:
        sets.append("vehicle.Z_ww=0.0")  # linear heave damping: I is conserved exactly
    sc = load("case1", sets).scenario
    plan = build(sc, "openloop")
    traj = Simulation(plan.spec).run()
    assert traj.status == "ok"
    I = invariant_along(traj, plan.vehicle)
    w = traj.nu[:, 2]
    assert np.abs(w).max() > 0.05 and np.abs(traj.nu[:, 0]).max() > 1.0  # heave does move
    if quadratic:
        # d/dt I = -Z_ww |w| w: add back its integral (trapezoid, O(dt^2))
        rate = -plan.vehicle.d_quad[2] * np.abs(w) * w
        I = I - np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * sc.dt)))
    # Every Runge-Kutta method conserves a linear invariant c^T x exactly (each stage has
    # c^T f = 0), so with linear damping the drift is round-off; with Z_ww the corrected I is
    # conserved to the trapezoid's O(dt^2) error on a rate of order Z_ww w^2 ~ 1e-8.
    assert np.abs(I - I[0]).max() < (1e-9 if quadratic else 1e-12)

"""Tuning objectives (objective_terms) against closed forms, and the one settling band default.

Expected values are derived by hand (integrals of exponentials, constant and square-wave
forces); the band default is checked against python-control's own default.
"""

from __future__ import annotations

import inspect
import math
from types import SimpleNamespace

import control as ct
import numpy as np
import pytest

from auvctl.metrics import DEFAULT_BAND, OBJECTIVE_KEYS, objective_terms, tracking_metrics
from auvctl.vocab import Status

DT = 1e-3


def traj_of(t_end=10.0, a=0.5, e0=(2.0, -1.0, 0.0, 0.0), force=(3.0, -2.0, 0.0, 0.0)):
    """error e0_i exp(-a t) per axis; constant commands; tau_act = tau_cmd."""
    t = np.arange(round(t_end / DT) + 1) * DT
    err = np.outer(np.exp(-a * t), e0)
    cmd = np.tile(np.asarray(force, float), (t.size, 1))
    z = np.zeros((t.size, 4))
    return SimpleNamespace(t=t, eta=err.copy(), ref=z, error=err, tau_cmd=cmd, tau_act=cmd.copy())


def test_tracking_effort_chattering_closed_form():
    a, T = 0.5, 10.0
    traj = traj_of(T, a)
    o = objective_terms(traj, ("x", "y"), ("surge", "sway"))
    assert set(o) == set(OBJECTIVE_KEYS)
    ise = lambda e0: e0**2 * (1 - math.exp(-2 * a * T)) / (2 * a)  # noqa: E731  int_0^T (e0 exp(-a t))^2 dt
    assert o["tracking"]["x"] == pytest.approx(ise(2.0) / T, rel=1e-6)  # m^2
    assert o["tracking"]["y"] == pytest.approx(ise(-1.0) / T, rel=1e-6)
    assert o["tracking_cost"] == pytest.approx((ise(2.0) + ise(-1.0)) / T, rel=1e-6)
    assert o["effort"] == {"surge": pytest.approx(9.0, rel=1e-12), "sway": pytest.approx(4.0, rel=1e-12)}  # N^2
    assert o["effort_cost"] == pytest.approx(13.0, rel=1e-12)
    assert o["chattering"] == {"surge": 0.0, "sway": 0.0} and o["chattering_cost"] == 0.0
    assert o["diverged"] is False and o["n_samples"] == traj.t.size
    assert o["horizon"] == pytest.approx(T) and o["chattering_of"] == "tau_cmd"
    assert o["saturated_fraction"] is None


def test_unreachable_axis_is_neither_rewarded_nor_punished():
    """z not among the axes: any z error leaves every figure unchanged; with z, the cost grows by
    exactly z's term."""
    base = objective_terms(traj_of(), ("x", "y"), ("surge", "sway"))
    wild = traj_of(e0=(2.0, -1.0, 50.0, 0.0))
    wild.error[:, 2] += np.sin(wild.t) * 7
    assert objective_terms(wild, ("x", "y"), ("surge", "sway")) == base
    with_z = objective_terms(wild, ("x", "y", "z"), ("surge", "sway"))
    assert with_z["tracking_cost"] == pytest.approx(base["tracking_cost"] + with_z["tracking"]["z"], rel=1e-12)
    assert with_z["tracking"]["z"] > 100
    assert list(with_z["tracking"]) == ["x", "y", "z"]


def test_chattering_of_the_output_with_limits_of_the_command_without():
    """A command switching +-F every K samples, an actuator output that does not switch (say, a
    slow lag): without limits the command chatters, with limits the output is scored."""
    F, K, J = 5.0, 200, 10
    traj = traj_of(t_end=J * K * DT)
    traj.tau_cmd[:-1, 0] = np.repeat([F if j % 2 == 0 else -F for j in range(J)], K)
    traj.tau_act[:, 0] = 1.0
    T = traj.t[-1]
    plain = objective_terms(traj, ("x",), ("surge",))
    assert plain["chattering"]["surge"] == pytest.approx(2 * F * (J - 1) / T, rel=1e-12)  # N/s
    assert plain["effort"]["surge"] == pytest.approx(F**2, rel=1e-12)
    limited = objective_terms(traj, ("x",), ("surge",), limits={"surge": 1.0})
    assert limited["chattering_of"] == "tau_act" and limited["chattering"]["surge"] == 0.0
    assert limited["effort"] == plain["effort"]  # effort is always the command's
    assert limited["saturated_fraction"] == {"surge": 1.0}


def test_diverged_run_scores_its_finite_prefix():
    traj = traj_of()
    k = 4321
    traj.error[k:, 1] = np.nan
    o = objective_terms(traj, ("x", "y"), ("surge", "sway"))
    assert o["diverged"] is True and o["n_samples"] == k
    assert o["t_end"] == traj.t[k - 1] and o["horizon"] == pytest.approx(traj.t[k - 1])
    prefix = SimpleNamespace(**{name: getattr(traj, name)[:k] for name in ("t", "error", "tau_cmd", "tau_act")})
    same = objective_terms(prefix, ("x", "y"), ("surge", "sway"))
    assert same["diverged"] is False
    for key in ("tracking", "tracking_cost", "effort", "effort_cost", "chattering", "chattering_cost"):
        assert o[key] == same[key], key


def test_diverged_status_and_too_short_prefix():
    traj = traj_of()
    traj.status = Status.DIVERGED  # beyond the scenario's limits, every sample finite
    o = objective_terms(traj, ("x",), ("surge",))
    assert o["diverged"] is True and o["n_samples"] == traj.t.size and o["tracking_cost"] is not None
    traj.status = Status.OK
    traj.tau_cmd[1:, 0] = np.inf
    o = objective_terms(traj, ("x",), ("surge",))
    assert o["diverged"] is True and o["n_samples"] == 1
    assert o["tracking_cost"] is None and o["effort"] == {"surge": None} and o["horizon"] is None


def test_objective_terms_agree_with_tracking_metrics():
    """Same definitions through another code path: ISE/T and int tau^2/T."""
    traj = traj_of()
    traj.error[:, 0] += 0.3 * np.sin(3 * traj.t)
    m = tracking_metrics(traj, actuated=("surge", "sway"))
    o = objective_terms(traj, ("x", "y", "psi"), ("surge", "sway"))
    T = m["t_end"] - m["t_start"]
    for p in ("x", "y", "psi"):
        assert o["tracking"][p] == pytest.approx(m["dofs"][p]["ise"] / T, rel=1e-12)
    for d in ("surge", "sway"):
        assert o["effort"][d] == pytest.approx(m["control"][d]["int_tau_sq"] / T, rel=1e-12)
        assert o["chattering"][d] == pytest.approx(m["control"][d]["total_variation"] / T, rel=1e-12)


@pytest.mark.parametrize(
    "axes, actuated, match",
    [
        ((), ("surge",), "no axis"),
        (("x", "w"), ("surge",), "unknown axis"),
        (("x", "x"), ("surge",), "twice"),
        (("x",), ("thrust",), "unknown actuated"),
    ],
)
def test_bad_names(axes, actuated, match):
    with pytest.raises(ValueError, match=match):
        objective_terms(traj_of(), axes, actuated)


def test_one_band_default():
    """DEFAULT_BAND is the default of tracking_metrics, and it is MATLAB's and python-control's
    default settling threshold (control.step_info(SettlingTimeThreshold=0.02))."""
    pc_default = inspect.signature(ct.step_info).parameters["SettlingTimeThreshold"].default
    assert DEFAULT_BAND == pc_default == 0.02
    assert inspect.signature(tracking_metrics).parameters["band"].default == DEFAULT_BAND
    assert tracking_metrics(traj_of())["band"] == DEFAULT_BAND

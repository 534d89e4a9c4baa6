"""Tests of auvctl.metrics.tracking on synthetic trajectories with closed-form answers.

The trajectories are tiny objects with the attributes of auvctl.sim.trajectory.Trajectory
(t, eta, ref, error = eta - ref, tau_cmd, tau). Every expected value below is derived by hand
(integrals of exponentials, geometric sums, counts of switches), not taken from the code.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import brentq

from auvctl.dofs import DOFS, POSITIONS
from auvctl.metrics import (
    CONTROL_KEYS,
    DOF_METRIC_KEYS,
    SERIES_KEYS,
    STEP_INFO_KEYS,
    average_abs_error,
    error_settling_time,
    position_error_3d,
    tracking_metrics,
)

DT = 1e-3
T_END = 20.0


def make_traj(t, ref, err, tau_cmd=None):
    """A trajectory-like object; ``eta = ref + err`` and ``error = eta - ref``."""
    ref = np.asarray(ref, float)
    eta = ref + np.asarray(err, float)
    tau_cmd = np.zeros((t.size, 4)) if tau_cmd is None else np.asarray(tau_cmd, float)
    return SimpleNamespace(t=t, eta=eta, ref=ref, error=eta - ref, tau_cmd=tau_cmd, tau=tau_cmd.copy())


def grid(t_end=T_END, dt=DT):
    n = round(t_end / dt) + 1
    return np.arange(n) * dt


def exp_case(e0=-3.0, a=0.5, x_ref=2.0):
    """x: constant reference x_ref, error e0 exp(-a t); y: a moving reference tracked exactly;
    z: constant -10 tracked exactly; psi: 0 tracked exactly."""
    t = grid()
    ref = np.zeros((t.size, 4))
    ref[:, 0] = x_ref
    ref[:, 1] = 2 * np.cos(0.01 * t)
    ref[:, 2] = -10.0
    err = np.zeros((t.size, 4))
    err[:, 0] = e0 * np.exp(-a * t)
    return t, make_traj(t, ref, err)


@pytest.mark.parametrize("band", [0.02, 0.05])
def test_exponential_error_closed_form(band):
    e0, a = -3.0, 0.5
    t, traj = exp_case(e0, a)
    T = t[-1]
    m = tracking_metrics(traj, band=band)["dofs"]["x"]
    E = abs(e0)
    assert m["iae"] == pytest.approx(E / a * (1 - math.exp(-a * T)), rel=1e-6)
    assert m["ise"] == pytest.approx(E**2 / (2 * a) * (1 - math.exp(-2 * a * T)), rel=1e-6)
    assert m["itae"] == pytest.approx(E / a**2 * (1 - math.exp(-a * T) * (1 + a * T)), rel=1e-6)
    assert m["max_abs_error"] == pytest.approx(E)
    assert m["final_abs_error"] == pytest.approx(E * math.exp(-a * T))
    assert m["initial_error"] == pytest.approx(e0)
    assert m["overshoot"] == 0.0
    assert m["band_abs"] == pytest.approx(band * E)
    # settling: |e| = band |e0| at t* = ln(1/band)/a; the result is the first sample after
    ts = math.log(1 / band) / a
    assert ts <= m["settling_time"] <= ts + DT + 1e-12


def test_exponential_error_step_figures():
    """Constant reference: step figures from y_init = eta(0) to y_final = the reference."""
    e0, a, x_ref = -3.0, 0.5, 2.0
    _t, traj = exp_case(e0, a, x_ref)
    m = tracking_metrics(traj)["dofs"]["x"]
    assert m["constant_reference"] is True
    S = m["step"]
    assert set(S) == set(STEP_INFO_KEYS)
    assert S["steady_state_value"] == x_ref
    # 10 % -> 90 % of the step: exp(-a t) from 0.9 to 0.1, i.e. ln(9)/a
    assert abs(S["rise_time"] - math.log(9) / a) < DT
    ts = math.log(1 / 0.02) / a
    assert ts <= S["settling_time"] <= ts + DT + 1e-12
    assert S["overshoot"] == 0.0 and S["undershoot"] == 0.0


def test_step_uses_reference_not_last_sample():
    """An unconverged run: the last sample is far from the target, so nothing settles."""
    t = grid(t_end=2.0)
    ref = np.zeros((t.size, 4))
    ref[:, 0] = 5.0
    err = np.zeros((t.size, 4))
    err[:, 0] = -5.0 * np.exp(-0.2 * t)  # still at 67 % of the initial error at t = 2 s
    m = tracking_metrics(make_traj(t, ref, err))["dofs"]["x"]
    assert m["step"]["steady_state_value"] == 5.0
    assert m["step"]["settling_time"] is None
    assert m["step"]["rise_time"] is None  # never reaches 90 % of the way
    assert m["settling_time"] is None


def test_damped_oscillation_overshoot():
    """e = e0 exp(-s t) cos(w t): the first extremum past zero is at
    t1 = (pi - atan(s/w))/w with -e(t1)/e0 = exp(-s t1) w / sqrt(s^2 + w^2)."""
    e0, s, w = 4.0, 0.3, 2.0
    t = grid()
    ref = np.zeros((t.size, 4))
    ref[:, 2] = -10.0
    err = np.zeros((t.size, 4))
    err[:, 2] = e0 * np.exp(-s * t) * np.cos(w * t)
    m = tracking_metrics(make_traj(t, ref, err))["dofs"]["z"]
    t1 = (math.pi - math.atan(s / w)) / w
    expected = 100 * math.exp(-s * t1) * w / math.hypot(s, w)
    assert m["overshoot"] == pytest.approx(expected, rel=1e-5)
    # for a constant reference, overshoot past zero error is the step overshoot
    assert m["step"]["overshoot"] == pytest.approx(expected, rel=1e-5)
    # settling: last time |e| = 0.02 e0, by root finding on a fine grid
    f = lambda x: abs(e0 * math.exp(-s * x) * math.cos(w * x)) - 0.02 * e0  # noqa: E731
    tt = np.arange(0.0, T_END, DT / 20)
    k = np.flatnonzero(np.abs(e0 * np.exp(-s * tt) * np.cos(w * tt)) >= 0.02 * e0)[-1]
    ts = brentq(f, tt[k], tt[k + 1], xtol=1e-13)
    assert ts <= m["settling_time"] <= ts + DT + 1e-12
    assert m["step"]["settling_time"] == m["settling_time"]


def test_moving_reference_has_no_step_figures():
    _, traj = exp_case()
    m = tracking_metrics(traj)["dofs"]["y"]
    assert m["constant_reference"] is False
    assert m["step"] is None
    assert m["iae"] == 0.0 and m["settling_time"] == 0.0  # tracked exactly from t0 = 0


def test_start_on_target_uses_absolute_floor():
    """psi starts on target (e0 = 0); error 0.1 t exp(-t) peaks at 0.1/e = 0.037 rad at t = 1,
    then leaves the 0.01 rad floor for good at the root of 0.1 t exp(-t) = 0.01 past t = 1."""
    t = grid()
    ref = np.zeros((t.size, 4))
    err = np.zeros((t.size, 4))
    err[:, 3] = 0.1 * t * np.exp(-t)
    m = tracking_metrics(make_traj(t, ref, err))["dofs"]["psi"]
    assert m["band_abs"] == 0.01
    assert m["overshoot"] is None  # relative to a zero initial error: undefined
    ts = brentq(lambda x: 0.1 * x * math.exp(-x) - 0.01, 1.0, 10.0, xtol=1e-13)
    assert ts <= m["settling_time"] <= ts + DT + 1e-12
    # the step figures of a zero-amplitude step are undefined, the target is still reported
    assert m["step"]["steady_state_value"] == 0.0
    assert all(m["step"][k] is None for k in STEP_INFO_KEYS if k != "steady_state_value")
    # a custom floor per DOF
    m2 = tracking_metrics(make_traj(t, ref, err), abs_floor={"x": 0.01, "y": 0.01, "z": 0.01, "psi": 0.05})
    assert m2["dofs"]["psi"]["settling_time"] == 0.0  # never leaves a 0.05 rad band


def test_rmse_of_sine_over_whole_periods():
    """RMSE is the sample RMS; A sin over whole periods, endpoint excluded, gives A/sqrt(2)."""
    A, P, N = 0.7, 5.0, 10_000  # N samples spanning exactly two periods
    t = np.arange(N) * (2 * P / N)
    ref = np.zeros((N, 4))
    err = np.zeros((N, 4))
    err[:, 0] = A * np.sin(2 * np.pi * t / P)
    m = tracking_metrics(make_traj(t, ref, err))["dofs"]["x"]
    assert m["rmse"] == pytest.approx(A / math.sqrt(2), rel=1e-12)


def test_position_error_3d_and_average_error():
    """ex = 3 q^k, ey = -4 q^k, ez = 0 (q = exp(-a dt)): e3 = 5 q^k, e_avg = 7/3 q^k;
    sample means are geometric sums."""
    a = 0.4
    t = grid()
    n = t.size
    q = math.exp(-a * DT)
    ref = np.zeros((n, 4))
    ref[:, 1] = np.sin(0.1 * t)
    err = np.zeros((n, 4))
    err[:, 0] = 3 * np.exp(-a * t)
    err[:, 1] = -4 * np.exp(-a * t)
    err[:, 3] = 1.0  # heading is not a position: must not enter e3
    traj = make_traj(t, ref, err)
    np.testing.assert_allclose(position_error_3d(traj), 5 * np.exp(-a * t), rtol=1e-12)
    np.testing.assert_allclose(average_abs_error(traj), 7 / 3 * np.exp(-a * t), rtol=1e-12)
    geo = (1 - q**n) / (n * (1 - q))
    geo2 = (1 - q ** (2 * n)) / (n * (1 - q**2))
    m = tracking_metrics(traj)
    assert m["position_error_3d"]["mean"] == pytest.approx(5 * geo, rel=1e-9)
    assert m["position_error_3d"]["rms"] == pytest.approx(5 * math.sqrt(geo2), rel=1e-9)
    assert m["position_error_3d"]["max"] == pytest.approx(5.0)
    assert m["position_error_3d"]["final"] == pytest.approx(5 * q ** (n - 1), rel=1e-9)
    assert m["average_abs_error"]["mean"] == pytest.approx(7 / 3 * geo, rel=1e-9)
    assert m["average_abs_error"]["rms"] == pytest.approx(7 / 3 * math.sqrt(geo2), rel=1e-9)


def test_control_figures_square_wave_and_unapplied_last_sample():
    """surge: +A, -A, +A, -A in blocks of M samples, then the last (unapplied) sample;
    sway: constant B with a huge last sample that is never applied; heave: unactuated."""
    A, B, M = 3.0, -2.0, 500
    n = 4 * M + 1
    t = np.arange(n) * DT
    tau = np.zeros((n, 4))
    tau[:-1, 0] = np.repeat([A, -A, A, -A], M)
    tau[-1, 0] = 100.0
    tau[:, 1] = B
    tau[-1, 1] = 1e6
    tau[:, 2] = 7.0  # not actuated: must not be reported
    traj = make_traj(t, np.zeros((n, 4)), np.zeros((n, 4)), tau)
    c = tracking_metrics(traj, actuated=("surge", "sway"))["control"]
    assert set(c) == {"surge", "sway"}
    span = t[-1] - t[0]
    assert c["surge"]["int_tau_sq"] == pytest.approx(A**2 * span, rel=1e-12)
    assert c["surge"]["int_abs_tau"] == pytest.approx(A * span, rel=1e-12)
    assert c["surge"]["max_abs_tau"] == A
    assert c["surge"]["total_variation"] == pytest.approx(3 * 2 * A)  # three switches of 2A
    assert c["sway"]["int_tau_sq"] == pytest.approx(B**2 * span, rel=1e-12)
    assert c["sway"]["max_abs_tau"] == abs(B)
    assert c["sway"]["total_variation"] == 0.0
    # reading B: surge and heave carry the inputs
    c_b = tracking_metrics(traj, actuated=("heave", "surge"))["control"]
    assert list(c_b) == ["surge", "heave"]
    assert c_b["heave"]["int_abs_tau"] == pytest.approx(7.0 * span, rel=1e-12)


def test_total_variation_of_sampled_sine():
    """Sine of amplitude A sampled so that its extrema are samples: TV = 4A per period."""
    A, per = 2.0, 400  # samples per period
    n = 3 * per + 2  # three periods of applied samples (0 .. 3 per) plus the unapplied one
    t = np.arange(n) * DT
    tau = np.zeros((n, 4))
    tau[:, 0] = A * np.sin(2 * np.pi * np.arange(n) / per)
    traj = make_traj(t, np.zeros((n, 4)), np.zeros((n, 4)), tau)
    c = tracking_metrics(traj, actuated=("surge",))["control"]["surge"]
    assert c["total_variation"] == pytest.approx(3 * 4 * A, rel=1e-9)


def test_output_keys_and_json():
    _, traj = exp_case()
    m = tracking_metrics(traj)
    assert set(m) == {
        "band",
        "abs_floor",
        "actuated",
        "t_start",
        "t_end",
        "n_samples",
        "dofs",
        "position_error_3d",
        "average_abs_error",
        "control",
    }
    assert list(m["dofs"]) == list(POSITIONS)
    for p in POSITIONS:
        assert set(m["dofs"][p]) == set(DOF_METRIC_KEYS)
    assert set(m["position_error_3d"]) == set(SERIES_KEYS)
    assert set(m["average_abs_error"]) == set(SERIES_KEYS)
    for d in m["control"]:
        assert d in DOFS and set(m["control"][d]) == set(CONTROL_KEYS)
    json.dumps(m, allow_nan=False)


def test_diverged_run_is_json_safe():
    _t, traj = exp_case()
    traj.eta[-5:, 0] = np.nan
    traj.error[-5:, 0] = np.nan
    m = tracking_metrics(traj)
    json.dumps(m, allow_nan=False)
    x = m["dofs"]["x"]
    assert x["iae"] is None and x["settling_time"] is None and x["final_abs_error"] is None
    assert x["step"]["rise_time"] is None and x["step"]["steady_state_value"] == 2.0
    assert m["position_error_3d"]["mean"] is None


def test_error_settling_time_rules():
    t = np.arange(5.0)
    assert error_settling_time(t, [1.0, 0.5, 0.0, 0.0, 0.0], 0.5) == 2.0  # on the edge = outside
    assert error_settling_time(t, [0.0, 0.0, 0.0, 0.0, 0.1], 0.05) is None
    assert error_settling_time(t, [0.0] * 5, 0.05) == 0.0
    with pytest.raises(ValueError):
        error_settling_time(t, [0.0] * 5, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"band": 0.0}, "band"),
        ({"band": 1.5}, "band"),
        ({"actuated": ("thrust",)}, "unknown actuated"),
        ({"abs_floor": -1.0}, "abs_floor"),
        ({"abs_floor": {"x": 0.01}}, "no entry"),
    ],
)
def test_invalid_arguments(kwargs, match):
    _, traj = exp_case()
    with pytest.raises(ValueError, match=match):
        tracking_metrics(traj, **kwargs)


def test_invalid_shapes():
    _t, traj = exp_case()
    traj.tau_cmd = traj.tau_cmd[:, :2]
    with pytest.raises(ValueError, match="tau_cmd must have shape"):
        tracking_metrics(traj)

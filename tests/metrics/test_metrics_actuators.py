"""Actuator metrics (saturation, chattering, mechanical energy) against closed forms.

The trajectories are synthetic; each expected value is derived by hand (arcsines of a clipped
sine, counts of switches, sums of sin^2 over whole periods, the time a first-order lag needs to
come within 1e-9 of its target), not taken from the code. Saturation is applied with np.clip,
the same rule as the simulation's (``|tau| <= max``), written independently here.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from auvctl.metrics import ACTUATOR_KEYS, CONTROL_KEYS, SATURATION_RTOL, actuator_metrics, tracking_metrics


def make(t, cmd, act=None, applied=None, nu=None):
    """A trajectory-like object: (n, 4) arrays, the given columns in surge (0) and yaw (3)."""
    n = t.size
    z = np.zeros((n, 4))
    out = SimpleNamespace(t=t, eta=z.copy(), ref=z.copy(), error=z.copy())
    out.tau_cmd = np.asarray(cmd, float)
    out.tau_act = out.tau_cmd.copy() if act is None else np.asarray(act, float)
    out.tau = out.tau_act.copy() if applied is None else np.asarray(applied, float)
    out.nu = z.copy() if nu is None else np.asarray(nu, float)
    return out


def periods(N_per: int, periods_: int, P: float):
    """Samples at k P / N_per over whole periods, plus the closing sample (never applied)."""
    n = N_per * periods_ + 1
    return np.arange(n) * (P / N_per)


@pytest.mark.parametrize("ratio", [0.3, 0.5, 0.9])
def test_saturated_sine_fraction_is_the_arcsine_law(ratio):
    """|A sin| >= M for a share 1 - (2/pi) asin(M/A) of each period; the clipped output sits
    at M exactly that long, and the command exceeds M as long."""
    A, P = 80.0, 2.0
    M = ratio * A
    t = periods(4000, 5, P)
    cmd = np.zeros((t.size, 4))
    cmd[:, 0] = A * np.sin(2 * np.pi * t / P)
    act = np.clip(cmd, -M, M)
    a = actuator_metrics(make(t, cmd, act), ("surge",), {"surge": M})["surge"]
    expected = 1 - 2 / math.pi * math.asin(ratio)
    dt = P / 4000
    assert a["saturated_fraction"] == pytest.approx(expected, abs=4 * dt / P)
    assert a["clipped_fraction"] == pytest.approx(expected, abs=4 * dt / P)
    assert a["max"] == M


def test_no_limit_means_no_fraction():
    t = periods(100, 2, 1.0)
    cmd = np.ones((t.size, 4))
    a = actuator_metrics(make(t, cmd), ("surge", "yaw"), {"surge": None})
    assert a["surge"]["saturated_fraction"] is None and a["surge"]["clipped_fraction"] is None
    assert a["yaw"]["saturated_fraction"] is None  # not in the mapping: no saturation
    assert actuator_metrics(make(t, cmd), ("surge",))["surge"]["max"] is None


def test_saturation_tolerance_is_relative_1e9():
    """Within (1 - 1e-9) max counts as saturated, a hair further does not."""
    t = np.arange(5) * 0.5
    act = np.zeros((5, 4))
    M = 10.0
    act[:, 0] = [M, -M * (1 - 0.5e-9), M * (1 - 2e-9), 0.0, M]  # the last is never applied
    a = actuator_metrics(make(t, act, act), ("surge",), {"surge": M})["surge"]
    assert SATURATION_RTOL == 1e-9
    assert a["saturated_fraction"] == pytest.approx(2 / 4)  # samples 0 and 1 of the 4 held
    assert a["clipped_fraction"] == 0.0  # the command never exceeds M


def test_lagged_output_reaches_the_limit_asymptotically():
    """A first-order lag behind a command clipped at M: tau_act = M (1 - exp(-t/T)) is within
    1e-9 M of M from t* = T ln(1e9) on, so the output counts as saturated for (t_end - t*)/t_end,
    while the command is clipped the whole run."""
    M, Tc, dt, t_end = 50.0, 0.4, 1e-3, 30.0
    t = np.arange(round(t_end / dt) + 1) * dt
    cmd = np.zeros((t.size, 4))
    cmd[:, 0] = 2 * M
    act = np.zeros((t.size, 4))
    act[:, 0] = M * -np.expm1(-t / Tc)
    a = actuator_metrics(make(t, cmd, act), ("surge",), {"surge": M})["surge"]
    t_star = Tc * math.log(1 / SATURATION_RTOL)
    assert a["saturated_fraction"] == pytest.approx((t_end - t_star) / t_end, abs=2 * dt / t_end)
    assert a["clipped_fraction"] == 1.0


def test_chattering_of_a_square_wave_counts_switches():
    """+a, -a, ... in J blocks of K samples: J - 1 switches of 2a over T = J K dt."""
    a_, J, K, dt = 4.0, 9, 250, 1e-3
    n = J * K + 1
    t = np.arange(n) * dt
    act = np.zeros((n, 4))
    act[:-1, 3] = np.repeat([a_ if j % 2 == 0 else -a_ for j in range(J)], K)
    act[-1, 3] = 1e6  # never applied: must not count
    m = actuator_metrics(make(t, act, act), ("yaw",))["yaw"]
    assert m["chattering"] == pytest.approx(2 * a_ * (J - 1) / (J * K * dt), rel=1e-12)


def test_chattering_of_a_sine_is_4A_per_period():
    """The total variation of A sin over one period is 4A (samples on the extrema make the
    sampled variation exact). The held signal ends with sample n-2 = A sin(-2 pi/N): the last
    sample (0) is never applied, so its step of A sin(2 pi/N) is not part of the variation."""
    A, P, N, periods_ = 3.0, 0.5, 400, 6
    t = periods(N, periods_, P)
    act = np.zeros((t.size, 4))
    act[:, 0] = A * np.sin(2 * np.pi * t / P)
    m = actuator_metrics(make(t, act, act), ("surge",))["surge"]
    T = periods_ * P
    assert m["chattering"] == pytest.approx((4 * A * periods_ - A * math.sin(2 * math.pi / N)) / T, rel=1e-9)


def test_energy_of_in_phase_sines_and_of_opposed_constants():
    """|F sin * V sin| summed over whole periods (N samples each) is F V N/2 per period, exactly,
    so the held integral is F V T / 2; a constant force against a constant velocity gives |F V| T."""
    F, V, P = 20.0, 0.8, 4.0
    t = periods(1000, 3, P)
    T = t[-1] - t[0]
    s = np.sin(2 * np.pi * t / P)
    applied = np.zeros((t.size, 4))
    nu = np.zeros((t.size, 4))
    applied[:, 0], nu[:, 0] = F * s, V * s
    applied[:, 3], nu[:, 3] = 5.0, -0.2  # yaw: N m against rad/s, work in J
    m = actuator_metrics(make(t, applied, applied, applied, nu), ("surge", "yaw"))
    assert m["surge"]["energy"] == pytest.approx(F * V * T / 2, rel=1e-12)
    assert m["yaw"]["energy"] == pytest.approx(5.0 * 0.2 * T, rel=1e-12)


def test_energy_uses_the_applied_force_and_the_dofs_own_velocity():
    """tau (applied = output + disturbance) and nu of the same DOF: the command, the output and
    the other DOFs' velocities do not enter."""
    t = np.arange(101) * 0.01
    cmd = np.full((101, 4), 100.0)
    act = np.full((101, 4), 7.0)
    applied = np.full((101, 4), 2.0)
    nu = np.zeros((101, 4))
    nu[:, 0] = 3.0
    nu[:, 1] = 50.0  # sway's velocity must not leak into surge's work
    m = actuator_metrics(make(t, cmd, act, applied, nu), ("surge",))["surge"]
    assert m["energy"] == pytest.approx(2.0 * 3.0 * 1.0, rel=1e-12)


def test_tracking_metrics_control_section_with_limits():
    """With limits, control[dof] keeps the command's figures and adds the output's."""
    t = periods(500, 2, 1.0)
    cmd = np.zeros((t.size, 4))
    cmd[:, 0] = 10 * np.sin(2 * np.pi * t)
    act = np.clip(cmd, -6.0, 6.0)
    traj = make(t, cmd, act)
    plain = tracking_metrics(traj, actuated=("surge",))["control"]["surge"]
    c = tracking_metrics(traj, actuated=("surge",), limits={"surge": 6.0})["control"]["surge"]
    assert set(plain) == set(CONTROL_KEYS)
    assert {k: c[k] for k in CONTROL_KEYS} == plain  # the command's figures are unchanged
    out = c["actuator"]
    assert set(out) == set(CONTROL_KEYS) | set(ACTUATOR_KEYS)
    assert out["max_abs_tau"] == 6.0 and plain["max_abs_tau"] == pytest.approx(10.0)
    assert out["int_tau_sq"] < plain["int_tau_sq"]
    assert out["chattering"] == pytest.approx(out["total_variation"] / (t[-1] - t[0]), rel=1e-15)


@pytest.mark.parametrize(
    "limits, match",
    [
        ({"heave": 5.0}, "not actuated"),
        ({"surge": -1.0}, "finite number > 0"),
        ({"surge": math.inf}, "finite number > 0"),
    ],
)
def test_bad_limits(limits, match):
    t = np.arange(10) * 0.1
    with pytest.raises(ValueError, match=match):
        actuator_metrics(make(t, np.zeros((10, 4))), ("surge",), limits)


def test_missing_array_is_named():
    t = np.arange(10) * 0.1
    traj = make(t, np.zeros((10, 4)))
    del traj.tau_act
    with pytest.raises(ValueError, match="tau_act"):
        actuator_metrics(traj, ("surge",))
    with pytest.raises(ValueError, match="tau_act"):
        tracking_metrics(traj, actuated=("surge",), limits={"surge": 1.0})

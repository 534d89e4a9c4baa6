"""Tests of auvctl.metrics.step_info.

Reference values come from (a) python-control's ``control.step_info`` run on the same samples,
(b) the values MATLAB documents (https://www.mathworks.com/help/control/ref/stepinfo.html, as
also used in python-control's ``control/tests/timeresp_test.py``), (c) python-control's own
docstring example, and (d) closed-form second-order formulas with an independent root find.
Time tolerances are tied to the sample step ``dt``.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from auvctl.metrics import STEP_INFO_KEYS, step_info

# python-control key -> auvctl key
PC_KEYS = {
    "RiseTime": "rise_time",
    "SettlingTime": "settling_time",
    "SettlingMin": "settling_min",
    "SettlingMax": "settling_max",
    "Overshoot": "overshoot",
    "Undershoot": "undershoot",
    "Peak": "peak",
    "PeakTime": "peak_time",
    "SteadyStateValue": "steady_state_value",
}
TIME_KEYS = ("rise_time", "settling_time", "peak_time")

# Systems from python-control's tests (control/tests/timeresp_test.py, fixtures siso_tf_kpos,
# siso_tf_kneg, siso_tf_asymptotic_from_neg1, siso_tf_step_matlab, siso_ss_step_matlab) plus a
# lightly damped second-order plant; (system, kwargs for step_response).
_A = [[0.68, -0.34], [0.34, 0.68]]
_B = [[0.18, -0.05], [0.04, 0.11]]
_C = [[0, -1.53], [-1.12, -1.10]]
_D = [[0, 0], [0.06, -0.37]]
SYSTEMS = {
    "tf_1_over_s2_0.4s_1": (ct.tf([1], [1, 0.4, 1]), {}),
    "kpos (-s+1)/(s^2+s+1)": (ct.tf([-1, 1], [1, 1, 1]), {}),
    "kneg (s-1)/(s^2+s+1)": (ct.tf([1, -1], [1, 1, 1]), {}),
    "asymptotic_from_neg1 (-s+1)/(s+1)": (ct.tf([-1, 1], [1, 1]), {"T": np.arange(0, 5, 1e-3)}),
    "matlab_doc tf([1 5 5],[1 1.65 5 6.5 2])": (ct.tf([1, 5, 5], [1, 1.65, 5, 6.5, 2]), {}),
    "matlab_doc ss(A,B,C,D,0.2)(2,1)": (ct.ss(_A, _B, _C, _D, 0.2)[1, 0], {"T": 4.6}),
}


def _response(name):
    sys, kw = SYSTEMS[name]
    t, y = ct.step_response(sys, **kw)
    return sys, np.asarray(t, float), np.asarray(y, float).squeeze()


def _assert_same(ours, ref, dt):
    """Times within half a sample (so the same sample), values to round-off."""
    for k in STEP_INFO_KEYS:
        if k in TIME_KEYS:
            np.testing.assert_allclose(ours[k], ref[k], atol=0.5 * dt, rtol=0, err_msg=k)
        else:
            np.testing.assert_allclose(ours[k], ref[k], rtol=1e-9, atol=1e-12, err_msg=k)


@pytest.mark.parametrize("name", list(SYSTEMS))
@pytest.mark.parametrize("give_yfinal", [False, True], ids=["last sample", "dcgain"])
def test_matches_python_control(name, give_yfinal):
    sys, t, y = _response(name)
    dt = float(np.min(np.diff(t)))
    yfinal = float(np.squeeze(sys.dcgain())) if give_yfinal else None
    pc = ct.step_info(y, T=t, yfinal=yfinal, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
    ref = {PC_KEYS[k]: v for k, v in pc.items()}
    ours = step_info(t, y, y_final=yfinal, y_init=0.0)
    _assert_same(ours, ref, dt)


@pytest.mark.parametrize("threshold, limits", [(0.05, (0.1, 0.9)), (0.01, (0.05, 0.95))])
def test_matches_python_control_other_thresholds(threshold, limits):
    _, t, y = _response("kpos (-s+1)/(s^2+s+1)")
    pc = ct.step_info(y, T=t, SettlingTimeThreshold=threshold, RiseTimeLimits=limits)
    ours = step_info(t, y, settling_threshold=threshold, rise_limits=limits)
    _assert_same(ours, {PC_KEYS[k]: v for k, v in pc.items()}, float(np.min(np.diff(t))))


def test_python_control_docstring_example():
    """``control.step_info`` docstring example, sys = (-s+1)/(s^2+s+1), printed to 4 digits."""
    t, y = ct.step_response(ct.tf([-1, 1], [1, 1, 1]))
    S = step_info(t, y, y_final=1.0)
    printed = {
        "rise_time": 1.256,
        "settling_time": 9.071,
        "settling_min": 0.9011,
        "settling_max": 1.208,
        "overshoot": 20.85,
        "undershoot": 27.88,
        "peak": 1.208,
        "peak_time": 4.187,
        "steady_state_value": 1.0,
    }
    for k, v in printed.items():
        assert float(f"{S[k]:.4}") == pytest.approx(v, rel=1e-3), k


def test_matlab_documented_values():
    """MATLAB's doc example: stepinfo(tf([1 5 5],[1 1.65 5 6.5 2])).

    https://www.mathworks.com/help/control/ref/stepinfo.html (values as in python-control's
    timeresp_test.py, siso_tf_step_matlab). MATLAB computes them on its own time grid (its
    peak time 8.053 s is 0.03 s from the exact 8.084 s), so, as python-control's test does,
    times are compared with atol = the sample step of the automatic grid; amplitudes rtol 5e-3.
    """
    sys = ct.tf([1, 5, 5], [1, 1.65, 5, 6.5, 2])
    t, y = ct.step_response(sys)
    dt = float(np.min(np.diff(t)))
    S = step_info(t, y, y_final=2.5)
    matlab = {
        "rise_time": 3.8456,
        "settling_time": 27.9762,
        "settling_min": 2.0689,
        "settling_max": 2.6873,
        "overshoot": 7.4915,
        "undershoot": 0.0,
        "peak": 2.6873,
        "peak_time": 8.0530,
    }
    for k in TIME_KEYS:
        assert S[k] == pytest.approx(matlab[k], abs=dt), k
    for k in ("settling_min", "settling_max", "overshoot", "peak"):
        assert S[k] == pytest.approx(matlab[k], rel=5e-3), k
    assert S["undershoot"] == 0.0


# --- second-order step, closed form ---------------------------------------------------------


def _second_order(zeta, wn):
    """Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1 (closed form)."""
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)

    def y(t):
        return 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + phi)

    return y, wd


def _exact_last_exit(f, thr, t_end, h):
    """Last time |f(t) - 1| = thr, found on a fine grid of step h and refined by brentq."""
    tt = np.arange(0.0, t_end, h)
    g = np.abs(f(tt) - 1) - thr
    k = np.flatnonzero(g >= 0)[-1]
    sign = np.sign(f(tt[k]) - 1)
    return brentq(lambda s: sign * (f(s) - 1) - thr, tt[k], tt[k + 1], xtol=1e-13)


@pytest.mark.parametrize("zeta", [0.1, 0.25, 0.4, 0.6, 0.8])
@pytest.mark.parametrize("wn", [1.0, 2.5])
def test_second_order_against_closed_form(zeta, wn):
    f, wd = _second_order(zeta, wn)
    dt = 1e-3
    thr = 0.02
    t_end = 12.0 / (zeta * wn)
    t = np.arange(0.0, t_end, dt)
    S = step_info(t, f(t), y_final=1.0, settling_threshold=thr)

    # Overshoot: 100 exp(-zeta pi / sqrt(1 - zeta^2)) (textbook, e.g. Ogata, Modern Control Eng.)
    os_exact = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert S["overshoot"] == pytest.approx(os_exact, rel=1e-5, abs=1e-6)
    # Peak time pi / wd
    assert abs(S["peak_time"] - math.pi / wd) <= dt
    # Rise time 10 % -> 90 %: exact crossings before the first peak, by root finding
    tp = math.pi / wd
    t10 = brentq(lambda s: f(s) - 0.1, 0.0, tp)
    t90 = brentq(lambda s: f(s) - 0.9, 0.0, tp)
    assert abs(S["rise_time"] - (t90 - t10)) < dt
    # Settling: the first sample after the exact last exit from the band
    ts = _exact_last_exit(f, thr, t_end, dt / 20)
    assert ts <= S["settling_time"] <= ts + dt + 1e-12
    # ... and the exact time is below the envelope bound ln(1/(thr sqrt(1-zeta^2)))/(zeta wn)
    assert ts <= math.log(1 / (thr * math.sqrt(1 - zeta**2))) / (zeta * wn)


# --- offsets and signs ----------------------------------------------------------------------


def _unit():
    f, _ = _second_order(0.3, 1.0)
    t = np.arange(0.0, 40.0, 1e-2)
    return t, f(t)


def test_offset_step_equals_zero_based_step():
    t, u = _unit()
    base = step_info(t, 20 * u, y_final=20.0, y_init=0.0)
    off = step_info(t, 10 + 20 * u, y_final=30.0, y_init=10.0)
    for k in ("rise_time", "settling_time", "overshoot", "undershoot", "peak", "peak_time"):
        assert off[k] == pytest.approx(base[k], rel=1e-12, abs=1e-12), k
    assert off["settling_min"] == pytest.approx(base["settling_min"] + 10)
    assert off["settling_max"] == pytest.approx(base["settling_max"] + 10)
    assert off["steady_state_value"] == 30.0
    # without y_init the offset is read as part of the step (MATLAB/python-control default)
    assert step_info(t, 10 + 20 * u, y_final=30.0)["overshoot"] != pytest.approx(base["overshoot"])


def test_negative_step_mirrors_positive():
    t, u = _unit()
    pos = step_info(t, 5 * u, y_final=5.0)
    neg = step_info(t, -5 * u, y_final=-5.0)
    for k in ("rise_time", "settling_time", "overshoot", "undershoot", "peak", "peak_time"):
        assert neg[k] == pytest.approx(pos[k], rel=1e-12, abs=1e-12), k
    assert neg["settling_min"] == pytest.approx(-pos["settling_max"])
    assert neg["settling_max"] == pytest.approx(-pos["settling_min"])
    assert pos["overshoot"] > 30  # the test signal really overshoots


def test_final_value_zero_is_honoured():
    """A step down from 1 to 0; python-control ignores yfinal=0 (``if yfinal:``), we do not."""
    t, u = _unit()
    down = step_info(t, 1 - u, y_final=0.0, y_init=1.0)
    up = step_info(t, u, y_final=1.0)
    for k in ("rise_time", "settling_time", "overshoot", "undershoot"):
        assert down[k] == pytest.approx(up[k], rel=1e-12, abs=1e-12), k
    assert down["steady_state_value"] == 0.0


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(-100, 100),
    b=st.floats(0.01, 100).flatmap(lambda m: st.sampled_from([m, -m])),
    zeta=st.floats(0.05, 0.95),
)
def test_affine_invariance(a, b, zeta):
    """Relative figures do not change under y -> a + b y with y_init -> a, y_final -> a + b."""
    f, _ = _second_order(zeta, 1.0)
    t = np.arange(0.0, 15.0 / zeta, 0.01)
    u = f(t)
    base = step_info(t, u, y_final=1.0)
    S = step_info(t, a + b * u, y_final=a + b, y_init=a)
    assert S["overshoot"] == pytest.approx(base["overshoot"], rel=1e-6, abs=1e-6)
    assert S["undershoot"] == pytest.approx(base["undershoot"], abs=1e-6)
    for k in TIME_KEYS:
        assert S[k] == pytest.approx(base[k], abs=0.011), k  # at most one sample apart


# --- undefined figures and input checks -------------------------------------------------------


def test_not_settled_is_none():
    t = np.arange(0.0, 2.0, 0.01)
    S = step_info(t, 1 - np.exp(-t), y_final=1.0)
    assert S["settling_time"] is None
    S = step_info(t := np.arange(0.0, 50.0, 0.01), 1 + 0.5 * np.sin(t), y_final=1.0)
    assert S["settling_time"] is None


def test_rise_level_never_reached_is_none():
    t = np.arange(0.0, 1.0, 0.01)
    S = step_info(t, 0.5 * t, y_final=1.0)  # reaches 0.5 at most
    assert S["rise_time"] is None
    assert S["settling_min"] is None and S["settling_max"] is None
    assert S["settling_time"] is None


def test_never_outside_band_settles_at_start():
    t = np.arange(0.0, 1.0, 0.1)
    S = step_info(t, np.full(t.size, 1.0 + 1e-3), y_final=1.0)
    assert S["settling_time"] == t[0]


def test_default_final_value_is_last_sample():
    t, u = _unit()
    y = 3 * u
    assert step_info(t, y) == step_info(t, y, y_final=float(y[-1]))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"y_final": 0.0}, "zero step amplitude"),
        ({"settling_threshold": 0.0}, "settling_threshold"),
        ({"settling_threshold": 1.0}, "settling_threshold"),
        ({"rise_limits": (0.9, 0.1)}, "rise_limits"),
    ],
)
def test_invalid_parameters(kwargs, match):
    t = np.arange(0.0, 1.0, 0.1)
    with pytest.raises(ValueError, match=match):
        step_info(t, t, **kwargs)


def test_invalid_data():
    t = np.arange(0.0, 1.0, 0.1)
    with pytest.raises(ValueError, match="same length"):
        step_info(t, t[:-1])
    with pytest.raises(ValueError, match="strictly increasing"):
        step_info(t[::-1], t)
    with pytest.raises(ValueError, match="finite"):
        step_info(t, np.where(t > 0.5, np.nan, t))
    with pytest.raises(TypeError):
        step_info(t, t, SettlingTimeThreshold=0.05)  # unknown keyword


def test_sample_on_band_edge_counts_as_outside():
    """python-control's rule ``|y/yf - 1| >= threshold`` (binary-exact numbers here)."""
    t = np.arange(4.0)
    y = np.array([0.0, 1.25, 1.0, 1.0])
    S = step_info(t, y, y_final=1.0, settling_threshold=0.25)
    assert S["settling_time"] == 2.0
    pc = ct.step_info(y, T=t, yfinal=1.0, SettlingTimeThreshold=0.25)
    assert pc["SettlingTime"] == S["settling_time"]


def test_settling_min_max_include_final_value():
    """python-control clamps SettlingMin/Max with the final value; a response that stays above
    it after the rise (1 + 0.5 exp(-t)) therefore has settling_min = y_final."""
    t = np.arange(0.0, 3.0, 0.01)
    y = 1 + 0.5 * np.exp(-t)
    S = step_info(t, y, y_final=1.0)
    assert S["settling_min"] == 1.0
    assert S["settling_max"] == pytest.approx(1.5)
    pc = ct.step_info(y, T=t, yfinal=1.0)
    assert pc["SettlingMin"] == S["settling_min"]


def test_docstring_examples_run():
    import doctest

    import auvctl.metrics.stepinfo as mod

    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0

"""The fast, all-DOFs-at-once metrics equal a plain evaluation of docs/metrics.md's formulas.

The oracle below is written from the tables of docs/metrics.md, one DOF and one sample at a
time in plain Python (loops over floats, no numpy reductions), so it shares no code and no
trick with auvctl.metrics (no row layout, no weights, no extremes shortcuts). It is slow and
obviously correct; the trajectories are random: varying and constant references, steps up and
down, runs that start on target, non-uniform time steps, saturated inputs, and diverged runs
(a nan tail). Sample times (settling, rise, peak) must match exactly; integrals to round-off.
"""

from __future__ import annotations

import math
import threading
from types import SimpleNamespace

import numpy as np
import pytest

from auvctl.dofs import DOFS, POSITIONS
from auvctl.metrics import (
    ACTUATOR_KEYS,
    DEFAULT_ABS_FLOOR,
    actuator_metrics,
    objective_terms,
    tracking_metrics,
)

REL = 1e-9  # integrals: summation order differs, nothing else
ABS = 1e-12


# --- the oracle: docs/metrics.md, one DOF at a time ------------------------------------------


def _finite(x):
    return x if x is not None and math.isfinite(x) else None


def _max(xs):
    """max, nan if any value is nan (Python's max would skip or keep a nan by position)."""
    xs = list(xs)
    return math.nan if any(math.isnan(v) for v in xs) else max(xs)


def _last_exit(t, outside):
    """docs 1./2.1: t[k+1] for the last k outside; t[0] if none; None if the last is outside."""
    last = None
    for k, o in enumerate(outside):
        if o:
            last = k
    if last is None:
        return t[0]
    return None if last == len(t) - 1 else t[last + 1]


def oracle_step(t, y, y_final, y_init, thr, lo=0.1, hi=0.9):
    """docs/metrics.md section 1, the table, literally."""
    d = y_final - y_init
    s = 1.0 if d > 0 else -1.0
    k_lo = next((k for k, v in enumerate(y) if s * (v - y_init - lo * d) >= 0), None)
    k_hi = next((k for k, v in enumerate(y) if s * (v - y_init - hi * d) >= 0), None)
    rise = t[k_hi] - t[k_lo] if k_lo is not None and k_hi is not None else None
    settling = _last_exit(t, [abs(v - y_final) >= thr * abs(d) for v in y])
    smin = min(min(y[k_hi:]), y_final) if k_hi is not None else None
    smax = max(max(y[k_hi:]), y_final) if k_hi is not None else None
    over = 100 * max(0.0, max(s * (v - y_final) for v in y)) / abs(d)
    under = 100 * max(0.0, max(-s * (v - y_init) for v in y)) / abs(d)
    exc = [abs(v - y_init) for v in y]
    peak = max(exc)
    return {
        "rise_time": rise,
        "settling_time": settling,
        "settling_min": smin,
        "settling_max": smax,
        "overshoot": over,
        "undershoot": under,
        "peak": peak,
        "peak_time": t[exc.index(peak)],
        "steady_state_value": y_final,
    }


def _trap(t, f):
    return sum((t[k + 1] - t[k]) * (f[k] + f[k + 1]) / 2 for k in range(len(t) - 1))


def oracle_dof(t, eta, ref, e, band, floor):
    """docs/metrics.md section 2.1 for one position DOF."""
    n = len(t)
    e0 = e[0]
    B = max(band * abs(e0), floor)
    rmax, rmin = max(ref), min(ref)
    if any(math.isnan(r) for r in ref):
        constant = False
    else:
        constant = (rmax - rmin) <= 1e-12 * max(1.0, max(abs(r) for r in ref))
    finite_e = all(math.isfinite(v) for v in e)
    if abs(e0) > floor and finite_e:
        overshoot = 100 * max(0.0, max(-math.copysign(1.0, e0) * v for v in e)) / abs(e0)
    else:
        overshoot = None
    step = None
    if constant:
        target = ref[0]
        if eta[0] != target and all(math.isfinite(v) for v in eta):
            step = oracle_step(t, eta, target, eta[0], band)
        else:
            step = dict.fromkeys(("rise_time", "settling_time", "settling_min", "settling_max", "overshoot"))
            step.update(undershoot=None, peak=None, peak_time=None, steady_state_value=target)
    ae = [abs(v) for v in e]
    return {
        "constant_reference": constant,
        "reference_initial": _finite(ref[0]),
        "initial_error": _finite(e0),
        "band_abs": _finite(B),
        "settling_time": _last_exit(t, [not (a < B) for a in ae]),
        "overshoot": overshoot,
        "iae": _finite(_trap(t, ae)),
        "ise": _finite(_trap(t, [v * v for v in e])),
        "itae": _finite(_trap(t, [(t[k] - t[0]) * ae[k] for k in range(n)])),
        "rmse": _finite(math.sqrt(sum(v * v for v in e) / n)),
        "max_abs_error": _finite(max(ae)) if finite_e else None,
        "final_abs_error": _finite(ae[-1]),
        "step": step,
    }


def oracle_series(x):
    """docs 2.2: mean, rms, max, final of a series (None if any sample is not finite)."""
    if not all(math.isfinite(v) for v in x):
        return dict.fromkeys(("mean", "rms", "max", "final"), None) | {"final": _finite(x[-1])}
    n = len(x)
    return {"mean": sum(x) / n, "rms": math.sqrt(sum(v * v for v in x) / n), "max": max(x), "final": x[-1]}


def oracle_held(t, tau):
    """docs 2.3: zero-order-held effort figures (samples 0 .. n-2 act)."""
    n = len(t)
    dt = [t[k + 1] - t[k] for k in range(n - 1)]
    return {
        "int_tau_sq": _finite(sum(tau[k] ** 2 * dt[k] for k in range(n - 1))),
        "int_abs_tau": _finite(sum(abs(tau[k]) * dt[k] for k in range(n - 1))),
        "max_abs_tau": _finite(_max(abs(tau[k]) for k in range(n - 1))),
        "total_variation": _finite(sum(abs(tau[k + 1] - tau[k]) for k in range(n - 2))),
    }


def oracle_actuator(t, cmd, act, applied, vel, mx):
    """docs 2.4: saturation, clipping, chattering, energy of one input."""
    n = len(t)
    T = t[-1] - t[0]
    dt = [t[k + 1] - t[k] for k in range(n - 1)]
    sat = clip = None
    if mx is not None:  # a share of time over a run with non-finite samples is undefined
        if all(math.isfinite(act[k]) for k in range(n - 1)):
            sat = sum(dt[k] for k in range(n - 1) if abs(act[k]) >= (1 - 1e-9) * mx) / T
        if all(math.isfinite(cmd[k]) for k in range(n - 1)):
            clip = sum(dt[k] for k in range(n - 1) if abs(cmd[k]) > mx) / T
    return {
        "max": mx,
        "saturated_fraction": sat,
        "clipped_fraction": clip,
        "chattering": _finite(sum(abs(act[k + 1] - act[k]) for k in range(n - 2)) / T),
        "energy": _finite(sum(abs(applied[k] * vel[k]) * dt[k] for k in range(n - 1))),
    }


def oracle_tracking(traj, band, actuated, limits=None):
    t = list(map(float, traj.t))
    cols = {name: np.asarray(getattr(traj, name), float).T.tolist() for name in ("eta", "ref", "error", "tau_cmd")}
    dofs = {
        p: oracle_dof(t, cols["eta"][i], cols["ref"][i], cols["error"][i], band, DEFAULT_ABS_FLOOR[p])
        for i, p in enumerate(POSITIONS)
    }
    ex, ey, ez = cols["error"][:3]
    e3 = [math.sqrt(ex[k] ** 2 + ey[k] ** 2 + ez[k] ** 2) for k in range(len(t))]
    eavg = [(abs(ex[k]) + abs(ey[k]) + abs(ez[k])) / 3 for k in range(len(t))]
    control = {d: oracle_held(t, cols["tau_cmd"][DOFS.index(d)]) for d in DOFS if d in actuated}
    if limits is not None:
        more = {name: np.asarray(getattr(traj, name), float).T.tolist() for name in ("tau_act", "tau", "nu")}
        for d in control:
            i = DOFS.index(d)
            args = (cols["tau_cmd"][i], more["tau_act"][i], more["tau"][i], more["nu"][i], limits.get(d))
            control[d]["actuator"] = oracle_held(t, more["tau_act"][i]) | oracle_actuator(t, *args)
    return {
        "dofs": dofs,
        "position_error_3d": oracle_series(e3),
        "average_abs_error": oracle_series(eavg),
        "control": control,
    }


def assert_same(ours, ref, path=""):
    """Same keys and values: bools and None exactly, floats to REL (times exactly)."""
    if isinstance(ref, dict):
        assert isinstance(ours, dict) and set(ours) >= set(ref), path
        for k in ref:
            assert_same(ours[k], ref[k], f"{path}.{k}")
    elif ref is None or isinstance(ref, bool):
        assert ours is ref, f"{path}: {ours!r} != {ref!r}"
    else:
        assert ours is not None, f"{path}: None, expected {ref!r}"
        if path.endswith(("time", "settling_time", "peak_time", "rise_time")):
            assert ours == pytest.approx(ref, rel=1e-15, abs=1e-15), path  # a sample time (or a difference of two)
        else:
            assert ours == pytest.approx(ref, rel=REL, abs=ABS), path


# --- random trajectories -----------------------------------------------------------------------


def random_traj(seed: int, n: int = 600, kind: str = "mixed"):
    """A trajectory-like object with every array of CHANNELS the metrics read."""
    rng = np.random.default_rng(seed)
    if kind == "nonuniform":
        t = rng.uniform(-1, 1) + np.concatenate([[0.0], np.cumsum(0.01 * (1 + 0.5 * rng.random(n - 1)))])
    else:
        t = 5.0 + np.arange(n) * 0.01
    tt = t - t[0]
    ref = np.empty((n, 4))
    eta = np.empty((n, 4))
    for i in range(4):
        style = rng.integers(0, 4) if kind in ("mixed", "nonuniform") else {"constant": 1, "varying": 0}[kind]
        if style == 0:  # varying reference
            ref[:, i] = rng.normal() * np.sin(rng.uniform(0.1, 2) * tt + rng.normal())
        else:  # constant reference; style 3 starts on target
            ref[:, i] = rng.normal() * 3
        e0 = 0.0 if style == 3 else rng.choice([-1, 1]) * rng.uniform(0.005, 4)
        zeta, wn = rng.uniform(0.1, 1.2), rng.uniform(0.5, 4)
        err = e0 * np.exp(-zeta * wn * tt) * np.cos(wn * np.sqrt(abs(1 - zeta**2)) * tt)
        err += 0.002 * rng.normal(size=n) * (style != 3)
        eta[:, i] = ref[:, i] + err
        if style == 3:
            eta[0, i] = ref[0, i]
    cmd = rng.normal(size=(n, 4)) * [40, 20, 5, 1] + 30 * np.sin(3 * tt)[:, None]
    mx = np.array([45.0, 25.0, 10.0, 2.0])
    act = np.clip(cmd, -mx, mx)
    act[::7] = cmd[::7] * 0.5  # some samples below the limit, not clipped
    nu = rng.normal(size=(n, 4))
    dist = 0.5 * rng.normal(size=(n, 4))
    return SimpleNamespace(
        t=t, eta=eta, ref=ref, error=eta - ref, tau_cmd=cmd, tau_act=act, tau=act + dist, nu=nu, tau_dist=dist
    ), dict(zip(DOFS, mx.tolist()))


def diverge(traj, at: int):
    """A nan tail from sample ``at`` (state and forces), as a diverged run leaves it."""
    for name in ("eta", "error", "nu", "tau_cmd", "tau_act", "tau"):
        getattr(traj, name)[at:] = np.nan
    return traj


CASES = [(seed, kind) for seed in range(6) for kind in ("mixed", "constant", "varying", "nonuniform")]


@pytest.mark.parametrize("seed, kind", CASES)
@pytest.mark.parametrize("band", [0.02, 0.05])
def test_tracking_equals_plain_formulas(seed, kind, band):
    traj, _ = random_traj(seed, kind=kind)
    pick = np.random.default_rng(seed + 99).random(4)
    actuated = [d for d, p in zip(DOFS, pick) if p < 0.7] or ["surge"]
    ours = tracking_metrics(traj, band=band, actuated=actuated)
    assert_same(ours, oracle_tracking(traj, band, actuated))


@pytest.mark.parametrize("seed", range(8))
def test_tracking_with_actuators_equals_plain_formulas(seed):
    traj, maxes = random_traj(seed)
    limits = {"surge": maxes["surge"], "sway": None, "yaw": maxes["yaw"]}  # sway: rate limit only
    actuated = ("surge", "sway", "yaw")
    ours = tracking_metrics(traj, actuated=actuated, limits=limits)
    ref = oracle_tracking(traj, 0.02, actuated, limits)
    assert_same(ours, ref)
    assert ours["control"]["surge"]["actuator"]["saturated_fraction"] > 0.1  # the data really saturate
    assert ours["control"]["sway"]["actuator"]["saturated_fraction"] is None
    alone = actuator_metrics(traj, actuated, limits)
    assert list(alone) == list(actuated)
    assert_same(alone, {d: {k: ref["control"][d]["actuator"][k] for k in ACTUATOR_KEYS} for d in actuated})
    assert all(set(alone[d]) == set(ACTUATOR_KEYS) for d in actuated)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("at", [1, 2, 137, 599])
def test_diverged_runs_equal_plain_formulas(seed, at):
    """A nan tail: every figure that touches it is None, the others (initial values, the floor,
    constant references, step targets) stay; the oracle says which."""
    traj, maxes = random_traj(seed, kind="constant" if seed % 2 else "mixed")
    diverge(traj, at)
    ours = tracking_metrics(traj, actuated=DOFS, limits=maxes)
    assert_same(ours, oracle_tracking(traj, 0.02, DOFS, maxes))


def test_inputs_are_not_modified_and_results_own_their_values():
    traj, maxes = random_traj(3)
    before = {k: v.copy() for k, v in vars(traj).items()}
    first = tracking_metrics(traj, actuated=DOFS, limits=maxes)
    for k, v in before.items():
        np.testing.assert_array_equal(getattr(traj, k), v, err_msg=k)
    other, _ = random_traj(4)
    tracking_metrics(other, actuated=DOFS, limits=maxes)  # reuses the scratch buffers
    assert first == tracking_metrics(traj, actuated=DOFS, limits=maxes)


def test_threads_do_not_share_scratch_buffers():
    """Batches score runs on threads: each thread's results equal the sequential ones."""
    trajs = [random_traj(s, n=3000)[0] for s in range(4)]
    expected = [tracking_metrics(tr, actuated=DOFS) for tr in trajs]
    results: dict[int, list] = {}

    def work(i):
        results[i] = [tracking_metrics(trajs[i], actuated=DOFS) for _ in range(15)]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for i in range(4):
        assert all(r == expected[i] for r in results[i])


# --- objective terms against the same oracle ---------------------------------------------------


def oracle_objective(traj, axes, actuated, limits=None):
    t = list(map(float, traj.t))
    e = np.asarray(traj.error, float).T.tolist()
    cmd = np.asarray(traj.tau_cmd, float).T.tolist()
    src = cmd if limits is None else np.asarray(traj.tau_act, float).T.tolist()
    # divergence: the first sample where the error (any axis, scored or not), a command or an
    # actuator output of an actuated input is not finite
    used = e + [cmd[DOFS.index(d)] for d in actuated] + [src[DOFS.index(d)] for d in actuated]
    bad = next((k for k in range(len(t)) if not all(math.isfinite(u[k]) for u in used)), None)
    m = len(t) if bad is None else bad
    t = t[:m]
    T = t[-1] - t[0]
    tracking = {p: _trap(t, [v * v for v in e[POSITIONS.index(p)][:m]]) / T for p in axes}
    effort = {d: oracle_held(t, cmd[DOFS.index(d)][:m])["int_tau_sq"] / T for d in actuated}
    chat = {d: oracle_held(t, src[DOFS.index(d)][:m])["total_variation"] / T for d in actuated}
    return {
        "diverged": bad is not None,
        "n_samples": m,
        "horizon": T,
        "tracking": tracking,
        "tracking_cost": sum(tracking.values()),
        "effort": effort,
        "effort_cost": sum(effort.values()),
        "chattering": chat,
        "chattering_cost": sum(chat.values()),
    }


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("with_limits", [False, True])
@pytest.mark.parametrize("at", [None, 250])
def test_objective_terms_equal_plain_formulas(seed, with_limits, at):
    traj, maxes = random_traj(seed, kind="nonuniform" if seed % 3 == 0 else "mixed")
    if at is not None:
        diverge(traj, at)
    axes = ("x", "y", "psi") if seed % 2 else ("x", "y")
    actuated = ("surge", "sway")
    limits = {"surge": maxes["surge"], "sway": None} if with_limits else None
    ours = objective_terms(traj, axes, actuated, limits)
    assert_same(ours, oracle_objective(traj, axes, actuated, limits))
    assert ours["chattering_of"] == ("tau_act" if with_limits else "tau_cmd")

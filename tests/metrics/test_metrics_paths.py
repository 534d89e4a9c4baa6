"""Path metrics (docs/metrics.md, section 6) on constructed trajectories with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from auvctl.metrics.paths import cross_track, path_metrics

WP = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0]])


def _traj(points, legs, dt=1.0):
    eta = np.zeros((len(points), 4))
    eta[:, :2] = points
    t = dt * np.arange(len(points))
    return t, eta, np.zeros((len(points), 4)), np.zeros((len(points), 4)), np.asarray(legs, dtype=float)


def test_cross_track_sign_and_size():
    """Left of a leg along +x (z up) is +y: positive; on the second leg (along +y) left is -x."""
    eta = np.array([[5.0, 2.0, 0, 0], [5.0, -3.0, 0, 0], [12.0, 5.0, 0, 0]])
    assert cross_track(eta, np.array([0, 0, 1]), WP).tolist() == pytest.approx([2.0, -3.0, -2.0])


def test_completed_when_every_waypoint_is_reached_in_order():
    pts = [(0, 1), (5, 1), (9.5, 0.5), (10, 5), (10.2, 9.6), (10, 12)]
    t, eta, nu, tau, legs = _traj(pts, [0, 0, 1, 1, 2, 2])
    m = path_metrics(t, eta, nu, tau, legs, WP, 1.0)
    assert m["completed"] and m["waypoints_reached"] == m["waypoints"] == 2
    assert m["time_to_complete"] == 4.0  # the sample the last leg ended
    y = np.array([1.0, 1.0, 0.5, 0.0])  # legs 1 and 2 only (not after the last waypoint)
    assert m["cross_track_rms"] == pytest.approx(np.sqrt(np.mean(y**2)))
    assert m["cross_track_max"] == 1.0
    assert [leg["reached"] for leg in m["legs"]] == [True, True]


def test_a_waypoint_passed_outside_the_radius_is_not_reached():
    pts = [(0, 1), (5, 3), (10.5, 3), (10, 5), (10, 9.8), (10, 12)]  # passes waypoint 2 three metres off
    t, eta, nu, tau, legs = _traj(pts, [0, 0, 1, 1, 2, 2])
    m = path_metrics(t, eta, nu, tau, legs, WP, 1.0)
    assert not m["completed"] and m["waypoints_reached"] == 0 and m["time_to_complete"] is None
    assert m["legs"][0]["closest"] == pytest.approx(np.hypot(0.5, 3.0))
    assert m["legs"][1]["reached"]  # reached, but after one missed: not in order


def test_energy_is_the_integral_of_abs_tau_nu():
    """Constant tau = (10, 0, -2, 1) and nu = (0.5, 0.1, 0.2, -0.3) for 4 s: (5 + 0.4 + 0.3) x 4 J."""
    t, eta, nu, tau, legs = _traj([(0, 0)] * 5, [0] * 5)
    nu[:] = (0.5, 0.1, 0.2, -0.3)
    tau[:] = (10.0, 0.0, -2.0, 1.0)
    assert path_metrics(t, eta, nu, tau, legs, WP, 1.0)["energy"] == pytest.approx(5.7 * 4)


def _random_mission(seed: int, n: int = 900):
    """A vehicle wandering around WP's legs: the leg switches when it comes near (or, seed % 3 == 0,
    goes back once), random velocities and forces, a nan tail for seed % 4 == 1."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(0.05 + 0.1 * rng.random(n))
    pts = np.cumsum(rng.normal(0, 0.4, (n, 2)), axis=0) + np.linspace([0, 0], [10, 12], n)
    legs = np.minimum(2, (3 * np.arange(n)) // n).astype(float)
    if seed % 3 == 0:
        legs[n // 2 : n // 2 + 20] = 0  # back to the first leg for a while
    _, eta, nu, tau, _ = _traj(pts, legs)
    nu[:] = rng.normal(size=(n, 4))
    tau[:] = rng.normal(size=(n, 4)) * 20
    if seed % 4 == 1:
        eta[n - 50 :] = np.nan
    return t, eta, nu, tau, legs


@pytest.mark.parametrize("seed", range(8))
def test_path_figures_do_not_depend_on_where_the_blocks_are_cut(seed):
    """A run feeds PathStream block by block (auvctl.app.run_metrics.RunMetrics): any cut gives the
    figures of the whole run at once (sums to round-off, times and reached waypoints exactly)."""
    from auvctl.metrics.paths import PathStream

    t, eta, nu, tau, legs = _random_mission(seed)
    whole = path_metrics(t, eta, nu, tau, legs, WP, 1.5)
    rng = np.random.default_rng(seed + 100)
    stream, a = PathStream(WP, 1.5), 0
    while a < len(t):
        b = min(len(t), a + int(rng.choice([1, 2, int(rng.integers(1, 200))])))
        stream.add(t[a:b], eta[a:b], nu[a:b], tau[a:b], legs[a:b])
        a = b
    cut = stream.result()

    def same(x, y):
        if isinstance(x, dict):
            assert x.keys() == y.keys()
            for k in x:
                same(x[k], y[k])
        elif isinstance(x, list):
            assert len(x) == len(y)
            for p, q in zip(x, y):
                same(p, q)
        elif isinstance(x, float) and not isinstance(x, bool):
            assert (np.isnan(x) and np.isnan(y)) or y == pytest.approx(x, rel=1e-12, abs=1e-12)
        else:
            assert x == y

    same(whole, cut)
    # an oracle for the figures the run depends on: the legs' first and last times, the energy
    for i, leg in enumerate(whole["legs"]):
        own = np.flatnonzero(legs == i)
        assert leg["t_start"] == (t[own[0]] if own.size else None) and leg["t_end"] == (
            t[own[-1]] if own.size else None
        )
    held = np.abs(tau[:-1] * nu[:-1]).sum(axis=1)
    assert whole["energy"] == pytest.approx(float(np.sum(held * np.diff(t))), rel=1e-12)

"""Path-following figures of a mission's run: cross-track error per leg and overall, whether every
waypoint was reached in order, the time it took and the energy the actuators spent.

Definitions are in ``docs/metrics.md`` (section 6). The inputs are plain arrays: the true
positions, the active leg the guidance logged at every sample (its ``mission`` diagnostic,
column ``leg``), the waypoints and the switch radius. The cross-track error is recomputed here
from the true positions (the guidance's own ``cross_track`` column is what it measured, noise
included).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

PATH_KEYS: tuple[str, ...] = (
    "cross_track_rms",
    "cross_track_max",
    "completed",
    "waypoints_reached",
    "waypoints",
    "time_to_complete",
    "energy",
    "legs",
)


def cross_track(eta: np.ndarray, leg: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Signed cross-track error of each sample from the line of its active leg [m].

    ``y_e = -(x - x_i) sin(pi_p) + (y - y_i) cos(pi_p)`` for leg i (Fossen 2021, Sec. 12.4):
    positive to the left of the leg (z up). After the last waypoint (leg ``n - 1``) the last leg's
    line is the one held.

    Parameters
    ----------
    eta : numpy.ndarray
        Positions, shape (m, >= 2): x, y [m] in the first two columns.
    leg : numpy.ndarray
        The active leg of each sample, shape (m,) (0-based, as logged).
    waypoints : numpy.ndarray
        Shape (n, 3) [m].

    Returns
    -------
    numpy.ndarray
        Shape (m,) [m].
    """
    wp = np.asarray(waypoints, dtype=float)
    i = np.clip(np.asarray(leg).astype(np.int64), 0, len(wp) - 2)
    a, b = wp[i, :2], wp[i + 1, :2]
    pi_p = np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0])
    dx, dy = eta[:, 0] - a[:, 0], eta[:, 1] - a[:, 1]
    return -dx * np.sin(pi_p) + dy * np.cos(pi_p)


def _merge(a: float, b: float, pick) -> float:
    """``pick(a, b)`` with nan propagating (as numpy's reductions do)."""
    return math.nan if math.isnan(a) or math.isnan(b) else pick(a, b)


class PathStream:
    """:func:`path_metrics`, fed a block at a time (see :mod:`auvctl.metrics.stream` for the rules):
    per leg, sums and extremes of the cross-track error and the distance to its end waypoint over
    its own samples, and the first sample after it (the one it switched at); the energy as a held
    integral, the sample before a block carried.

    Parameters
    ----------
    waypoints : array_like
        Shape (n, 3) [m].
    switch_radius : float
        The circle of acceptance [m].
    """

    def __init__(self, waypoints: Any, switch_radius: float):
        self.wp = np.asarray(waypoints, dtype=float)
        self.radius = float(switch_radius)
        k = len(self.wp) - 1
        self.sq, self.count = [0.0] * k, [0] * k
        self.top = [-math.inf] * k  # max |y_e| of each leg's samples
        self.t_first: list[float | None] = [None] * k
        self.t_last: list[float | None] = [None] * k
        self.closest = [math.inf] * k
        self.t_switched: list[float | None] = [None] * k  # the first sample with a later leg
        self.all_sq, self.all_count, self.all_top = 0.0, 0, -math.inf  # legs 1 .. n - 1
        self.energy = 0.0
        self._prev: tuple[float, float] | None = None  # the last sample's time and power, held into the next

    def add(self, t: np.ndarray, eta: np.ndarray, nu: np.ndarray, tau_act: np.ndarray, leg: np.ndarray) -> None:
        """Take a block: times (m,), positions, velocities and actuator forces (m, 4), the legs (m,)."""
        t, eta = np.asarray(t, dtype=float), np.asarray(eta, dtype=float)
        if not t.size:
            return
        leg = np.rint(np.asarray(leg, dtype=float)).astype(np.int64)
        y_e = cross_track(eta, leg, self.wp)
        for i in range(len(self.wp) - 1):
            end = self.wp[i + 1, :2]
            own = np.flatnonzero(leg == i)
            near = own
            if self.t_switched[i] is None:
                switched = np.flatnonzero(leg > i)
                if switched.size:  # the sample it switched at counts for reaching waypoint i + 1
                    self.t_switched[i] = float(t[switched[0]])
                    near = np.append(own, switched[0])
            if near.size:
                dist = np.hypot(eta[near, 0] - end[0], eta[near, 1] - end[1])
                self.closest[i] = _merge(self.closest[i], float(dist.min()), min)
            if own.size:
                y = y_e[own]
                self.sq[i] += float(np.sum(y * y))
                self.count[i] += own.size
                self.top[i] = _merge(self.top[i], float(np.max(np.abs(y))), max)
                self.t_first[i] = float(t[own[0]]) if self.t_first[i] is None else self.t_first[i]
                self.t_last[i] = float(t[own[-1]])
        y = y_e[leg <= len(self.wp) - 2]
        if y.size:
            self.all_sq += float(np.sum(y * y))
            self.all_count += y.size
            self.all_top = _merge(self.all_top, float(np.max(np.abs(y))), max)
        power = np.abs(np.asarray(tau_act, dtype=float) * np.asarray(nu, dtype=float)).sum(axis=1)  # W
        T, P = t, power
        if self._prev is not None:
            T, P = np.concatenate(([self._prev[0]], t)), np.concatenate(([self._prev[1]], power))
        self.energy += float(np.sum(P[:-1] * np.diff(T)))  # held: the last sample waits for the next block
        self._prev = (float(t[-1]), float(power[-1]))

    def result(self) -> dict[str, Any]:
        """The figures of every sample taken, as :func:`path_metrics` returns them."""
        k = len(self.wp) - 1
        legs, reached, t_done, in_order = [], 0, None, True
        for i in range(k):
            closest = None if math.isinf(self.closest[i]) else self.closest[i]
            hit = self.t_switched[i] is not None and closest is not None and closest <= self.radius * (1 + 1e-9)
            in_order = in_order and hit
            if in_order:
                reached += 1
                if i == k - 1:
                    t_done = self.t_switched[i]
            rms, mx = _rms_max(self.sq[i], self.count[i], self.top[i])
            legs.append({"leg": i + 1, "cross_track_rms": rms, "cross_track_max": mx, "t_start": self.t_first[i],
                         "t_end": self.t_last[i], "closest": closest, "reached": hit})  # fmt: skip
        rms, mx = _rms_max(self.all_sq, self.all_count, self.all_top)
        return {
            "cross_track_rms": rms,
            "cross_track_max": mx,
            "completed": reached == k,
            "waypoints_reached": reached,
            "waypoints": k,
            "time_to_complete": t_done,
            "energy": self.energy,
            "legs": legs,
        }


def _rms_max(sq: float, count: int, top: float) -> tuple[float | None, float | None]:
    """(RMS, max |.|) of a series from its sum of squares, its length and its max |.|; (None, None) when empty."""
    return (None, None) if not count else (math.sqrt(sq / count), top)


def path_metrics(
    t: np.ndarray,
    eta: np.ndarray,
    nu: np.ndarray,
    tau_act: np.ndarray,
    leg: np.ndarray,
    waypoints: Any,
    switch_radius: float,
) -> dict[str, Any]:
    """The path-following figures of one mission run (docs/metrics.md, section 6).

    Parameters
    ----------
    t : numpy.ndarray
        Times [s], shape (m,).
    eta : numpy.ndarray
        True positions and heading, shape (m, 4) [m, m, m, rad].
    nu : numpy.ndarray
        Body velocities, shape (m, 4) [m/s, m/s, m/s, rad/s].
    tau_act : numpy.ndarray
        The force the actuators delivered per DOF, shape (m, 4) [N, N, N, N m].
    leg : numpy.ndarray
        The active leg logged at each sample, shape (m,) (0-based; ``n - 1`` after the last
        waypoint).
    waypoints : array_like
        Shape (n, 3) [m].
    switch_radius : float
        The circle of acceptance [m]: a waypoint counts as reached when the vehicle came within
        it horizontally while the leg ending there was active.

    Returns
    -------
    dict
        :data:`PATH_KEYS`: ``cross_track_rms`` and ``cross_track_max`` [m] over the samples of
        legs 1 .. n - 1 (the mission in progress); ``completed`` (every waypoint reached, in
        order); ``waypoints_reached`` and ``waypoints`` (n - 1: the first is the start);
        ``time_to_complete`` [s] (when the last was reached; None when not completed);
        ``energy`` [J], ``sum_k sum_i |tau_act,i[k] nu_i[k]| dt_k``; ``legs``, per leg (1-based
        ``leg``, ``cross_track_rms``, ``cross_track_max``, ``t_start``, ``t_end``,
        ``closest`` [m] to its end waypoint, ``reached``).
    """
    stream = PathStream(waypoints, switch_radius)
    stream.add(t, eta, nu, tau_act, leg)
    return stream.result()


__all__ = ["PATH_KEYS", "PathStream", "cross_track", "path_metrics"]

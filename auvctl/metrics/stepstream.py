"""The step figures of the position DOFs, computed block by block (see :mod:`auvctl.metrics.stream`).

The definitions are those of :func:`auvctl.metrics.step_info` (MATLAB ``stepinfo`` with
python-control's sample-level rules), with ``y_init = eta(t0)`` and ``y_final`` the target (the
reference at ``t0``): both are known at the first sample, and so is every level the figures
measure against (the rise levels, the settling band), so each figure is a running reduction:

- rise time: the first samples at or past 10 % and 90 % of the step (the 90 % one searched from
  the 10 % one on), found in the block they occur in;
- settling time: the exit rule of :class:`ExitTime` on ``|y - y_final|``;
- settling min/max: the extremes of the samples from the 90 % sample on;
- overshoot, undershoot: from the extremes of ``y``; peak: the largest ``|y - y_init|``, its first
  occurrence (a later block replaces it only when strictly larger).

``tests/metrics/test_metrics_stream.py`` checks the figures against :func:`~auvctl.metrics.step_info`.
"""

from __future__ import annotations

import math

import numpy as np

from auvctl.metrics.rows import finite, first_reached, settling_times
from auvctl.metrics.stepinfo import STEP_INFO_KEYS

RISE_LIMITS = (0.1, 0.9)  # MATLAB's RiseTimeLimits, python-control's default


class ExitTime:
    """The band's exit rule over blocks: the time of the first sample after the last one outside."""

    def __init__(self, k: int):
        self.value: list[float | None] = [None] * k  # None: no sample outside yet
        self.pending = [False] * k  # the last sample seen was outside

    def add(self, t: np.ndarray, X: np.ndarray, band: np.ndarray) -> None:
        """Take a block's deviations ``X`` (k, m) at times ``t`` (m,) against ``band`` (k,)."""
        for i, s in enumerate(settling_times(t, X, band)):
            if s is None:  # the block's last sample is outside
                self.pending[i] = True
            elif s != t[0]:  # a sample outside, followed by sample s
                self.value[i], self.pending[i] = s, False
            elif self.pending[i]:  # none outside: this block's first sample follows the last outside
                self.value[i], self.pending[i] = float(t[0]), False

    def result(self, t_first: float) -> list[float | None]:
        """Per row: the exit time, ``t_first`` when never outside, None when the last sample is."""
        return [None if p else (t_first if v is None else v) for v, p in zip(self.value, self.pending)]


class StepStream:
    """The step figures of the positions whose target differs from their start, fed a block at a time.

    Parameters
    ----------
    y_final : numpy.ndarray
        Each position's target, the reference at ``t0``, shape (k,).
    y_init : numpy.ndarray
        Each position at ``t0``, shape (k,).
    threshold : float
        Settling band as a fraction of the step ``|y_final - y_init|``, in (0, 1).
    """

    def __init__(self, y_final: np.ndarray, y_init: np.ndarray, threshold: float):
        self.yf_all = [float(v) for v in y_final]
        y0_all = [float(v) for v in y_init]
        self.rows = [i for i, (f, y) in enumerate(zip(self.yf_all, y0_all)) if y != f]  # a zero step has no figures
        k = len(self.rows)
        self.yf = np.array([self.yf_all[i] for i in self.rows])
        self.y0 = np.array([y0_all[i] for i in self.rows])
        self.d = (self.yf - self.y0).tolist()  # the step amplitude, relative to y_init
        self.band = threshold * np.abs(self.yf - self.y0)
        self.y_max, self.y_min = np.full(k, -np.inf), np.full(k, np.inf)
        self.t_lo: list[float | None] = [None] * k
        self.t_hi: list[float | None] = [None] * k
        self.s_max, self.s_min = [-math.inf] * k, [math.inf] * k  # from the 90 % sample on
        self.peak, self.t_peak = [-math.inf] * k, [math.nan] * k
        self.settling = ExitTime(k)

    def add(self, t: np.ndarray, positions: np.ndarray) -> None:
        """Take a block: times ``t`` (m,) and every position's rows (k_all, m)."""
        if not self.rows:
            return
        Y = positions[self.rows]
        np.maximum(self.y_max, Y.max(axis=1), out=self.y_max)
        np.minimum(self.y_min, Y.min(axis=1), out=self.y_min)
        D = Y - self.y0[:, None]
        lo, hi = RISE_LIMITS
        for i, d in enumerate(self.d):
            start = 0
            if self.t_lo[i] is None:
                j = first_reached(D[i], lo * d, d > 0)
                if j is None:
                    continue
                self.t_lo[i], start = float(t[j]), j
            if self.t_hi[i] is None:
                j = first_reached(D[i], hi * d, d > 0, start)  # at or after the 10 % sample
                if j is None:
                    continue
                self.t_hi[i], start = float(t[j]), j
            self.s_max[i] = max(self.s_max[i], float(Y[i, start:].max()))
            self.s_min[i] = min(self.s_min[i], float(Y[i, start:].min()))
        self.settling.add(t, np.abs(Y - self.yf[:, None]), self.band)
        np.abs(D, out=D)
        for i, j in enumerate(D.argmax(axis=1).tolist()):
            if D[i, j] > self.peak[i]:  # strictly: the first occurrence stands
                self.peak[i], self.t_peak[i] = float(D[i, j]), float(t[j])

    def result(self, constant: list[int], t_first: float) -> dict[int, dict]:
        """Per position of ``constant`` (those whose reference held still), its step figures.

        A zero step amplitude (the run starts on target) and a non-finite run have none: every
        value but ``steady_state_value`` (the target) is None.
        """
        out: dict[int, dict] = {}
        for i in constant:
            S = dict.fromkeys(STEP_INFO_KEYS)
            S["steady_state_value"] = finite(self.yf_all[i])
            out[i] = S
        settling = self.settling.result(t_first)
        for j, i in enumerate(self.rows):
            y_max, y_min = float(self.y_max[j]), float(self.y_min[j])
            if i not in out or not (math.isfinite(y_max) and math.isfinite(y_min)):  # nan or inf: none
                continue
            yf, y0, d = float(self.yf[j]), float(self.y0[j]), self.d[j]
            amp, up = abs(d), d > 0
            past_final = y_max - yf if up else yf - y_min
            before_init = y0 - y_min if up else y_max - y0
            t_lo, t_hi = self.t_lo[j], self.t_hi[j]
            S = {
                "rise_time": t_hi - t_lo if t_lo is not None and t_hi is not None else None,
                "settling_time": settling[j],
                # after the rise, clamped with the final value (python-control)
                "settling_min": min(self.s_min[j], yf) if t_hi is not None else None,
                "settling_max": max(self.s_max[j], yf) if t_hi is not None else None,
                "overshoot": 100.0 * max(0.0, past_final) / amp,  # percent of the step
                "undershoot": 100.0 * max(0.0, before_init) / amp,
                "peak": self.peak[j],
                "peak_time": self.t_peak[j],
                "steady_state_value": yf,
            }
            out[i] = {key: finite(v) for key, v in S.items()}
        return out


__all__ = ["RISE_LIMITS", "ExitTime", "StepStream"]

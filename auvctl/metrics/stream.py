"""The tracking metrics of :func:`auvctl.metrics.tracking_metrics`, computed block by block.

A run hands its samples to :class:`TrackingStream` as it computes them (:meth:`~TrackingStream.add`,
one block at a time) and asks for the figures at the end (:meth:`~TrackingStream.result`): the
memory it takes is that of one block, whatever the run's duration. :func:`tracking_metrics` is
the same stream fed the whole trajectory at once, so there is one definition of every figure
(``docs/metrics.md``), and ``tests/metrics/test_metrics_stream.py`` holds a run cut into blocks of
any size to the whole-run figures.

Every figure is a reduction that merges across blocks exactly, given the sample before a block
(its time and its rows, carried over: :meth:`TrackingStream._rows`):

- sums (RMS, the series' means) add up; maxima and minima merge (nan propagates, as numpy's);
- trapezoidal integrals (IAE, ISE, ITAE) are sums over intervals: a block's rows start with the
  sample before it, so the interval across the boundary is counted once, in the later block;
- zero-order-held integrals (effort, energy, shares of time) take the same extended rows
  (:class:`~auvctl.metrics.rows.Held`): the sample before a block is held until the block's
  first, a block's last sample waits for the next (the run's last sample never acts);
- settling times (the band's exit rule, python-control's ``outside[-1] + 1``) keep the time of
  the sample after the last one outside (:class:`~auvctl.metrics.stepstream.ExitTime`);
- the band of every settling time is known at the first sample (``max(band |e(t0)|, floor)``, and
  for the step figures ``settling_threshold |y_final - y_init|`` with ``y_final`` the target), so
  no second pass is needed. Step figures are kept for every position whose target differs from its
  start; whether its reference stayed constant (so that they apply) is known at the end.

Sums differ from a whole-array sum in the order of the additions only (round-off); maxima,
minima, first and last crossings are exact.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from auvctl.dofs import DOF_INDEX, DOFS, POSITIONS
from auvctl.metrics.actuators import ActuatorStream
from auvctl.metrics.defaults import DEFAULT_ABS_FLOOR, DEFAULT_ACTUATED, DEFAULT_BAND
from auvctl.metrics.inputs import check_limits, check_names
from auvctl.metrics.positions import PositionStream
from auvctl.metrics.rows import Held, finite

# the arrays the figures read: always, and with actuator limits
TRACKING_ARRAYS: tuple[str, ...] = ("eta", "ref", "error", "tau_cmd")
LIMITED_ARRAYS: tuple[str, ...] = ("tau_act", "tau", "nu")
SERIES = ("position_error_3d", "average_abs_error")


def _floor_for(abs_floor, name: str) -> float:
    """The settling band's floor of one position, checked."""
    if isinstance(abs_floor, Mapping):
        try:
            value = float(abs_floor[name])
        except KeyError:
            raise ValueError(f"abs_floor has no entry for DOF {name!r}") from None
    else:
        value = float(abs_floor)
    if not value > 0:
        raise ValueError(f"abs_floor for {name!r} must be > 0, got {value}")
    return value


class TrackingStream:
    """:func:`auvctl.metrics.tracking_metrics`, fed a block at a time.

    Parameters
    ----------
    band, abs_floor, actuated, limits
        As :func:`auvctl.metrics.tracking_metrics`.

    Raises
    ------
    ValueError
        On ``band`` outside (0, 1), a non-positive floor, an unknown DOF or a bad limit.
    """

    def __init__(
        self,
        band: float = DEFAULT_BAND,
        abs_floor: float | Mapping[str, float] | None = None,
        actuated: Sequence[str] = DEFAULT_ACTUATED,
        limits: Mapping[str, float | None] | None = None,
    ):
        if not 0.0 < band < 1.0:
            raise ValueError(f"band must be in (0, 1), got {band}")
        self.band = float(band)
        self.names = check_names(actuated, DOFS, "actuated DOF")
        self.maxes = None if limits is None else check_limits(limits, self.names)
        self.floors = {p: _floor_for(DEFAULT_ABS_FLOOR if abs_floor is None else abs_floor, p) for p in POSITIONS}
        self.arrays = TRACKING_ARRAYS + (LIMITED_ARRAYS if self.maxes is not None else ())
        self.cols = [DOF_INDEX[d] for d in self.names]
        self.n = 0
        self._carry: dict[str, np.ndarray] = {}  # the last sample taken: each array's rows (k, 1)
        self.cmd = Held(len(self.names))
        self.act = None if self.maxes is None else ActuatorStream([self.maxes[d] for d in self.names])
        self.series = np.zeros(4)  # sum e3, sum e3^2, sum e_avg, sum e_avg^2
        self.series_max = np.full(2, -np.inf)

    def _rows(self, name: str, a: np.ndarray, cols: Sequence[int] | None = None) -> np.ndarray:
        """A block's columns as contiguous rows, the sample before the block first when there is one."""
        rows = a.T if cols is None else a[:, cols].T
        prev = self._carry.get(name)
        ext = np.ascontiguousarray(rows, dtype=float) if prev is None else np.concatenate((prev, rows), axis=1)
        self._carry[name] = ext[:, -1:].copy()
        return ext

    def _read(self, block) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """A block's times and arrays, checked."""
        t = np.asarray(block.t, dtype=float)
        if t.ndim != 1:
            raise ValueError(f"t must be 1-D, got shape {t.shape}")
        a = {}
        for name in self.arrays:
            if not hasattr(block, name):
                raise ValueError(f"the trajectory has no array {name!r} (needed for these metrics)")
            a[name] = arr = np.asarray(getattr(block, name), dtype=float)
            if arr.shape != (t.size, 4):
                raise ValueError(f"{name} must have shape ({t.size}, 4), got {arr.shape}")
        return t, a

    def add(self, block) -> None:
        """Take the next samples of the run.

        Parameters
        ----------
        block : Block or Trajectory
            Any object with ``t`` (m,) and the arrays the figures read, each (m, 4): ``eta``,
            ``ref``, ``error``, ``tau_cmd``, and with ``limits`` ``tau_act``, ``tau``, ``nu``.
            Blocks come in order, each after the one before.

        Raises
        ------
        ValueError
            On malformed arrays, or times that are not finite and strictly increasing.
        """
        t, a = self._read(block)
        m = t.size
        if not m:
            return
        T = self._rows("t", t[:, None])[0]  # with the time of the sample before the block
        dt = np.diff(T)
        if not (bool(np.all(dt > 0)) and math.isfinite(T[0]) and math.isfinite(T[-1])):
            raise ValueError("t must be finite and strictly increasing")
        if not self.n:  # the first sample fixes the initial errors, the bands, the steps' rows
            self.t_start = float(t[0])
            e0, r0, y0 = a["error"][0], a["ref"][0], a["eta"][0]
            self.positions = PositionStream(e0, r0, y0, self.band, list(self.floors.values()), self.t_start)
        A, E2 = self.positions.add(T, self._rows("error", a["error"]), a["ref"].T, np.ascontiguousarray(a["eta"].T))
        mine = slice(T.size - m, None)  # the block's own samples
        s3 = E2[0, mine] + E2[1, mine] + E2[2, mine]  # Fig. 18's 3D error, squared
        e3 = np.sqrt(s3)
        e_avg = (A[0, mine] + A[1, mine] + A[2, mine]) / 3.0  # our reading of Fig. 17
        self.series += (e3.sum(), s3.sum(), e_avg.sum(), np.square(e_avg).sum())
        np.maximum(self.series_max, (e3.max(), e_avg.max()), out=self.series_max)
        self.series_final = (float(e3[-1]), float(e_avg[-1]))
        # the forces' rows, carried even when the block brings no interval yet (a first block of one sample)
        rows = {name: self._rows(name, a[name], self.cols) for name in ("tau_cmd", *LIMITED_ARRAYS) if name in a}
        if dt.size:
            self.cmd.add(dt, rows["tau_cmd"])
            if self.act is not None:
                self.act.add(dt, self.cmd, *(rows[name] for name in LIMITED_ARRAYS))
        self.n += m
        self.t_end = float(t[-1])

    def result(self) -> dict:
        """The figures of every sample taken, as :func:`auvctl.metrics.tracking_metrics` returns them.

        Returns
        -------
        dict
            See :func:`auvctl.metrics.tracking_metrics`.

        Raises
        ------
        ValueError
            When fewer than two samples were taken.
        """
        if self.n < 2:
            raise ValueError(f"t must be 1-D with at least two samples, got shape ({self.n},)")
        n = self.n
        control: dict[str, dict] = dict(zip(self.names, self.cmd.dicts()))
        if self.act is not None:
            figures = self.act.result(self.t_end - self.t_start, self.cmd)
            for d, effort, fig in zip(self.names, self.act.act.dicts(), figures):
                control[d]["actuator"] = {**effort, **fig}
        s, top = self.series.tolist(), self.series_max.tolist()
        series = {}
        for i, name in enumerate(SERIES):
            total, sq = s[2 * i], s[2 * i + 1]
            series[name] = {"mean": finite(total / n), "rms": finite(math.sqrt(sq / n)), "max": finite(top[i]),
                            "final": finite(self.series_final[i])}  # fmt: skip
        return {
            "band": self.band,
            "abs_floor": self.floors,
            "actuated": self.names,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "n_samples": n,
            "dofs": dict(zip(POSITIONS, self.positions.result())),
            **series,
            "control": control,
        }


__all__ = ["LIMITED_ARRAYS", "TRACKING_ARRAYS", "TrackingStream"]

"""Figures of the position DOFs: error-based figures and, for constant references, step figures.

The figures of section 2.1 of ``docs/metrics.md``, computed for several DOFs at once, each a
row of an error array, a block at a time (:class:`PositionStream`; see :mod:`auvctl.metrics.stream`
for how the blocks merge). :class:`auvctl.metrics.stream.TrackingStream` holds one for the four
position DOFs; :func:`dof_metrics` is the same for one.
"""

from __future__ import annotations

import math

import numpy as np

from auvctl.metrics.rows import finite, trapezoid_weights, weighted_sums
from auvctl.metrics.stepstream import ExitTime, StepStream

DOF_METRIC_KEYS: tuple[str, ...] = (
    "constant_reference",
    "reference_initial",
    "initial_error",
    "band_abs",
    "settling_time",
    "overshoot",
    "iae",
    "ise",
    "itae",
    "rmse",
    "max_abs_error",
    "final_abs_error",
    "step",
)


class PositionStream:
    """The error figures of ``k`` position DOFs given as rows, with their step figures.

    Parameters
    ----------
    e0, r0, y0 : numpy.ndarray
        At the first sample: each row's error ``eta - ref``, reference and position, shape (k,).
    band : float
        Relative band, in (0, 1).
    floors : sequence of float
        Absolute floor of each row's band, > 0.
    t0 : float
        The first sample's time [s].
    """

    def __init__(self, e0: np.ndarray, r0: np.ndarray, y0: np.ndarray, band: float, floors, t0: float):
        k = len(e0)
        self.e0, self.r0, self.t0, self.n = [float(v) for v in e0], [float(v) for v in r0], t0, 0
        self.floors = [float(f) for f in floors]
        self.band_abs = np.array([max(band * abs(e), f) for e, f in zip(self.e0, self.floors)])
        self.e_max, self.e_min = np.full(k, -np.inf), np.full(k, np.inf)
        self.r_max, self.r_min = self.e_max.copy(), self.e_min.copy()
        self.iae, self.ise, self.itae, self.ssq = (np.zeros(k) for _ in range(4))
        self.settling = ExitTime(k)
        self.steps = StepStream(np.asarray(r0, dtype=float), np.asarray(y0, dtype=float), band)

    def add(self, T: np.ndarray, E: np.ndarray, R: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Take a block: times ``T`` and error rows ``E`` (k, m + own), the sample before the block
        first when there is one (own = 1), then the block's own reference and position rows ``R``,
        ``Y`` (k, m). Returns ``|E|`` and ``E^2`` (the extended rows) for the figures over axes."""
        own = T.size - Y.shape[1]
        mine = slice(own, None)  # the block's own samples
        A, E2 = np.abs(E), np.square(E)
        np.maximum(self.e_max, E[:, mine].max(axis=1), out=self.e_max)  # nan propagates
        np.minimum(self.e_min, E[:, mine].min(axis=1), out=self.e_min)
        np.maximum(self.r_max, R.max(axis=1), out=self.r_max)
        np.minimum(self.r_min, R.min(axis=1), out=self.r_min)
        self.settling.add(T[mine], A[:, mine], self.band_abs)  # nan counts as outside
        if T.size > 1:  # trapezoidal, as every integral of the error, from the sample before the block
            w = trapezoid_weights(np.diff(T))
            self.iae += weighted_sums(A, w)
            self.itae += weighted_sums(A, w * (T - self.t0))
            self.ise += weighted_sums(E2, w)
        self.ssq += E2[:, mine].sum(axis=1)
        self.final = A[:, -1].tolist()
        self.steps.add(T[mine], Y)
        self.n += Y.shape[1]
        return A, E2

    def result(self) -> list[dict]:
        """Per row, the keys of :data:`DOF_METRIC_KEYS` (see :func:`dof_metrics`)."""
        e0, e_max, e_min = self.e0, self.e_max.tolist(), self.e_min.tolist()
        r_max, r_min = self.r_max.tolist(), self.r_min.tolist()
        settling = self.settling.result(self.t0)
        # ptp(r) <= 1e-12 max(1, max |r|), with max |r| = max(|max r|, |min r|); nan: not constant
        constant = [hi - lo <= 1e-12 * max(1.0, abs(hi), abs(lo)) for hi, lo in zip(r_max, r_min)]
        steps = self.steps.result([i for i, c in enumerate(constant) if c], self.t0)
        out = []
        for i, floor in enumerate(self.floors):
            # overshoot past zero error, percent: max_k -sign(e0) e[k] is max(e) for e0 < 0, -min(e)
            # for e0 > 0; undefined when the run starts inside the floor (|e0| <= floor), where the
            # ratio has no meaning, and over a non-finite run
            past_zero = -e_min[i] if e0[i] > 0 else e_max[i]
            defined = abs(e0[i]) > floor and not math.isnan(past_zero)
            overshoot = 100.0 * max(0.0, past_zero) / abs(e0[i]) if defined else None
            out.append(
                {
                    "constant_reference": constant[i],
                    "reference_initial": finite(self.r0[i]),
                    "initial_error": finite(e0[i]),
                    "band_abs": finite(float(self.band_abs[i])),
                    "settling_time": settling[i],
                    "overshoot": finite(overshoot),
                    "iae": finite(float(self.iae[i])),
                    "ise": finite(float(self.ise[i])),
                    "itae": finite(float(self.itae[i])),
                    "rmse": finite(math.sqrt(float(self.ssq[i]) / self.n)),
                    "max_abs_error": finite(max(e_max[i], -e_min[i])),  # nan stays nan: first argument
                    "final_abs_error": finite(self.final[i]),
                    "step": steps.get(i),
                }
            )
        return out


def dof_metrics(t, eta, ref, error, band: float, abs_floor: float) -> dict:
    """Error-based figures of one position DOF, plus step figures for a constant reference.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    eta, ref, error : numpy.ndarray
        Position, reference and error ``eta - ref`` of this DOF, each shape (n,).
    band : float
        Relative band, in (0, 1): the settling band is ``max(band |e(t0)|, abs_floor)``, and
        ``band`` is the ``settling_threshold`` of the step figures.
    abs_floor : float
        Absolute floor of the settling band, > 0, in the DOF's unit.

    Returns
    -------
    dict
        Keys ``constant_reference`` (bool), ``reference_initial``, ``initial_error``,
        ``band_abs``, ``settling_time``, ``overshoot`` (percent), ``iae``, ``ise``, ``itae``,
        ``rmse``, ``max_abs_error``, ``final_abs_error``, ``step``. ``step`` is ``None`` for a
        varying reference, else a dict with the keys of :func:`auvctl.metrics.step_info`
        computed with ``y_init = eta(t0)`` and ``y_final = ref`` (the target, not the last
        sample); all its values but ``steady_state_value`` are ``None`` if ``eta(t0)`` equals
        the target or ``eta`` is not finite (a diverged run). Definitions in
        ``docs/metrics.md``.
    """
    t = np.asarray(t, dtype=float)
    E = np.asarray(error, dtype=float)[None, :]
    R, Y = np.asarray(ref, dtype=float)[None, :], np.asarray(eta, dtype=float)[None, :]
    stream = PositionStream(E[:, 0], R[:, 0], Y[:, 0], band, [abs_floor], float(t[0]))
    stream.add(t, E, R, Y)
    return stream.result()[0]


__all__ = ["DOF_METRIC_KEYS", "PositionStream", "dof_metrics"]

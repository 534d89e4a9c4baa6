"""Figures of the position DOFs: error-based figures and, for constant references, step figures.

The figures of section 2.1 of ``docs/metrics.md``, computed for several DOFs at once, each a
row of an error array (see :mod:`auvctl.metrics.rows`). :func:`auvctl.metrics.tracking_metrics`
calls :func:`position_rows` for the four position DOFs; :func:`dof_metrics` is the same for one.
"""

from __future__ import annotations

import math

import numpy as np

from auvctl.metrics.rows import as_rows, finite, scratch, settling_times, trapezoid_weights, weighted_sums
from auvctl.metrics.stepinfo import STEP_INFO_KEYS, step_info_rows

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


def reference_extremes(ref: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First, largest and smallest value of each reference column.

    Parameters
    ----------
    ref : numpy.ndarray
        References, shape (n, k).

    Returns
    -------
    first, r_max, r_min : numpy.ndarray
        Each of shape (k,).
    """
    R = as_rows(ref, name="rows.a")
    return R[:, 0].copy(), R.max(axis=1), R.min(axis=1)


def position_rows(t, dt, E, ref_extremes, eta, band: float, floors) -> tuple[list[dict], np.ndarray, np.ndarray]:
    """Error-based figures of ``k`` position DOFs given as rows, plus their step figures.

    Parameters
    ----------
    t, dt : numpy.ndarray
        Sample times (n,) and steps (n - 1,).
    E : numpy.ndarray
        Rows (k, n) of the error ``eta - ref``; **overwritten** with ``E^2``.
    ref_extremes : tuple of numpy.ndarray
        First, largest and smallest value of each row's reference (:func:`reference_extremes`).
    eta : numpy.ndarray
        The positions as columns, shape (n, k): column ``i`` belongs to row ``i`` (only the
        columns of constant references are read).
    band : float
        Relative band, in (0, 1).
    floors : array_like
        Absolute floor of each row's band, shape (k,), > 0.

    Returns
    -------
    figures : list of dict
        Per row, the keys of :data:`DOF_METRIC_KEYS` (see :func:`dof_metrics`).
    A, E2 : numpy.ndarray
        ``|E|`` (a scratch buffer, valid until the next call) and ``E^2`` (``E`` itself), for
        the figures over several axes.
    """
    k, n = E.shape
    w = trapezoid_weights(dt)
    floors = [float(f) for f in floors]
    e0 = E[:, 0].tolist()
    band_abs = [max(band * abs(e), f) for e, f in zip(e0, floors)]
    e_max, e_min = E.max(axis=1).tolist(), E.min(axis=1).tolist()  # nan if any sample is nan

    A = np.abs(E, out=scratch("rows.a", (k, n)))
    settling = settling_times(t, A, np.array(band_abs))  # nan counts as outside
    iae = weighted_sums(A, w).tolist()  # trapezoidal, as every integral of the error
    itae = weighted_sums(A, w * (t - t[0])).tolist()
    final = A[:, -1].tolist()
    E2 = np.square(E, out=E)
    ise = weighted_sums(E2, w).tolist()
    ssq = E2.sum(axis=1).tolist()

    r0, r_max, r_min = (np.asarray(v, dtype=float).tolist() for v in ref_extremes)
    constant = []
    for hi, lo in zip(r_max, r_min):
        # ptp(r) <= 1e-12 max(1, max |r|), with max |r| = max(|max r|, |min r|); nan: not constant
        constant.append(hi - lo <= 1e-12 * max(1.0, abs(hi), abs(lo)))
    steps = _step_figures(t, eta, r0, [i for i in range(k) if constant[i]], band)

    figures = []
    for i in range(k):
        # overshoot past zero error, percent: max_k -sign(e0) e[k] is max(e) for e0 < 0, -min(e)
        # for e0 > 0; undefined when the run starts inside the floor (|e0| <= floor), where the
        # ratio has no meaning, and over a non-finite run
        past_zero = -e_min[i] if e0[i] > 0 else e_max[i]
        if abs(e0[i]) > floors[i] and not math.isnan(past_zero):
            overshoot: float | None = 100.0 * max(0.0, past_zero) / abs(e0[i])
        else:
            overshoot = None
        figures.append(
            {
                "constant_reference": constant[i],
                "reference_initial": finite(r0[i]),
                "initial_error": finite(e0[i]),
                "band_abs": finite(band_abs[i]),
                "settling_time": settling[i],
                "overshoot": finite(overshoot),
                "iae": finite(iae[i]),
                "ise": finite(ise[i]),
                "itae": finite(itae[i]),
                "rmse": finite(math.sqrt(ssq[i] / n)),
                "max_abs_error": finite(max(e_max[i], -e_min[i])),  # nan stays nan: first argument
                "final_abs_error": finite(final[i]),
                "step": steps.get(i),
            }
        )
    return figures, A, E2


def _step_figures(t, eta, r0: list[float], rows: list[int], band: float) -> dict[int, dict]:
    """Step figures of the rows with a constant reference: ``y_init = eta(t0)``, ``y_final = ref``.

    A zero step amplitude (the run starts on target) and a non-finite run have none: every value
    but ``steady_state_value`` (the target) is None.
    """
    out: dict[int, dict] = {}
    for i in rows:
        S = dict.fromkeys(STEP_INFO_KEYS)
        S["steady_state_value"] = finite(r0[i])
        out[i] = S
    moving = [i for i in rows if float(eta[0, i]) != r0[i]]
    if not moving:
        return out
    Y = as_rows(eta, moving, name="trk.Y")
    y_max, y_min = Y.max(axis=1).tolist(), Y.min(axis=1).tolist()
    ends = zip(y_max, y_min)
    keep = [j for j, (hi, lo) in enumerate(ends) if math.isfinite(hi) and math.isfinite(lo)]  # nan or inf: none
    if not keep:
        return out
    Ys = Y if len(keep) == len(moving) else Y[keep]
    rows_kept = [moving[j] for j in keep]
    target = np.array([r0[i] for i in rows_kept])
    extremes = [y_max[j] for j in keep], [y_min[j] for j in keep]
    figures = step_info_rows(t, Ys, target, Ys[:, 0].copy(), settling_threshold=band, extremes=extremes)
    for i, S in zip(rows_kept, figures):
        out[i] = {key: finite(v) for key, v in S.items()}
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
    E = np.array(error, dtype=float)[None, :]  # a copy: position_rows overwrites it
    r = np.asarray(ref, dtype=float)
    extremes = np.array([r[0]]), np.array([r.max()]), np.array([r.min()])
    figures, _, _ = position_rows(t, np.diff(t), E, extremes, np.asarray(eta, dtype=float)[:, None], band, [abs_floor])
    return figures[0]


__all__ = ["DOF_METRIC_KEYS", "dof_metrics", "position_rows", "reference_extremes"]

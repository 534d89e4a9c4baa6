"""Step-response characteristics with an explicit initial value (MATLAB ``stepinfo`` semantics).

Sources
-------
- MATLAB Control System Toolbox, ``stepinfo(y, t, yfinal, yinit)``:
  https://www.mathworks.com/help/control/ref/stepinfo.html (characteristics are relative to
  ``yinit`` and ``yfinal``; overshoot and undershoot in percent).
- python-control 0.10.2, ``control.step_info`` (``control/timeresp.py``). With ``y_init = 0``
  this function reproduces python-control's sample-level definitions exactly (same sample
  indices, no interpolation); ``tests/metrics/test_metrics_stepinfo.py`` checks that.

Where this function differs from python-control (all documented in ``docs/metrics.md``):

1. An explicit initial value ``y_init``: every level (rise limits, settling band, overshoot,
   undershoot, peak) is measured relative to ``y_init`` and the step amplitude
   ``|y_final - y_init|``. python-control assumes the step starts from 0.
2. ``y_final = 0`` is honoured. python-control tests ``if yfinal:``, so an explicit 0 is
   silently replaced by the last sample (or the DC gain).
3. Undefined figures are ``None``: "not settled" gives ``settling_time=None`` (python-control
   gives ``nan``); a response that never reaches a rise level gives ``rise_time=None`` and
   ``settling_min = settling_max = None`` (python-control raises ``IndexError``).
4. A zero step amplitude (``y_final == y_init``) raises ``ValueError``: no relative figure exists.
5. A degenerate case: if every sample lies on the far side of ``y_init`` from ``y_final``,
   python-control's ``|max(s y)| - |y_final|`` can report a spurious overshoot; here
   overshoot is 0 there.
"""

from __future__ import annotations

import numpy as np

from auvctl.metrics.rows import first_reached, scratch, settling_times

STEP_INFO_KEYS: tuple[str, ...] = (
    "rise_time",
    "settling_time",
    "settling_min",
    "settling_max",
    "overshoot",
    "undershoot",
    "peak",
    "peak_time",
    "steady_state_value",
)


def _as_series(t, y) -> tuple[np.ndarray, np.ndarray]:
    """Validate and return ``t`` and ``y`` as 1-D float arrays of equal length >= 2."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.ndim != 1:
        raise ValueError(f"t and y must be 1-D, got shapes {t.shape} and {y.shape}")
    if t.shape != y.shape:
        raise ValueError(f"t and y must have the same length, got {t.size} and {y.size}")
    if t.size < 2:
        raise ValueError("need at least two samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, y


def last_exit_time(t: np.ndarray, outside: np.ndarray) -> float | None:
    """Time of the first sample after the last sample outside a band.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    outside : numpy.ndarray of bool
        ``outside[k]`` is True when sample ``k`` is outside the band, shape (n,).

    Returns
    -------
    float or None
        ``t[k_last + 1]`` where ``k_last`` is the last sample outside; ``t[0]`` if no sample
        is outside; ``None`` if the last sample is outside (not settled). This is
        python-control's rule (``control.step_info``: ``outside_threshold[-1] + 1``), with
        ``None`` in place of ``nan``. No interpolation: the result is a sample time, and
        the true crossing lies in ``(t[k_last], t[k_last + 1]]``.
    """
    idx = np.flatnonzero(outside)
    if idx.size == 0:
        return float(t[0])
    if idx[-1] + 1 >= t.size:
        return None
    return float(t[idx[-1] + 1])


def step_info(
    t,
    y,
    y_final: float | None = None,
    y_init: float = 0.0,
    settling_threshold: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
) -> dict[str, float | None]:
    """Step-response characteristics relative to an initial and a final value.

    MATLAB ``stepinfo(y, t, yfinal, yinit)`` semantics, with python-control's sample-level
    definitions (``control.step_info``, python-control 0.10.2): every time is a sample time of
    ``t`` (no interpolation), and with ``y_init = 0`` the results equal python-control's.

    Let ``d = y_final - y_init`` (the step amplitude) and ``s = sign(d)``. Then

    - ``rise_time = t[k_hi] - t[k_lo]``, where ``k_lo`` (``k_hi``) is the first sample with
      ``s (y[k] - y_init - rise_limits[0] d) >= 0`` (resp. ``rise_limits[1]``).
    - ``settling_time = t[k + 1]``, ``k`` the last sample with
      ``|y[k] - y_final| >= settling_threshold |d|``; ``t[0]`` if there is none.
    - ``settling_min = min(min(y[k_hi:]), y_final)``, ``settling_max = max(max(y[k_hi:]), y_final)``
      (python-control includes ``y_final``; MATLAB's text says "once the response has risen").
    - ``overshoot = 100 max(0, max_k s (y[k] - y_final)) / |d|`` (percent).
    - ``undershoot = 100 max(0, max_k -s (y[k] - y_init)) / |d|`` (percent).
    - ``peak = max_k |y[k] - y_init|``, ``peak_time = t`` at its first occurrence (MATLAB:
      "peak absolute value of y"; measured from ``y_init`` here, equal when ``y_init = 0``).
    - ``steady_state_value = y_final``.

    Parameters
    ----------
    t : array_like
        Sample times, shape (n,), strictly increasing. The step is taken to act at ``t[0]``;
        times are reported on this axis (not shifted to start at 0), as python-control does.
    y : array_like
        Response samples, shape (n,), finite.
    y_final : float, optional
        Steady-state (target) value. Defaults to the last sample ``y[-1]`` (MATLAB and
        python-control for response data). An explicit 0 is used as given.
    y_init : float, optional
        Value before the step (MATLAB's ``yinit``). Default 0, python-control's assumption.
    settling_threshold : float, optional
        Settling band as a fraction of ``|y_final - y_init|``, in (0, 1). Default 0.02
        (MATLAB's ``SettlingTimeThreshold``).
    rise_limits : tuple of float, optional
        Lower and upper rise levels as fractions of the step, ``0 <= lo < hi <= 1``.
        Default (0.1, 0.9) (MATLAB's ``RiseTimeLimits``).

    Returns
    -------
    dict
        Keys ``rise_time``, ``settling_time``, ``settling_min``, ``settling_max``,
        ``overshoot``, ``undershoot``, ``peak``, ``peak_time``, ``steady_state_value``
        (see above); plain floats, or ``None`` when undefined: ``settling_time`` is ``None``
        when the response is still outside the band at the last sample (not settled);
        ``rise_time``, ``settling_min``, ``settling_max`` are ``None`` when the response
        never reaches the corresponding rise level.

    Raises
    ------
    ValueError
        On malformed input, or when ``y_final == y_init`` (zero step amplitude).

    Examples
    --------
    A first-order step from 10 to 30 (time constant 1 s):

    >>> import numpy as np
    >>> t = np.arange(0.0, 10.0, 0.01)
    >>> y = 10 + 20 * (1 - np.exp(-t))
    >>> S = step_info(t, y, y_final=30.0, y_init=10.0)
    >>> round(S["rise_time"], 2), round(S["settling_time"], 2), S["overshoot"]
    (2.2, 3.92, 0.0)
    """
    t, y = _as_series(t, y)
    y_final = float(y[-1]) if y_final is None else float(y_final)
    y_init = float(y_init)
    if not (np.isfinite(y_final) and np.isfinite(y_init)):
        raise ValueError("y_final and y_init must be finite")
    if not 0.0 < settling_threshold < 1.0:
        raise ValueError(f"settling_threshold must be in (0, 1), got {settling_threshold}")
    lo, hi = (float(v) for v in rise_limits)
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"rise_limits must satisfy 0 <= lo < hi <= 1, got {rise_limits}")

    if y_final == y_init:
        raise ValueError("zero step amplitude: y_final == y_init, no relative figure is defined")
    return step_info_rows(t, y[None, :], np.array([y_final]), np.array([y_init]), settling_threshold, (lo, hi))[0]


def step_info_rows(
    t: np.ndarray,
    Y: np.ndarray,
    y_final: np.ndarray,
    y_init: np.ndarray,
    settling_threshold: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    extremes: tuple[list[float], list[float]] | None = None,
) -> list[dict[str, float | None]]:
    """:func:`step_info` of several responses on one time axis, computed together.

    The definitions are those of :func:`step_info`, evaluated for all rows at once (one pass
    over the data per figure); :func:`step_info` itself calls this with one row. Every figure is
    exact, not approximated: overshoot and undershoot use ``max_k fl(y[k] - c) = fl(max_k y[k]
    - c)`` (rounding is monotone), the rise levels ``s (y - y_init - lo d) >= 0`` are compared as
    ``y - y_init >= lo d`` (``<=`` for a step down; the same test in floating point, since
    ``fl(a - b)`` has the sign of ``a - b``).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,), strictly increasing, finite.
    Y : numpy.ndarray
        Responses, shape (k, n), finite (not checked here).
    y_final, y_init : numpy.ndarray
        Per row, the final (target) and initial values, shape (k,), with ``y_final != y_init``.
    settling_threshold : float, optional
        Settling band as a fraction of the step, in (0, 1).
    rise_limits : tuple of float, optional
        Lower and upper rise levels, ``0 <= lo < hi <= 1``.
    extremes : tuple of list, optional
        The largest and smallest sample of each row, if the caller has them.

    Returns
    -------
    list of dict
        One dict per row with the keys of :data:`STEP_INFO_KEYS`, as :func:`step_info` returns.
    """
    lo, hi = rise_limits
    k, n = Y.shape
    yf_, y0_ = np.asarray(y_final, dtype=float), np.asarray(y_init, dtype=float)
    yf, y0 = yf_.tolist(), y0_.tolist()
    d = [a - b for a, b in zip(yf, y0)]  # step amplitude (MATLAB: relative to yinit, yfinal)
    amp = [abs(v) for v in d]

    # Rise time: first samples at or past lo and hi of the step (python-control:
    # np.nonzero(sgnInf * (yout - RiseTimeLimits[i] * InfValue) >= 0)[0][0]).
    D = np.subtract(Y, y0_[:, None], out=scratch("step.D", (k, n)))
    k_lo: list[int | None] = []
    k_hi: list[int | None] = []
    for i in range(k):
        # s (y - y_init - c d) >= 0 is y - y_init >= c d for a step up, <= c d for a step down;
        # the hi level is reached at or after the lo level (hi d is past lo d)
        j_lo = first_reached(D[i], lo * d[i], d[i] > 0)
        k_lo.append(j_lo)
        k_hi.append(None if j_lo is None else first_reached(D[i], hi * d[i], d[i] > 0, j_lo))

    # Settling time: first sample after the last one with |y - y_final| >= threshold |d|
    # (python-control: np.abs(yout/InfValue - 1) >= SettlingTimeThreshold, generalised to y_init).
    dev = np.subtract(Y, yf_[:, None], out=scratch("step.dev", (k, n)))
    np.abs(dev, out=dev)
    band = np.array([settling_threshold * a for a in amp])
    settling = settling_times(t, dev, band)  # y finite: not (dev < b) is dev >= b

    # Overshoot / undershoot from the extremes of y: max_k s (y[k] - c) is max(y) - c for a step
    # up and c - min(y) for a step down (rounding is monotone, so this is exact).
    y_max, y_min = extremes if extremes is not None else (Y.max(axis=1).tolist(), Y.min(axis=1).tolist())

    # Peak: largest excursion from y_init (python-control: np.abs(yout).argmax(), first occurrence).
    np.abs(D, out=D)
    k_peak = D.argmax(axis=1).tolist()

    out: list[dict[str, float | None]] = []
    for i in range(k):
        up = d[i] > 0
        past_final = y_max[i] - yf[i] if up else yf[i] - y_min[i]
        before_init = y0[i] - y_min[i] if up else y_max[i] - y0[i]
        kl, kh = k_lo[i], k_hi[i]
        rise_time = float(t[kh] - t[kl]) if kl is not None and kh is not None else None
        # Settling min/max after the rise (python-control clamps with the final value).
        if kh is not None:
            settling_min: float | None = min(float(Y[i, kh:].min()), yf[i])
            settling_max: float | None = max(float(Y[i, kh:].max()), yf[i])
        else:
            settling_min = settling_max = None
        kp = k_peak[i]
        out.append(
            {
                "rise_time": rise_time,
                "settling_time": settling[i],
                "settling_min": settling_min,
                "settling_max": settling_max,
                "overshoot": 100.0 * max(0.0, past_final) / amp[i],  # percent of the step
                "undershoot": 100.0 * max(0.0, before_init) / amp[i],
                "peak": float(D[i, kp]),
                "peak_time": float(t[kp]),
                "steady_state_value": yf[i],
            }
        )
    return out

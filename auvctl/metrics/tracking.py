"""Tracking and control-effort metrics of one run.

Pure functions over a trajectory (:class:`auvctl.sim.trajectory.Trajectory`, or any object with
the arrays ``t`` (n,), ``eta``, ``ref``, ``error``, ``tau_cmd`` (n, 4); with actuator limits also
``tau_act``, ``tau``, ``nu``). Columns are named by
:mod:`auvctl.dofs`: positions ``x, y, z, psi``, forces ``surge, sway, heave, yaw``. Which DOFs
carry a force is passed in (``actuated``), never guessed from the data.

Every definition, with its formula and source, is in ``docs/metrics.md``. Sources:

- MATLAB ``stepinfo`` / python-control ``control.step_info`` for the step figures
  (:func:`auvctl.metrics.stepinfo.step_info`);
- the integral criteria IAE, ISE, ITAE: the standard integral performance indices of the
  control textbooks (e.g. Dorf & Bishop, *Modern Control Systems*, "performance indices");
- the paper (Vu et al. 2024): Fig. 17 "average error compared to the set signal" and Fig. 18
  "error in 3D space", which the paper does not define; the definitions here are ours.

Every figure is computed for all DOFs at once on contiguous rows (:mod:`auvctl.metrics.rows`):
one pass over the data per figure. ``tests/metrics/test_metrics_fast.py`` checks the result against a
plain per-DOF evaluation of the formulas of ``docs/metrics.md``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from auvctl.metrics.defaults import DEFAULT_ACTUATED, DEFAULT_BAND
from auvctl.metrics.positions import DOF_METRIC_KEYS, dof_metrics
from auvctl.metrics.rows import Held
from auvctl.metrics.stepinfo import last_exit_time
from auvctl.metrics.stream import TrackingStream

SERIES_KEYS: tuple[str, ...] = ("mean", "rms", "max", "final")
CONTROL_KEYS: tuple[str, ...] = ("int_tau_sq", "int_abs_tau", "max_abs_tau", "total_variation")


def trapezoid(t: np.ndarray, f: np.ndarray) -> float:
    """Trapezoidal integral of samples ``f`` over ``t``.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    f : numpy.ndarray
        Samples, shape (n,).

    Returns
    -------
    float
        ``sum_k (t[k+1] - t[k]) (f[k] + f[k+1]) / 2``.
    """
    dt = np.diff(t)
    return float(np.sum(dt * (f[1:] + f[:-1]) / 2.0))


def zoh_integral(t: np.ndarray, f: np.ndarray) -> float:
    """Exact integral of a zero-order-held signal: ``sum_{k<n-1} f[k] (t[k+1] - t[k])``.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    f : numpy.ndarray
        Held values, shape (n,); ``f[k]`` acts over ``[t[k], t[k+1])``, the last is not used.

    Returns
    -------
    float
        The left Riemann sum, which is exact for a signal held over each step.
    """
    return float(np.sum(f[:-1] * np.diff(t)))


def error_settling_time(t, e, band_abs: float) -> float | None:
    """First time after which ``|e|`` stays strictly inside ``band_abs`` until the end.

    Parameters
    ----------
    t : array_like
        Sample times, shape (n,), strictly increasing.
    e : array_like
        Error samples, shape (n,).
    band_abs : float
        Half-width of the band, > 0, in the unit of ``e``.

    Returns
    -------
    float or None
        ``t[k + 1]`` with ``k`` the last sample where ``|e[k]| >= band_abs``; ``t[0]`` if there
        is none; ``None`` if the last sample is outside (never settles). Same sample-level rule
        as :func:`auvctl.metrics.step_info` and python-control's ``step_info``.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    if band_abs <= 0:
        raise ValueError(f"band_abs must be > 0, got {band_abs}")
    return last_exit_time(t, ~(np.abs(e) < band_abs))  # nan counts as outside


def position_error_3d(traj) -> np.ndarray:
    """The 3D position error ``e3(t) = sqrt(ex^2 + ey^2 + ez^2)`` (paper, Fig. 18).

    Parameters
    ----------
    traj : Trajectory
        Any object with ``error`` of shape (n, 4), columns ``x, y, z, psi``.

    Returns
    -------
    numpy.ndarray
        ``e3`` at every sample, shape (n,), in m.
    """
    e = np.asarray(traj.error, dtype=float)[:, :3]
    return np.sqrt(np.sum(e * e, axis=1))


def average_abs_error(traj) -> np.ndarray:
    """The "average error" ``e_avg(t) = (|ex| + |ey| + |ez|) / 3`` (our reading of Fig. 17).

    The paper plots an "average error compared to the set signal" without defining it; this is
    the mean of the absolute position errors over the three axes, at each time.

    Parameters
    ----------
    traj : Trajectory
        Any object with ``error`` of shape (n, 4), columns ``x, y, z, psi``.

    Returns
    -------
    numpy.ndarray
        ``e_avg`` at every sample, shape (n,), in m.
    """
    e = np.asarray(traj.error, dtype=float)[:, :3]
    return np.mean(np.abs(e), axis=1)


def control_metrics(t, tau) -> dict[str, float | None]:
    """Control-effort figures of one commanded force, zero-order held.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    tau : numpy.ndarray
        Commanded force/moment, shape (n,); ``tau[k]`` is held over ``[t[k], t[k+1])`` and the
        last sample is never applied (see :mod:`auvctl.sim.trajectory`), so only samples
        ``0 .. n-2`` enter.

    Returns
    -------
    dict
        ``int_tau_sq`` = sum_{k<n-1} tau[k]^2 dt_k, ``int_abs_tau`` = sum_{k<n-1} |tau[k]| dt_k
        (exact integrals of the held signal), ``max_abs_tau`` = max_{k<n-1} |tau[k]|,
        ``total_variation`` = sum_{k<n-2} |tau[k+1] - tau[k]| (chattering index).
    """
    held = Held(1)
    held.add(np.diff(np.asarray(t, dtype=float)), np.asarray(tau, dtype=float)[None, :])
    return held.dicts()[0]


def tracking_metrics(
    traj,
    band: float = DEFAULT_BAND,
    abs_floor: float | Mapping[str, float] | None = None,
    actuated: Sequence[str] = DEFAULT_ACTUATED,
    limits: Mapping[str, float | None] | None = None,
) -> dict:
    """Tracking, control-effort and actuator metrics of one run, JSON-serialisable.

    Parameters
    ----------
    traj : Trajectory
        A :class:`auvctl.sim.trajectory.Trajectory`, or any object with arrays ``t`` (n,),
        ``eta``, ``ref``, ``error`` (= eta - ref) and ``tau_cmd``, each (n, 4), n >= 2; with
        ``limits`` also ``tau_act``, ``tau`` and ``nu``. ``error`` is used as given (the
        heading error is not wrapped here).
    band : float, optional
        Relative settling band, in (0, 1). Default :data:`DEFAULT_BAND` (0.02, MATLAB's
        default); the paper's "deviation of less than 5 %" is ``band=0.05``.
    abs_floor : float or mapping, optional
        Absolute floor of the settling band per position DOF (``x, y, z`` in m, ``psi`` in
        rad); a single float applies to all. Default :data:`DEFAULT_ABS_FLOOR` (0.01 each).
    actuated : sequence of str, optional
        DOFs that carry a control input (names from :data:`auvctl.dofs.DOFS`). Default
        ``("surge", "sway")``, the paper's cases 1 and 2 (reading A); pass the scenario's
        actuation for any other split.
    limits : mapping, optional
        The scenario has actuator limits: DOF -> the input's saturation ``max`` (N, N m for
        yaw) or None (rate limit or lag only). When given, each ``control[dof]`` gains an
        ``actuator`` entry (see Returns). Default None: no actuator section.

    Returns
    -------
    dict
        ``band``, ``abs_floor`` (dict per DOF), ``actuated`` (list), ``t_start``, ``t_end``,
        ``n_samples``;
        ``dofs``: ``{"x"|"y"|"z"|"psi": dict}`` with the keys of :func:`dof_metrics`;
        ``position_error_3d`` and ``average_abs_error``: each ``{"mean", "rms", "max",
        "final"}`` over the samples of :func:`position_error_3d` / :func:`average_abs_error`;
        ``control``: ``{dof: {"int_tau_sq", "int_abs_tau", "max_abs_tau",
        "total_variation"}}`` for each actuated DOF, from ``tau_cmd``; with ``limits``, each
        also holds ``actuator``: the same four figures of ``tau_act`` and those of
        :func:`auvctl.metrics.actuator_metrics`.
        Undefined or non-finite values are ``None``.

    Raises
    ------
    ValueError
        On malformed arrays, ``band`` outside (0, 1), a non-positive floor, an unknown DOF or a
        bad limit.
    """
    stream = TrackingStream(band, abs_floor, actuated, limits)
    stream.add(traj)
    return stream.result()


__all__ = [
    "CONTROL_KEYS",
    "DOF_METRIC_KEYS",
    "SERIES_KEYS",
    "average_abs_error",
    "control_metrics",
    "dof_metrics",
    "error_settling_time",
    "position_error_3d",
    "tracking_metrics",
    "trapezoid",
    "zoh_integral",
]

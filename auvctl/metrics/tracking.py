"""Tracking and control-effort metrics of one run.

Pure functions over a trajectory (:class:`auvctl.sim.trajectory.Trajectory`, or any object with
the arrays ``t`` (n,), ``eta``, ``ref``, ``error``, ``tau_cmd`` (n, 4)). Columns are named by
:mod:`auvctl.dofs`: positions ``x, y, z, psi``, forces ``surge, sway, heave, yaw``. Which DOFs
carry a force is passed in (``actuated``), never guessed from the data.

Every definition, with its formula and source, is in ``docs/metrics.md``. Sources:

- MATLAB ``stepinfo`` / python-control ``control.step_info`` for the step figures
  (:func:`auvctl.metrics.stepinfo.step_info`);
- the integral criteria IAE, ISE, ITAE: the standard integral performance indices of the
  control textbooks (e.g. Dorf & Bishop, *Modern Control Systems*, "performance indices");
- the paper (Vu et al. 2024): Fig. 17 "average error compared to the set signal" and Fig. 18
  "error in 3D space", which the paper does not define; the definitions here are ours.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from auvctl.dofs import DOFS, POSITIONS
from auvctl.metrics.stepinfo import STEP_INFO_KEYS, last_exit_time, step_info

# Absolute floor of the settling band, per position DOF, in the DOF's unit (m, m, m, rad).
# Used when band * |e(t0)| is smaller, e.g. for a reference that starts on target (e(t0) = 0).
# 1 cm and 0.01 rad (0.57 deg) are below the paper's plotted resolution and well above
# integration round-off.
DEFAULT_ABS_FLOOR: dict[str, float] = {"x": 0.01, "y": 0.01, "z": 0.01, "psi": 0.01}

# The paper's reading A (case1/case2): surge and sway carry the two control inputs.
DEFAULT_ACTUATED: tuple[str, ...] = ("surge", "sway")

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
SERIES_KEYS: tuple[str, ...] = ("mean", "rms", "max", "final")
CONTROL_KEYS: tuple[str, ...] = ("int_tau_sq", "int_abs_tau", "max_abs_tau", "total_variation")


def _num(x) -> float | None:
    """A plain float, or None if not finite (JSON has no nan/inf)."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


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


def _series_summary(x: np.ndarray) -> dict[str, float | None]:
    """Sample mean, RMS, max and final value of a nonnegative series."""
    return {
        "mean": _num(np.mean(x)),
        "rms": _num(np.sqrt(np.mean(x * x))),
        "max": _num(np.max(x)),
        "final": _num(x[-1]),
    }


def _floor_for(abs_floor, name: str) -> float:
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


def _is_constant(r: np.ndarray) -> bool:
    """True if the reference column does not change over the run (up to round-off)."""
    return bool(np.ptp(r) <= 1e-12 * max(1.0, float(np.max(np.abs(r)))))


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
    e0 = float(error[0])
    abs_e = np.abs(error)
    band_abs = max(band * abs(e0), abs_floor)
    constant = _is_constant(ref)

    # Overshoot past zero error, relative to the initial error (percent); undefined when the
    # run starts inside the floor (|e0| <= abs_floor), where the ratio has no meaning.
    if abs(e0) > abs_floor:
        overshoot = 100.0 * max(0.0, float(np.max(-np.sign(e0) * error))) / abs(e0)
    else:
        overshoot = None

    step = None
    if constant:
        target = float(ref[0])
        if float(eta[0]) != target and np.all(np.isfinite(eta)):
            step = step_info(t, eta, y_final=target, y_init=float(eta[0]), settling_threshold=band)
            step = {k: _num(v) for k, v in step.items()}
        else:  # zero step amplitude (starts on target) or a non-finite (diverged) run
            step = dict.fromkeys(STEP_INFO_KEYS)
            step["steady_state_value"] = _num(target)

    return {
        "constant_reference": constant,
        "reference_initial": _num(ref[0]),
        "initial_error": _num(e0),
        "band_abs": _num(band_abs),
        "settling_time": error_settling_time(t, error, band_abs),
        "overshoot": _num(overshoot),
        "iae": _num(trapezoid(t, abs_e)),
        "ise": _num(trapezoid(t, error * error)),
        "itae": _num(trapezoid(t, (t - t[0]) * abs_e)),
        "rmse": _num(np.sqrt(np.mean(error * error))),
        "max_abs_error": _num(np.max(abs_e)),
        "final_abs_error": _num(abs_e[-1]),
        "step": step,
    }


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
    applied = tau[:-1]
    return {
        "int_tau_sq": _num(zoh_integral(t, tau * tau)),
        "int_abs_tau": _num(zoh_integral(t, np.abs(tau))),
        "max_abs_tau": _num(np.max(np.abs(applied))),
        "total_variation": _num(np.sum(np.abs(np.diff(applied)))),
    }


def tracking_metrics(
    traj,
    band: float = 0.02,
    abs_floor: float | Mapping[str, float] | None = None,
    actuated: Sequence[str] = DEFAULT_ACTUATED,
) -> dict:
    """Tracking and control-effort metrics of one run, JSON-serialisable.

    Parameters
    ----------
    traj : Trajectory
        A :class:`auvctl.sim.trajectory.Trajectory`, or any object with arrays ``t`` (n,),
        ``eta``, ``ref``, ``error`` (= eta - ref) and ``tau_cmd``, each (n, 4), n >= 2.
        ``error`` is used as given (the heading error is not wrapped here).
    band : float, optional
        Relative settling band, in (0, 1). Default 0.02 (2 %, MATLAB's default); the paper's
        "deviation of less than 5 %" is ``band=0.05``.
    abs_floor : float or mapping, optional
        Absolute floor of the settling band per position DOF (``x, y, z`` in m, ``psi`` in
        rad); a single float applies to all. Default :data:`DEFAULT_ABS_FLOOR` (0.01 each).
    actuated : sequence of str, optional
        DOFs that carry a control input (names from :data:`auvctl.dofs.DOFS`). Default
        ``("surge", "sway")``, the paper's cases 1 and 2 (reading A); pass the scenario's
        actuation for any other split.

    Returns
    -------
    dict
        ``band``, ``abs_floor`` (dict per DOF), ``actuated`` (list), ``t_start``, ``t_end``,
        ``n_samples``;
        ``dofs``: ``{"x"|"y"|"z"|"psi": dict}`` with the keys of :func:`dof_metrics`;
        ``position_error_3d`` and ``average_abs_error``: each ``{"mean", "rms", "max",
        "final"}`` over the samples of :func:`position_error_3d` / :func:`average_abs_error`;
        ``control``: ``{dof: {"int_tau_sq", "int_abs_tau", "max_abs_tau",
        "total_variation"}}`` for each actuated DOF, from ``tau_cmd``.
        Undefined or non-finite values are ``None``.

    Raises
    ------
    ValueError
        On malformed arrays, ``band`` outside (0, 1), a non-positive floor or an unknown DOF.
    """
    t = np.asarray(traj.t, dtype=float)
    arrays = {name: np.asarray(getattr(traj, name), dtype=float) for name in ("eta", "ref", "error", "tau_cmd")}
    n = t.size
    if t.ndim != 1 or n < 2:
        raise ValueError(f"t must be 1-D with at least two samples, got shape {t.shape}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    for name, a in arrays.items():
        if a.shape != (n, 4):
            raise ValueError(f"{name} must have shape ({n}, 4), got {a.shape}")
    if not 0.0 < band < 1.0:
        raise ValueError(f"band must be in (0, 1), got {band}")
    unknown = [d for d in actuated if d not in DOFS]
    if unknown:
        raise ValueError(f"unknown actuated DOF(s) {unknown}; expected names from {DOFS}")
    floors = {p: _floor_for(DEFAULT_ABS_FLOOR if abs_floor is None else abs_floor, p) for p in POSITIONS}

    eta, ref, err, tau_cmd = arrays["eta"], arrays["ref"], arrays["error"], arrays["tau_cmd"]
    dofs = {p: dof_metrics(t, eta[:, i], ref[:, i], err[:, i], band, floors[p]) for i, p in enumerate(POSITIONS)}
    control = {d: control_metrics(t, tau_cmd[:, DOFS.index(d)]) for d in DOFS if d in actuated}

    return {
        "band": float(band),
        "abs_floor": floors,
        "actuated": [d for d in DOFS if d in actuated],
        "t_start": float(t[0]),
        "t_end": float(t[-1]),
        "n_samples": int(n),
        "dofs": dofs,
        "position_error_3d": _series_summary(position_error_3d(traj)),
        "average_abs_error": _series_summary(average_abs_error(traj)),
        "control": control,
    }

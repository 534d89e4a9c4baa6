"""Reading and checking the inputs of the metrics: trajectory arrays, DOF names, actuator limits.

A trajectory is anything with the arrays named in :data:`auvctl.sim.trajectory.CHANNELS`
(``t`` of shape (n,), the others (n, 4)); only the arrays a figure needs are read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np


def read_arrays(traj, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The time axis, its steps and the named (n, 4) arrays of a trajectory, checked.

    Parameters
    ----------
    traj : Trajectory
        Any object with ``t`` (n,) and the named arrays, each (n, 4), n >= 2.
    names : sequence of str
        Array names from :data:`auvctl.sim.trajectory.CHANNELS`.

    Returns
    -------
    t : numpy.ndarray
        Sample times, shape (n,), float64.
    dt : numpy.ndarray
        Steps ``t[k+1] - t[k]``, shape (n - 1,).
    arrays : dict of numpy.ndarray
        The named arrays as float64 (no copy when they already are).

    Raises
    ------
    ValueError
        If ``t`` is not 1-D with at least two samples, not finite and strictly increasing, or an
        array does not have shape (n, 4); an array the trajectory lacks is named.
    """
    t = np.asarray(traj.t, dtype=float)
    n = t.size
    if t.ndim != 1 or n < 2:
        raise ValueError(f"t must be 1-D with at least two samples, got shape {t.shape}")
    dt = np.diff(t)
    # dt > 0 everywhere (nan fails it) and finite ends: then every t[k] is finite
    if not (bool(np.all(dt > 0)) and math.isfinite(t[0]) and math.isfinite(t[-1])):
        raise ValueError("t must be finite and strictly increasing")
    arrays = {}
    for name in names:
        if not hasattr(traj, name):
            raise ValueError(f"the trajectory has no array {name!r} (needed for these metrics)")
        a = np.asarray(getattr(traj, name), dtype=float)
        if a.shape != (n, 4):
            raise ValueError(f"{name} must have shape ({n}, 4), got {a.shape}")
        arrays[name] = a
    return t, dt, arrays


def check_names(names: Sequence[str], allowed: tuple[str, ...], what: str) -> list[str]:
    """Names in the canonical order of ``allowed``; unknown or repeated names are an error.

    Parameters
    ----------
    names : sequence of str
        The caller's names (e.g. actuated DOFs, position axes).
    allowed : tuple of str
        :data:`auvctl.dofs.DOFS` or :data:`auvctl.dofs.POSITIONS`.
    what : str
        What the names are, for the message ("actuated DOF", "axis").

    Returns
    -------
    list of str
        The names, ordered as in ``allowed``.

    Raises
    ------
    ValueError
        On a name not in ``allowed`` or a name given twice.
    """
    if isinstance(names, str):
        names = [names]
    unknown = [d for d in names if d not in allowed]
    if unknown:
        raise ValueError(f"unknown {what}(s) {unknown}; expected names from {allowed}")
    if len(set(names)) != len(names):
        raise ValueError(f"{what}s given twice in {list(names)}")
    return [d for d in allowed if d in names]


def check_limits(limits: Mapping[str, float | None], actuated: Sequence[str]) -> dict[str, float | None]:
    """The saturation limit ``max`` of each actuated input, checked.

    Parameters
    ----------
    limits : mapping
        DOF name -> the input's ``max`` (> 0, in N or N m for yaw) or None (no saturation). An
        actuated DOF missing from the mapping has no saturation; a DOF that is not actuated is an
        error (a limit on an input that does not exist is a caller's mistake).
    actuated : sequence of str
        The actuated DOFs, checked names.

    Returns
    -------
    dict
        ``{dof: max or None}`` for every actuated DOF.

    Raises
    ------
    ValueError
        On a DOF not in ``actuated`` or a limit that is not a finite number > 0.
    """
    extra = [d for d in limits if d not in actuated]
    if extra:
        raise ValueError(f"limits name DOF(s) {extra} that are not actuated (actuated: {list(actuated)})")
    out: dict[str, float | None] = {}
    for d in actuated:
        v = limits.get(d)
        if v is not None:
            v = float(v)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"limits[{d!r}] (max) must be a finite number > 0 or None, got {v}")
        out[d] = v
    return out


__all__ = ["check_limits", "check_names", "read_arrays"]

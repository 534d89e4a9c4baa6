"""Actuator figures of one run: saturation, chattering and mechanical energy per actuated input.

Scenarios may limit each actuated input (``[actuators.<dof>]``: saturation ``max``, rate limit
``rate``, first-order lag ``time_constant``; see :mod:`auvctl.sim.loop`). The trajectory then
carries the controller's command ``tau_cmd``, the actuator output ``tau_act``, the applied force
``tau = tau_act + Delta`` and the body velocity ``nu``. Every figure is defined, with its unit and
source, in ``docs/metrics.md`` (section 2.4); all are ours, none is in the paper (whose plant
applies any force at once).

Zero-order hold, as everywhere in the metrics: sample ``k`` acts over ``[t[k], t[k+1])`` and the
last sample never enters (see :mod:`auvctl.sim.trajectory`). ``T = t[n-1] - t[0]`` is the horizon.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from auvctl.dofs import DOF_INDEX, DOFS
from auvctl.metrics.defaults import SATURATION_RTOL
from auvctl.metrics.inputs import check_limits, check_names, read_arrays
from auvctl.metrics.rows import (
    as_rows,
    finite_or_none,
    held_figures,
    scratch,
    weighted_sums,
)

ACTUATOR_KEYS: tuple[str, ...] = ("max", "saturated_fraction", "clipped_fraction", "chattering", "energy")

# the arrays actuator_metrics reads
ACTUATOR_ARRAYS: tuple[str, ...] = ("tau_cmd", "tau_act", "tau", "nu")


def actuator_rows(
    t: np.ndarray,
    dt: np.ndarray,
    cmd_held: Mapping[str, np.ndarray],
    act_held: Mapping[str, np.ndarray],
    applied: np.ndarray,
    vel: np.ndarray,
    maxes: Sequence[float | None],
) -> list[dict[str, float | None]]:
    """The actuator figures of ``k`` inputs given as rows.

    Parameters
    ----------
    t, dt : numpy.ndarray
        Sample times (n,) and steps (n - 1,).
    cmd_held, act_held : mapping
        :func:`~auvctl.metrics.rows.held_figures` of the rows (k, n) of the command ``tau_cmd``
        and of the actuator output ``tau_act`` (their ``abs``, ``max_abs``, ``total_variation``
        are read).
    applied, vel : numpy.ndarray
        Rows (k, n) of the applied force ``tau`` and of the body velocity ``nu`` of each input's DOF.
    maxes : sequence of float or None
        Each input's saturation limit (> 0), or None.

    Returns
    -------
    list of dict
        Per input, the keys of :data:`ACTUATOR_KEYS` (``max`` is the limit as given).
    """
    T = float(t[-1] - t[0])
    k, n = applied.shape
    lim = np.array([np.inf if m is None else m for m in maxes], dtype=float)
    sat = np.full(k, np.nan)
    clip = np.full(k, np.nan)
    idx = np.flatnonzero(np.isfinite(lim))
    if idx.size:
        mask = scratch("act.mask", (idx.size, n - 1), bool)
        # share of the held intervals at the limit (within SATURATION_RTOL) ...
        at_limit = np.greater_equal(act_held["abs"][idx], ((1.0 - SATURATION_RTOL) * lim[idx])[:, None], out=mask)
        sat[idx] = weighted_sums(at_limit, dt) / T
        # ... and beyond it: the command the saturation clips
        clip[idx] = weighted_sums(np.greater(cmd_held["abs"][idx], lim[idx][:, None], out=mask), dt) / T
        # a share of time over a non-finite run is undefined (the max propagates nan)
        sat[idx[np.isnan(act_held["max_abs"][idx])]] = np.nan
        clip[idx[np.isnan(cmd_held["max_abs"][idx])]] = np.nan
    chattering = act_held["total_variation"] / T
    power = np.multiply(applied[:, :-1], vel[:, :-1], out=scratch("act.power", (k, n - 1)))  # tau_i nu_i [W]
    np.abs(power, out=power)
    energy = weighted_sums(power, dt)
    rows = zip(finite_or_none(sat), finite_or_none(clip), finite_or_none(chattering), finite_or_none(energy))
    return [
        {"max": m, "saturated_fraction": s, "clipped_fraction": c, "chattering": ch, "energy": e}
        for m, (s, c, ch, e) in zip(maxes, rows)
    ]


def actuator_metrics(
    traj, actuated: Sequence[str], limits: Mapping[str, float | None] | None = None
) -> dict[str, dict[str, float | None]]:
    """Saturation, chattering and mechanical energy of each actuated input of one run.

    Parameters
    ----------
    traj : Trajectory
        A :class:`auvctl.sim.trajectory.Trajectory`, or any object with ``t`` (n,) and
        ``tau_cmd``, ``tau_act``, ``tau``, ``nu``, each (n, 4), n >= 2.
    actuated : sequence of str
        The DOFs that carry a control input (names from :data:`auvctl.dofs.DOFS`).
    limits : mapping, optional
        DOF -> saturation limit ``max`` (N, N m for yaw) or None; an actuated DOF not in the
        mapping has no saturation. Default: no input saturates.

    Returns
    -------
    dict
        ``{dof: {"max", "saturated_fraction", "clipped_fraction", "chattering", "energy"}}`` for
        each actuated DOF, in the order of :data:`auvctl.dofs.DOFS`:

        - ``max``: the limit as given (None: no saturation);
        - ``saturated_fraction``: ``sum_{k<n-1} dt_k [|tau_act[k]| >= (1 - 1e-9) max] / T``, the
          share of the run the output sits at its limit, in [0, 1]; None without ``max``;
        - ``clipped_fraction``: ``sum_{k<n-1} dt_k [|tau_cmd[k]| > max] / T``, the share of the
          run the command asks for more than the limit; None without ``max``;
        - ``chattering``: ``sum_{k<n-2} |tau_act[k+1] - tau_act[k]| / T`` [N/s, N m/s];
        - ``energy``: ``sum_{k<n-1} |tau[k] nu[k]| dt_k`` [J], the mechanical work the applied
          force does along its own DOF (not an electrical energy).

        Non-finite values are None.

    Raises
    ------
    ValueError
        On malformed arrays, an unknown DOF, or a bad limit.
    """
    names = check_names(actuated, DOFS, "actuated DOF")
    maxes = check_limits(limits or {}, names)
    t, dt, a = read_arrays(traj, ACTUATOR_ARRAYS)
    cols = [DOF_INDEX[d] for d in names]
    cmd_held = held_figures(dt, as_rows(a["tau_cmd"], cols, name="act.cmd"), name="held.cmd")
    act_held = held_figures(dt, as_rows(a["tau_act"], cols, name="act.act"), name="held.act")
    applied, vel = as_rows(a["tau"], cols, name="act.tau"), as_rows(a["nu"], cols, name="act.nu")
    return dict(zip(names, actuator_rows(t, dt, cmd_held, act_held, applied, vel, [maxes[d] for d in names])))


def actuator_section(
    t, dt, a: Mapping[str, np.ndarray], names: Sequence[str], maxes: Mapping[str, float | None], cmd_held
) -> dict[str, dict[str, float | None]]:
    """The ``actuator`` entries of :func:`auvctl.metrics.tracking_metrics`' control section.

    Parameters
    ----------
    t, dt : numpy.ndarray
        Sample times (n,) and steps (n - 1,).
    a : mapping
        The arrays of :data:`ACTUATOR_ARRAYS`, each (n, 4), checked.
    names : sequence of str
        The actuated DOFs, checked and ordered.
    maxes : mapping
        DOF -> limit or None, checked.
    cmd_held : mapping
        :func:`~auvctl.metrics.rows.held_figures` of the command rows of ``names``.

    Returns
    -------
    dict
        ``{dof: {"int_tau_sq", "int_abs_tau", "max_abs_tau", "total_variation", *ACTUATOR_KEYS}}``:
        the command's effort figures of the actuator output ``tau_act`` and the figures of
        :func:`actuator_metrics`.
    """
    cols = [DOF_INDEX[d] for d in names]
    act_held = held_figures(dt, as_rows(a["tau_act"], cols, name="act.act"), name="held.act")
    applied, vel = as_rows(a["tau"], cols, name="act.tau"), as_rows(a["nu"], cols, name="act.nu")
    figures = actuator_rows(t, dt, cmd_held, act_held, applied, vel, [maxes[d] for d in names])
    effort = effort_dicts(act_held)
    return {d: {**effort[i], **figures[i]} for i, d in enumerate(names)}


def effort_dicts(held: Mapping[str, np.ndarray]) -> list[dict[str, float | None]]:
    """The effort figures of :func:`auvctl.metrics.rows.held_figures` as one dict per row.

    Parameters
    ----------
    held : mapping
        The arrays :func:`~auvctl.metrics.rows.held_figures` returns.

    Returns
    -------
    list of dict
        Per row ``{"int_tau_sq", "int_abs_tau", "max_abs_tau", "total_variation"}``.
    """
    cols = zip(
        finite_or_none(held["int_sq"]),
        finite_or_none(held["int_abs"]),
        finite_or_none(held["max_abs"]),
        finite_or_none(held["total_variation"]),
    )
    return [{"int_tau_sq": a, "int_abs_tau": b, "max_abs_tau": c, "total_variation": d} for a, b, c, d in cols]


__all__ = ["ACTUATOR_ARRAYS", "ACTUATOR_KEYS", "actuator_metrics", "actuator_rows", "actuator_section", "effort_dicts"]

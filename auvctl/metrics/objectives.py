"""Scalar costs for tuning: tracking, control effort and chattering of one run, per unit time.

A tuner scores thousands of candidate gain sets; it needs a few numbers with written
definitions, cheap to compute, that do not grow with the horizon (each is an integral divided by
the horizon ``T``, so runs of different lengths compare). Definitions, units and sources are in
``docs/metrics.md`` (section 4); all are ours. Which position axes are scored is the caller's
choice (the axes the model can reach, from the structural analysis): an axis not given never
enters, so an unreachable axis (z in case 1) is neither rewarded nor punished.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from auvctl.dofs import DOF_INDEX, DOFS, POSITION_INDEX, POSITIONS
from auvctl.metrics.defaults import SATURATION_RTOL
from auvctl.metrics.inputs import check_limits, check_names, read_arrays
from auvctl.metrics.rows import (
    as_rows,
    finite_or_none,
    finite_prefix,
    held_total_variation,
    scratch,
    trapezoid_weights,
    weighted_sums,
)
from auvctl.vocab import Status

OBJECTIVE_KEYS: tuple[str, ...] = (
    "diverged",
    "n_samples",
    "t_start",
    "t_end",
    "horizon",
    "axes",
    "actuated",
    "chattering_of",
    "tracking",
    "tracking_cost",
    "effort",
    "effort_cost",
    "chattering",
    "chattering_cost",
    "saturated_fraction",
)


def _total(values: list[float | None]) -> float | None:
    """The sum, or None when a term is None."""
    total = 0.0
    for v in values:
        if v is None:
            return None
        total += v
    return total


def objective_terms(
    traj, axes: Sequence[str], actuated: Sequence[str], limits: Mapping[str, float | None] | None = None
) -> dict:
    """Tracking cost, control effort and chattering of one run, each per unit time.

    Parameters
    ----------
    traj : Trajectory
        A :class:`auvctl.sim.trajectory.Trajectory`, or any object with ``t`` (n,), ``error``
        (= eta - ref) and ``tau_cmd``, each (n, 4), and ``tau_act`` when ``limits`` is given.
        A ``status`` attribute equal to ``"diverged"`` marks the run as diverged.
    axes : sequence of str
        The position axes to score (from :data:`auvctl.dofs.POSITIONS`), at least one.
    actuated : sequence of str
        The DOFs that carry a control input (from :data:`auvctl.dofs.DOFS`).
    limits : mapping, optional
        The scenario has actuator limits: DOF -> saturation ``max`` or None. Then chattering
        is that of the actuator output ``tau_act`` and ``saturated_fraction`` is reported;
        default None: no actuator limits, chattering of the command ``tau_cmd``.

    Returns
    -------
    dict
        With ``T = t[m-1] - t[0]`` over the ``m`` samples used and zero-order-held forces
        (samples ``0 .. m-2`` act):

        - ``tracking``: ``{axis: ISE / T}``, ISE the trapezoidal integral of ``e^2`` (as
          ``tracking_metrics``' ``ise``) [m^2; rad^2 for psi]; ``tracking_cost``: their sum;
        - ``effort``: ``{dof: sum_{k<m-1} tau_cmd[k]^2 dt_k / T}`` [N^2; (N m)^2 for yaw], the
          mean squared command; ``effort_cost``: their sum;
        - ``chattering``: ``{dof: sum_{k<m-2} |tau[k+1] - tau[k]| / T}`` [N/s; N m/s for yaw]
          of ``chattering_of`` (``"tau_act"`` with limits, else ``"tau_cmd"``);
          ``chattering_cost``: their sum;
        - ``saturated_fraction``: with limits, ``{dof: share of [t0, t_end) with |tau_act| >=
          (1 - 1e-9) max}`` (None for an input without ``max``); else None;
        - ``diverged``: True when ``status`` is ``"diverged"`` or a sample is not finite. The
          figures then cover the finite prefix (the samples before the first non-finite one):
          what the run did before it failed, a shorter ``T``. A tuner must treat a diverged
          run as infeasible, not compare its costs with complete runs';
        - ``n_samples`` (``m``), ``t_start``, ``t_end``, ``horizon`` (``T``), ``axes``,
          ``actuated`` (canonical order).

        Costs are None when fewer than two finite samples remain or a value is not finite.

    Raises
    ------
    ValueError
        On malformed arrays, unknown or repeated names, no axis, or a bad limit.
    """
    axes_ = check_names(axes, POSITIONS, "axis")
    if not axes_:
        raise ValueError("no axis to score: give at least one position axis")
    names = check_names(actuated, DOFS, "actuated DOF")
    maxes = None if limits is None else check_limits(limits, names)
    source = "tau_cmd" if maxes is None else "tau_act"
    t, dt, a = read_arrays(traj, ("error", "tau_cmd") if maxes is None else ("error", "tau_cmd", "tau_act"))
    diverged = getattr(traj, "status", None) == Status.DIVERGED

    cols = [DOF_INDEX[d] for d in names]
    E = as_rows(a["error"], [POSITION_INDEX[p] for p in axes_], name="obj.E")
    C = as_rows(a["tau_cmd"], cols, name="obj.C")
    X = C if maxes is None else as_rows(a["tau_act"], cols, name="obj.X")
    # every value finite <=> these sums are (one pass each; an overflow only costs the exact check)
    m = t.size
    if not all(np.isfinite(float(np.sum(v))) for v in (a["error"], C, X)):
        m = finite_prefix(t, [a["error"], C.T, X.T])
        diverged = diverged or m < t.size
    result: dict = {
        "diverged": bool(diverged),
        "n_samples": int(m),
        "t_start": float(t[0]),
        "t_end": float(t[m - 1]) if m else None,
        "horizon": None,
        "axes": axes_,
        "actuated": names,
        "chattering_of": source,
        "tracking": dict.fromkeys(axes_),
        "tracking_cost": None,
        "effort": dict.fromkeys(names),
        "effort_cost": None,
        "chattering": dict.fromkeys(names),
        "chattering_cost": None,
        "saturated_fraction": None if maxes is None else dict.fromkeys(names),
    }
    if m < 2:
        return result
    if m < t.size:
        t, dt, E, C, X = t[:m], dt[: m - 1], E[:, :m], C[:, :m], X[:, :m]
    T = float(t[-1] - t[0])
    result["horizon"] = T

    E2 = np.square(E, out=E)  # E is not needed after this
    tracking = finite_or_none(weighted_sums(E2, trapezoid_weights(dt)) / T)
    Ch = C[:, :-1]
    effort = finite_or_none(weighted_sums(np.square(Ch, out=scratch("obj.sq", Ch.shape)), dt) / T)
    chattering = finite_or_none(held_total_variation(X) / T)
    result.update(
        tracking=dict(zip(axes_, tracking)),
        tracking_cost=_total(tracking),
        effort=dict(zip(names, effort)),
        effort_cost=_total(effort),
        chattering=dict(zip(names, chattering)),
        chattering_cost=_total(chattering),
    )
    if maxes is not None:
        held = np.abs(X[:, :-1], out=scratch("obj.sq", Ch.shape))
        fractions: dict[str, float | None] = {}
        for i, d in enumerate(names):
            lim = maxes[d]
            if lim is None:
                fractions[d] = None
                continue
            at_limit = held[i : i + 1] >= (1.0 - SATURATION_RTOL) * lim
            fractions[d] = float(weighted_sums(at_limit, dt)[0]) / T
        result["saturated_fraction"] = fractions
    return result


__all__ = ["OBJECTIVE_KEYS", "objective_terms"]

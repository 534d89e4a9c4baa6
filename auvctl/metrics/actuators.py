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
from auvctl.metrics.rows import Held, as_rows, finite_or_none, weighted_sums

ACTUATOR_KEYS: tuple[str, ...] = ("max", "saturated_fraction", "clipped_fraction", "chattering", "energy")

# the arrays actuator_metrics reads
ACTUATOR_ARRAYS: tuple[str, ...] = ("tau_cmd", "tau_act", "tau", "nu")


class ActuatorStream:
    """The actuator figures of ``k`` inputs, fed a block at a time (see :class:`~auvctl.metrics.rows.Held`).

    Parameters
    ----------
    maxes : sequence of float or None
        Each input's saturation limit (> 0), or None.
    """

    def __init__(self, maxes: Sequence[float | None]):
        self.maxes = list(maxes)
        k = len(self.maxes)
        self.lim = np.array([np.inf if m is None else m for m in self.maxes], dtype=float)
        self.act = Held(k)
        self.sat_time, self.clip_time, self.energy = np.zeros(k), np.zeros(k), np.zeros(k)

    def add(self, dt: np.ndarray, cmd: Held, act: np.ndarray, applied: np.ndarray, vel: np.ndarray) -> None:
        """Take a block's rows (k, m + 1), the held sample before it first: the actuator output
        ``tau_act``, the applied force ``tau`` and the velocity ``nu`` of each input's DOF; ``cmd``
        holds the command's :class:`~auvctl.metrics.rows.Held` after this block."""
        self.act.add(dt, act)
        lim = self.lim[:, None]
        # share of the held intervals at the limit (within SATURATION_RTOL) ...
        self.sat_time += weighted_sums(self.act.abs >= (1.0 - SATURATION_RTOL) * lim, dt)
        # ... and beyond it: the command the saturation clips
        self.clip_time += weighted_sums(cmd.abs > lim, dt)
        power = np.multiply(applied[:, :-1], vel[:, :-1])  # tau_i nu_i [W]
        self.energy += weighted_sums(np.abs(power, out=power), dt)

    def result(self, T: float, cmd: Held) -> list[dict[str, float | None]]:
        """Per input the keys of :data:`ACTUATOR_KEYS` (``max`` as given) over the horizon ``T`` [s]."""
        bounded = np.isfinite(self.lim)  # a share of time over a non-finite run is undefined
        sat = np.where(bounded & ~np.isnan(self.act.max_abs), self.sat_time / T, np.nan)
        clip = np.where(bounded & ~np.isnan(cmd.max_abs), self.clip_time / T, np.nan)
        rows = zip(
            finite_or_none(sat), finite_or_none(clip), finite_or_none(self.act.tv / T), finite_or_none(self.energy)
        )
        return [
            {"max": m, "saturated_fraction": s, "clipped_fraction": c, "chattering": ch, "energy": e}
            for m, (s, c, ch, e) in zip(self.maxes, rows)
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
    cmd = Held(len(names))
    cmd.add(dt, as_rows(a["tau_cmd"], cols))
    stream = ActuatorStream([maxes[d] for d in names])
    stream.add(dt, cmd, *(as_rows(a[name], cols) for name in ("tau_act", "tau", "nu")))
    return dict(zip(names, stream.result(float(t[-1] - t[0]), cmd)))


__all__ = ["ACTUATOR_ARRAYS", "ACTUATOR_KEYS", "ActuatorStream", "actuator_metrics"]

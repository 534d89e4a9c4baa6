"""The metrics of a run, as ``run.json`` records them: the tracking metrics of docs/metrics.md, a
mission's path-following figures and the controller's own. :class:`RunMetrics` is fed each block
as the run computes it and holds no sample (:mod:`auvctl.metrics.stream`).
"""

from __future__ import annotations

from typing import Any

from auvctl.app.plan import Plan
from auvctl.sim.trajectory import Trajectory


class RunMetrics:
    """A run's tracking metrics (:class:`~auvctl.metrics.stream.TrackingStream`) and, for a mission,
    its path figures (:class:`~auvctl.metrics.paths.PathStream`, the leg read from the guidance's
    ``mission`` diagnostic), fed block by block."""

    def __init__(self, plan: Plan, band: float):
        from auvctl.metrics.paths import PathStream
        from auvctl.metrics.stream import TrackingStream

        self.tracking = TrackingStream(band, actuated=plan.split.actuated, limits=plan.limits)
        m = plan.scenario.mission
        self.path = None if m is None else PathStream(m.waypoints, m.switch_radius)

    def add(self, blk: Any) -> None:
        """Take the next block (a Block or a whole Trajectory)."""
        self.tracking.add(blk)
        if self.path is not None and "mission" in blk.info:
            self.path.add(blk.t, blk.eta, blk.nu, blk.tau_act, blk.info["mission"][:, 0])

    def result(self) -> dict[str, Any]:
        """:func:`auvctl.metrics.tracking_metrics` of every sample taken, with ``mission`` for a mission."""
        metrics = self.tracking.result()
        if self.path is not None:
            metrics["mission"] = self.path.result()
        return metrics


def compute_metrics(traj: Trajectory, plan: Plan, band: float, fed: RunMetrics | None = None) -> dict[str, Any] | None:
    """run.json's ``metrics`` over the samples recorded (None for one sample: no figure is defined on
    one instant): from ``fed``, the run's :class:`RunMetrics` fed every sample as it went (``traj``
    then needs only ``t`` and the controller's diagnostics), or else from ``traj``; with the
    controller's own figures (:meth:`~auvctl.controllers.base.Controller.run_metrics`)."""
    if len(traj.t) < 2:
        return None
    if fed is None:
        fed = RunMetrics(plan, band)
        fed.add(traj)
    return {**fed.result(), **plan.controller.run_metrics(traj.info)}  # a controller's own figures (an NMPC's solves)


__all__ = ["RunMetrics", "compute_metrics"]

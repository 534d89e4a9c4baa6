"""The metrics of a finished run, as ``run.json`` records them: the tracking metrics of
docs/metrics.md, a mission's path-following figures and the controller's own.
"""

from __future__ import annotations

from typing import Any

from auvctl.app.plan import Plan
from auvctl.sim.trajectory import Trajectory


def metrics_stream(plan: Plan, band: float) -> Any:
    """The run's tracking metrics, fed each block as computed (:class:`~auvctl.metrics.stream.TrackingStream`)."""
    from auvctl.metrics.stream import TrackingStream

    return TrackingStream(band, actuated=plan.split.actuated, limits=plan.limits)


def compute_metrics(traj: Trajectory, plan: Plan, band: float, stream: Any = None) -> dict[str, Any] | None:
    """run.json's ``metrics`` over the samples recorded (None for one sample: no figure is defined on
    one instant): :func:`auvctl.metrics.tracking_metrics` from ``stream`` (the run's
    :class:`~auvctl.metrics.stream.TrackingStream`, fed every sample as it went; then ``traj`` needs
    only ``t``, a mission's arrays and the controller's diagnostics) or else from ``traj``, with a
    mission's path figures and the controller's own (:meth:`~auvctl.controllers.base.Controller.run_metrics`)."""
    from auvctl.metrics import tracking_metrics

    if len(traj.t) < 2:
        return None
    if stream is not None:
        metrics = stream.result()
    else:
        metrics = tracking_metrics(traj, band=band, actuated=plan.split.actuated, limits=plan.limits)
    mission = mission_metrics(traj, plan)
    if mission is not None:
        metrics["mission"] = mission
    return {**metrics, **plan.controller.run_metrics(traj.info)}  # a controller's own figures (an NMPC's solves)


def mission_metrics(traj: Trajectory, plan: Plan) -> dict[str, Any] | None:
    """The path-following figures of a mission's run (docs/metrics.md, section 6,
    :func:`auvctl.metrics.paths.path_metrics`; ``traj.info["mission"]`` carries the leg); None without one."""
    m = plan.scenario.mission
    if m is None or "mission" not in traj.info:
        return None
    from auvctl.metrics.paths import path_metrics

    leg = traj.info["mission"][:, 0]
    return path_metrics(traj.t, traj.eta, traj.nu, traj.tau_act, leg, m.waypoints, m.switch_radius)


__all__ = ["compute_metrics", "metrics_stream", "mission_metrics"]

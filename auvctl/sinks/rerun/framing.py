"""Where the 3D view's camera looks from, computed without rerun (in the run's own process).

The camera frames the reference path and the initial position of the resolved scenario, so a
file opens with the whole scene in view.
"""

from __future__ import annotations

import numpy as np


def eye_numbers(points: np.ndarray) -> tuple[list[float], list[float]]:
    """Camera position and target (world frame) framing ``points`` (n, 3): their centre, from
    above and aside, at least a few hull lengths away."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    size = max(float(np.max(hi - lo)), 4.0)
    position = centre + size * np.array([0.9, -1.3, 0.8])
    return position.tolist(), centre.tolist()


def scenario_points(scenario: dict, samples: int = 200) -> np.ndarray:
    """The reference path and the initial position of a resolved scenario (n, 3)."""
    try:
        from auvctl.scenario.models import Scenario
        from auvctl.sim.trajectory import CHANNELS

        sc = Scenario.model_validate(scenario)
    except Exception:  # a scenario of a test or of an older version: frame the origin
        return np.zeros((1, 3))
    t = np.linspace(0.0, sc.duration, samples)
    ref = np.column_stack([sc.reference_signal(a).evaluate(t) for a in CHANNELS["ref"].labels[:3]])
    start = np.array([[sc.initial.x, sc.initial.y, sc.initial.z]])
    return np.vstack([ref, start])

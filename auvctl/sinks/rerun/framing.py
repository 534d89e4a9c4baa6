"""Where the 3D view's camera looks from, computed without rerun (in the run's own process).

The camera frames the points the app hands the sinks in :attr:`~auvctl.sinks.base.RunMeta.frame_points`
(the reference path and the initial position), so a file opens with the whole scene in view.
"""

from __future__ import annotations

import numpy as np


def eye_numbers(points: np.ndarray) -> tuple[list[float], list[float]]:
    """Camera position and target (world frame) framing ``points`` (n, 3): their centre, from
    above and aside, at least a few hull lengths away.

    Parameters
    ----------
    points : numpy.ndarray
        World ``x, y, z`` [m], reshaped to ``(n, 3)``; non-finite rows are ignored, none left:
        the origin.

    Returns
    -------
    position, target : list of float
        The camera's position and the point it looks at (the points' bounding-box centre) [m];
        the camera sits ``size * (0.9, -1.3, 0.8)`` from it, ``size`` the box's largest side
        (at least 4 m).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    size = max(float(np.max(hi - lo)), 4.0)
    position = centre + size * np.array([0.9, -1.3, 0.8])
    return position.tolist(), centre.tolist()

"""Metrics: pure functions over response data and trajectories.

Definitions, with formulas and sources, are in ``docs/metrics.md``. Nothing here imports the
simulation (compiled code) or the app layer: the inputs are plain arrays.

- :func:`step_info`: MATLAB ``stepinfo`` figures with an explicit initial value, equal to
  python-control's ``control.step_info`` when ``y_init = 0``.
- :func:`tracking_metrics`: per-DOF tracking figures, 3D error, control effort and (with
  actuator limits) actuator figures of one run.
- :func:`actuator_metrics`: saturation, chattering and mechanical energy per actuated input.
- :func:`objective_terms`: scalar costs for tuning (tracking, effort, chattering).
- :data:`DEFAULT_BAND`: the one settling band default (2 %) every caller uses.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from auvctl.metrics.defaults import DEFAULT_ABS_FLOOR, DEFAULT_ACTUATED, DEFAULT_BAND, SATURATION_RTOL

if TYPE_CHECKING:
    from auvctl.metrics.actuators import ACTUATOR_KEYS, actuator_metrics
    from auvctl.metrics.objectives import OBJECTIVE_KEYS, objective_terms
    from auvctl.metrics.stepinfo import STEP_INFO_KEYS, step_info
    from auvctl.metrics.tracking import (
        CONTROL_KEYS,
        DOF_METRIC_KEYS,
        SERIES_KEYS,
        average_abs_error,
        error_settling_time,
        position_error_3d,
        tracking_metrics,
    )

# The functions are imported on first use (PEP 562), so that a command that needs only the
# defaults (every command's --band option, `auvctl --help`) does not import numpy for them.
_LAZY = {
    "ACTUATOR_KEYS": "actuators",
    "actuator_metrics": "actuators",
    "OBJECTIVE_KEYS": "objectives",
    "objective_terms": "objectives",
    "STEP_INFO_KEYS": "stepinfo",
    "step_info": "stepinfo",
    "CONTROL_KEYS": "tracking",
    "DOF_METRIC_KEYS": "tracking",
    "SERIES_KEYS": "tracking",
    "average_abs_error": "tracking",
    "error_settling_time": "tracking",
    "position_error_3d": "tracking",
    "tracking_metrics": "tracking",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f"auvctl.metrics.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'auvctl.metrics' has no attribute {name!r}")


__all__ = [
    "ACTUATOR_KEYS",
    "CONTROL_KEYS",
    "DEFAULT_ABS_FLOOR",
    "DEFAULT_ACTUATED",
    "DEFAULT_BAND",
    "DOF_METRIC_KEYS",
    "OBJECTIVE_KEYS",
    "SATURATION_RTOL",
    "SERIES_KEYS",
    "STEP_INFO_KEYS",
    "actuator_metrics",
    "average_abs_error",
    "error_settling_time",
    "objective_terms",
    "position_error_3d",
    "step_info",
    "tracking_metrics",
]

"""The metrics' defaults, defined once: every caller (run, compare, sweep, report) takes them here.

Each value is explained where it stands and in ``docs/metrics.md``.
"""

from __future__ import annotations

# Relative settling band: |e| must stay below band |e(t0)| (with the floor below). 2 % is
# MATLAB's stepinfo default (SettlingTimeThreshold = 0.02) and python-control's; the paper's
# "deviation of less than 5 %" (Section 4) is band = 0.05, which a caller passes explicitly.
DEFAULT_BAND: float = 0.02

# Absolute floor of the settling band, per position DOF, in the DOF's unit (m, m, m, rad).
# Used when band * |e(t0)| is smaller, e.g. for a reference that starts on target (e(t0) = 0).
# 1 cm and 0.01 rad (0.57 deg) are below the paper's plotted resolution and well above
# integration round-off.
DEFAULT_ABS_FLOOR: dict[str, float] = {"x": 0.01, "y": 0.01, "z": 0.01, "psi": 0.01}

# The paper's reading A (case1/case2): surge and sway carry the two control inputs.
DEFAULT_ACTUATED: tuple[str, ...] = ("surge", "sway")

# An input counts as saturated when |tau_act| >= (1 - SATURATION_RTOL) max. Without a lag the
# simulation clips the output to max exactly; a rate-limited value (previous + rate dt) can land
# on max up to round-off (~1e-16 relative), which 1e-9 absorbs while staying far below any
# physical margin. With a lag the output approaches max only asymptotically (docs/metrics.md).
SATURATION_RTOL: float = 1e-9

__all__ = ["DEFAULT_ABS_FLOOR", "DEFAULT_ACTUATED", "DEFAULT_BAND", "SATURATION_RTOL"]

"""A chunk of logged samples as named columns: what every message template and CDR layout reads.

Column names are ``<array>.<label>`` with the arrays and labels of
:data:`auvctl.sim.trajectory.CHANNELS` (``eta.x``, ``tau_act.surge``, ``current.y``), plus
``t`` [s], ``step`` (k), ``sec``/``nsec`` (the log time split), ``q.z``/``q.w`` (the yaw
quaternion of psi), ``info.<name>.<label>`` (the controller's diagnostics) and the current's
arrow ``arrow.qz``/``arrow.qw`` (its heading as a yaw quaternion), ``arrow.shaft``/``arrow.head``
[m] (its length split 4:1, ``CURRENT_ARROW_SECONDS`` of the current's displacement).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from auvctl.sim.trajectory import CHANNELS
from auvctl.sinks.base import CURRENT_ARROW_SECONDS, LOGGED, time_ns, yaw_quaternion

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Block

InfoKeys = list[tuple[str, tuple[str, ...]]]


def sample_columns(block: Block, rows: slice, info_keys: InfoKeys) -> dict[str, np.ndarray]:
    """The columns of ``block``'s samples ``rows`` (see the module docstring).

    Parameters
    ----------
    block : Block
        The block the samples come from.
    rows : slice
        Block-local rows to take (the sink's decimation, :func:`~auvctl.sinks.base.decimation`).
    info_keys : list of (str, tuple of str)
        The diagnostics to include, ``(name, labels)`` in file order (fixed at the first block).
        A diagnostic missing from ``block.info``, or a label past its width, is all NaN.

    Returns
    -------
    dict of str to numpy.ndarray
        Column name -> values, each of shape ``(m,)`` with ``m`` the number of rows taken; the
        array columns may be views into the block's arrays, not copies.
    """
    t = np.asarray(block.t[rows], dtype=np.float64)
    ns = time_ns(t)
    cols: dict[str, np.ndarray] = {
        "t": t,
        "step": block.start + np.arange(*rows.indices(len(block)), dtype=np.int64),
        "sec": ns // 1_000_000_000,
        "nsec": ns % 1_000_000_000,
    }
    for name in LOGGED:
        arr = getattr(block, name)
        for j, label in enumerate(CHANNELS[name].labels):
            cols[f"{name}.{label}"] = arr[rows, j]
    q = yaw_quaternion(block.eta[rows, 3])
    cols["q.z"], cols["q.w"] = q[:, 2], q[:, 3]
    cur = np.asarray(block.current[rows], dtype=np.float64)
    heading = yaw_quaternion(np.arctan2(cur[:, 1], cur[:, 0]))
    length = np.hypot(cur[:, 0], cur[:, 1]) * CURRENT_ARROW_SECONDS
    cols["arrow.qz"], cols["arrow.qw"] = heading[:, 2], heading[:, 3]
    cols["arrow.shaft"], cols["arrow.head"] = 0.8 * length, 0.2 * length
    for name, labels in info_keys:
        arr = block.info.get(name)
        if arr is None:
            for lab in labels:
                cols[f"info.{name}.{lab}"] = np.full(t.size, np.nan)
            continue
        arr = np.asarray(arr, dtype=np.float64).reshape(len(block), -1)[rows]
        for j, lab in enumerate(labels):
            cols[f"info.{name}.{lab}"] = arr[:, j] if j < arr.shape[1] else np.full(t.size, np.nan)
    return cols

"""What every log sink shares: the run's identity, the sink protocol and small helpers.

A sink receives a run in three calls: ``open(meta)`` once, ``write(block)`` for each block of
samples while the simulation runs, and ``close(status, message)`` once at the end. ``close`` is
always called (also after an error), is idempotent and leaves a valid file.

Decimation: a sink built with ``log_every=N`` keeps the samples whose global index
``block.start + i`` is a multiple of ``N`` (so sample 0 is always kept).

Axis convention (the paper's): world frame ``x, y, z`` right-handed with ``z`` up (``z = -10`` is
10 m below the surface), heading ``psi`` about ``+z``. The vehicle's body frame ``base_link`` sits
at ``(x, y, z)`` rotated by ``psi`` about ``z``: quaternion ``(0, 0, sin(psi/2), cos(psi/2))``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Block

# Hull drawn in both viewers: a box of this size [m] (length along body x, width, height),
# centred on the vehicle's origin. Only a picture: the model's geometry does not depend on it.
HULL_SIZE: tuple[float, float, float] = (1.6, 0.5, 0.4)

# Path points kept for the 3D path drawings (sim-time spacing [s]): a point every 0.1 s draws the
# paths of the paper's cases (speeds below 1 m/s) smoothly at a tenth of the samples' size.
SCENE_PATH_SPACING = 0.1
# At most this many points per path in a whole-path drawing (MCAP's /scene/whole_path): past it
# the spacing doubles, so one message stays below about 1 MB of JSON however long the run.
WHOLE_PATH_POINTS = 10_000
# The current's arrow in the 3D views is the distance the water moves in this time [s]
# (0.2 m/s -> 2 m): long enough to see beside the 1.6 m hull.
CURRENT_ARROW_SECONDS = 10.0

# The force channels of the actuator chain, by the name the files give them (docs/logs.md):
# the controller's command, the actuator output, the disturbance, the applied force.
CONTROL_KINDS: dict[str, str] = {
    "commanded": "tau_cmd",
    "actuator": "tau_act",
    "disturbance": "tau_dist",
    "applied": "tau",
}
# The arrays every sink writes (names, labels and units in auvctl.sim.trajectory.CHANNELS).
LOGGED = ("eta", "nu", "ref", "error", *CONTROL_KINDS.values(), "current")


WORLD_FRAME = "world"
BODY_FRAME = "base_link"


@dataclass
class RunMeta:
    """The identity of a run, given to every sink at ``open``.

    Attributes
    ----------
    run_id : str
        The run's unique name, e.g. ``"case1-hsmc-20261213T010203Z"``: the recording id and file
        metadata of both log files.
    scenario_name : str
        The scenario's ``name``.
    controller : str
        The controller's registry name (``hsmc``, ...).
    dt : float
        The simulation step [s].
    actuated : tuple of str
        Names of the actuated DOFs, e.g. ``("surge", "sway")``.
    scenario : dict
        The fully resolved scenario, JSON-serialisable (stored as file metadata).
    software : dict of str to str
        Package name -> version, for the file's provenance.
    info_labels : dict of str to tuple of str
        The controller's diagnostics: name -> column labels (``Block.info[name]`` has shape
        ``(len, k)`` with ``k = len(labels)``).
    frame_points : tuple of (float, float, float)
        Points the whole run should be framed on before any sample (the reference path and the
        start, ``(n, 3)`` world ``x, y, z`` [m]): what a viewer's camera is set up to show; empty:
        the origin.
    """

    run_id: str  # e.g. "case1-hsmc-20261213T010203Z"
    scenario_name: str
    controller: str
    dt: float
    actuated: tuple[str, ...]  # DOF names, e.g. ("surge", "sway")
    scenario: dict  # fully resolved scenario, JSON-serialisable
    software: dict[str, str] = field(default_factory=dict)  # versions
    # controller diagnostics: name -> column labels (Block.info[name] has shape (len, k))
    info_labels: dict[str, tuple[str, ...]] = field(default_factory=dict)
    # points the whole run should be framed on before any sample (the reference path and the
    # start, (n, 3) world x, y, z): what a viewer's camera is set up to show; empty: the origin
    frame_points: tuple[tuple[float, float, float], ...] = ()


@runtime_checkable
class Sink(Protocol):
    """A log file writer fed while the simulation runs.

    ``warnings`` holds what went wrong without stopping the file (a live viewer that could not be
    reached, ...), each said once, for the run's manifest.
    """

    @property
    def warnings(self) -> list[str]:
        """What went wrong without stopping the file, each said once."""
        ...

    def open(self, meta: RunMeta) -> None:
        """Create the file (before any block).

        Parameters
        ----------
        meta : RunMeta
            The run's identity, written into the file's header and metadata.
        """
        ...

    def write(self, block: Block) -> None:
        """Write one block's logged samples. A sink copies what it keeps: the block's arrays may
        be overwritten by the next block once this returns (``Simulation.blocks(reuse=True)``).

        Parameters
        ----------
        block : Block
            The next contiguous samples of the run (``block.start`` follows the previous block's
            last sample); only the samples kept by the sink's ``log_every`` are written.
        """
        ...

    def close(self, status: str, message: str = "") -> None:
        """Finish the file (always called, idempotent, leaves a valid file).

        Parameters
        ----------
        status : str
            How the run ended (a :class:`~auvctl.vocab.Status` value: ``ok``, ``diverged``,
            ``interrupted``, ``error``, ``invalid``), recorded in the file.
        message : str
            A human-readable reason to go with ``status`` (empty when there is none).
        """
        ...


def decimation(start: int, n: int, log_every: int) -> slice:
    """The samples of a block (``start .. start + n - 1``) kept by ``log_every``, as a slice.

    Parameters
    ----------
    start : int
        Global index of the block's first sample.
    n : int
        Number of samples in the block.
    log_every : int
        Keep the samples whose global index is a multiple of this (>= 1).

    Returns
    -------
    slice
        Block-local rows ``first, first + log_every, ... < n``; empty when no sample of the block
        is kept.

    Raises
    ------
    ValueError
        ``log_every`` below 1.
    """
    if log_every < 1:
        raise ValueError(f"log_every must be >= 1, got {log_every}")
    first = (-start) % log_every
    return slice(first, n, log_every)


def kept_indices(start: int, n: int, log_every: int) -> np.ndarray:
    """Global indices of the samples of a block kept by ``log_every``.

    Parameters
    ----------
    start : int
        Global index of the block's first sample.
    n : int
        Number of samples in the block.
    log_every : int
        Keep the samples whose global index is a multiple of this (>= 1).

    Returns
    -------
    numpy.ndarray
        The kept global sample indices, int64 of shape ``(m,)``: the rows of :func:`decimation`
        plus ``start``.

    Raises
    ------
    ValueError
        ``log_every`` below 1.
    """
    s = decimation(start, n, log_every)
    return np.arange(start + s.start, start + n, log_every, dtype=np.int64)


def time_ns(t: np.ndarray) -> np.ndarray:
    """Sim time [s] to integer nanoseconds, rounded (the MCAP log time and Rerun's sim_time).

    Parameters
    ----------
    t : numpy.ndarray
        Sim times [s], any shape.

    Returns
    -------
    numpy.ndarray
        ``round(t * 1e9)`` [ns] as int64, the shape of ``t``.
    """
    return np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def yaw_quaternion(psi: np.ndarray) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of a rotation by ``psi`` [rad] about ``+z``; shape (n, 4).

    Parameters
    ----------
    psi : numpy.ndarray
        Headings [rad], shape ``(n,)``.

    Returns
    -------
    numpy.ndarray
        ``(0, 0, sin(psi/2), cos(psi/2))`` per row, float64 of shape ``(n, 4)``.
    """
    psi = np.asarray(psi, dtype=np.float64)
    q = np.zeros((psi.shape[0], 4))
    q[:, 2] = np.sin(0.5 * psi)
    q[:, 3] = np.cos(0.5 * psi)
    return q


def info_columns(meta_labels: dict[str, tuple[str, ...]], info: dict[str, np.ndarray]) -> dict[str, tuple[str, ...]]:
    """Column labels of each info array, from ``meta.info_labels`` or ``"0", "1", ...``.

    Parameters
    ----------
    meta_labels : dict of str to tuple of str
        Diagnostic name -> column labels, as in :attr:`RunMeta.info_labels`.
    info : dict of str to numpy.ndarray
        Diagnostic name -> its array, shape ``(n,)`` (one column) or ``(n, k)``.

    Returns
    -------
    dict of str to tuple of str
        For each array of ``info``: its labels from ``meta_labels`` when there are exactly ``k``
        of them, else ``"0" .. "k-1"``.
    """
    out: dict[str, tuple[str, ...]] = {}
    for name, arr in info.items():
        k = 1 if np.ndim(arr) == 1 else int(np.shape(arr)[1])
        labels = tuple(meta_labels.get(name, ()))
        out[name] = labels if len(labels) == k else tuple(str(i) for i in range(k))
    return out


def check_block(block: Block) -> None:
    """Raise ValueError unless every logged array of ``block`` has ``len(block.t)`` rows of its
    channel's width (checked before anything of the block is written).

    Parameters
    ----------
    block : Block
        The block to check: each array of :data:`LOGGED` must have shape ``(len(block.t), k)``
        with ``k`` its channel's label count, each ``info`` array ``len(block.t)`` rows.

    Raises
    ------
    ValueError
        An array of the wrong shape (the message names it).
    """
    n = len(block.t)
    from auvctl.sim.trajectory import CHANNELS

    for name in LOGGED:
        shape, k = np.shape(getattr(block, name)), len(CHANNELS[name].labels)
        if shape != (n, k):
            raise ValueError(f"block {name} has shape {shape}, expected ({n}, {k})")
    for name, arr in block.info.items():
        if np.shape(arr)[:1] != (n,):
            raise ValueError(f"block info[{name!r}] has shape {np.shape(arr)}, expected ({n}, k)")

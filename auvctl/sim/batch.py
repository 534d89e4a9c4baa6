"""Many runs at once: each a :class:`~auvctl.sim.engine.Simulation`, spread over threads.

The compiled loop releases Python's GIL, so runs advance in parallel on as many threads as the
process may use; what remains in Python per run (building its inputs, joining its blocks,
measuring it) is small beside the loop. Every run goes through the same loop as a single run:
a batch gives, run for run, the numbers single runs give.

Each run can be measured where it ran (``reduce``: a function of the trajectory returning a
row of numbers) so a sweep of thousands of runs keeps rows, not trajectories.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvctl.sim.engine import WHOLE_RUN_SAMPLES, Simulation
from auvctl.sim.spec import RunSpec
from auvctl.sim.trajectory import Trajectory
from auvctl.vocab import Engine, Status


@dataclass
class BatchResult:
    """Per-run outcome of :func:`simulate_batch`, in the order of the specs given.

    Error figures are over the samples recorded (``samples[i]`` of them), of ``eta - eta_d``
    per position DOF (columns x, y, z, psi): ``final_abs_error`` at the last sample,
    ``max_abs_error``, ``rms_error`` = sqrt(mean(e^2)). ``final_state`` is the true state at the
    last sample. ``rows`` holds what ``reduce`` returned for each run, ``trajectories`` the
    whole runs when kept.

    Below, n is the number of runs.

    Attributes
    ----------
    status : list of Status
        How each run ended (``ok`` or ``diverged``).
    message : list of str
        Why each run stopped early ("" when it reached the horizon).
    t_end : numpy.ndarray
        Time of each run's last sample recorded [s], shape (n,).
    samples : numpy.ndarray
        Samples recorded per run, int64, shape (n,).
    final_state : numpy.ndarray
        True state [x, y, z, psi, u, v, w, r] at each run's last sample, shape (n, 8).
    final_abs_error : numpy.ndarray
        |eta - eta_d| at the last sample [m, m, m, rad], shape (n, 4).
    max_abs_error : numpy.ndarray
        max over the samples of |eta - eta_d| [m, m, m, rad], shape (n, 4).
    rms_error : numpy.ndarray
        sqrt(mean((eta - eta_d)^2)) over the samples [m, m, m, rad], shape (n, 4).
    rows : list of dict or None
        What ``reduce`` returned for each run; None without ``reduce``.
    trajectories : list of Trajectory or None
        Every run's whole trajectory when kept (``keep_trajectories``), else None.
    wall_time_s : float
        Wall-clock time of the whole batch, compilation included [s].
    info : dict of str to object
        About the batch: ``threads``, the number of threads used.
    """

    status: list[Status]
    message: list[str]
    t_end: np.ndarray
    samples: np.ndarray
    final_state: np.ndarray
    final_abs_error: np.ndarray
    max_abs_error: np.ndarray
    rms_error: np.ndarray
    rows: list[dict[str, Any]] | None = None
    trajectories: list[Trajectory] | None = None
    wall_time_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.status)


def cpu_count() -> int:
    """Threads a batch uses by default: ``$AUVCTL_THREADS``, else the CPUs this process may use."""
    env = os.environ.get("AUVCTL_THREADS")
    if env:
        return max(1, int(env))
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def simulate_batch(
    specs: Sequence[RunSpec],
    engine: Engine = Engine.AUTO,
    threads: int | None = None,
    keep_trajectories: bool = False,
    reduce: Callable[[Trajectory], dict[str, Any]] | None = None,
) -> BatchResult:
    """Run every spec (see the module docstring).

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs, in the order of the result's entries.
    engine : Engine
        Where each law runs.
    threads : int, optional
        Threads to run on (at most one per run). Default: :func:`cpu_count`.
    keep_trajectories : bool
        Also return every run's whole :class:`~auvctl.sim.trajectory.Trajectory` (memory: about
        0.2 kB per sample and run).
    reduce : callable, optional
        Applied to each run's trajectory on its thread; its results are ``rows``. It must be
        thread-safe.

    Returns
    -------
    BatchResult
        One entry per spec, in order.

    Raises
    ------
    LawError
        ``engine`` is ``COMPILED`` and numba cannot compile a law (before any run starts).
    Exception
        Whatever a run raised (a law on the Python path, ``reduce``) propagates; no result is
        returned.
    """
    t0 = time.perf_counter()
    threads = max(1, min(threads or cpu_count(), len(specs) or 1))
    n = len(specs)
    status: list[Status] = [Status.RUNNING] * n
    message = [""] * n
    t_end, samples = np.zeros(n), np.zeros(n, dtype=np.int64)
    final_state = np.zeros((n, 8))
    final_e, max_e, rms_e = np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 4))
    rows: list[dict[str, Any]] = [{} for _ in range(n)]
    trajectories: list[Trajectory | None] = [None] * n

    # compile (or load) each law once, here, before the threads start
    sims = [Simulation(sp, engine) for sp in specs]

    def one(i: int) -> None:
        traj = sims[i].run()
        sims[i] = None  # type: ignore[call-overload]  # free the run as soon as it is measured
        status[i], message[i], t_end[i], samples[i] = traj.status, traj.message, traj.t_end, len(traj.t)
        final_state[i, :4], final_state[i, 4:] = traj.eta[-1], traj.nu[-1]
        e = np.abs(traj.error)
        final_e[i], max_e[i] = e[-1], e.max(axis=0)
        rms_e[i] = np.sqrt(np.mean(traj.error**2, axis=0))
        if reduce is not None:
            rows[i] = reduce(traj)
        if keep_trajectories:
            trajectories[i] = traj

    if threads == 1:
        for i in range(n):
            one(i)
    else:
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(one, range(n)))
    return BatchResult(
        status,
        message,
        t_end,
        samples,
        final_state,
        final_e,
        max_e,
        rms_e,
        rows if reduce is not None else None,
        trajectories if keep_trajectories else None,  # type: ignore[arg-type]
        time.perf_counter() - t0,
        {"threads": threads},
    )


__all__ = ["WHOLE_RUN_SAMPLES", "BatchResult", "cpu_count", "simulate_batch"]

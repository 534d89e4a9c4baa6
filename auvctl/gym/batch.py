"""A batch of N environments of a task: their state, their random inputs, and the compiled step on threads.

:class:`EnvBatch` holds the state of N environments of a :class:`~auvctl.gym.task.Task` and steps
them with the compiled :func:`auvctl.gym.kernel.step_batch`, a chunk of environments per thread.
The single environment is a batch of one, so the vector environment's environment i and a single
environment reset with the same seed give the same numbers.

**Seeds.** Each environment has a generator (Gymnasium's ``np_random``); every reset draws from it
one integer, the seed of that episode's measurement noise and ocean current (the scenario's
``noise.seed`` in a run: :func:`auvctl.app.plan.run_spec`), so ``reset(seed=s)`` reproduces an
episode and the following unseeded resets.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba
import numpy as np
from numba import types

from auvctl.gym import kernel
from auvctl.gym.task import Task
from auvctl.sim import channels
from auvctl.sim.batch import cpu_count
from auvctl.sim.compiled import typeof
from auvctl.sim.inputs import InputStream

MIN_PER_THREAD = 64  # environments per thread at least: fewer are stepped on the caller's thread


class EnvBatch:
    """N environments of a task: their state, their random inputs, and the compiled step.

    Parameters
    ----------
    task : Task
        The task.
    n : int
        Number of environments.

    Attributes
    ----------
    reset_flags : numpy.ndarray
        (n,) bool: the environments the next :meth:`step` resets (their episode ended).
    k : numpy.ndarray
        (n,) int64: each environment's plant sample (t = k dt).
    """

    def __init__(self, task: Task, n: int):
        self.task, self.n = task, n
        n_parts = len(task.spec.part_list)
        self.eta, self.nu = np.zeros((n, 4)), np.zeros((n, 4))
        self.tau_act, self.tau_lim = np.zeros((n, 4)), np.zeros((n, 4))
        self.s = np.zeros((n, n_parts))
        self.k, self.steps = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self.base = np.zeros(n, dtype=np.int64)
        self.reset_flags = np.ones(n, dtype=bool)
        W = task.window
        self.R = np.zeros((n, W + 1, kernel.RANDOM)) if task.random else np.zeros((1, 1, kernel.RANDOM))
        self.streams: list[InputStream | None] = [None] * n
        threads = max(1, min(n // MIN_PER_THREAD, cpu_count()))
        self._cuts = [n * c // threads for c in range(threads + 1)]
        self._pool = ThreadPoolExecutor(threads - 1, thread_name_prefix="auvctl-gym") if threads > 1 else None
        self._dim = len(task.consts.low)
        self._entry: Any = None

    def _compile(self, args: tuple) -> Any:
        """The kernel compiled (or loaded from numba's cache) for these arguments' types, called without
        numba's per-call type dispatch (its cost on nested named tuples is tens of microseconds)."""
        sig = (*(typeof(v) if isinstance(v, tuple) else numba.typeof(v) for v in args), types.int64, types.int64)
        kernel.step_batch.compile(sig)
        self._entry = kernel.step_batch.overloads[sig].entry_point
        return self._entry

    def close(self) -> None:
        """Stop the batch's threads (idempotent)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def restart(self, i: int, rng: np.random.Generator) -> None:
        """Flag environment i for a reset, with the next episode's seed drawn from ``rng``.

        Parameters
        ----------
        i : int
            The environment.
        rng : numpy.random.Generator
            Its generator (one integer is drawn).
        """
        seed = int(rng.integers(0, 2**63 - 1))
        self.reset_flags[i] = True
        if not self.task.random:
            return
        sp = self.task.spec
        spec = dataclasses.replace(
            sp,
            noise=dataclasses.replace(sp.noise, seed=seed) if sp.noise is not None else None,
            current=dataclasses.replace(sp.current, seed=seed) if sp.current is not None else None,
        )
        self.streams[i] = InputStream(spec)
        self.base[i] = 0
        self._fill(i, 0, 0, self.task.window + 1)

    def _fill(self, i: int, at: int, k0: int, count: int) -> None:
        """Columns at .. at + count - 1 of environment i's window: its random inputs at samples k0 ..."""
        stream = self.streams[i]
        assert stream is not None
        U = stream.block(k0, count)
        self.R[i, at : at + count, kernel.RND_NOISE : kernel.RND_NOISE + 8] = U[channels.NOISE : channels.NOISE + 8].T
        self.R[i, at : at + count, kernel.RND_CURRENT : kernel.RND_CURRENT + 2] = U[
            channels.CURRENT : channels.CURRENT + 2
        ].T

    def _advance_windows(self) -> None:
        """Move every window that its environment has used up (the next sample is its last column)."""
        W = self.task.window
        for i in np.flatnonzero((self.k - self.base == W) & ~self.reset_flags).tolist():
            self.R[i, 0] = self.R[i, W]
            self.base[i] += W
            self._fill(i, 1, int(self.base[i]) + 1, W)

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One control period of every environment (flagged ones reset instead, their action ignored).

        Parameters
        ----------
        actions : numpy.ndarray
            (n, action_dim), finite.

        Returns
        -------
        obs, reward, terminated, truncated : numpy.ndarray
            New arrays: (n, obs_dim) float64, (n,) float64, (n,) bool, (n,) bool.
        """
        t = self.task
        sp = t.spec
        obs, rew = np.empty((self.n, self._dim)), np.empty(self.n)
        term, trunc = np.empty(self.n, dtype=bool), np.empty(self.n, dtype=bool)
        args = (sp.plant, sp.actuators, sp.parts, sp.limits, t.consts, t.signals, self.R, self.base, self.eta,
                self.nu, self.tau_act, self.tau_lim, self.s, self.k, self.steps, self.reset_flags, actions, obs, rew,
                term, trunc)  # fmt: skip
        run = self._entry if self._entry is not None else self._compile(args)
        if self._pool is None:
            run(*args, 0, self.n)
        else:  # the first chunk on this thread, the others on the pool's
            cuts = self._cuts
            others = [self._pool.submit(run, *args, cuts[c], cuts[c + 1]) for c in range(1, len(cuts) - 1)]
            run(*args, cuts[0], cuts[1])
            for f in others:
                f.result()
        if t.random:
            self._advance_windows()
        return obs, rew, term, trunc


def check_actions(actions: Any, shape: tuple[int, ...]) -> np.ndarray:
    """The actions as a C-contiguous float64 array of ``shape``; finite, else a ValueError.

    Parameters
    ----------
    actions : array_like
        What the caller passed.
    shape : tuple of int
        (n, action_dim).

    Returns
    -------
    numpy.ndarray
    """
    a = np.ascontiguousarray(actions, dtype=np.float64)
    if not a.flags.writeable:  # the compiled step is typed for writable arrays
        a = a.copy()
    if shape[0] == 1 and a.shape == shape[1:]:
        a = a.reshape(shape)
    if a.shape != shape or not np.all(np.isfinite(a)):
        what = "non-finite entries" if a.shape == shape else f"shape {np.shape(actions)}"
        raise ValueError(
            f"auvctl.gym: an action must be finite, of shape {shape[1:] if shape[0] == 1 else shape}; got {what}"
        )
    return a


__all__ = ["EnvBatch", "check_actions"]

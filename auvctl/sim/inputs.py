"""The exogenous inputs of a run, block by block: references, forces, noise, current.

Signals are analytic functions of time, evaluated on each block's times with their first two
derivatives. Noise and a Gauss-Markov current are random streams drawn block after block from
generators seeded once per run, so a run is the same whatever its block size: numpy's
``Generator`` gives the same numbers drawn in one call or in pieces.

The current (Fossen 2021, Section 10.3 and the first-order Gauss-Markov process of its chapter
on environmental forces) has a fixed direction beta in the world frame and a speed V:

- ``constant``: V = ``speed``;
- ``gauss-markov``: the deviation x = V - ``speed`` follows x_dot + mu x = w, w white with
  standard deviation ``sigma``, integrated by Euler's method on the time grid as Fossen does,
  x[k+1] = x[k] + dt (w[k] - mu x[k]); V is kept within [``speed_min``, ``speed_max``] (the
  clamp acts on the state). Applied to the deviation, the process fluctuates around the
  scenario's ``speed`` instead of decaying to 0 (mu = 0 is Fossen's random walk from ``speed``).

The current's generator is its own, seeded from the noise seed and a fixed tag, so adding a
current never changes a run's measurement noise.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

import numpy as np

from auvctl.sim import channels
from auvctl.sim.spec import CurrentSpec, RunSpec

CURRENT_STREAM = 0x63757272  # "curr": the current's generator is default_rng([seed, CURRENT_STREAM])


def times(k0: int, n: int, dt: float) -> np.ndarray:
    """t_k = k dt for k = k0 .. k0 + n - 1 (each a product, so blocks agree with the whole run).

    Parameters
    ----------
    k0 : int
        Index of the first sample.
    n : int
        Number of samples.
    dt : float
        Time step [s].

    Returns
    -------
    numpy.ndarray
        The times [s], float64, shape (n,).
    """
    return np.arange(k0, k0 + n, dtype=np.float64) * dt


class CurrentProcess:
    """V_c on the time grid, block after block (see the module docstring).

    Stateful: each call of :meth:`speeds` or :meth:`block` continues where the last one ended,
    so the blocks must be asked for in order.

    Parameters
    ----------
    spec : CurrentSpec
        The current: speed, direction, and the Gauss-Markov parameters and seed.
    dt : float
        Time step of the grid [s] (the Euler step of the Gauss-Markov process).
    """

    def __init__(self, spec: CurrentSpec, dt: float):
        self.spec = spec
        self.dt = dt
        self.direction = np.array([np.cos(spec.direction), np.sin(spec.direction)])
        self.rng = np.random.default_rng([spec.seed, CURRENT_STREAM]) if spec.gauss_markov else None
        self.x = 0.0  # deviation from the nominal speed at the next sample

    def speeds(self, n: int) -> np.ndarray:
        """The speed V at the next ``n`` samples [m/s].

        Parameters
        ----------
        n : int
            Number of samples; the process advances by ``n`` steps.

        Returns
        -------
        numpy.ndarray
            Shape (n,): ``spec.speed`` throughout for a constant current.
        """
        s = self.spec
        if self.rng is None:
            return np.full(n, s.speed)
        w = s.sigma * self.rng.standard_normal(n)
        out = np.empty(n)
        x, a, lo, hi = self.x, 1.0 - self.dt * s.mu, s.speed_min - s.speed, s.speed_max - s.speed
        for k in range(n):
            out[k] = x
            x = min(max(a * x + self.dt * w[k], lo), hi)
        self.x = x
        return s.speed + out

    def block(self, n: int) -> np.ndarray:
        """V_c = V (cos beta, sin beta) at the next ``n`` samples, shape (n, 2).

        Parameters
        ----------
        n : int
            Number of samples; the process advances by ``n`` steps.

        Returns
        -------
        numpy.ndarray
            World-frame current velocity, columns x and y [m/s], shape (n, 2).
        """
        return self.speeds(n)[:, None] * self.direction[None, :]


class _SignalCache:
    """Evaluated signals shared between runs with the same signals and time grid (sweeps)."""

    def __init__(self, size: int = 16):
        self._items: OrderedDict[Any, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()
        self._size = size

    def get(self, key: Any, make: Any) -> np.ndarray:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = make()
        value.setflags(write=False)
        with self._lock:
            self._items[key] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value


_signals = _SignalCache()


def _fill(U: np.ndarray, at: int, signals: dict[int, Any], t: np.ndarray, order: int) -> None:
    """Channels at .. at + 3 of U: the signal of each DOF that has one (its derivative of ``order``)."""
    for i, signal in signals.items():
        U[at + i] = signal.evaluate(t, order)


class InputStream:
    """The inputs of one run, handed out block by block in order.

    Parameters
    ----------
    spec : RunSpec
        The run: its reference, the controller's feed-forward signals, the disturbance, noise
        and current, and ``dt``.
    """

    def __init__(self, spec: RunSpec):
        self.spec = spec
        self.reference = dict(enumerate(spec.reference))
        self.feedforward = spec.controller.feedforward()
        # The measurement noise's generator and the 8 standard deviations; None without noise.
        self.noise: tuple[np.random.Generator, np.ndarray] | None = None
        if spec.noise is not None and any(spec.noise.std):
            self.noise = np.random.default_rng(spec.noise.seed), np.asarray(spec.noise.std)
        self.current = CurrentProcess(spec.current, spec.dt) if spec.current is not None else None

    def _signal_key(self, k0: int, n: int) -> Any:
        sp = self.spec
        signals = (
            tuple(self.reference.items()),
            tuple(sorted(self.feedforward.items())),
            tuple(sorted(sp.disturbance.items())),
        )
        key = (signals, sp.dt, k0, n)
        try:
            hash(key)
        except TypeError:  # a signal that cannot be hashed: evaluated every time
            return None
        return key

    def _evaluate(self, k0: int, n: int) -> np.ndarray:
        """The columns made of signals (references, feed-forward, disturbance); zeros elsewhere."""
        sp = self.spec
        t = times(k0, n, sp.dt)
        U = np.zeros((channels.INPUT_CHANNELS, n))
        for at, order in ((channels.ETA_D, 0), (channels.ETA_D_DOT, 1), (channels.ETA_D_DDOT, 2)):
            _fill(U, at, self.reference, t, order)
        _fill(U, channels.TAU_FF, self.feedforward, t, 0)
        _fill(U, channels.TAU_DIST, sp.disturbance, t, 0)
        return U

    def block(self, k0: int, n: int) -> np.ndarray:
        """The inputs of samples k0 .. k0 + n - 1 as one array of shape (channels, n), as
        :mod:`auvctl.sim.loop` lays them out (call with consecutive blocks). Without noise and current, runs with the
        same signals share one read-only array.

        Parameters
        ----------
        k0 : int
            Index of the block's first sample; each call must start where the previous one
            ended (the noise and current streams advance with every call).
        n : int
            Samples in the block.

        Returns
        -------
        numpy.ndarray
            float64, shape (:data:`~auvctl.sim.channels.INPUT_CHANNELS`, n): eta_d and its two
            derivatives, feed-forward, disturbance, noise on [eta, nu] and current, in the rows
            :mod:`auvctl.sim.loop` names. Read-only when shared (no noise, no current).
        """
        key = self._signal_key(k0, n)
        random = self.noise is not None or self.current is not None
        if key is None:
            U = self._evaluate(k0, n)
        elif random:
            U = _signals.get(key, lambda: self._evaluate(k0, n)).copy()
        else:
            return _signals.get(key, lambda: self._evaluate(k0, n))
        if self.noise is not None:
            rng, std = self.noise
            with np.errstate(over="ignore"):  # an overflow is a non-finite measurement: the loop stops on it
                U[channels.NOISE : channels.NOISE + 8] = (rng.standard_normal((n, 8)) * std).T
        if self.current is not None:
            U[channels.CURRENT : channels.CURRENT + 2] = self.current.block(n).T
        return U


__all__ = ["CURRENT_STREAM", "CurrentProcess", "InputStream", "times"]

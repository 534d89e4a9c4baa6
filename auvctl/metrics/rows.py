"""Figures of several signals at once: each signal is a row of a ``(k, n)`` array.

A trajectory stores its arrays as ``(n, 4)``, one column per DOF. numpy reduces such a column
slowly (a strided walk, and along axis 0 of ``(n, 4)`` an inner loop of length 4), so the
metrics copy the columns they need once into contiguous rows (:func:`as_rows`) and compute
every figure for all rows together: one pass per figure, not one per figure and DOF.

The large intermediate arrays come from :func:`scratch`: per-thread buffers reused from call to
call. Fresh arrays of a few hundred kB are mapped from the system and faulted in page by page on
every call, which cost more than the arithmetic itself (about 400 page faults, over 1 ms, per
10,001-sample run on the development machine); reusing them costs nothing. Results never
reference a buffer: every figure leaves as a Python float.

Integrals are weighted sums (:func:`weighted_sums`, numpy's own loops, not BLAS): the
trapezoidal rule with the weights of :func:`trapezoid_weights`, the zero-order hold with the
steps ``dt`` over the held samples ``0 .. n-2``. They equal the per-sample sums of ``docs/metrics.md`` to round-off (the
summation order differs). Maxima, minima and first/last crossings are exact.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence

import numpy as np

# Buffers up to this size are kept (per thread, per name) between calls: (4, 10,001) float64 is
# 320 kB, so runs up to ~32,000 samples reuse theirs; longer runs allocate afresh, where the page
# faults are a small share of the arithmetic. About 20 names are in use, so at most ~20 MB a thread.
SCRATCH_KEEP_BYTES = 1 << 20

_LOCAL = threading.local()


def scratch(name: str, shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """A reusable, uninitialised array for intermediate results, private to the calling thread.

    Parameters
    ----------
    name : str
        The buffer's name; two arrays alive at once must have different names (each function
        uses its own prefix). Every shape asked for under one name is a view of one buffer.
    shape : tuple of int
        The shape wanted.
    dtype : type, optional
        float64 (default) or bool.

    Returns
    -------
    numpy.ndarray
        A C-contiguous array of ``shape``, contents undefined; it is overwritten by the next
        call with the same name on this thread, so never return it.
    """
    try:
        views = _LOCAL.views
    except AttributeError:
        views = _LOCAL.views = {}
        _LOCAL.flat = {}
    key = (name, shape, dtype)
    view = views.get(key)  # the common case: a shape this name has had before
    if view is not None:
        return view
    if len(views) > 512:  # runs of many different lengths: forget the old shapes' views
        views.clear()
    flat = _LOCAL.flat
    size = math.prod(shape)
    buf = flat.get((name, dtype))
    if buf is None or buf.size < size:
        buf = np.empty(size, dtype=dtype)
        if buf.nbytes > SCRATCH_KEEP_BYTES:
            return buf.reshape(shape)  # too large to keep: an ordinary array
        flat[(name, dtype)] = buf
        for old in [k for k in views if k[0] == name and k[2] == dtype]:
            del views[old]  # views of the replaced buffer
    view = views[key] = buf[:size].reshape(shape)
    return view


def as_rows(a: np.ndarray, cols: Sequence[int] | None = None, name: str | None = None) -> np.ndarray:
    """Columns of an ``(n, m)`` array as contiguous float64 rows.

    Parameters
    ----------
    a : numpy.ndarray
        Samples, shape (n, m).
    cols : sequence of int, optional
        The columns to take, in this order; default all.
    name : str, optional
        Copy into the :func:`scratch` buffer of this name instead of a new array.

    Returns
    -------
    numpy.ndarray
        A C-contiguous array of shape (len(cols), n): row ``i`` is column ``cols[i]``.
    """
    shape = (a.shape[1] if cols is None else len(cols), a.shape[0])
    out = np.empty(shape) if name is None else scratch(name, shape)
    if cols is None:
        np.copyto(out, a.T)
    else:
        for i, c in enumerate(cols):
            out[i] = a[:, c]
    return out


def weighted_sums(X: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``sum_j X[i, j] w[j]`` per row, by numpy's own loops.

    Not a BLAS product (``X @ w``): OpenBLAS runs ``dot`` and, for some shapes, ``gemv`` on its
    own threads, which wait on each other on a loaded machine (a 1-D dot of 10,001 samples took
    over 1 ms of wall time on the development machine) and compete with a batch's threads.

    Parameters
    ----------
    X : numpy.ndarray
        Shape (k, m), float or bool.
    w : numpy.ndarray
        Weights, shape (m,).

    Returns
    -------
    numpy.ndarray
        Shape (k,).
    """
    return np.einsum("ij,j->i", X, w)


def trapezoid_weights(dt: np.ndarray) -> np.ndarray:
    """Weights ``w`` with ``sum_k w[k] f[k]`` = the trapezoidal integral of samples ``f``.

    Parameters
    ----------
    dt : numpy.ndarray
        Steps ``t[k+1] - t[k]``, shape (n - 1,), n >= 2.

    Returns
    -------
    numpy.ndarray
        Shape (n,): ``w[0] = dt[0] / 2``, ``w[k] = (dt[k-1] + dt[k]) / 2``, ``w[n-1] = dt[n-2] / 2``,
        so that ``sum_k w[k] f[k] = sum_k dt[k] (f[k] + f[k+1]) / 2``.
    """
    w = np.empty(dt.size + 1)
    w[0] = 0.5 * dt[0]
    w[-1] = 0.5 * dt[-1]
    np.add(dt[:-1], dt[1:], out=w[1:-1])
    w[1:-1] *= 0.5
    return w


def settling_times(t: np.ndarray, X: np.ndarray, band: np.ndarray) -> list[float | None]:
    """Per row, the first time after which ``X < band`` holds to the end (the band's exit rule).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    X : numpy.ndarray
        Nonnegative deviations (such as ``|e|``), shape (k, n); nan counts as outside.
    band : numpy.ndarray
        Each row's band, shape (k,).

    Returns
    -------
    list of float or None
        Per row, as :func:`auvctl.metrics.stepinfo.last_exit_time` with ``outside = not (X <
        band)``: ``t[j + 1]`` for the last sample ``j`` outside, ``t[0]`` if no sample is
        outside, ``None`` if the last one is (not settled).
    """
    k, n = X.shape
    # outside = not (X < band), in a boolean buffer whose rows are padded to whole 8-byte words
    # (padding False), so that the last True of a row is found among n/8 words: numpy's argmax
    # on a reversed view would first copy the row byte by byte
    width = -(-n // 8) * 8
    mask = scratch("rows.outside", (k, width), bool)
    mask[:, n:] = False
    np.less(X, band[:, None], out=mask[:, :n])
    np.logical_not(mask[:, :n], out=mask[:, :n])
    words = mask.view("<u8")  # little-endian: sample 8 j + b is byte b, bit 8 b, of word j
    last_word = words.shape[1] - 1 - (words[:, ::-1] != 0).argmax(axis=1)
    out: list[float | None] = []
    for i, j in enumerate(last_word.tolist()):
        word = int(words[i, j])
        if not word:  # no sample outside
            out.append(float(t[0]))
            continue
        last = 8 * j + (word.bit_length() - 1) // 8  # the last sample outside
        out.append(None if last + 1 >= n else float(t[last + 1]))
    return out


def first_reached(x: np.ndarray, level: float, up: bool, start: int = 0) -> int | None:
    """The first index ``j >= start`` with ``x[j] >= level`` (``up``) or ``x[j] <= level``.

    The search runs through windows of growing size (256, then 4 times larger each time), so it
    costs in proportion to the answer, not to ``len(x)``: a rise is found early in a run.

    Parameters
    ----------
    x : numpy.ndarray
        Samples, shape (n,).
    level : float
        The level to reach.
    up : bool
        True: reached at ``x >= level``; False: at ``x <= level``.
    start : int, optional
        First index searched.

    Returns
    -------
    int or None
        The index, or None when ``x`` never reaches the level.
    """
    n = x.size
    reached = np.greater_equal if up else np.less_equal
    width = 256
    while start < n:
        stop = min(n, start + width)
        m = reached(x[start:stop], level)
        j = int(m.argmax())
        if m[j]:
            return start + j
        start, width = stop, 4 * width
    return None


class Held:
    """Zero-order-held figures of ``k`` signals, fed a block at a time: sample ``j`` acts over
    ``[t[j], t[j+1])`` and the run's last sample never does (see :mod:`auvctl.sim.trajectory`).

    Each block's rows start with the block before's last sample, which is held until the block's
    first; the block's own last sample waits for the next block (or the end, where it does not
    act). Over the held samples: ``int_sq = sum_j X[j]^2 dt_j``, ``int_abs = sum_j |X[j]| dt_j``,
    ``max_abs = max_j |X[j]|`` and ``tv = sum_j |X[j+1] - X[j]|``, the total variation of the held
    signal over ``[t[0], t[n-1])`` (the step into a block's last sample is added once that sample
    is known to be held).

    Parameters
    ----------
    k : int
        Number of signals.
    """

    def __init__(self, k: int):
        self.int_sq, self.int_abs, self.tv = np.zeros(k), np.zeros(k), np.zeros(k)
        self.max_abs = np.full(k, -np.inf)
        self.deferred: np.ndarray | None = None  # |x[last] - x[last - 1]|, added once x[last] is held
        self.abs: np.ndarray = np.zeros((k, 0))  # |X| of the last block's held samples

    def add(self, dt: np.ndarray, X: np.ndarray) -> None:
        """Take rows ``X`` (k, m + 1) over steps ``dt`` (m,), m >= 1: every column but the last is held."""
        H = X[:, :-1]
        self.abs = np.abs(H)
        self.int_sq += weighted_sums(np.square(H), dt)
        self.int_abs += weighted_sums(self.abs, dt)
        np.maximum(self.max_abs, self.abs.max(axis=1), out=self.max_abs)  # nan propagates
        if self.deferred is not None:
            self.tv += self.deferred  # X[:, 0] is held now
        self.tv += held_total_variation(X)
        self.deferred = np.abs(X[:, -1] - X[:, -2])

    def dicts(self) -> list[dict[str, float | None]]:
        """Per signal ``int_tau_sq``, ``int_abs_tau``, ``max_abs_tau``, ``total_variation``; None where not finite."""
        cols = zip(*(finite_or_none(a) for a in (self.int_sq, self.int_abs, self.max_abs, self.tv)))
        return [{"int_tau_sq": a, "int_abs_tau": b, "max_abs_tau": c, "total_variation": d} for a, b, c, d in cols]


def held_total_variation(X: np.ndarray) -> np.ndarray:
    """Total variation of zero-order-held signals over ``[t[0], t[n-1])``.

    Parameters
    ----------
    X : numpy.ndarray
        Signals, shape (k, n); sample ``j`` is held over ``[t[j], t[j+1])``, the last never acts.

    Returns
    -------
    numpy.ndarray
        ``sum_{j<n-2} |X[j+1] - X[j]|`` per row, shape (k,); 0 when n = 2 (one held sample).
    """
    k, n = X.shape
    H = X[:, :-1]
    step = np.subtract(H[:, 1:], H[:, :-1], out=scratch("held.step", (k, n - 2)))
    np.abs(step, out=step)
    return step.sum(axis=1)


def finite(x: float | None) -> float | None:
    """``x``, or None when it is None or not finite (JSON has no nan/inf).

    Parameters
    ----------
    x : float or None

    Returns
    -------
    float or None
    """
    return x if x is not None and math.isfinite(x) else None


def finite_or_none(values) -> list[float | None]:
    """Plain floats, ``None`` where not finite (JSON has no nan/inf).

    Parameters
    ----------
    values : array_like
        A 1-D array or sequence of numbers.

    Returns
    -------
    list of float or None
    """
    return [v if math.isfinite(v) else None for v in np.asarray(values, dtype=float).tolist()]


def finite_prefix(t: np.ndarray, arrays: Sequence[np.ndarray]) -> int:
    """Number of leading samples at which ``t`` and every array are finite.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, shape (n,).
    arrays : sequence of numpy.ndarray
        Each of shape (n,) or (n, m).

    Returns
    -------
    int
        ``n`` when every value is finite, else the index of the first sample with a non-finite
        value (the samples before it are the run's finite prefix).
    """
    ok = np.isfinite(t)
    for a in arrays:
        f = np.isfinite(a)
        ok &= f if f.ndim == 1 else f.all(axis=1)
    bad = np.flatnonzero(~ok)
    return int(bad[0]) if bad.size else int(t.size)


__all__ = [
    "Held",
    "as_rows",
    "finite",
    "finite_or_none",
    "finite_prefix",
    "first_reached",
    "held_total_variation",
    "scratch",
    "settling_times",
    "trapezoid_weights",
    "weighted_sums",
]

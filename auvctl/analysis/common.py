"""What the analyses share: tolerances, the probes of C(nu) and D(nu), frozen containers, JSON helpers."""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from auvctl.dofs import POSITIONS
from auvctl.scenario.models import Scenario

UNITS = {"u": "m/s", "v": "m/s", "w": "m/s", "r": "rad/s"}
RANK_TOL = 1e-10  # relative singular-value threshold for the (scaled) Kalman matrix
ZERO_TOL = 1e-12  # an entry this small (relative) counts as structurally zero
PROBE_SEED = 20240331  # fixed: the random probes of C(nu), D(nu) are reproducible


def frozen_array(a: Any) -> np.ndarray:
    """A read-only float copy of ``a`` (records are frozen; so are the arrays they hold).

    Parameters
    ----------
    a : array_like
        Anything :func:`numpy.array` turns into a float array (a matrix, a vector, nested lists).

    Returns
    -------
    numpy.ndarray
        A new float array of ``a``'s shape with ``writeable`` cleared; ``a`` itself is untouched.
    """
    out = np.array(a, dtype=float)
    out.flags.writeable = False
    return out


def frozen_map(m: Mapping[str, Any]) -> Mapping[str, Any]:
    """A read-only view of a copy of ``m``.

    Parameters
    ----------
    m : mapping of str to Any
        The entries; copied (shallowly), so later changes to ``m`` do not show through.

    Returns
    -------
    mapping of str to Any
        A :class:`types.MappingProxyType` over the copy: item assignment raises ``TypeError``.
    """
    return MappingProxyType(dict(m))


def json_number(v: float | None) -> float | None:
    """JSON has no inf or nan: those become null.

    Parameters
    ----------
    v : float or None
        The number to write.

    Returns
    -------
    float or None
        ``float(v)`` when finite; None for None, ``inf``, ``-inf`` and ``nan``.
    """
    return None if v is None or not math.isfinite(v) else float(v)


def json_matrix(a: np.ndarray) -> list:
    """A matrix as nested lists of floats.

    Parameters
    ----------
    a : numpy.ndarray
        The matrix (any shape; a ``(n, m)`` matrix gives ``n`` rows of ``m`` floats).

    Returns
    -------
    list
        ``a`` as (nested) lists of Python floats, ready for :func:`json.dumps`.
    """
    return np.asarray(a, dtype=float).tolist()


def rank(A: np.ndarray, tol: float = 1e-9) -> int:
    """Numerical rank: singular values above ``tol`` times the largest.

    Parameters
    ----------
    A : numpy.ndarray
        The matrix, shape ``(n, m)``; an empty one has rank 0.
    tol : float
        Relative threshold on the singular values (dimensionless).

    Returns
    -------
    int
        The number of singular values greater than ``tol * s_max``; 0 when ``A`` is empty or zero.
    """
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > tol * s[0])) if s[0] > 0 else 0


def probe_velocities(rng: np.random.Generator, k: int = 16) -> np.ndarray:
    """``k`` random body velocities (u, v, w, r) at which C(nu) and D(nu) are probed.

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of the draws (seed it with :data:`PROBE_SEED` for reproducible probes).
    k : int
        How many velocities to draw.

    Returns
    -------
    numpy.ndarray
        Shape ``(k, 4)``: rows nu = (u, v, w, r) [m/s, m/s, m/s, rad/s], each entry drawn from a
        zero-mean normal distribution of standard deviation 2.
    """
    return rng.normal(scale=2.0, size=(k, 4))


def reference_at_start(scenario: Scenario) -> np.ndarray:
    """eta_d(0) for x, y, z, psi.

    Parameters
    ----------
    scenario : Scenario
        Its reference signals (:meth:`Scenario.reference_signal`) are evaluated at t = 0.

    Returns
    -------
    numpy.ndarray
        Shape ``(4,)``: the reference (x, y, z [m], psi [rad]) at t = 0, in Table 1 order.
    """
    return np.array([float(scenario.reference_signal(p).evaluate(np.zeros(1))[0]) for p in POSITIONS])

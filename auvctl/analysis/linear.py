"""Eq. (1) linearised at rest and its Kalman controllability: records and how they are computed."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from auvctl.analysis.common import RANK_TOL, frozen_array, frozen_map, json_matrix
from auvctl.dofs import STATE
from auvctl.model import Split, rotation


@dataclass(frozen=True)
class Controllability:
    """Kalman rank of [B, AB, ..., A^(n-1) B] and the directions no input reaches.

    Attributes
    ----------
    n : int
        State dimension (8: eta and nu).
    kalman_rank : int
        Numerical rank of the (scaled) Kalman matrix.
    singular_values : tuple of float
        Its singular values, descending.
    uncontrollable_directions : tuple of mapping
        A basis of the left null space, each vector as {state symbol: coefficient} scaled so its
        largest entry is 1: w^T x is invariant for the linearisation.
    """

    n: int
    kalman_rank: int
    singular_values: tuple[float, ...]
    uncontrollable_directions: tuple[Mapping[str, float], ...]

    @property
    def controllable(self) -> bool:
        """Full rank: every direction of the state can be steered near rest."""
        return self.kalman_rank == self.n

    def to_json(self) -> dict[str, Any]:
        """The JSON form (the controllability keys of ``linearisation``)."""
        return {
            "n": self.n,
            "kalman_rank": self.kalman_rank,
            "singular_values": list(self.singular_values),
            "uncontrollable_directions": [dict(d) for d in self.uncontrollable_directions],
        }


@dataclass(frozen=True)
class LinearisationFacts:
    """x_dot = A x + B tau1 at rest (Eq. 1 linearised) and its controllability.

    Attributes
    ----------
    A : ndarray, (8, 8)
        d x_dot / d x at x = 0, tau1 = 0, x = [eta, nu].
    B : ndarray, (8, number of inputs)
        d x_dot / d tau1 there.
    max_abs_diff_numerical_jacobian : float
        max |analytic - central difference| over A and B (a check of the analytic form).
    controllability : Controllability
        The Kalman rank of (A, B) and its left null space.
    """

    A: np.ndarray
    B: np.ndarray
    max_abs_diff_numerical_jacobian: float
    controllability: Controllability

    def to_json(self) -> dict[str, Any]:
        """The JSON form (``linearisation``)."""
        return {
            "A": json_matrix(self.A),
            "B": json_matrix(self.B),
            "max_abs_diff_numerical_jacobian": self.max_abs_diff_numerical_jacobian,
            **self.controllability.to_json(),
        }


# -- computing them --------------------------------------------------------------------------------
def linearisation(split: Split) -> tuple[np.ndarray, np.ndarray]:
    """A, B of x_dot = f(x, B tau1) (Eq. 1) at x = 0, tau1 = 0, analytically.

    At rest C(0) = 0 and C(nu) nu is quadratic; D(nu) nu = D0 nu + O(|nu|^2); J(psi) nu has zero
    derivative in psi at nu = 0. So A = [[0, J(0)], [0, -M^-1 D0]], B = [[0], [M^-1 B]].

    Parameters
    ----------
    split : Split
        The vehicle and its actuated DOFs (B maps tau1 to the four forces).

    Returns
    -------
    A : ndarray, (8, 8)
    B : ndarray, (8, number of inputs)
    """
    V = split.vehicle
    D0 = V.D(np.zeros(4))
    A = np.zeros((8, 8))
    A[:4, 4:] = rotation(0.0)
    A[4:, 4:] = -V.M_inv @ D0
    B = np.zeros((8, len(split.a)))
    B[4:] = V.M_inv @ split.B
    return A, B


def numerical_jacobian(split: Split, h: float = 1e-7) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of ``vehicle.dynamics`` at rest (a check of :func:`linearisation`).

    Parameters
    ----------
    split : Split
        As for :func:`linearisation`.
    h : float
        The step of the differences.

    Returns
    -------
    A : ndarray, (8, 8)
    B : ndarray, (8, number of inputs)
    """
    f = split.vehicle.dynamics
    na = len(split.a)
    A = np.zeros((8, 8))
    B = np.zeros((8, na))
    x0, u0 = np.zeros(8), np.zeros(na)
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = h
        A[:, j] = (f(0.0, x0 + dx, split.B @ u0) - f(0.0, x0 - dx, split.B @ u0)) / (2 * h)
    for j in range(na):
        du = np.zeros(na)
        du[j] = h
        B[:, j] = (f(0.0, x0, split.B @ (u0 + du)) - f(0.0, x0, split.B @ (u0 - du))) / (2 * h)
    return A, B


def controllability(A: np.ndarray, B: np.ndarray) -> Controllability:
    """Kalman rank of [B, AB, ..., A^(n-1) B], with A, B scaled to unit norm first.

    Scaling A by a constant does not change the Krylov subspace, but keeps A^7 from spreading the
    singular values over 20 decades (cond(A) is about 1e7 here: surge damping is 6.8e-6 kg/s).

    Parameters
    ----------
    A : ndarray, (n, n)
    B : ndarray, (n, m)

    Returns
    -------
    Controllability
        The rank, the singular values and a readable basis of the uncontrollable directions.
    """
    n = A.shape[0]
    if B.shape[1] == 0:
        return Controllability(n, 0, (), ())
    As, Bs = A / max(np.linalg.norm(A, 2), 1e-300), B / np.linalg.norm(B, 2)
    K = np.hstack([np.linalg.matrix_power(As, k) @ Bs for k in range(n)])
    U, s, _ = np.linalg.svd(K)
    kalman_rank = int(np.sum(s > RANK_TOL * s[0]))
    left = U[:, kalman_rank:].T  # w^T A^k B = 0 for all k: w^T x is invariant for the linearisation
    if len(left):
        # a readable basis of the left null space: the identity on pivot columns (QR with pivoting)
        _, _, piv = scipy.linalg.qr(left, pivoting=True)
        left = np.linalg.solve(left[:, piv[: len(left)]], left)
    dirs = []
    for w in left:
        w = w / w[np.argmax(np.abs(w))]
        dirs.append(frozen_map({STATE[i]: float(w[i]) for i in range(n) if abs(w[i]) > 1e-9}))
    return Controllability(n, kalman_rank, tuple(float(v) for v in s), tuple(dirs))


def linearisation_report(split: Split) -> LinearisationFacts:
    """The analytic linearisation at rest, its check against central differences, its controllability.

    Parameters
    ----------
    split : Split
        The vehicle and its actuated DOFs.

    Returns
    -------
    LinearisationFacts
    """
    A, B = linearisation(split)
    An, Bn = numerical_jacobian(split)
    diff = float(max(np.abs(A - An).max(), np.abs(B - Bn).max(initial=0.0)))
    return LinearisationFacts(frozen_array(A), frozen_array(B), diff, controllability(A, B))


__all__ = [
    "Controllability",
    "LinearisationFacts",
    "controllability",
    "linearisation",
    "linearisation_report",
    "numerical_jacobian",
]

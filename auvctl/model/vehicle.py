"""One vehicle: the coefficients of the paper's Table 2, the matrix M of Eq. (3) and its checks.

A :class:`Vehicle` is built once from its coefficients and never changes. It holds M (numpy),
checks the properties Eq. (1) needs (M invertible with a positive definite symmetric part, D
dissipative), and hands compiled code its constants as a :class:`~auvctl.model.plant.Plant`.
Its methods ``C``, ``D``, ``nu_dot`` and ``dynamics`` are the functions of
:mod:`auvctl.model.plant` with numpy in and out, run by the interpreter, for analyses, tests and
notebooks: the same code the simulation compiles, no second implementation of the physics.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from auvctl.jit import python_function
from auvctl.model import plant as _compiled_plant
from auvctl.model.plant import Plant
from auvctl.model.vec import as_array, mat4, vec4
from auvctl.scenario.coefficients import COEFFICIENTS


class _Plant:
    """The compiled functions of :mod:`auvctl.model.plant`, run by the interpreter (the same code)."""

    def __getattr__(self, name: str) -> Any:
        return python_function(getattr(_compiled_plant, name))


_plant = _Plant()


class ModelError(ValueError):
    """A vehicle whose matrices break a property the equations need (the message says which)."""


def inertia_matrix(p: Mapping[str, float]) -> np.ndarray:
    """M of Eq. (3), the added-mass coefficients added to the rigid body as printed (docs/reading.md).

    Parameters
    ----------
    p : mapping of str to float
        Table 2 coefficients; needs at least ``m`` [kg], ``x_g``, ``y_g`` [m], ``I_z`` [kg m^2]
        and the added masses ``X_udot``, ``X_wdot``, ``Y_vdot``, ``Y_rdot``, ``Z_udot``,
        ``Z_wdot``, ``N_vdot``, ``N_rdot`` (a missing one is a KeyError).

    Returns
    -------
    numpy.ndarray
        M, shape (4, 4), rows and columns in DOF order (surge, sway, heave, yaw); not symmetric
        in general (X_wdot and Z_udot, Y_rdot and N_vdot enter separately).
    """
    m, xg, yg = p["m"], p["x_g"], p["y_g"]
    return np.array(
        [
            [m + p["X_udot"], 0.0, p["X_wdot"], -m * yg],
            [0.0, m + p["Y_vdot"], 0.0, p["Y_rdot"] + m * xg],
            [p["Z_udot"], 0.0, m + p["Z_wdot"], 0.0],
            [-m * yg, m * xg + p["N_vdot"], 0.0, p["I_z"] + p["N_rdot"]],
        ]
    )


@dataclass(frozen=True)
class Vehicle:
    """M, C(nu), D(nu), J(psi) of Eqs. (1)-(5) for one set of Table 2 coefficients.

    Build it with :meth:`from_params`; ``plant`` is what compiled code uses.

    Attributes
    ----------
    params : mapping of str to float
        Every coefficient of :data:`~auvctl.scenario.coefficients.COEFFICIENTS`, as floats
        (those not given are 0).
    M : numpy.ndarray
        The inertia matrix of Eq. (3), shape (4, 4), as printed (not symmetric for Table 2).
    M_inv : numpy.ndarray
        M^-1, shape (4, 4).
    plant : Plant
        The same vehicle's constants (M^-1, mass, centre of gravity, damping) for compiled code.
    """

    params: Mapping[str, float]
    M: np.ndarray  # Eq. (3), as printed (not symmetric for Table 2)
    M_inv: np.ndarray
    plant: Plant = field(repr=False)

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> Vehicle:
        """Build the matrices from Table 2 coefficients and check the properties Eq. (1) needs.

        Parameters
        ----------
        params : mapping of str to float
            Coefficients named as in :data:`~auvctl.scenario.coefficients.COEFFICIENTS`;
            missing ones are 0.

        Returns
        -------
        Vehicle

        Raises
        ------
        ModelError
            When M is singular, when its symmetric part is not positive definite, when
            D + D^T is not positive definite at rest, or for an unknown coefficient.
        """
        unknown = sorted(set(params) - set(COEFFICIENTS))
        if unknown:
            raise ModelError(f"unknown vehicle coefficient(s) {unknown}; known: {sorted(COEFFICIENTS)}")
        p = {name: float(params.get(name, 0.0)) for name in COEFFICIENTS}
        M = inertia_matrix(p)
        check_inertia(M)
        M_inv = np.linalg.inv(M)
        d_lin = np.abs([p["X_u"], p["Y_v"], p["Z_w"], p["N_r"]])  # docs/reading.md: the damping of Eq. (5)
        d_quad = np.abs([p["X_uu"], p["Y_vv"], p["Z_ww"], p["N_rr"]])
        d_sway_yaw = -p["Y_r"]  # D[1, 3], Fossen's sign convention
        D0 = np.diag(d_lin)
        D0[1, 3] = d_sway_yaw
        if not _is_positive_definite(D0 + D0.T):
            eig = np.linalg.eigvalsh(D0 + D0.T)
            raise ModelError(
                "damping is not dissipative: D + D^T at rest must be positive definite "
                f"(eigenvalues {np.array2string(eig, precision=4)}); the linear damping "
                "coefficients X_u, Y_v, Z_w, N_r must be non-zero and Y_r^2 < 4 |Y_v| |N_r|"
            )
        compiled = Plant(
            M_inv=mat4(M_inv),
            m=p["m"],
            x_g=p["x_g"],
            y_g=p["y_g"],
            m11=float(M[0, 0]),
            m22=float(M[1, 1]),
            d_lin=vec4(d_lin),
            d_quad=vec4(d_quad),
            d_sway_yaw=d_sway_yaw,
        )
        M.setflags(write=False)  # a frozen model object: shared between runs (auvctl.app.plan), never changed
        M_inv.setflags(write=False)
        return cls(params=MappingProxyType(p), M=M, M_inv=M_inv, plant=compiled)

    # -- Eqs. (1)-(5), numpy in and out (the compiled functions of auvctl.model.plant) ---------------
    def C(self, nu: np.ndarray) -> np.ndarray:
        """Coriolis and centripetal matrix C(nu), Eq. (4) (:func:`~auvctl.model.plant.coriolis`).

        Parameters
        ----------
        nu : numpy.ndarray
            Body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s], shape (4,).

        Returns
        -------
        numpy.ndarray
            C(nu), shape (4, 4), skew-symmetric.
        """
        return as_array(_plant.coriolis(self.plant, vec4(nu)))

    def D(self, nu: np.ndarray) -> np.ndarray:
        """Hydrodynamic damping D(nu), Eq. (5) (:func:`~auvctl.model.plant.damping`).

        Parameters
        ----------
        nu : numpy.ndarray
            Body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s], shape (4,).

        Returns
        -------
        numpy.ndarray
            D(nu), shape (4, 4): linear plus quadratic damping on the diagonal, -Y_r at [1, 3].
        """
        return as_array(_plant.damping(self.plant, vec4(nu)))

    def nu_dot(self, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """M^-1 (tau - C(nu) nu - D(nu) nu), Eq. (1) (:func:`~auvctl.model.plant.kinetics`).

        Parameters
        ----------
        nu : numpy.ndarray
            Body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s], shape (4,).
        tau : numpy.ndarray
            Force on each DOF [N, N, N, N m], shape (4,).

        Returns
        -------
        numpy.ndarray
            nu_dot [m/s^2, m/s^2, m/s^2, rad/s^2], shape (4,).
        """
        return as_array(_plant.kinetics(self.plant, vec4(nu), vec4(tau)))

    def dynamics(self, t: float, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """x_dot = f(t, x, tau) for x = [eta, nu] and the force 4-vector tau (Eq. 1), no current.

        The signature of an ODE right-hand side (``scipy.integrate.solve_ivp`` with ``args``);
        no actuator dynamics.

        Parameters
        ----------
        t : float
            Time [s]; unused (the vehicle is time-invariant).
        x : numpy.ndarray
            State [x, y, z, psi, u, v, w, r], shape (8,).
        tau : numpy.ndarray
            Force on each DOF [N, N, N, N m], shape (4,).

        Returns
        -------
        numpy.ndarray
            [eta_dot, nu_dot] = [J(psi) nu, M^-1 (tau - C nu - D nu)], shape (8,).
        """
        x = np.asarray(x, dtype=float)
        nu = vec4(x[4:])
        eta_dot = _plant.rotation(float(x[3])) @ nu
        return np.concatenate((as_array(eta_dot), self.nu_dot(x[4:], tau)))

    def kinetic_energy(self, nu: np.ndarray) -> float:
        """T = 1/2 nu^T M nu (only M's symmetric part contributes).

        Parameters
        ----------
        nu : numpy.ndarray
            Body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s], shape (4,).

        Returns
        -------
        float
            Kinetic energy, rigid body plus added mass [J].
        """
        nu = np.asarray(nu, dtype=float)
        return 0.5 * float(nu @ self.M @ nu)

    @property
    def d_lin(self) -> np.ndarray:
        """Linear damping per DOF, |X_u|, |Y_v|, |Z_w|, |N_r| (the diagonal of D at rest)."""
        return as_array(self.plant.d_lin)

    @property
    def d_quad(self) -> np.ndarray:
        """Quadratic damping per DOF, |X_u|u||, |Y_v|v||, |Z_w|w||, |N_r|r||."""
        return as_array(self.plant.d_quad)

    @property
    def asymmetry(self) -> float:
        """max |M - M^T|: zero for a physical inertia matrix; Eq. (3) as printed is not."""
        return float(np.max(np.abs(self.M - self.M.T)))


def rotation(psi: float) -> np.ndarray:
    """J(psi) of Eq. (2) as a numpy array (:func:`~auvctl.model.plant.rotation`).

    Parameters
    ----------
    psi : float
        Heading [rad].

    Returns
    -------
    numpy.ndarray
        J(psi), shape (4, 4): the rotation by psi on [x, y], the identity on [z, psi].
    """
    return as_array(_plant.rotation(float(psi)))


def rotation_dot(psi: float, r: float) -> np.ndarray:
    """d/dt J(psi) as a numpy array (:func:`~auvctl.model.plant.rotation_dot`).

    Parameters
    ----------
    psi : float
        Heading [rad].
    r : float
        Yaw rate, psi_dot [rad/s].

    Returns
    -------
    numpy.ndarray
        r dJ/dpsi, shape (4, 4), zero outside the [x, y] block.
    """
    return as_array(_plant.rotation_dot(float(psi), float(r)))


def _is_positive_definite(A: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        return False
    return True


def check_inertia(M: np.ndarray) -> None:
    """M must be invertible with a positive definite symmetric part (Eq. 1 and Section 2).

    Parameters
    ----------
    M : numpy.ndarray
        An inertia matrix, shape (4, 4) (:func:`inertia_matrix`). Singular means a condition
        number above 1e12.

    Raises
    ------
    ModelError
        Naming which property fails, with the numbers.
    """
    if not np.all(np.isfinite(M)):  # before LAPACK, which would complain on stderr
        raise ModelError("the inertia matrix M of Eq. (3) has entries that are not finite (coefficients too large)")
    cond = np.linalg.cond(M)
    if not np.isfinite(cond) or cond > 1e12:
        raise ModelError(f"the inertia matrix M of Eq. (3) is singular (condition number {cond:.3g})")
    sym = 0.5 * (M + M.T)
    if not _is_positive_definite(sym):
        eig = np.linalg.eigvalsh(sym)
        raise ModelError(
            "the symmetric part of the inertia matrix M of Eq. (3) is not positive definite "
            f"(eigenvalues {np.array2string(eig, precision=4)}); check m, I_z and the added masses"
        )


__all__ = ["ModelError", "Vehicle", "check_inertia", "inertia_matrix", "rotation", "rotation_dot"]

"""Hierarchical sliding mode control (HSMC) of Vu et al. (2024), Eqs. (21)-(28).

Errors and surfaces (Eq. 21, Eq. 22; e2 and e4 are the body velocities themselves)::

    e1 = eta1 - eta1d,  e2 = nu1,  e3 = eta2 - eta2d,  e4 = nu2        (Eq. 21)
    S1 = k1 e1 + e2,   S2 = k2 e3 + e4,   S = lambda S1 + beta S2      (Eq. 22)

Along Eq. (20), S1_dot = h1 + g1 tau and S2_dot = h2 + g2 tau with the drifts

    h1 = k1 (eta1_dot - eta1d_dot) + f1,   h2 = k2 (eta2_dot - eta2d_dot) + f2   (Eq. 25)

(eta1_dot, eta2_dot are the rows of J(psi) nu; the paper's k1 J11 nu1 is the same in reading A).
Eq. (26) inverts g1 and g2 separately, but its sum Eq. (28) multiplies out to

    G = lambda g1 + beta g2
    tau_eq = -G^-1 (lambda h1 + beta h2)                               (Eqs. 26, 28)
    tau_sw = -G^-1 (k S + delta sw(S))                                 (Eqs. 26, 28)
    tau = tau_eq + tau_sw                                              (Eq. 23)

which needs only G invertible (so it also serves reading B, where g2 is singular) and gives
S_dot = -k S - delta sw(S) exactly, hence V = 1/2 S^T S has V_dot <= 0 (Eqs. 24, 27).
``sw`` is ``sign`` (the paper's sgn), or a boundary layer of width ``boundary_layer``:
``sat`` (S / phi clipped to [-1, 1]) or ``tanh`` (tanh(S / phi)).

In the law every vector has one entry per DOF: ``sigma = k e + nu`` holds S1 on the actuated
DOFs and S2 on the unactuated ones, S sits on the actuated DOFs, and ``S = L sigma`` with L
holding lambda at [a_j, a_j] and beta at [a_j, b_j] (S_j = lambda_j S1_j + beta_j S2_j pairs the
j-th actuated with the j-th unactuated DOF). G^-1 is G's inverse placed on the actuated block.

Fully actuated split: there is no S2; the law degenerates to the classical sliding mode
controller on S = lambda S1 with G = lambda g1 (k2 and beta are not used).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pydantic import Field

from auvctl.controllers.base import (
    Controller,
    Diagnostic,
    Gains,
    NonNegativePerAxis,
    PerAxis,
    PositiveFloat,
    PreconditionError,
    Reference,
    axis_vector,
    matrix_rank,
    per_dof,
    scalars,
)
from auvctl.controllers.tuning import HSMC as TUNING
from auvctl.jit import law as jit_law
from auvctl.jit import njit
from auvctl.model import Split
from auvctl.model.plant import Plant, rotation
from auvctl.model.split import f
from auvctl.model.vec import Mat4, Vec4, dot, sat, sign, tanh
from auvctl.vocab import Switching

SWITCH_CODE = {Switching.SIGN: 0, Switching.SAT: 1, Switching.TANH: 2}


class HSMCParams(Gains):
    """Gains of Eqs. (22)-(28). Table 4 of the paper is missing: every default is the project's
    choice (see the reasons in scenarios/case1.toml). A scalar applies to every axis."""

    k1: PerAxis = Field(0.5, description="S1 = k1 e1 + e2, per eta1 axis (Eq. 22) [1/s]")
    k2: PerAxis = Field(0.5, description="S2 = k2 e3 + e4, per eta2 axis (Eq. 22) [1/s]")
    lam: PerAxis = Field(1.0, description="lambda of S = lambda S1 + beta S2, per component of S (Eq. 22)")
    beta: PerAxis = Field(0.1, description="beta of S = lambda S1 + beta S2, per component of S (Eq. 22)")
    k: NonNegativePerAxis = Field(1.0, description="reaching gain k of Eq. (26)-(27) [1/s]")
    delta: NonNegativePerAxis = Field(0.1, description="switching gain delta of Eq. (26)-(27) [m/s^2]")
    switching: Switching = Field(
        Switching.SIGN, description="sw(S): sign (the paper's sgn), sat or tanh with boundary_layer"
    )
    boundary_layer: PositiveFloat = Field(0.05, description="phi of sat(S/phi), tanh(S/phi); unused for sign")


class HSMCGains(NamedTuple):
    """The law's constants, one entry per DOF (see the module docstring).

    Attributes
    ----------
    k : Vec4
        k1 on eta1's DOFs, k2 on eta2's [1/s]: sigma = k e + nu holds S1 and S2 (Eq. 22).
    L : Mat4
        S = L sigma: lambda_j at [a_j, a_j], beta_j at [a_j, b_j], zero elsewhere (Eq. 22).
    G_inv : Mat4
        G^-1 = (lambda g1 + beta g2)^-1 on the [a, a] block, zero elsewhere (Eqs. 26, 28).
    k_s : Vec4
        The reaching gain k on the actuated DOFs, zero elsewhere [1/s] (Eq. 26).
    delta : Vec4
        The switching gain delta on the actuated DOFs, zero elsewhere [m/s^2] (Eq. 26).
    switching : int
        Which sw(S): the :data:`SWITCH_CODE` of ``sign`` (0), ``sat`` (1) or ``tanh`` (2).
    phi : float
        Boundary-layer width of ``sat`` and ``tanh``, in the units of S; unused by ``sign``.
    """

    k: Vec4  # [1/s] k1 on eta1's DOFs, k2 on eta2's (Eq. 22)
    L: Mat4  # S = L sigma: lambda at [a_j, a_j], beta at [a_j, b_j] (Eq. 22)
    G_inv: Mat4  # (lambda g1 + beta g2)^-1 on the actuated block (Eqs. 26, 28)
    k_s: Vec4  # [1/s] reaching gain k on the actuated DOFs (Eq. 26)
    delta: Vec4  # switching gain on the actuated DOFs (Eq. 26)
    switching: int  # SWITCH_CODE of sw
    phi: float  # boundary layer of sat and tanh


class HSMCInfo(NamedTuple):
    """The law's diagnostics, one entry per DOF.

    Attributes
    ----------
    S : Vec4
        S = lambda S1 + beta S2 on the actuated DOFs, zero elsewhere (Eq. 22); a velocity-like
        quantity, mixing [m/s] and [rad/s] where a pair joins a translation and the yaw.
    sigma : Vec4
        S1 = k1 e1 + e2 on the actuated DOFs, S2 = k2 e3 + e4 on the unactuated ones (Eq. 22).
    tau_eq : Vec4
        The equivalent control -G^-1 (lambda h1 + beta h2) on the actuated DOFs (Eqs. 26, 28)
        [N, N m].
    tau_sw : Vec4
        The switching control -G^-1 (k S + delta sw(S)) on the actuated DOFs (Eqs. 26, 28)
        [N, N m].
    V : float
        1/2 S^T S, the Lyapunov function of Eq. (24).
    """

    S: Vec4  # S on the actuated DOFs (Eq. 22)
    sigma: Vec4  # S1 on the actuated DOFs, S2 on the unactuated (Eq. 22)
    tau_eq: Vec4  # equivalent control (Eq. 26)
    tau_sw: Vec4  # switching control (Eq. 26)
    V: float  # 1/2 S^T S (Eq. 24)


@njit
def switch(S: Vec4, kind: int, phi: float) -> Vec4:
    """sw(S) of Eq. (26): sgn(S), sat(S/phi) or tanh(S/phi), element-wise (``kind``: SWITCH_CODE).

    Parameters
    ----------
    S : Vec4
        The sliding surface, one entry per DOF.
    kind : int
        0: ``sign``, 1: ``sat`` (S / phi clipped to [-1, 1]), any other value: ``tanh``.
    phi : float
        Boundary-layer width, in the units of S (> 0; ignored by ``sign``).

    Returns
    -------
    Vec4
        sw(S), each entry in [-1, 1].
    """
    if kind == 0:
        return sign(S)
    if kind == 1:
        return sat(S / phi)
    return tanh(S / phi)


@jit_law
def law(t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: HSMCGains) -> tuple[Vec4, HSMCInfo]:
    """tau = tau_eq + tau_sw of Eqs. (21)-(28); see the module docstring.

    Parameters
    ----------
    t : float
        Time of the sample [s] (unused: the law depends on t only through ``ref``).
    eta : Vec4
        Measured position and heading [x, y, z, psi] [m, m, m, rad], world frame.
    nu : Vec4
        Measured body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s]; e2 and e4 of Eq. (21).
    ref : Reference
        eta_d and eta_d_dot at ``t`` (``eta_ddot`` and ``tau_ff`` are not used).
    model : Plant
        The vehicle the controller believes in: f = f(model, nu) in h1, h2 of Eq. (25).
    g : HSMCGains
        The constants of :meth:`HSMC.make_gains`.

    Returns
    -------
    tau : Vec4
        tau_eq + tau_sw (Eq. 23) per DOF [N, N, N, N m]; zero on the unactuated DOFs.
    info : HSMCInfo
        S, S1/S2, both parts of the control and V at this sample.
    """
    e = eta - ref.eta  # e1 on eta1's DOFs, e3 on eta2's (Eq. 21)
    sigma = g.k * e + nu  # S1 = k1 e1 + e2, S2 = k2 e3 + e4 (Eqs. 21-22)
    S = g.L @ sigma  # S = lambda S1 + beta S2 (Eq. 22)
    h = g.k * (rotation(eta[3]) @ nu - ref.eta_dot) + f(model, nu)  # h1, h2: S1_dot = h1 + g1 tau (Eq. 25)
    tau_eq = -(g.G_inv @ (g.L @ h))  # Eqs. (26), (28)
    tau_sw = -(g.G_inv @ (g.k_s * S + g.delta * switch(S, g.switching, g.phi)))  # Eqs. (26), (28)
    return tau_eq + tau_sw, HSMCInfo(S, sigma, tau_eq, tau_sw, 0.5 * dot(S, S))  # Eq. (23); V of Eq. (24)


def G_matrix(params: HSMCParams, split: Split) -> np.ndarray:
    """G = lambda g1 + beta g2 of Eq. (26)/(28) (lambda g1 alone when nothing is unactuated).

    ``lambda`` and ``beta`` enter as diagonal matrices, one entry per component of S.

    Parameters
    ----------
    params : HSMCParams
        Its ``lam`` and ``beta`` are used.
    split : Split
        The decomposition (its constant g1 and g2, Eq. 11).

    Returns
    -------
    numpy.ndarray
        G, shape ``(len(split.a), len(split.a))``.

    Raises
    ------
    PreconditionError
        When ``lam`` or ``beta`` is a list of the wrong length.
    """
    lam = np.diag(axis_vector(params.lam, split.actuated, "lam", "S = lambda S1 + beta S2 (Eq. 22)"))
    if not split.b:
        return lam @ split.g1
    beta = np.diag(axis_vector(params.beta, split.actuated, "beta", "S = lambda S1 + beta S2 (Eq. 22)"))
    return lam @ split.g1 + beta @ split.g2


def check_split(params: HSMCParams, split: Split) -> None:
    """Preconditions of Eqs. (22)-(28) (raises PreconditionError, naming the matrix).

    Checked: at least one DOF actuated; as many unactuated DOFs as actuated ones, or none;
    each per-axis gain list as long as its axes; G = lambda g1 + beta g2 of full rank.

    Parameters
    ----------
    params : HSMCParams
        The gains k1, k2, lam, beta, k, delta.
    split : Split
        The decomposition the law would be built on.

    Raises
    ------
    PreconditionError
        At the first condition that fails.
    """
    na, nb = len(split.a), len(split.b)
    lab = split.labels()
    if na == 0:
        raise PreconditionError("no DOF is actuated, so Eq. (28) has no input")
    if nb and nb != na:
        raise PreconditionError(
            f"S = lambda S1 + beta S2 (Eq. 22) adds S1 ({na} values, one per actuated DOF) and S2 ({nb} "
            f"values, one per unactuated DOF): the HSMC needs two actuated inputs (or all four DOFs actuated)"
        )
    axis_vector(params.k1, lab["eta1"], "k1", "S1 = k1 e1 + e2 (Eq. 22)")
    if nb:
        axis_vector(params.k2, lab["eta2"], "k2", "S2 = k2 e3 + e4 (Eq. 22)")
    axis_vector(params.k, split.actuated, "k", "Eq. (26)")
    axis_vector(params.delta, split.actuated, "delta", "Eq. (26)")
    G = G_matrix(params, split)
    rank = matrix_rank(G)
    if rank < na:
        raise PreconditionError(
            f"G = lambda g1 + beta g2 (Eqs. 26, 28) has rank {rank} of {na} for lambda = {params.lam}, "
            f"beta = {params.beta}, so tau = G^-1(...) of Eq. (28) is undefined; change lambda or beta"
        )


class HSMC(Controller):
    """Eqs. (21)-(28), multiplied out so that only G = lambda g1 + beta g2 is inverted."""

    name = "hsmc"
    tuning = TUNING
    summary = "hierarchical sliding mode, S = lambda S1 + beta S2, tau = G^-1(...) (Eqs. 22-28)"
    Params = HSMCParams
    Info = HSMCInfo
    law = staticmethod(law)

    @classmethod
    def check(cls, params, split):
        """Preconditions of Eqs. (22)-(28): see :func:`check_split`.

        Parameters
        ----------
        params : HSMCParams
            The gains k1, k2, lam, beta, k, delta.
        split : Split
            The decomposition the law would be built on.

        Raises
        ------
        PreconditionError
            When the law is undefined for ``split``.
        """
        check_split(params, split)

    def make_gains(self, params, split):
        """k, L, G^-1, reaching and switching gains on the DOFs (see :class:`HSMCGains`).

        Parameters
        ----------
        params : HSMCParams
            The gains; k2 and beta are ignored when every DOF is actuated.
        split : Split
            The decomposition (its g1, g2 and DOF indices).

        Returns
        -------
        HSMCGains
        """
        lab = split.labels()
        k1 = axis_vector(params.k1, lab["eta1"], "k1", "Eq. (22)")
        lam = axis_vector(params.lam, split.actuated, "lam", "Eq. (22)")
        if split.b:
            k2 = axis_vector(params.k2, lab["eta2"], "k2", "Eq. (22)")
            beta = axis_vector(params.beta, split.actuated, "beta", "Eq. (22)")
        else:
            k2, beta = np.zeros(0), np.zeros((0,))
        G = G_matrix(params, split)  # Eqs. (26), (28)
        return HSMCGains(
            k=split.scatter(k1, k2),
            L=split.embed((np.diag(lam), split.a, split.a), (np.diag(beta), split.a, split.b)),
            G_inv=split.embed((np.linalg.inv(G), split.a, split.a)),
            k_s=split.scatter(axis_vector(params.k, split.actuated, "k", "Eq. (26)")),
            delta=split.scatter(axis_vector(params.delta, split.actuated, "delta", "Eq. (26)")),
            switching=SWITCH_CODE[Switching(params.switching)],
            phi=float(params.boundary_layer),
        )

    @classmethod
    def diagnostics(cls, split) -> dict[str, Diagnostic]:
        """S, S1, S2 (when there is a subsystem 2), tau_eq, tau_sw and V, labelled as in the paper.

        Parameters
        ----------
        split : Split
            The decomposition: S, S1 and the controls are read on the actuated DOFs, S2 on
            the unactuated ones.

        Returns
        -------
        dict of str to Diagnostic
        """
        lab = split.labels()
        out = {"S": per_dof("S", split.a, split.actuated), "S1": per_dof("sigma", split.a, lab["eta1"])}
        if split.b:
            out["S2"] = per_dof("sigma", split.b, lab["eta2"])
        out["tau_eq"] = per_dof("tau_eq", split.a, split.actuated)
        out["tau_sw"] = per_dof("tau_sw", split.a, split.actuated)
        out["V"] = scalars("V")
        return out


__all__ = ["HSMC", "G_matrix", "HSMCGains", "HSMCInfo", "HSMCParams", "check_split", "law", "switch"]

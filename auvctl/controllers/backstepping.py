"""Backstepping ("recursion based control") of Vu et al. (2024), Eqs. (12)-(18).

The split of Eq. (11) gives two second-order subsystems, each in strict feedback form::

    eta1_dot = J11 nu1,  nu1_dot = f1 + g1 tau          (Eq. 13, the actuated part)
    eta2_dot = J22 nu2,  nu2_dot = f2 + g2 tau          (Eq. 14, the unactuated part)

Each gets the textbook two-step backstepping law (docs/reading.md)::

    e1 = eta1 - eta1d                                   (Eq. 12)
    alpha1 = J11^-1 (-c1 e1 + eta1d_dot),  e2 = nu1 - alpha1
    tau1 = g1^-1 (-c2 e2 - J11^T e1 - f1 + alpha1_dot)  (Eq. 16)
    e3 = eta2 - eta2d,  alpha2 = J22^-1 (-c3 e3 + eta2d_dot),  e4 = nu2 - alpha2
    tau2 = g2^-1 (-c4 e4 - J22^T e3 - f2 + alpha2_dot)  (Eq. 17)
    tau = alpha tau1 + beta tau2                        (Eq. 15, Eq. 18)

The paper writes ``e4 = eta2_dot - eta2d_dot``; with J22 = I that equals ``nu2 - alpha2`` only
when c3 = 0, so the textbook form ``e4 = nu2 - alpha2`` is used (and ``e2`` likewise).
``alpha1_dot`` and ``alpha2_dot`` are analytic: J11^-1 depends on psi, so its derivative brings
in the yaw rate r.

In the law every vector has one entry per DOF: e holds e1 on eta1's DOFs and e3 on eta2's, and
likewise e_vel (e2, e4), alpha (alpha1, alpha2) and the bracket w of Eqs. (16)-(17). That works
because, for every split the preconditions admit, J(psi) is block diagonal (J12 = J21 = 0) with
blocks that are rotations or identities, so J11^-1 = J11^T, J22^-1 = J22^T, and on all DOFs at
once alpha = J^T (-c e + eta_d_dot), d/dt J^-1 = J_dot^T. tau1 = g1^-1 w[a] and tau2 = g2^-1 w[b]
are the constant matrices W1, W2 applied to w.

Preconditions (checked before any run): the split has as many unactuated DOFs as actuated
ones (tau1 and tau2 must be summable, Eq. 15), or none (fully actuated, see below); J11 and J22
are invertible for every heading (which leaves J12 = J21 = 0); g1 and g2 are invertible. In
reading B (surge and heave actuated) g2 has rank 1, so Eq. (17) is undefined and the
controller refuses.

Fully actuated split: there is no subsystem 2, and Eq. (15) degenerates to ``tau = alpha tau1``
with Eq. (16) on all four DOFs (eta1 = eta, J11 = J, g1 = M^-1); ``beta``, ``c3`` and ``c4``
are not used. The Lyapunov function V1 = 1/2 (e1^T e1 + e2^T e2) then decreases as
V1_dot = -e1^T c1 e1 - e2^T c2 e2 exactly when alpha = 1.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from pydantic import Field

from auvctl.controllers.base import (
    SINGULAR_TOL,
    Controller,
    Diagnostic,
    Gains,
    PerAxis,
    PositiveFloat,
    PreconditionError,
    Reference,
    axis_vector,
    matrix_rank,
    per_dof,
    scalars,
)
from auvctl.controllers.tuning import BACKSTEPPING as TUNING
from auvctl.jit import law as jit_law
from auvctl.model import Split, rotation
from auvctl.model import plant as _plant
from auvctl.model.plant import Plant
from auvctl.model.split import f
from auvctl.model.vec import Mat4, Vec4, dot


def singular_headings(split: Split, block: str) -> list[float]:
    """Headings psi in [-pi, pi) at which J11 or J22 (``block``) of Eq. (6) is singular."""
    return list(_singular_headings(split.a, split.b, block))


@lru_cache(maxsize=64)
def _singular_headings(a: tuple[int, ...], b: tuple[int, ...], block: str) -> tuple[float, ...]:
    # J(psi) depends on the split only (Eq. 2), not on the vehicle: computed once per split
    rows, cols = (a, a) if block == "J11" else (b, b)
    grid = np.linspace(-np.pi, np.pi, 721)[:-1]  # 0.5 degree steps, includes +-pi/2 and 0
    ix = np.ix_(np.array(rows, dtype=int), np.array(cols, dtype=int))
    dets = np.array([np.linalg.det(rotation(p)[ix]) for p in grid])
    return tuple(float(p) for p in grid[np.abs(dets) < SINGULAR_TOL])


class BacksteppingParams(Gains):
    """Gains of Eqs. (15)-(17). A scalar applies to every axis; a list gives one value per axis.

    Defaults are Table 3's recoverable values (c1..c4); alpha and beta are not recoverable from
    the paper (their labels were lost in extraction) and their defaults are the project's choice.
    """

    c1: PerAxis = Field([0.15, 0.12], description="alpha1 = J11^-1(-c1 e1 + eta1d_dot), per eta1 axis (Table 3)")
    c2: PerAxis = Field([90.0, 90.0], description="Eq. (16) gain on e2, per nu1 axis (Table 3)")
    c3: PerAxis = Field([0.2, 0.2], description="alpha2 = J22^-1(-c3 e3 + eta2d_dot), per eta2 axis (Table 3)")
    c4: PerAxis = Field([0.1, 0.1], description="Eq. (17) gain on e4, per nu2 axis (Table 3)")
    alpha: PositiveFloat = Field(
        1.0, description="Eq. (15) weight of tau1 (not in the paper: 1 keeps Eq. (16) as derived)"
    )
    beta: PositiveFloat = Field(
        0.01, description="Eq. (15) weight of tau2 (not in the paper: chosen, see scenarios/case1.toml)"
    )


class BacksteppingGains(NamedTuple):
    """The law's constants, one entry per DOF (see the module docstring).

    Attributes
    ----------
    c_pos : Vec4
        c1 on eta1's DOFs, c3 on eta2's [1/s]: alpha = J^T (-c_pos e + eta_d_dot).
    c_vel : Vec4
        c2 on nu1's DOFs, c4 on nu2's [1/s]: the gains on e2 and e4 in Eqs. (16), (17).
    W1 : Mat4
        g1^-1 = Mbar (Eq. 11) at the [a, a] block, zero elsewhere: tau1 = W1 w (Eq. 16).
    W2 : Mat4
        g2^-1 at rows a, columns b, zero elsewhere: tau2 = W2 w maps the unactuated rows of the
        bracket w to the actuated inputs (Eq. 17); all zero when every DOF is actuated.
    alpha, beta : float
        The weights of tau = alpha tau1 + beta tau2 (Eq. 15).
    mask_a : Vec4
        1 on the actuated DOFs (subsystem 1), else 0: V1 sums over these.
    mask_b : Vec4
        1 on the unactuated DOFs (subsystem 2), else 0: V2 sums over these.
    """

    c_pos: Vec4  # [1/s] c1 on eta1's DOFs, c3 on eta2's
    c_vel: Vec4  # [1/s] c2 on nu1's DOFs, c4 on nu2's
    W1: Mat4  # g1^-1 = Mbar from the actuated rows of w to tau1 (Eq. 16)
    W2: Mat4  # g2^-1 from the unactuated rows of w to tau2 (Eq. 17); zero when fully actuated
    alpha: float  # Eq. (15)
    beta: float  # Eq. (15)
    mask_a: Vec4  # 1 on the actuated DOFs (subsystem 1)
    mask_b: Vec4  # 1 on the unactuated DOFs (subsystem 2)


class BacksteppingInfo(NamedTuple):
    """The law's diagnostics, one entry per DOF.

    Attributes
    ----------
    e : Vec4
        e1 = eta1 - eta1d on eta1's DOFs, e3 = eta2 - eta2d on eta2's (Eq. 12) [m, rad].
    e_vel : Vec4
        e2 = nu1 - alpha1 on nu1's DOFs, e4 = nu2 - alpha2 on nu2's [m/s, rad/s].
    alpha : Vec4
        The virtual controls alpha1, alpha2: the body velocities the position errors ask for
        [m/s, rad/s].
    alpha_dot : Vec4
        Their analytic time derivatives [m/s^2, rad/s^2].
    tau1 : Vec4
        tau1 = g1^-1 (...) of Eq. (16), on the actuated DOFs (zero elsewhere) [N, N m].
    tau2 : Vec4
        tau2 = g2^-1 (...) of Eq. (17), also on the actuated DOFs (zero when fully actuated)
        [N, N m].
    V1 : float
        1/2 (e1^T e1 + e2^T e2), the Lyapunov function of subsystem 1.
    V2 : float
        1/2 (e3^T e3 + e4^T e4), that of subsystem 2 (0 when fully actuated).
    """

    e: Vec4  # e1 on eta1's DOFs, e3 on eta2's (Eq. 12)
    e_vel: Vec4  # e2 = nu1 - alpha1, e4 = nu2 - alpha2
    alpha: Vec4  # alpha1, alpha2
    alpha_dot: Vec4  # their time derivatives
    tau1: Vec4  # Eq. (16), on the actuated DOFs
    tau2: Vec4  # Eq. (17), on the actuated DOFs
    V1: float  # 1/2 (e1^T e1 + e2^T e2)
    V2: float  # 1/2 (e3^T e3 + e4^T e4)


@jit_law
def law(
    t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: BacksteppingGains
) -> tuple[Vec4, BacksteppingInfo]:
    """tau = alpha tau1 + beta tau2 of Eqs. (12)-(18); see the module docstring.

    Parameters
    ----------
    t : float
        Time of the sample [s] (unused: the law depends on t only through ``ref``).
    eta : Vec4
        Measured position and heading [x, y, z, psi] [m, m, m, rad], world frame.
    nu : Vec4
        Measured body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s].
    ref : Reference
        eta_d and its first two derivatives at ``t`` (``tau_ff`` is not used).
    model : Plant
        The vehicle the controller believes in: f = f(model, nu) of Eq. (11).
    g : BacksteppingGains
        The constants of :meth:`Backstepping.make_gains`.

    Returns
    -------
    tau : Vec4
        The force per DOF [N, N, N, N m]; zero on the unactuated DOFs (W1 and W2 have rows on
        the actuated DOFs only).
    info : BacksteppingInfo
        The errors, virtual controls, tau1, tau2 and Lyapunov functions at this sample.
    """
    J = _plant.rotation(eta[3])  # Eq. (2): J11 on a, J22 on b, J12 = J21 = 0 for the splits admitted
    J_dot = _plant.rotation_dot(eta[3], nu[3])  # d/dt J(psi), psi_dot = r
    e = eta - ref.eta  # e1, e3 (Eq. 12)
    e_dot = J @ nu - ref.eta_dot  # Eq. (1)
    v = -g.c_pos * e + ref.eta_dot
    alpha = J.T @ v  # alpha1 = J11^-1 (-c1 e1 + eta1d_dot), alpha2 likewise (J11^-1 = J11^T)
    e_vel = nu - alpha  # e2 = nu1 - alpha1, e4 = nu2 - alpha2
    alpha_dot = J_dot.T @ v + J.T @ (-g.c_pos * e_dot + ref.eta_ddot)  # d/dt J^-1 = J_dot^T
    w = -g.c_vel * e_vel - J.T @ e - f(model, nu) + alpha_dot  # the brackets of Eqs. (16), (17)
    tau1 = g.W1 @ w  # Eq. (16)
    tau2 = g.W2 @ w  # Eq. (17)
    V1 = 0.5 * dot(g.mask_a, e * e + e_vel * e_vel)
    V2 = 0.5 * dot(g.mask_b, e * e + e_vel * e_vel)
    info = BacksteppingInfo(e, e_vel, alpha, alpha_dot, tau1, tau2, V1, V2)
    return g.alpha * tau1 + g.beta * tau2, info  # Eq. (15), Eq. (18)


def check_split(params: BacksteppingParams, split: Split) -> None:
    """Preconditions of Eqs. (15)-(17) for ``split`` (raises PreconditionError, naming the matrix).

    Checked: at least one DOF actuated; as many unactuated DOFs as actuated ones, or none; g1
    and g2 of full rank; J11 and J22 regular at every heading (hence J block diagonal); and
    each per-axis gain list as long as its subsystem.

    Parameters
    ----------
    params : BacksteppingParams
        The gains c1..c4, alpha, beta.
    split : Split
        The decomposition the law would be built on.

    Raises
    ------
    PreconditionError
        When any condition fails; rank and heading problems are reported together, in one
        message.
    """
    na, nb = len(split.a), len(split.b)
    labels = split.labels()
    problems: list[str] = []
    if na == 0:
        raise PreconditionError("no DOF is actuated, so Eq. (16) has no input tau1")
    if nb and nb != na:
        raise PreconditionError(
            f"the split has {na} actuated and {nb} unactuated DOFs; Eq. (15) adds tau1 ({na} values) and "
            f"tau2 = g2^-1(...) of Eq. (17), which needs g2 = -M22^-1 M21 Mbar^-1 square ({nb}x{na}) and "
            "invertible: backstepping needs two actuated inputs (or all four DOFs actuated)"
        )
    r1 = matrix_rank(split.g1)
    if r1 < na:
        problems.append(f"g1 = Mbar^-1 (Eq. 11) has rank {r1} of {na}, so tau1 = g1^-1(...) of Eq. (16) is undefined")
    if nb:
        r2 = matrix_rank(split.g2)
        if r2 < na:
            problems.append(
                f"g2 = -M22^-1 M21 Mbar^-1 (Eq. 11) has rank {r2} of {na} (M21, rows {', '.join(split.unactuated)} "
                f"x columns {', '.join(split.actuated)}, has rank {matrix_rank(split.M21)}), so "
                "tau2 = g2^-1(-c4 e4 - J22^T e3 - f2 + alpha2_dot) of Eq. (17) is undefined"
            )
    blocks = (("J11", "alpha1 = J11^-1(...) of Eq. (16)", "eta1"), ("J22", "alpha2 = J22^-1(...) of Eq. (17)", "eta2"))
    for block, eq, sub in blocks:
        if block == "J22" and not nb:
            continue
        bad = singular_headings(split, block)
        if bad:
            A = split.J_blocks(bad[0])[0 if block == "J11" else 3]
            degs = ", ".join(f"{np.degrees(p):+.0f} deg" for p in bad[:4])
            problems.append(
                f"{block} (rows {', '.join(labels[sub])} of J(psi), Eq. 2/6) has rank {matrix_rank(A)} of {len(A)} "
                f"at psi = {degs}, so {eq} is undefined there"
            )
    if problems:
        raise PreconditionError("; ".join(problems))
    # J11, J22 invertible at every heading leaves J block diagonal in the split, which the law uses
    for psi in (0.3, 1.2, 2.5):
        _, J12, J21, _ = split.J_blocks(psi)
        assert not J12.any() and not J21.any(), "J11, J22 regular at every heading implies J12 = J21 = 0"
    axis_vector(params.c1, labels["eta1"], "c1", "alpha1 of Eq. (16)")
    axis_vector(params.c2, labels["nu1"], "c2", "Eq. (16)")
    if nb:
        axis_vector(params.c3, labels["eta2"], "c3", "alpha2 of Eq. (17)")
        axis_vector(params.c4, labels["nu2"], "c4", "Eq. (17)")


class Backstepping(Controller):
    """Eqs. (12)-(18): backstepping on each subsystem of Eq. (11), mixed by Eq. (15)."""

    name = "backstepping"
    tuning = TUNING
    summary = "backstepping per subsystem (Eqs. 16-17), tau = alpha tau1 + beta tau2 (Eq. 15)"
    Params = BacksteppingParams
    Info = BacksteppingInfo
    law = staticmethod(law)

    @classmethod
    def check(cls, params, split):
        """Preconditions of Eqs. (15)-(17): see :func:`check_split`.

        Parameters
        ----------
        params : BacksteppingParams
            The gains c1..c4, alpha, beta.
        split : Split
            The decomposition the law would be built on.

        Raises
        ------
        PreconditionError
            When the law is undefined for ``split``.
        """
        check_split(params, split)

    def make_gains(self, params, split):
        """c_pos, c_vel, the constant inverses g1^-1 = Mbar and g2^-1, alpha, beta (see
        :class:`BacksteppingGains`).

        Parameters
        ----------
        params : BacksteppingParams
            The gains; c3 and c4 are ignored when every DOF is actuated.
        split : Split
            The decomposition (its Mbar, g2, DOF indices and masks).

        Returns
        -------
        BacksteppingGains
        """
        lab = split.labels()
        c1 = axis_vector(params.c1, lab["eta1"], "c1", "Eq. (16)")
        c2 = axis_vector(params.c2, lab["nu1"], "c2", "Eq. (16)")
        if split.b:
            c3 = axis_vector(params.c3, lab["eta2"], "c3", "Eq. (17)")
            c4 = axis_vector(params.c4, lab["nu2"], "c4", "Eq. (17)")
            W2 = split.embed((np.linalg.inv(split.g2), split.a, split.b))  # Eq. (17)
        else:
            c3 = c4 = np.zeros(0)
            W2 = split.embed()
        return BacksteppingGains(
            c_pos=split.scatter(c1, c3),
            c_vel=split.scatter(c2, c4),
            W1=split.embed((split.Mbar, split.a, split.a)),  # g1^-1 = Mbar (Eq. 11)
            W2=W2,
            alpha=float(params.alpha),
            beta=float(params.beta),
            mask_a=split.mask_a,
            mask_b=split.mask_b,
        )

    @classmethod
    def diagnostics(cls, split) -> dict[str, Diagnostic]:
        """e1, e2, alpha1, alpha1_dot, tau1 (and e3, e4, alpha2, alpha2_dot, tau2) and V.

        Parameters
        ----------
        split : Split
            The decomposition: e1, e2, alpha1 are read on the actuated DOFs, e3, e4, alpha2
            on the unactuated ones (present only when there are any).

        Returns
        -------
        dict of str to Diagnostic
            ``V`` holds V1 and V2, or V1 alone when every DOF is actuated.
        """
        lab, a, b = split.labels(), split.a, split.b
        out = {
            "e1": per_dof("e", a, lab["eta1"]),
            "e2": per_dof("e_vel", a, lab["nu1"]),
            "alpha1": per_dof("alpha", a, lab["nu1"]),
            "alpha1_dot": per_dof("alpha_dot", a, lab["nu1"]),
            "tau1": per_dof("tau1", a, split.actuated),
        }
        if b:
            out.update(
                e3=per_dof("e", b, lab["eta2"]),
                e4=per_dof("e_vel", b, lab["nu2"]),
                alpha2=per_dof("alpha", b, lab["nu2"]),
                alpha2_dot=per_dof("alpha_dot", b, lab["nu2"]),
                tau2=per_dof("tau2", a, split.actuated),
                V=scalars("V1", "V2"),
            )
        else:
            out["V"] = scalars("V1")
        return out


__all__ = ["Backstepping", "BacksteppingGains", "BacksteppingInfo", "BacksteppingParams", "check_split", "law"]

"""LQR on the model linearised at hover, with model feedforward and optional integral action.

The law (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
Ch. 16, "linear quadratic optimal control") acts on the body-frame errors and the model
feedforward ``tau_ff`` of :func:`auvctl.controllers.baseline.tracking`::

    x = [e_p, nu - nu_r, z_p],   z_p_dot = e_p          (e_p: the regulated positions; z_p if integral)
    tau = tau_ff - K x

with the gain ``K = R^-1 B^T P`` of the hover linearisation (A, B), Bryson's rule weights Q, R
and the Riccati equation: :mod:`auvctl.controllers.lqr_design` computes it once when the
controller is built, and refuses an (A, B) that is not stabilisable.

**Sampling.** The design is continuous-time while the loop holds the command over each step dt:
with ``|lambda| dt`` of the fastest closed-loop pole near 1 or above, the sampled loop loses its
margins or goes unstable. :meth:`LQR.design` records that pole (``closed_loop_fastest_pole``);
the defaults keep it at 17 rad/s on a BlueROV2 Heavy (0.17 at dt = 0.01 s). The controller is
not told dt when it is built, so it cannot check this itself.

**Integral action** (optional, on by default): z_p integrates e_p by backward Euler at the
samples; conditional integration holds it while any actuated input was not carried out
(``ref.tau_lim`` against the previous command) when ``anti_windup`` is on.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from auvctl.controllers.base import Controller, Diagnostic, Reference, per_dof
from auvctl.controllers.baseline import saturated, tracking
from auvctl.controllers.lqr_design import (
    DEFAULT_FORCE,
    HOVER,
    Design,
    LQRParams,
    design,
    linearise,
    unstabilisable,
)
from auvctl.controllers.tuning import LQR as TUNING
from auvctl.jit import law as jit_law
from auvctl.model.plant import Plant
from auvctl.model.vec import ONES, Mat4, Vec4, mat4, vec4


class LQRGains(NamedTuple):
    """The law's constants: K split by state blocks and placed on DOF rows and columns.

    Attributes
    ----------
    K_e : Mat4
        K's columns of the position errors: rows the actuated DOFs, columns the regulated positions.
    K_v : Mat4
        K's columns of the velocity errors (all four velocities).
    K_z : Mat4
        K's columns of the integrators (zero without integral action).
    M : Mat4
        The model's inertia matrix (feedforward).
    mask : Vec4
        1 on the regulated DOFs.
    integral : float
        1 with integral action, else 0.
    anti_windup : float
        1: hold the integrators while an input saturates.
    """

    K_e: Mat4
    K_v: Mat4
    K_z: Mat4
    M: Mat4
    mask: Vec4
    integral: float
    anti_windup: float


class LQRState(NamedTuple):
    """The integrators, the previous command and time (see :class:`~auvctl.controllers.pid.PIDState`).

    Attributes
    ----------
    z : Vec4
        Integral of the body-frame position error on the regulated DOFs [m s, rad s].
    tau_prev : Vec4
        The previous command [N, N m].
    t_prev : float
        The previous sample's time [s].
    started : float
        0 before the first sample, then 1.
    """

    z: Vec4
    tau_prev: Vec4
    t_prev: float
    started: float


class LQRInfo(NamedTuple):
    """The law's diagnostics, one entry per DOF.

    Attributes
    ----------
    e : Vec4
        Body-frame position error on the regulated DOFs [m, rad].
    e_v : Vec4
        Velocity error nu - nu_r [m/s, rad/s].
    z : Vec4
        The integrator [m s, rad s].
    tau_ff : Vec4
        The model feedforward [N, N m].
    """

    e: Vec4
    e_v: Vec4
    z: Vec4
    tau_ff: Vec4


@jit_law
def law(
    t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: LQRGains, s: LQRState
) -> tuple[Vec4, LQRInfo, LQRState]:
    """tau = tau_ff - K x with x = [e_p, nu - nu_r, z_p]; see the module docstring.

    Parameters
    ----------
    t : float
        Time of the sample [s].
    eta, nu : Vec4
        Measured position [m, rad] (world) and body velocity [m/s, rad/s].
    ref : Reference
        eta_d and its derivatives (feedforward), and tau_lim (anti-windup).
    model : Plant
        The controller's model (feedforward).
    g : LQRGains
        The constants of :meth:`LQR.make_gains`.
    s : LQRState
        The integrators, the previous command and time.

    Returns
    -------
    tau : Vec4
        The force per DOF [N, N, N, N m]; zero on the unactuated DOFs (K has rows there only).
    info : LQRInfo
        Errors, integrator and feedforward.
    state : LQRState
        The state for the next sample.
    """
    e, e_v, tau_ff, tracked, _ = tracking(eta, nu, ref, model, g.M, g.mask)
    e_v = e_v + (ONES - g.mask) * nu  # the velocities not regulated are regulated to 0
    dt = (t - s.t_prev) * s.started
    hold = ONES - saturated(ref.tau_lim, s.tau_prev) * (s.started * g.anti_windup)
    held = min(hold[0], hold[1], hold[2], hold[3])  # one input saturated holds every integrator
    z = tracked * (s.z + (dt * held * g.integral) * e)  # z_p_dot = e_p, backward Euler
    tau = tau_ff - (g.K_e @ e + g.K_v @ e_v + g.K_z @ z)  # u = -K x (Fossen 2021, Ch. 16)
    return tau, LQRInfo(e, e_v, z, tau_ff), LQRState(z, tau, t, 1.0)


class LQR(Controller):
    """LQR on the hover linearisation, with model feedforward and optional integral action (Fossen 2021, Ch. 16)."""

    name = "lqr"
    tuning = TUNING
    summary = (
        "LQR on the hover linearisation (Riccati, Bryson weights), model feedforward, integral (Fossen 2021, Ch. 16)"
    )
    Params = LQRParams
    Info = LQRInfo
    State = LQRState
    law = staticmethod(law)

    @classmethod
    def check(cls, params, split):
        """(A, B) stabilisable and per-axis lists as long as the actuated DOFs: see :func:`design`.

        Parameters
        ----------
        params : LQRParams
            The weights.
        split : Split
            The decomposition the law would be built on.

        Raises
        ------
        PreconditionError
            Naming the modes no input moves.
        """
        design(params, split)

    def make_gains(self, params, split):
        """K from :func:`design`, placed on DOF rows and columns, with M and the masks.

        Parameters
        ----------
        params : LQRParams
            The weights.
        split : Split
            The controller's model.

        Returns
        -------
        LQRGains
        """
        d = self._design = design(params, split)
        p, n_p, a = d.positions, len(d.positions), list(split.a)
        K_z = d.K[:, n_p + 4 :] if params.integral else np.zeros((len(a), n_p))
        mask = np.zeros(4)
        mask[p] = 1.0
        return LQRGains(
            K_e=split.embed((d.K[:, :n_p], a, p)),
            K_v=split.embed((d.K[:, n_p : n_p + 4], a, range(4))),
            K_z=split.embed((K_z, a, p)),
            M=mat4(split.vehicle.M),
            mask=vec4(mask),
            integral=1.0 if params.integral else 0.0,
            anti_windup=1.0 if params.anti_windup else 0.0,
        )

    def design(self) -> dict[str, Any]:
        """A, B, Q, R and K as lists (the manifest's ``controller.design``), with the states and inputs named."""
        d = self._design
        poles = np.linalg.eigvals(d.A - d.B @ d.K)
        return {
            "linearisation": HOVER,
            "states": d.states,
            "inputs": d.inputs,
            **{k: getattr(d, k).tolist() for k in ("A", "B", "Q", "R", "K")},
            "closed_loop_max_real_pole": float(poles.real.max()),
            "closed_loop_fastest_pole": float(np.abs(poles).max()),  # |lambda| dt << 1 for the sampled loop
        }

    @classmethod
    def diagnostics(cls, split) -> dict[str, Diagnostic]:
        """e, e_v, the integrator z and the feedforward, on the actuated DOFs.

        Parameters
        ----------
        split : Split
            The decomposition.

        Returns
        -------
        dict of str to Diagnostic
        """
        lab = split.labels()
        return {
            "e": per_dof("e", split.a, lab["eta1"]),
            "e_v": per_dof("e_v", split.a, lab["nu1"]),
            "z": per_dof("z", split.a, lab["eta1"]),
            "tau_ff": per_dof("tau_ff", split.a, split.actuated),
        }


__all__ = [
    "DEFAULT_FORCE",
    "HOVER",
    "LQR",
    "Design",
    "LQRGains",
    "LQRInfo",
    "LQRParams",
    "LQRState",
    "design",
    "law",
    "linearise",
    "unstabilisable",
]

"""PID per DOF with model feedforward and anti-windup: the baseline a reviewer asks for first.

The MIMO nonlinear PID of Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion
Control*, 2nd ed., Ch. 15 ("PID control with acceleration feedforward"), written per DOF in the
body frame on the errors ``e``, ``e_v`` and the model feedforward ``tau_ff`` of
:func:`~auvctl.controllers.baseline.tracking` (their equations are in :mod:`auvctl.controllers.baseline`)::

    tau = tau_ff - Kp e - Kd e_v - Ki z,   z_dot = e           (per DOF; z: the law's state)

**Gains by pole placement** (Fossen 2021, Ch. 15, "pole placement" of the mass-damper-spring
``m e_ddot + d e_dot + k e = 0``), per DOF, with ``m = M[i, i]`` and ``d = D_lin[i, i]`` of the
controller's model::

    Kp = m w_n^2,   Kd = 2 zeta w_n m - d,   Ki = Kp w_n / 10

so the closed loop ``m s^3 + (d + Kd) s^2 + Kp s + Ki`` has the poles of
``(s^2 + 2 zeta w_n s + w_n^2)`` and one near ``-w_n / 10`` (the integrator ten times slower).
``kp``, ``kd``, ``ki`` override these where given.

**Missions.** Where ``ref.track[i] == 0`` the DOF is speed-controlled: a PI on the speed error
with the same pole placement (``m e_v_dot + d e_v = -Kd e_v - Kp z_s``, ``z_s_dot = e_v``:
the speed loop's P is the position loop's Kd, its I the position loop's Kp); heading and depth
follow ``eta_d`` (``track = 1``). The integrator of the mode a DOF is not in is reset to zero.

**Anti-windup** (Astrom and Hagglund 2006, *Advanced PID Control*, Section 3.5), from the
previous command ``tau_prev`` (the state) and what the actuators made of it, ``ref.tau_lim``:

- ``back-calculation``: ``z_dot = e - (tau_lim - tau_prev) / (Ki T_t)`` (``z_s`` alike, with
  Kp), tracking time ``T_t = sqrt(T_i T_d)`` with ``T_i = Kp / Ki = 10 / w_n`` and the closed
  loop's ``T_d = 2 zeta / w_n`` (Astrom and Hagglund's rule of thumb);
- ``conditional``: a DOF's integrator stops while its previous command was not carried out
  (``|tau_lim - tau_prev| > 1e-6 (1 + |tau_prev|)``);
- ``off``: the plain integrator, which winds up.

The integrator is integrated by backward Euler at the samples, ``z_k = z_k-1 + (t_k - t_k-1) e_k``,
over the sample interval the law measures from its own state (none at its first call).

**Preconditions.** PID drives a DOF through its own input: by default it controls every actuated
DOF of the scenario and leaves the others to themselves (case 1: surge and sway; heave and yaw get
no force, which ``controller.design.controlled`` records). ``dofs`` names the DOFs to control
explicitly; one that is not actuated is refused.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

import numpy as np
from pydantic import Field

from auvctl.controllers.base import (
    Controller,
    Diagnostic,
    Gains,
    NonNegativePerAxis,
    PerAxis,
    PreconditionError,
    Reference,
    axis_vector,
    per_dof,
)
from auvctl.controllers.baseline import DofNames, saturated, tracking
from auvctl.controllers.tuning import PID as TUNING
from auvctl.dofs import DOFS
from auvctl.jit import law as jit_law
from auvctl.model import Split
from auvctl.model.plant import Plant
from auvctl.model.vec import ONES, Mat4, Vec4, mat4
from auvctl.scenario.types import Number


class AntiWindup(StrEnum):
    """How the PID's integrator behaves while the actuators saturate (see the module docstring)."""

    BACK_CALCULATION = "back-calculation"
    CONDITIONAL = "conditional"
    OFF = "off"


ANTI_WINDUP_CODE = {AntiWindup.OFF: 0, AntiWindup.BACK_CALCULATION: 1, AntiWindup.CONDITIONAL: 2}


class PIDParams(Gains):
    """Pole placement per DOF (Fossen 2021, Ch. 15); a scalar applies to every actuated DOF, a list
    gives one value per actuated DOF in input order."""

    w_n: PerAxis = Field(1.0, description="closed-loop natural frequency per actuated DOF [rad/s]")
    zeta: PerAxis = Field(1.0, description="closed-loop relative damping per actuated DOF")
    kp: NonNegativePerAxis | None = Field(None, description="Kp override [N/m, N m/rad]; default m w_n^2")
    kd: Number | list[Number] | None = Field(
        None, description="Kd override [N s/m, N m s/rad]; default 2 zeta w_n m - d"
    )
    ki: NonNegativePerAxis | None = Field(None, description="Ki override [N/(m s), N m/(rad s)]; default Kp w_n / 10")
    anti_windup: AntiWindup = Field(
        AntiWindup.BACK_CALCULATION, description="back-calculation, conditional (integration) or off"
    )
    dofs: DofNames | None = Field(
        None, description="the DOFs the PID controls (each must be actuated; default: every actuated DOF)"
    )


class PIDGains(NamedTuple):
    """The law's constants, one entry per DOF (zero on the DOFs the PID does not control).

    Attributes
    ----------
    kp, kd, ki : Vec4
        Kp [N/m, N m/rad], Kd [N s/m, N m s/rad], Ki [N/(m s), N m/(rad s)] per DOF.
    aw_z : Vec4
        1 / (Ki T_t), the back-calculation gain of the position integrator [m s / N per s].
    aw_s : Vec4
        1 / (Kp T_t), that of the speed integrator.
    M : Mat4
        The model's inertia matrix M = M_RB + M_A (for the feedforward M nu_r_dot).
    mask : Vec4
        1 on the DOFs the PID controls, else 0.
    anti_windup : int
        :data:`ANTI_WINDUP_CODE`: 0 off, 1 back-calculation, 2 conditional integration.
    """

    kp: Vec4
    kd: Vec4
    ki: Vec4
    aw_z: Vec4  # 1 / (Ki T_t) (Astrom and Hagglund 2006, Section 3.5)
    aw_s: Vec4  # 1 / (Kp T_t)
    M: Mat4  # M = M_RB + M_A of the controller's model
    mask: Vec4  # 1 on the controlled DOFs
    anti_windup: int  # ANTI_WINDUP_CODE


class PIDState(NamedTuple):
    """What the PID carries from one sample to the next.

    Attributes
    ----------
    z : Vec4
        The position integrator, integral of the body-frame error e on position-tracked DOFs [m s, rad s].
    z_s : Vec4
        The speed integrator, integral of e_v = nu - nu_d on speed-controlled DOFs [m, rad].
    tau_prev : Vec4
        The previous command (anti-windup compares it with ``ref.tau_lim``) [N, N m].
    t_prev : float
        The previous sample's time [s].
    started : float
        0 before the first sample, 1 after (no integration at the first call).
    """

    z: Vec4
    z_s: Vec4
    tau_prev: Vec4
    t_prev: float
    started: float


class PIDInfo(NamedTuple):
    """The law's diagnostics, one entry per DOF.

    Attributes
    ----------
    e : Vec4
        e = R^T (eta - eta_d) on position-tracked DOFs, else 0 [m, rad].
    e_v : Vec4
        e_v = nu - nu_r on the controlled DOFs [m/s, rad/s].
    z : Vec4
        The position integrator after this sample [m s, rad s].
    z_s : Vec4
        The speed integrator after this sample [m, rad].
    tau_i : Vec4
        The integral action -(Ki z + Kp z_s) [N, N m].
    tau_ff : Vec4
        The model feedforward M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g [N, N m].
    """

    e: Vec4
    e_v: Vec4
    z: Vec4
    z_s: Vec4
    tau_i: Vec4
    tau_ff: Vec4


@jit_law
def law(
    t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: PIDGains, s: PIDState
) -> tuple[Vec4, PIDInfo, PIDState]:
    """tau = tau_ff - Kp e - Kd e_v - Ki z (speed DOFs: - Kd e_v - Kp z_s); see the module docstring.

    Parameters
    ----------
    t : float
        Time of the sample [s]; the integrators advance by t - t_prev.
    eta : Vec4
        Measured position and heading [m, m, m, rad], world frame.
    nu : Vec4
        Measured body velocity [m/s, m/s, m/s, rad/s].
    ref : Reference
        eta_d, its derivatives, nu_d and track, and tau_lim (for the anti-windup).
    model : Plant
        The vehicle the controller believes in (feedforward).
    g : PIDGains
        The constants of :meth:`PID.make_gains`.
    s : PIDState
        The integrators, the previous command and time.

    Returns
    -------
    tau : Vec4
        The force per DOF [N, N, N, N m]; zero on the DOFs not controlled.
    info : PIDInfo
        Errors, integrators, integral action and feedforward at this sample.
    state : PIDState
        The state for the next sample.
    """
    e, e_v, tau_ff, tracked, speed = tracking(eta, nu, ref, model, g.M, g.mask)
    dt = (t - s.t_prev) * s.started
    windup = (ref.tau_lim - s.tau_prev) * s.started  # what the actuators could not carry out
    if g.anti_windup == 1:  # back-calculation (Astrom and Hagglund 2006, Eq. 3.19)
        z = tracked * (s.z + dt * (e - g.aw_z * windup))
        z_s = speed * (s.z_s + dt * (e_v - g.aw_s * windup))
    elif g.anti_windup == 2:  # conditional integration: hold while saturated
        hold = ONES - saturated(ref.tau_lim, s.tau_prev) * s.started
        z = tracked * (s.z + dt * hold * e)
        z_s = speed * (s.z_s + dt * hold * e_v)
    else:
        z = tracked * (s.z + dt * e)
        z_s = speed * (s.z_s + dt * e_v)
    tau_i = -(g.ki * z + g.kp * z_s)
    tau = g.mask * (tau_ff - g.kp * e - g.kd * e_v + tau_i)  # Fossen 2021, Ch. 15: PID plus feedforward
    return tau, PIDInfo(e, e_v, z, z_s, tau_i, tau_ff), PIDState(z, z_s, tau, t, 1.0)


def pole_placement(params: PIDParams, split: Split) -> dict[str, np.ndarray]:
    """Kp, Kd, Ki and the tracking time T_t per actuated DOF (input order), from the model.

    Parameters
    ----------
    params : PIDParams
        w_n and zeta (and any kp, kd, ki override).
    split : Split
        The controller's model: m = M[i, i] and d = D_lin[i, i] of each actuated DOF i.

    Returns
    -------
    dict of str to numpy.ndarray
        ``kp``, ``kd``, ``ki``, ``T_t``, each of shape ``(len(split.a),)``.

    Raises
    ------
    PreconditionError
        When a per-axis list has the wrong length.
    """
    axes = split.actuated
    ia = list(split.a)
    m = np.diag(split.vehicle.M)[ia]
    d = np.diag(split.vehicle.D_lin)[ia]
    w = axis_vector(params.w_n, axes, "w_n", "the pole placement (Fossen 2021, Ch. 15)")
    zeta = axis_vector(params.zeta, axes, "zeta", "the pole placement (Fossen 2021, Ch. 15)")
    kp = m * w**2  # Kp = m w_n^2
    kd = 2.0 * zeta * w * m - d  # Kd = 2 zeta w_n m - d
    ki = kp * w / 10.0  # Ki = Kp w_n / 10
    if params.kp is not None:
        kp = axis_vector(params.kp, axes, "kp", "tau = tau_ff - Kp e - Kd e_v - Ki z")
    if params.kd is not None:
        kd = axis_vector(params.kd, axes, "kd", "tau = tau_ff - Kp e - Kd e_v - Ki z")
    if params.ki is not None:
        ki = axis_vector(params.ki, axes, "ki", "tau = tau_ff - Kp e - Kd e_v - Ki z")
    T_t = np.sqrt((10.0 / w) * (2.0 * zeta / w))  # T_t = sqrt(T_i T_d) (Astrom and Hagglund 2006, Section 3.5)
    return {"kp": kp, "kd": kd, "ki": ki, "T_t": T_t}


def _inverse_or_zero(x: np.ndarray) -> np.ndarray:
    """1 / x where x > 0, else 0."""
    out = np.zeros_like(x)
    np.divide(1.0, x, out=out, where=x > 0)
    return out


def controlled_dofs(params: PIDParams, split: Split) -> list[str]:
    """The DOFs the PID controls: ``dofs`` as given, or every actuated DOF of the split."""
    return list(params.dofs) if params.dofs is not None else list(split.actuated)


class PID(Controller):
    """PID per DOF in the body frame with model feedforward and anti-windup (Fossen 2021, Ch. 15)."""

    name = "pid"
    tuning = TUNING
    summary = "PID per DOF, body frame, model feedforward, anti-windup; gains by pole placement (Fossen 2021, Ch. 15)"
    Params = PIDParams
    Info = PIDInfo
    State = PIDState
    law = staticmethod(law)
    missions = True

    @classmethod
    def check(cls, params, split):
        """Every DOF in ``dofs`` actuated, per-axis lists as long as the actuated DOFs.

        Parameters
        ----------
        params : PIDParams
            The gains and the DOFs to control.
        split : Split
            The decomposition the law would be built on.

        Raises
        ------
        PreconditionError
            Naming the unactuated DOFs and the two ways out.
        """
        dofs = controlled_dofs(params, split)
        missing = [d for d in dofs if d not in split.actuated]
        if missing:
            ok = [d for d in dofs if d in split.actuated]
            raise PreconditionError(
                f"pid controls each DOF of controllers.pid.dofs (here {', '.join(dofs)}) through its own input, "
                f"but {', '.join(missing)} {'is' if len(missing) == 1 else 'are'} not actuated in this scenario "
                f"(actuated: {', '.join(split.actuated)}), so its error has no force to act on; set "
                f"controllers.pid.dofs = {ok!r} to leave {', '.join(missing)} uncontrolled, or actuate "
                f"{'it' if len(missing) == 1 else 'them'}"
            )
        pole_placement(params, split)

    def make_gains(self, params, split):
        """Kp, Kd, Ki by pole placement (or as given), the anti-windup gains, M and the mask.

        Parameters
        ----------
        params : PIDParams
            The gains.
        split : Split
            The controller's model (M, D_lin) and its actuated DOFs.

        Returns
        -------
        PIDGains
        """
        pp = pole_placement(params, split)
        dofs = controlled_dofs(params, split)
        controlled = np.array([1.0 if DOFS[i] in dofs else 0.0 for i in split.a])
        kp, kd, ki = pp["kp"] * controlled, pp["kd"] * controlled, pp["ki"] * controlled
        return PIDGains(
            kp=split.scatter(kp),
            kd=split.scatter(kd),
            ki=split.scatter(ki),
            aw_z=split.scatter(_inverse_or_zero(ki * pp["T_t"])),
            aw_s=split.scatter(_inverse_or_zero(kp * pp["T_t"])),
            M=mat4(split.vehicle.M),
            mask=split.scatter(controlled),
            anti_windup=ANTI_WINDUP_CODE[AntiWindup(params.anti_windup)],
        )

    def design(self):
        """The gains per actuated DOF as designed (recorded in the manifest's ``controller.design``)."""
        pp = pole_placement(self.params, self.split)
        return {
            "dofs": list(self.split.actuated),
            "controlled": [d for d in self.split.actuated if d in controlled_dofs(self.params, self.split)],
            **{k: [float(x) for x in v] for k, v in pp.items()},
        }

    @classmethod
    def diagnostics(cls, split) -> dict[str, Diagnostic]:
        """e, e_v, the integrators z and z_s, the integral action and the feedforward, on the actuated DOFs.

        Parameters
        ----------
        split : Split
            The decomposition: every diagnostic is read on the actuated DOFs.

        Returns
        -------
        dict of str to Diagnostic
        """
        lab = split.labels()
        return {
            "e": per_dof("e", split.a, lab["eta1"]),
            "e_v": per_dof("e_v", split.a, lab["nu1"]),
            "z": per_dof("z", split.a, lab["eta1"]),
            "z_s": per_dof("z_s", split.a, lab["nu1"]),
            "tau_i": per_dof("tau_i", split.a, split.actuated),
            "tau_ff": per_dof("tau_ff", split.a, split.actuated),
        }


__all__ = [
    "ANTI_WINDUP_CODE",
    "PID",
    "AntiWindup",
    "PIDGains",
    "PIDInfo",
    "PIDParams",
    "PIDState",
    "law",
    "pole_placement",
    "saturated",
    "tracking",
]

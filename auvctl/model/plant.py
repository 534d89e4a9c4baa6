"""The plant of Vu et al. (2024), Eqs. (1)-(5), with actuators and an ocean current, compiled.

State ``[eta, nu]`` with ``eta = [x, y, z, psi]`` (world frame, z positive up, so the paper's
z = -10 is 10 m below the surface) and ``nu = [u, v, w, r]`` (body frame, velocity over
ground)::

    eta_dot = J(psi) nu                                  (Eq. 1, first line)
    M nu_dot + C(nu) nu + D(nu) nu = tau                 (Eq. 1, second line)

Every function here is written once, compiled by numba, and used by the simulation loop, by
the control laws (the split's f1, f2 of Eq. 11 are :func:`kinetics` at tau = 0) and, through
:class:`~auvctl.model.vehicle.Vehicle`, by analyses and tests. Vectors are
:class:`~auvctl.model.vec.Vec4`, matrices :class:`~auvctl.model.vec.Mat4`.

Beyond the paper (each absent unless a scenario asks for it; absent, the plant is exactly the
paper's, to the last bit):

- **Ocean current** (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and Motion
  Control*, 2nd ed., Section 10.3, irrotational current): a horizontal current
  ``V_c = (V_x, V_y)`` in the world frame, held over each step, is seen in the body frame as
  ``nu_c = R(psi)^T V_c`` (:func:`body_current`). The kinetics act on the relative velocity
  ``nu_r = nu - nu_c``: ``M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau`` with the paper's
  lumped M and C, and ``eta_dot = J(psi) nu = J(psi) nu_r + [V_c; 0, 0]``. The state keeps the
  velocity over ground, ``nu = nu_r + nu_c``, whose derivative adds ``d/dt nu_c = r dR^T/dpsi V_c``
  (:func:`body_current_rate`; V_c is constant within a step).
- **Actuators**: the force ``tau_act`` the actuators deliver is a plant state when an input
  has a first-order lag ``T d(tau_act)/dt = tau_lim - tau_act`` (:class:`Actuators`); the
  disturbance of Section 4 adds to it: ``tau = tau_act + Delta``. Saturation and rate limit,
  which make ``tau_lim`` out of the controller's command, act at the samples (see
  :mod:`auvctl.sim.loop` and docs/equations.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from auvctl.jit import njit
from auvctl.model.vec import Mat4, O, Rot4, Vec4, absolute


class Plant(NamedTuple):
    """The constants of Eqs. (1)-(5) for one vehicle, in the form compiled code reads them.

    Built by :meth:`auvctl.model.vehicle.Vehicle.from_params` (its ``plant``); M itself (and its checks) live on the
    :class:`~auvctl.model.vehicle.Vehicle`.

    Attributes
    ----------
    M_inv : Mat4
        M^-1, M of Eq. (3).
    m : float
        Mass [kg].
    x_g, y_g : float
        Centre of gravity, body x and y [m].
    m11 : float
        M[0, 0] = m + X_udot [kg]: a1 = m11 u in C(nu), Eq. (4).
    m22 : float
        M[1, 1] = m + Y_vdot [kg]: a2 = m22 v in C(nu), Eq. (4).
    d_lin : Vec4
        Linear damping |X_u|, |Y_v|, |Z_w|, |N_r| [kg/s, kg/s, kg/s, kg m^2/s].
    d_quad : Vec4
        Quadratic damping |X_u|u||, |Y_v|v||, |Z_w|w||, |N_r|r|| [kg/m, kg/m, kg/m, kg m^2].
    d_sway_yaw : float
        D[1, 3] = -Y_r [kg m/s].
    """

    M_inv: Mat4
    m: float
    x_g: float
    y_g: float
    m11: float
    m22: float
    d_lin: Vec4
    d_quad: Vec4
    d_sway_yaw: float


class Actuators(NamedTuple):
    """Per DOF, the limits of the actuator chain (an unactuated DOF has ``mask = 0``).

    ``max`` and ``rate`` are infinite, ``lagged`` and ``inv_T`` zero, where a scenario sets no
    limit: the chain then passes the command through unchanged.

    Attributes
    ----------
    mask : Vec4
        1 on the actuated DOFs (the diagonal of B B^T, Eq. 6), 0 elsewhere.
    max : Vec4
        Saturation, |tau_act| <= max [N, N m].
    rate : Vec4
        Rate limit, |d tau_act / dt| <= rate [N/s, N m/s].
    lagged : Vec4
        1 where the input has a first-order lag, else 0.
    inv_T : Vec4
        1 / T where lagged, else 0 [1/s].
    """

    mask: Vec4
    max: Vec4
    rate: Vec4
    lagged: Vec4
    inv_T: Vec4


@njit
def rotation(psi: float) -> Rot4:
    """J(psi) of Eq. (2): a rotation about z by psi on [x, y], the identity on [z, psi].

    Parameters
    ----------
    psi : float
        Heading [rad].
    """
    return Rot4(math.cos(psi), math.sin(psi))


@njit
def rotation_dot(psi: float, r: float) -> Mat4:
    """d/dt J(psi) = r dJ/dpsi (from Eq. 2, psi_dot = r); the backstepping's alpha_dot needs it.

    Parameters
    ----------
    psi : float
        Heading [rad].
    r : float
        Yaw rate [rad/s].
    """
    c, s = math.cos(psi), math.sin(psi)
    return Mat4(Vec4(-s * r, -c * r, O, O), Vec4(c * r, -s * r, O, O), Vec4(O, O, O, O), Vec4(O, O, O, O))


@njit
def coriolis(p: Plant, nu: Vec4) -> Mat4:
    """C(nu) of Eq. (4), with a1 = M[0, 0] u and a2 = M[1, 1] v (Fossen's m11 u, m22 v).

    Skew-symmetric, so nu^T C(nu) nu = 0: the Coriolis and centripetal forces do no work.

    Parameters
    ----------
    p : Plant
        The vehicle's constants.
    nu : Vec4
        Body velocity [u, v, w, r] (relative to the water under a current).
    """
    u, v, r = nu[0], nu[1], nu[3]
    a1 = p.m11 * u
    a2 = p.m22 * v
    mr, mxr, myr = p.m * r, p.m * p.x_g * r, p.m * p.y_g * r
    return Mat4(
        Vec4(O, -mr, O, -mxr - a2),
        Vec4(mr, O, O, -myr + a1),
        Vec4(O, O, O, O),
        Vec4(mxr + a2, myr - a1, O, O),
    )


@njit
def damping(p: Plant, nu: Vec4) -> Mat4:
    """D(nu), Eq. (5) (missing from the paper; docs/reading.md): linear plus quadratic damping on
    the diagonal and the sway-yaw term D[1, 3] = -Y_r (Fossen's sign convention). ``O`` marks
    the entries that are zero whatever the state.

    Parameters
    ----------
    p : Plant
        The vehicle's constants.
    nu : Vec4
        Body velocity [u, v, w, r] (relative to the water under a current).
    """
    d = p.d_lin + p.d_quad * absolute(nu)
    return Mat4(Vec4(d[0], O, O, O), Vec4(O, d[1], O, p.d_sway_yaw), Vec4(O, O, d[2], O), Vec4(O, O, O, d[3]))


@njit
def kinetics(p: Plant, nu: Vec4, tau: Vec4) -> Vec4:
    """nu_dot = M^-1 (tau - C(nu) nu - D(nu) nu): Eq. (1), second line, solved for nu_dot.

    At tau = 0 this is f of Eq. (11) on every DOF (f1 = f[a], f2 = f[b]; see
    :func:`auvctl.model.split.f`).

    Parameters
    ----------
    p : Plant
        The vehicle's constants.
    nu : Vec4
        Body velocity [u, v, w, r].
    tau : Vec4
        Force on each DOF [N, N, N, N m].
    """
    return p.M_inv @ (tau - (coriolis(p, nu) + damping(p, nu)) @ nu)


@njit
def body_current(J: Rot4, current: Vec4) -> Vec4:
    """nu_c = R(psi)^T V_c = J(psi)^T V_c: the world-frame current ``current = (V_x, V_y, 0, 0)``
    in the body frame (Fossen 2021, Section 10.3); no heave or yaw component.

    Parameters
    ----------
    J : Rot4
        J(psi) of Eq. (2) (:func:`rotation`).
    current : Vec4
        V_c = (V_x, V_y, 0, 0), world frame [m/s].
    """
    return J.T @ current


@njit
def body_current_rate(nu_c: Vec4, r: float) -> Vec4:
    """d/dt nu_c = r dR(psi)^T/dpsi V_c = r (v_c, -u_c, 0, 0), with V_c constant (held over the step).

    Parameters
    ----------
    nu_c : Vec4
        The current in the body frame (:func:`body_current`) [m/s].
    r : float
        Yaw rate [rad/s].
    """
    return Vec4(r * nu_c[1], -r * nu_c[0], 0.0, 0.0)


@njit
def x_dot(
    p: Plant, act: Actuators, eta: Vec4, nu: Vec4, tau_act: Vec4, tau_lim: Vec4, dist: Vec4, current: Vec4
) -> tuple[Vec4, Vec4, Vec4]:
    """The plant's state derivative: (eta_dot, nu_dot, d tau_act / dt).

    ``tau_lim`` is the saturated, rate-limited command and ``dist`` the disturbance, both held
    over the step; ``current`` is V_c (world frame, held).

    Parameters
    ----------
    p : Plant
        The vehicle simulated.
    act : Actuators
        The actuator chain (its lags).
    eta : Vec4
        Position and heading [x, y, z, psi] (world frame).
    nu : Vec4
        Body velocity over ground [u, v, w, r].
    tau_act : Vec4
        The actuators' output, a state where an input lags [N, N m].
    tau_lim : Vec4
        The saturated, rate-limited command [N, N m].
    dist : Vec4
        The disturbance Delta on the inputs (Section 4) [N, N m].
    current : Vec4
        V_c = (V_x, V_y, 0, 0), world frame [m/s].
    """
    J = rotation(eta[3])  # Eq. (2)
    nu_c = body_current(J, current)
    nu_r = nu - nu_c  # velocity relative to the water (Fossen 2021, Section 10.3)
    nu_r_dot = kinetics(p, nu_r, tau_act + dist)  # Eq. (1) in nu_r; tau = actuator output + Delta
    nu_dot = nu_r_dot + body_current_rate(nu_c, nu[3])
    eta_dot = J @ nu  # Eq. (1), first line: J nu_r + V_c
    tau_act_dot = act.inv_T * (tau_lim - tau_act)  # first-order lag: T d(tau_act)/dt = tau_lim - tau_act
    return eta_dot, nu_dot, tau_act_dot


__all__ = [
    "Actuators",
    "Plant",
    "body_current",
    "body_current_rate",
    "coriolis",
    "damping",
    "kinetics",
    "rotation",
    "rotation_dot",
    "x_dot",
]

"""A PD law on the actuated DOFs, written once and compiled by auvctl (docs/controllers.md).

    tau = M_a (-kp e - kd e_dot) + the model's own drift cancelled:  tau = M (-kp e - kd e_dot - f(nu))

on the actuated DOFs only (the unactuated ones get no force; the loop applies none there).
"""

from __future__ import annotations

from typing import NamedTuple

from pydantic import Field

from auvctl.controllers.base import Controller, Gains, PositiveFloat, Reference
from auvctl.jit import law
from auvctl.model.plant import Plant, rotation
from auvctl.model.split import f
from auvctl.model.vec import Mat4, Vec4, mat4


class PDParams(Gains):
    """Proportional and derivative gains, the same on every actuated DOF."""

    kp: PositiveFloat = Field(0.5, description="[1/s^2] proportional gain")
    kd: PositiveFloat = Field(1.5, description="[1/s] derivative gain")


class PDGains(NamedTuple):
    kp: float
    kd: float
    M: Mat4  # the model's inertia, to turn an acceleration into a force
    mask: Vec4  # 1 on the actuated DOFs


class PDInfo(NamedTuple):
    e: Vec4  # position error
    e_dot: Vec4  # its rate


@law
def pd_law(t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: PDGains) -> tuple[Vec4, PDInfo]:
    e = eta - ref.eta
    e_dot = rotation(eta[3]) @ nu - ref.eta_dot  # Eq. (1) of the paper: eta_dot = J(psi) nu
    accel = -g.kp * e - g.kd * e_dot - f(model, nu)  # cancel the model's drift (Eq. 11: f)
    return g.mask * (g.M @ accel), PDInfo(e, e_dot)


class PD(Controller):
    """PD with drift cancellation on the actuated DOFs."""

    name = "pd"
    summary = "PD on the actuated DOFs, the model's drift cancelled (example)"
    Params = PDParams
    Info = PDInfo
    law = staticmethod(pd_law)

    def make_gains(self, params, split):
        return PDGains(params.kp, params.kd, mat4(split.vehicle.M), split.mask_a)

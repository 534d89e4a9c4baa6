"""The PD law of :mod:`auvctl_example.pd` written with numpy arrays and scipy: numba cannot compile
a call into scipy, so auvctl runs this law on the Python path (the function executed by the
interpreter, called from the compiled loop) with a one-line notice. Same numbers, slower."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from auvctl.controllers.base import Reference
from auvctl.model.plant import Plant
from auvctl.model.split import f
from auvctl.model.vec import Vec4
from auvctl_example.pd import PD, PDGains, PDInfo


def numpy_pd_law(t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: PDGains):
    c, s = np.cos(eta[3]), np.sin(eta[3])
    J = np.eye(4)
    J[:2, :2] = [[c, -s], [s, c]]  # J(psi), Eq. (2)
    e = np.asarray(eta) - np.asarray(ref.eta)
    e_dot = J @ np.asarray(nu) - np.asarray(ref.eta_dot)
    accel = -g.kp * e - g.kd * e_dot - np.asarray(f(model, nu))
    tau = scipy.linalg.solve(np.asarray(model.M_inv), accel)  # M accel, through scipy
    return np.asarray(g.mask) * tau, PDInfo(e, e_dot)


class NumpyPD(PD):
    """The PD of :class:`auvctl_example.pd.PD`, in plain numpy."""

    name = "pd-numpy"
    summary = "PD in plain numpy and scipy (runs on the Python path; example)"
    law = staticmethod(numpy_pd_law)

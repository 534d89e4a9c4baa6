"""The NMPC's optimal control problem in CasADi: its parameters, the model, the NLP and its solve.

:class:`NMPCParams` (horizon, rate, weights, solver options) and :class:`Problem`, built once per
controller: the prediction model is the plant's own code evaluated on CasADi symbols (an RK4
step of :func:`~auvctl.model.plant.kinetics` and J(psi) nu, tau = B f by
:func:`~auvctl.model.parts.parts_force` with thrusters), the multiple-shooting NLP solved by
IPOPT, warm-started per run (:class:`Warm`). :mod:`auvctl.controllers.nmpc` gives the equations
and the reasons; its law calls :meth:`Problem.solve`. CasADi is imported by
:func:`import_casadi`, when a problem is built, never by ``import auvctl``.
"""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections import OrderedDict
from typing import Annotated, Any, NamedTuple

import numpy as np
from pydantic import Field

from auvctl.controllers.base import (
    Gains,
    NonNegative,
    NonNegativePerAxis,
    PerAxis,
    PositiveFloat,
    Reference,
    axis_vector,
)
from auvctl.dofs import POSITIONS, VELOCITIES
from auvctl.jit import python_function
from auvctl.model import Split
from auvctl.model.plant import Plant, kinetics
from auvctl.model.vec import Rot4, Vec4
from auvctl.scenario.types import Integer

PositiveInteger = Annotated[Integer, Field(gt=0)]

INSTALL_HINT = "pip install auvctl[nmpc]"
WARM_SLOTS = 64  # runs whose warm start a controller keeps (the oldest is dropped)


def import_casadi() -> Any:
    """CasADi, imported on first use; a missing one is a one-paragraph error.

    Returns
    -------
    module
        The ``casadi`` module.

    Raises
    ------
    ScenarioError
        When CasADi is not installed (field ``controller``; exit 2), saying how to install it.
    """
    try:
        import casadi
    except ImportError:
        from auvctl.scenario import ScenarioError

        raise ScenarioError(
            "controller `nmpc` needs CasADi (its optimiser, with IPOPT), which is not installed in this "
            f"Python environment; install the optional dependency with `{INSTALL_HINT}` (or `pip install casadi`), "
            "or choose another controller",
            field="controller",
        ) from None
    return casadi


class NMPCParams(Gains):
    """Horizon, rate and weights of the optimal control problem (see the module docstring).

    Defaults are the project's choice for the BlueROV2 Heavy (reasons in
    scenarios/bluerov2-heavy-helix.toml).
    """

    rate: PositiveFloat = Field(10.0, description="solves per second [Hz]; the command is held between solves")
    horizon: PositiveInteger = Field(20, description="N, intervals of 1/rate predicted (horizon N / rate seconds)")
    q_eta: PerAxis = Field(100.0, description="weight of the position error per axis x, y, z, psi [1/m^2, 1/rad^2]")
    q_nu: NonNegativePerAxis = Field(
        10.0, description="weight of the body-velocity error per axis u, v, w, r [s^2/m^2, s^2/rad^2]"
    )
    r: NonNegative = Field(1e-3, description="weight of each input squared (thrust [1/N^2], or force per DOF)")
    terminal: NonNegative = Field(10.0, description="factor on Q at the end of the horizon")
    tau_max: PerAxis | None = Field(
        None, description="|tau| <= tau_max per actuated DOF [N, N m], vehicles without parts only; none: unbounded"
    )
    max_iter: PositiveInteger = Field(100, description="IPOPT's iteration limit per solve")
    tol: PositiveFloat = Field(1e-6, description="IPOPT's convergence tolerance")


class Warm(NamedTuple):
    """One run's warm start: the previous solution and its multipliers, and when it was solved.

    Attributes
    ----------
    w : numpy.ndarray
        The decision variables [vec(X), vec(U)].
    lam_x, lam_g : numpy.ndarray
        Their bound multipliers and the constraints' multipliers.
    t : float
        Time of that solve [s].
    cost : float
        Its optimal cost.
    """

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    t: float
    cost: float


class Problem:
    """The optimal control problem of one controller, built once in CasADi (see the module docstring).

    Parameters
    ----------
    params : NMPCParams
        Horizon, rate, weights and solver options.
    split : Split
        The vehicle (its plant and parts) and the actuated DOFs.

    Attributes
    ----------
    nx, nu, N : int
        States (8), inputs per interval and intervals.
    h : float
        The interval, 1 / rate [s].
    lo, hi : numpy.ndarray
        The inputs' bounds, shape (nu,).
    B : numpy.ndarray
        (4, nu): tau = B u (the thrusters' allocation matrix, or the actuated DOFs' columns of I).
    inputs : str
        What u is: ``thrust`` (per thruster) or ``force`` (per actuated DOF).
    step : casadi.Function
        F(x, u, h): one RK4 step of the prediction model.
    solver : casadi.Function
        The NLP solver (IPOPT).
    """

    def __init__(self, params: NMPCParams, split: Split):
        ca = import_casadi()
        self.ca = ca
        vehicle = split.vehicle
        self.plant = vehicle.plant
        self.nx, self.N, self.h = 8, int(params.horizon), 1.0 / float(params.rate)
        if vehicle.parts:
            from auvctl.model.allocation import allocation_matrix
            from auvctl.model.assembly import compile_parts

            parts = compile_parts(vehicle.parts, np.asarray(split.mask_a, dtype=float), 1.0)
            self.B = allocation_matrix(parts, np.zeros(4))  # type: ignore[arg-type]  # parts: never NoParts here
            self.lo = np.array([p.lo for p in vehicle.parts], dtype=float)
            self.hi = np.array([p.hi for p in vehicle.parts], dtype=float)
            self.inputs = "thrust"
            force = _thruster_force(parts)
        else:
            na = len(split.a)
            self.B = np.zeros((4, na))
            for j, i in enumerate(split.a):
                self.B[i, j] = 1.0
            bound = (
                axis_vector(params.tau_max, split.actuated, "tau_max", "lo <= u <= hi")
                if params.tau_max is not None
                else np.full(na, math.inf)
            )
            self.lo, self.hi = -bound, bound
            self.inputs = "force"
            force = _dof_force(self.B)
        self.nu = len(self.lo)
        self.step = _rk4_function(ca, self.plant, force, self.nu)
        self.q = np.concatenate(
            (
                axis_vector(params.q_eta, POSITIONS, "q_eta", "the stage cost"),
                axis_vector(params.q_nu, VELOCITIES, "q_nu", "the stage cost"),
            )
        )
        self.r, self.terminal = float(params.r), float(params.terminal)
        self.options = {
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": False,
            "ipopt.max_iter": int(params.max_iter),
            "ipopt.tol": float(params.tol),
            "ipopt.warm_start_init_point": "yes",
        }
        self.solver = self._build()
        n_w = self.nx * (self.N + 1) + self.nu * self.N
        self.lbx, self.ubx = np.full(n_w, -math.inf), np.full(n_w, math.inf)
        self.lbx[self.nx * (self.N + 1) :] = np.tile(self.lo, self.N)
        self.ubx[self.nx * (self.N + 1) :] = np.tile(self.hi, self.N)
        self.warm: OrderedDict[int, Warm] = OrderedDict()
        self.lock = threading.Lock()
        self.slots = itertools.count(1)

    def _build(self) -> Any:
        """The NLP of the module docstring: multiple shooting, parameters [x(t), x_d,1 .. x_d,N]."""
        ca, nx, nu, N = self.ca, self.nx, self.nu, self.N
        X, U, P = ca.SX.sym("X", nx, N + 1), ca.SX.sym("U", nu, N), ca.SX.sym("P", nx, N + 1)
        sq = np.sqrt(self.q)
        cost, g = 0, [X[:, 0] - P[:, 0]]  # x_0 = x(t)
        for k in range(N):
            weight = sq * math.sqrt(self.terminal) if k == N - 1 else sq
            cost += ca.sumsqr(weight * (X[:, k + 1] - P[:, k + 1])) + self.r * ca.sumsqr(U[:, k])  # stage cost
            g.append(X[:, k + 1] - self.step(X[:, k], U[:, k], self.h))  # x_{k+1} = F(x_k, u_k, h)
        nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": cost, "g": ca.vertcat(*g), "p": ca.vec(P)}
        return ca.nlpsol("nmpc", "ipopt", nlp, self.options)

    def new_slot(self) -> int:
        """A fresh slot for a run's warm start."""
        return next(self.slots)

    def reference(self, t: float, eta: Vec4, nu: Vec4, ref: Reference) -> np.ndarray:
        """[x(t), x_d,1 .. x_d,N] as the solver's parameters, column by column (module docstring).

        Parameters
        ----------
        t : float
            Time [s] (unused: the reference is extrapolated from ``ref``).
        eta, nu : Vec4
            The measured state.
        ref : Reference
            eta_d and its first two derivatives at t.

        Returns
        -------
        numpy.ndarray
            Shape (8, N + 1).
        """
        e0, e1, e2 = np.array(ref.eta), np.array(ref.eta_dot), np.array(ref.eta_ddot)
        P = np.empty((self.nx, self.N + 1))
        x0 = np.concatenate((np.array(eta, dtype=float), np.array(nu, dtype=float)))
        x0[3] = e0[3] + math.remainder(x0[3] - e0[3], 2.0 * math.pi)  # the heading within pi of psi_d
        P[:, 0] = x0
        for k in range(1, self.N + 1):
            s = k * self.h
            eta_d = e0 + s * e1 + 0.5 * s * s * e2  # Taylor, second order
            eta_d_dot = e1 + s * e2
            c, sn = math.cos(eta_d[3]), math.sin(eta_d[3])
            nu_d = np.array(
                [
                    c * eta_d_dot[0] + sn * eta_d_dot[1],
                    -sn * eta_d_dot[0] + c * eta_d_dot[1],
                    eta_d_dot[2],
                    eta_d_dot[3],
                ]
            )  # J(psi_d)^T eta_d_dot (Eq. 2)
            P[:4, k], P[4:, k] = eta_d, nu_d
        return P

    def solve(
        self, slot: int, t: float, eta: Vec4, nu: Vec4, ref: Reference
    ) -> tuple[np.ndarray | None, bool, float, int, float]:
        """One solve: the first interval's input, whether it converged, its wall time, iterations and cost.

        Parameters
        ----------
        slot : int
            The run's warm-start slot.
        t : float
            Time [s].
        eta, nu : Vec4
            The measured state.
        ref : Reference
            The reference at t.

        Returns
        -------
        u0 : numpy.ndarray or None
            The input of the first interval (None when the solver gave nothing finite).
        ok : bool
            Whether IPOPT converged.
        seconds : float
            The solve's wall time.
        iterations : int
            IPOPT's iterations.
        cost : float
            The optimal cost.
        """
        P = self.reference(t, eta, nu, ref)
        nx, N = self.nx, self.N
        with self.lock:
            warm = self.warm.get(slot)
            if warm is not None and t > warm.t:
                w0, lam_x0, lam_g0 = self._shift(warm)
            else:
                w0 = np.concatenate((np.tile(P[:, 0], N + 1), np.zeros(self.nu * N)))
                w0[nx * (N + 1) :] = np.tile(np.clip(0.0, self.lo, self.hi), N)
                lam_x0, lam_g0 = np.zeros_like(w0), np.zeros(nx * (N + 1))
            start = time.perf_counter()
            sol = self.solver(
                x0=w0, p=P.T.ravel(), lbx=self.lbx, ubx=self.ubx, lbg=0.0, ubg=0.0, lam_x0=lam_x0, lam_g0=lam_g0
            )
            seconds = time.perf_counter() - start
            stats = self.solver.stats()
            w = np.asarray(sol["x"], dtype=float).ravel()
            cost = float(sol["f"])
            ok = bool(stats.get("success", False))
            finite = bool(np.all(np.isfinite(w)))
            if ok and finite:
                self.warm[slot] = Warm(w, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel(), t, cost)
                self.warm.move_to_end(slot)
                while len(self.warm) > WARM_SLOTS:
                    self.warm.popitem(last=False)
            else:
                self.warm.pop(slot, None)  # the next solve starts cold
        u0 = np.clip(w[nx * (N + 1) : nx * (N + 1) + self.nu], self.lo, self.hi) if finite else None
        return u0, ok, seconds, int(stats.get("iter_count", 0)), cost

    def _shift(self, warm: Warm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The previous solution one interval on: every block moved up, the last one repeated."""
        nx, nu, N = self.nx, self.nu, self.N
        split = nx * (N + 1)

        def shifted(v: np.ndarray, width: int, count: int) -> np.ndarray:
            blocks = v.reshape(count, width)
            return np.concatenate((blocks[1:], blocks[-1:])).ravel()

        w = np.concatenate((shifted(warm.w[:split], nx, N + 1), shifted(warm.w[split:], nu, N)))
        lam_x = np.concatenate((shifted(warm.lam_x[:split], nx, N + 1), shifted(warm.lam_x[split:], nu, N)))
        return w, lam_x, shifted(warm.lam_g, nx, N + 1)


def _thruster_force(parts: Any) -> Any:
    """tau = B f by the plant's own :func:`~auvctl.model.parts.parts_force` (thrusters: independent of nu)."""
    from auvctl.model.parts import parts_force

    forces = python_function(parts_force)

    def force(u: Any, nu: Vec4) -> Vec4:
        return forces(parts, [u[j] for j in range(len(parts.kind))], nu)

    return force


def _dof_force(B: np.ndarray) -> Any:
    """tau on the actuated DOFs, zero elsewhere."""
    column = {int(np.flatnonzero(B[:, j])[0]): j for j in range(B.shape[1])}  # DOF -> its input

    def force(u: Any, nu: Vec4) -> Vec4:
        return Vec4(*(u[column[i]] if i in column else 0.0 for i in range(4)))

    return force


def _rk4_function(ca: Any, plant: Plant, force: Any, nu: int) -> Any:
    """F(x, u, h), the classical RK4 step of :func:`auvctl.sim.rk4.rk4_step` on the plant's own functions."""
    nu_dot = python_function(kinetics)
    x, u, h = ca.SX.sym("x", 8), ca.SX.sym("u", nu), ca.SX.sym("h")

    def x_dot(s: Any) -> Any:
        nu_v = Vec4(s[4], s[5], s[6], s[7])
        eta_dot = Rot4(ca.cos(s[3]), ca.sin(s[3])) @ nu_v  # J(psi) nu (Eq. 2), the Rot4 rotation() returns
        acc = nu_dot(plant, nu_v, force(u, nu_v))  # M^-1 (tau - C nu - D nu - g) (Fossen 2021, Ch. 8)
        return ca.vertcat(*eta_dot, *acc)

    k1 = x_dot(x)  # RK4 as in auvctl.sim.rk4.rk4_step, input held over the step
    k2 = x_dot(x + (h / 2) * k1)
    k3 = x_dot(x + (h / 2) * k2)
    k4 = x_dot(x + h * k3)
    return ca.Function("rk4", [x, u, h], [x + (h / 6) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)], ["x", "u", "h"], ["x_next"])


__all__ = ["INSTALL_HINT", "WARM_SLOTS", "NMPCParams", "Problem", "Warm", "import_casadi"]

"""Nonlinear model predictive control (NMPC) with CasADi: multiple shooting, RK4, IPOPT.

At each solve (``rate`` times a second; the command is held in between, a zero-order hold) the
law solves the optimal control problem (Rawlings, Mayne and Diehl, *Model Predictive Control:
Theory, Computation, and Design*, 2nd ed., 2017, Ch. 1-2 and 8; the multiple-shooting
transcription of Bock and Plitt 1984, their Section 8.5)::

    min   sum_{k=1..N} ||x_k - x_d,k||^2_{Q_k} + sum_{k=0..N-1} ||u_k||^2_R
    s.t.  x_0 = x(t)                                        (the measured state)
          x_{k+1} = F(x_k, u_k, h),  k = 0 .. N-1           (RK4 of the plant, one step h = 1/rate)
          lo <= u_k <= hi                                   (the actuators' limits, hard)

with x = [eta, nu] (8 states), Q_k = diag(q_eta, q_nu) and Q_N = terminal Q. The input u is:

- **with thrusters** (a vehicle with parts): the thrust of each thruster f [N], the force on the
  vehicle tau = B f (B: the thrusters' columns, :func:`auvctl.model.allocation.allocation_matrix`)
  and lo, hi each thruster's ``min``, ``max``; the law commands tau = B f of the first interval,
  which the allocation delivers exactly since f is within the limits;
- **without parts**: the force on each actuated DOF [N, N m], within +-``tau_max`` when given
  (the scenario's ``[actuators]`` limits are not visible to a controller: repeat them there).

**The prediction model is the plant's own code.** ``F`` is the classical RK4 step of
:func:`auvctl.sim.rk4.rk4_step` applied to eta_dot = J(psi) nu (Eq. 2, the
:class:`~auvctl.model.vec.Rot4` product :func:`~auvctl.model.plant.rotation` returns, built on
CasADi's cos and sin) and nu_dot = :func:`~auvctl.model.plant.kinetics` (M^-1 (tau - C(nu) nu -
D(nu) nu - g), Fossen 2021, Ch. 8), whose Python function (:func:`auvctl.jit.python_function`)
is evaluated on CasADi symbols, as is :func:`~auvctl.model.parts.parts_force` for tau = B f:
the Vec4/Mat4 operators are plain arithmetic, which CasADi's SX supports. No equation is
written a second time; ``tests/controllers/test_controllers_nmpc.py`` checks one predicted step
against the plant's RK4 step to 1e-10. The model has no ocean current and no actuator lag.

**The reference over the horizon** is extrapolated from what the law sees at t (eta_d and its
first two derivatives): eta_d(t + s) = eta_d + s eta_d_dot + s^2/2 eta_d_ddot, and the desired
body velocity nu_d = J(psi_d)^T eta_d_dot(t + s) (Eq. 2 inverted). The measured heading is
shifted by a multiple of 2 pi to within pi of psi_d.

**Solver.** IPOPT (Wächter and Biegler 2006) through CasADi's ``nlpsol`` on the SX expression
graph (exact Hessian, MUMPS), warm-started from the previous solution shifted by one interval
(primal and multipliers, ``warm_start_init_point``). CasADi's ``sqpmethod`` with ``qrqp`` was
tried and failed on this problem (the |nu| of the quadratic damping makes the Hessian
indefinite at nu = 0), so IPOPT is the solver. A solve that does not converge counts as a
failure: its final iterate is applied when finite (IPOPT keeps it within the bounds), else the
held command stays, and the next solve starts cold.

**State and cache.** The law's State (floats and a Vec4, as the loop carries) holds the held
command, the time of the next solve, the failures so far and the run's slot in the
controller's Python-side cache, where the warm start lives (a slot per run, so the runs of a
batch that share one controller do not share warm starts). CasADi cannot run in compiled code:
the law runs on the Python path (:mod:`auvctl.sim.compiled`); the held samples cost a Python
call each, about 0.1 ms.

**Diagnostics and metrics.** Info holds each sample's solve time [s] (0 where the command is
held), IPOPT's iterations, the failures so far and the optimal cost; the run's metrics get
``solver_failures``, ``solve_time_max``, ``solve_time_mean`` and ``solves``
(:meth:`NMPC.run_metrics`).

CasADi is optional (``pip install auvctl[nmpc]``): it is imported when an NMPC is built,
never by ``import auvctl``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from auvctl.controllers.base import (
    Controller,
    PreconditionError,
    Reference,
    axis_vector,
)
from auvctl.controllers.nmpc_problem import INSTALL_HINT, NMPCParams, Problem, import_casadi
from auvctl.controllers.tuning import NMPC as TUNING
from auvctl.dofs import POSITIONS, VELOCITIES
from auvctl.model.plant import Plant
from auvctl.model.vec import ZERO, Vec4, vec4
from auvctl.vocab import PartKind


class NMPCGains(NamedTuple):
    """The law's constants.

    Attributes
    ----------
    key : int
        The controller's entry in the table of problems (its CasADi solver and warm starts).
    period : float
        1 / rate, the time between solves [s].
    """

    key: int  # the controller's entry in _PROBLEMS
    period: float  # 1 / rate [s]


class NMPCState(NamedTuple):
    """What the law carries from sample to sample.

    Attributes
    ----------
    tau : Vec4
        The command held since the last solve [N, N, N, N m].
    t_next : float
        Time of the next solve [s] (-inf at the start: solve at once).
    failures : float
        Solves that did not converge so far in this run.
    slot : float
        The run's slot in the controller's cache of warm starts.
    """

    tau: Vec4  # the held command
    t_next: float  # time of the next solve
    failures: float  # failed solves so far
    slot: float  # the run's warm-start slot


class NMPCInfo(NamedTuple):
    """The law's diagnostics at one sample.

    Attributes
    ----------
    solve_time : float
        Wall time of the solve made at this sample [s]; 0 where the command is held.
    iterations : float
        IPOPT's iterations of that solve; 0 where held.
    failures : float
        Failed solves so far in the run.
    cost : float
        The optimal cost of the last solve.
    """

    solve_time: float  # [s], 0 where held
    iterations: float  # IPOPT iterations, 0 where held
    failures: float  # failed solves so far
    cost: float  # optimal cost of the last solve


_PROBLEMS: dict[int, Problem] = {}
_KEYS = itertools.count(1)


def law(
    t: float, eta: Vec4, nu: Vec4, ref: Reference, model: Plant, g: NMPCGains, state: NMPCState
) -> tuple[Vec4, NMPCInfo, NMPCState]:
    """The held command, or a new solve when its time has come (see the module docstring).

    Plain Python (CasADi cannot run in compiled code): the simulation runs it on the Python path.

    Parameters
    ----------
    t : float
        Time of the sample [s].
    eta : Vec4
        Measured position and heading [m, m, m, rad].
    nu : Vec4
        Measured body velocity [m/s, m/s, m/s, rad/s].
    ref : Reference
        eta_d and its first two derivatives at ``t``.
    model : Plant
        The vehicle the controller believes in (the problem was built on it).
    g : NMPCGains
        The controller's key and the solve period.
    state : NMPCState
        The held command, the next solve's time, the failures so far, the run's slot.

    Returns
    -------
    tau : Vec4
        The command [N, N, N, N m].
    info : NMPCInfo
        This sample's solve time, iterations, failures so far and cost.
    state : NMPCState
        The next sample's state.
    """
    problem = _PROBLEMS[g.key]
    if t < state.t_next - 1e-9 * g.period:
        warm = problem.warm.get(int(state.slot))
        return state.tau, NMPCInfo(0.0, 0.0, state.failures, warm.cost if warm else math.nan), state
    u0, ok, seconds, iterations, cost = problem.solve(int(state.slot), t, eta, nu, ref)
    failures = state.failures + (0.0 if ok else 1.0)
    tau = state.tau if u0 is None else vec4(problem.B @ u0)
    return tau, NMPCInfo(seconds, float(iterations), failures, cost), NMPCState(tau, t + g.period, failures, state.slot)


class NMPC(Controller):
    """Nonlinear MPC on the plant's own equations, thruster limits as hard constraints (CasADi, IPOPT)."""

    name = "nmpc"
    tuning = TUNING
    summary = "nonlinear MPC: multiple shooting, RK4 of the plant, IPOPT, actuator limits hard (CasADi)"
    Params = NMPCParams
    Info = NMPCInfo
    State = NMPCState
    law = staticmethod(law)
    run_metric_diagnostics = ("solve_time", "failures")
    python_path = "CasADi and IPOPT solve each sample in Python"

    @classmethod
    def check(cls, params, split):
        """What the NMPC needs: CasADi, an actuated DOF, and a model it can predict with.

        Parameters
        ----------
        params : NMPCParams
            Its parameters (``tau_max`` against the split's actuated DOFs).
        split : Split
            The vehicle and its actuated DOFs.

        Raises
        ------
        ScenarioError
            CasADi is not installed.
        PreconditionError
            No DOF is actuated; the vehicle has parts other than thrusters (fins, propellers:
            their force depends on the flow, which the prediction model does not evaluate), or a
            thruster with a lag; ``tau_max`` on a vehicle with parts, or of the wrong length.
        """
        import_casadi()
        if not split.a:
            raise PreconditionError("no DOF is actuated, so the NMPC has no input to optimise")
        parts = split.vehicle.parts
        other = [p.name for p in parts if p.kind is not PartKind.THRUSTER]
        if other:
            raise PreconditionError(
                f"the NMPC's prediction model has tau = B f with a constant thruster matrix B, but the vehicle's "
                f"{', '.join(other)} {'is' if len(other) == 1 else 'are'} not thrusters (fins and propellers make a "
                "force that depends on the flow, which the model it can evaluate on CasADi symbols does not have): "
                "the NMPC needs a vehicle whose parts are all thrusters, or one without parts (per-DOF forces)"
            )
        lagged = [p.name for p in parts if p.time_constant > 0]
        if lagged:
            raise PreconditionError(
                f"thruster(s) {', '.join(lagged)} have a time constant, but the NMPC's prediction model has no "
                "thruster lag (it would predict a thrust the thrusters do not yet deliver): set time_constant = 0, "
                "or choose another controller"
            )
        if parts and params.tau_max is not None:
            raise PreconditionError(
                "tau_max bounds the per-DOF forces of a vehicle without parts; this vehicle has thrusters, whose "
                "min and max are the NMPC's bounds: remove tau_max"
            )
        if params.tau_max is not None:
            axis_vector(params.tau_max, split.actuated, "tau_max", "lo <= u <= hi")
        axis_vector(params.q_eta, POSITIONS, "q_eta", "the stage cost")
        axis_vector(params.q_nu, VELOCITIES, "q_nu", "the stage cost")

    def make_gains(self, params, split):
        """Build the CasADi problem (once) and register it; the gains name it.

        Parameters
        ----------
        params : NMPCParams
            Horizon, rate, weights.
        split : Split
            The vehicle and its actuated DOFs.

        Returns
        -------
        NMPCGains

        Raises
        ------
        PreconditionError
            When the plant's functions cannot be evaluated on CasADi symbols (a model the NMPC
            cannot use).
        """
        try:
            self.problem = Problem(params, split)
        except (TypeError, AttributeError, NotImplementedError, RuntimeError) as exc:  # symbols the model refuses
            raise PreconditionError(
                f"the NMPC could not build its prediction model from the vehicle's equations on CasADi symbols "
                f"({type(exc).__name__}: {exc}); it needs the plant's kinetics written in operations CasADi supports"
            ) from None
        key = next(_KEYS)
        _PROBLEMS[key] = self.problem
        return NMPCGains(key=key, period=self.problem.h)

    def initial_state(self, eta0, nu0):
        """No command held, a solve at once, no failure, a fresh warm-start slot.

        Parameters
        ----------
        eta0, nu0 : Vec4
            The initial state (unused: the first solve starts from the measured state).

        Returns
        -------
        NMPCState
        """
        return NMPCState(ZERO, -math.inf, 0.0, float(self.problem.new_slot()))

    def design(self) -> dict[str, Any]:
        """The problem as built: horizon, interval, weights, inputs and bounds, solver and options."""
        p = self.problem
        return {
            "formulation": "multiple shooting, RK4 of the plant's kinetics, one step per interval",
            "horizon": p.N,
            "interval_s": p.h,
            "inputs": p.inputs,
            "B": p.B.tolist(),
            "lo": p.lo.tolist(),
            "hi": p.hi.tolist(),
            "Q": p.q.tolist(),
            "R": p.r,
            "terminal": p.terminal,
            "solver": "ipopt",
            "options": dict(p.options),
        }

    def run_metrics(self, info: Mapping[str, np.ndarray]) -> dict[str, Any]:
        """``solver_failures``, ``solve_time_max`` and ``solve_time_mean`` [s] and ``solves`` of a run.

        Parameters
        ----------
        info : mapping of str to numpy.ndarray
            The run's diagnostics ``solve_time`` and ``failures``, shape (n, 1) each.

        Returns
        -------
        dict
            Empty when the diagnostics are missing.
        """
        if "solve_time" not in info or "failures" not in info or not len(info["failures"]):
            return {}
        times = np.asarray(info["solve_time"], dtype=float).ravel()
        solved = times[times > 0]
        return {
            "solver_failures": int(np.asarray(info["failures"]).ravel()[-1]),
            "solves": int(solved.size),
            "solve_time_max": float(solved.max()) if solved.size else 0.0,
            "solve_time_mean": float(solved.mean()) if solved.size else 0.0,
        }


__all__ = ["INSTALL_HINT", "NMPC", "NMPCGains", "NMPCInfo", "NMPCParams", "NMPCState", "law"]

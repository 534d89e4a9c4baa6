"""The closed loop, compiled: fixed-step classical RK4 with the control held over each step.

One function, :func:`run_block`, advances one run through a block of samples; the single run,
the batch and the Python path (a law executed by the interpreter) all go through it. It is
compiled once per control law (the law is an argument of function type, so numba caches the
loop per law's signature; see :mod:`auvctl.sim.compiled`).

At sample k (time t_k = k dt):

1. the law sees the measured state ``x_k + noise_k`` and the reference at t_k, and commands
   ``tau_cmd`` (zero on the unactuated DOFs: no force is applied where there is no actuator);
2. the actuator chain makes ``tau_lim`` out of it at the sample: saturation ``|tau| <= max``,
   then the rate limit ``|tau_lim,k - tau_lim,k-1| <= rate dt`` (the command moves at most
   ``rate dt`` from the previous sample's ``tau_lim``; at k = 0 from 0: actuators start at rest);
3. without a lag the actuator output is ``tau_act = tau_lim``; with a lag of time constant T it
   is a state, ``T d(tau_act)/dt = tau_lim - tau_act``;
4. ``tau_lim``, the disturbance ``Delta_k`` and the current ``V_c,k`` are held over
   [t_k, t_k+1) while RK4 integrates (eta, nu, tau_act) with the plant of
   :func:`auvctl.model.plant.x_dot` (applied force ``tau_act + Delta_k``).

Sample k records the true state, the command and the actuator output at t_k; the last
sample's command is computed for the record and never applied. The run diverges (and stops
after recording the offending sample) when the state is not finite or leaves the limits, when
the command is not finite, or when a step gives a non-finite state: the codes of
:class:`Stop`, in that order of checking, the same for every engine.

The loop's pieces have modules of their own, imported from there: the layout of ``U`` and ``R``
(:mod:`auvctl.sim.channels`), the actuators (:mod:`auvctl.sim.actuation`), the RK4 step
(:mod:`auvctl.sim.rk4`) and the divergence checks (:mod:`auvctl.sim.divergence`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from auvctl.controllers.base import Reference, call_law
from auvctl.guidance import guide, record_guidance
from auvctl.jit import entry
from auvctl.model.plant import Actuators, Plant, body_current, rotation
from auvctl.model.vec import ONES, ZERO, Vec4, all_finite, store_all
from auvctl.sim.actuation import actuate, scratch
from auvctl.sim.channels import (
    CURRENT,
    ETA,
    ETA_D,
    ETA_D_DDOT,
    ETA_D_DOT,
    NOISE,
    NU,
    RECORD_CHANNELS,
    TAU_ACT,
    TAU_CMD,
    TAU_DIST,
    TAU_FF,
    read4,
    record_parts,
    write4,
)
from auvctl.sim.divergence import Limits, out_of_bounds
from auvctl.sim.rk4 import rk4_step


class Carry(NamedTuple):
    """A run's state between blocks.

    Attributes
    ----------
    eta : Vec4
        True position and heading at the next sample [m, m, m, rad].
    nu : Vec4
        True body velocity over ground at the next sample [m/s, m/s, m/s, rad/s].
    tau_act : Vec4
        The per-DOF actuator chain's output (a state where an input lags) [N, N, N, N m]; zero on a
        vehicle with parts.
    tau_lim : Vec4
        The last command as the actuators could carry it out: saturated and rate-limited (where
        the next rate limit starts from; zero at the start: actuators at rest), or what the
        allocation could deliver [N, N, N, N m].
    s : numpy.ndarray
        The parts' outputs (thrust, angle, shaft speed), shape (n,); updated in place. Empty
        without parts.
    ctrl : named tuple
        The law's state (:class:`~auvctl.controllers.base.NoState` for a stateless law).
    guide : named tuple
        The guidance's state (active leg, integral or adaptive estimate).
    pending : int
        A :class:`Stop` found after the last step (or at the initial state): the next sample
        is recorded, then the run stops. 0 for none.
    pending_value : float
        The number that Stop is about (the position or velocity reached; NaN for a non-finite
        state).
    """

    eta: Vec4  # true position and heading
    nu: Vec4  # true body velocity over ground
    tau_act: Vec4  # the per-DOF actuator chain's output
    tau_lim: Vec4  # the last command as the actuators could carry it out
    s: np.ndarray  # the parts' outputs
    ctrl: Any  # the law's state
    guide: Any  # the guidance's state
    pending: int  # a Stop found after the last step (the next sample is recorded, then the run stops)
    pending_value: float  # the number that Stop is about


@entry
def run_block(
    law: Any,
    gains: Any,
    plant: Plant,
    model: Plant,
    act: Actuators,
    parts: Any,
    mission: Any,
    limits: Limits,
    dt: float,
    k0: int,
    k_last: int,
    carry: Carry,
    U: np.ndarray,
    R: np.ndarray,
    done: np.ndarray,
) -> tuple[int, int, Carry]:
    """Advance one run through samples k0 .. k0 + n - 1 (n = columns of the block's inputs ``U``).

    Writes the samples into the columns of ``R`` (channels ETA .., the parts, the law's Info) and
    the count so far into ``done[0]`` (read after an exception inside a law). Returns ``(stop,
    rows, carry)``: the :class:`Stop` (``NONE`` unless the run diverged in this block), the rows
    written, and the state to continue from. ``k_last`` is the run's last sample (no step is
    taken after it); a block never goes past it.

    Parameters
    ----------
    law : first-class function
        The control law ``(t, eta, nu, ref, model, gains[, state]) -> (tau, info[, state])``,
        compiled or the Python adapter (:mod:`auvctl.sim.compiled`).
    gains : tuple
        The controller's gains (its :meth:`~auvctl.controllers.base.Controller.make_gains`).
    plant : Plant
        The vehicle simulated.
    model : Plant
        The vehicle the law is built on (passed to the law).
    act : Actuators
        The per-DOF actuator chain: mask, saturation, rate limit, lag.
    parts : Parts or NoParts
        The vehicle's parts and their allocation.
    mission : Mission or NoMission
        The mission guidance flies (:mod:`auvctl.guidance`).
    limits : Limits
        Divergence bounds, checked after every step.
    dt : float
        Time step [s].
    k0 : int
        Index of the block's first sample (t = k0 dt).
    k_last : int
        Index of the run's last sample (``steps``).
    carry : Carry
        The state to start from (the initial one, or what the previous block returned).
    U : numpy.ndarray
        The block's inputs, float64, C-contiguous, shape (INPUT_CHANNELS, n), rows as laid out
        above (ETA_D .. CURRENT).
    R : numpy.ndarray
        The records, written: float64, C-contiguous, shape (RECORD_CHANNELS + 2 n_parts + the
        law's Info width, at least n).
    done : numpy.ndarray
        int64, shape (1,): samples recorded so far in this block, kept current.

    Returns
    -------
    stop : int
        A :class:`Stop` code; ``NONE`` (0) when the block ran to its end or to ``k_last``.
    rows : int
        The columns of ``R`` written.
    carry : Carry
        The state to continue from: at the sample after the last one recorded when the block
        ran to its end; at the last sample recorded when the run ended (``k_last`` or a stop).
    """
    eta, nu, tau_act, tau_lim_prev, s, cstate, gstate, pending, pending_value = carry
    step = act.rate * dt
    n = U.shape[1]
    n_parts = len(s)
    work = scratch(parts, n_parts)
    info_at = RECORD_CHANNELS + 2 * n_parts
    for j in range(n):
        k = k0 + j
        t = k * dt
        eta_m, nu_m = eta + read4(U, j, NOISE), nu + read4(U, j, NOISE + 4)
        signals = Reference(
            read4(U, j, ETA_D),
            read4(U, j, ETA_D_DOT),
            read4(U, j, ETA_D_DDOT),
            read4(U, j, TAU_FF),
            tau_lim_prev,
            ZERO,
            ONES,
        )
        ref, gstate = guide(mission, gstate, t, eta_m, signals, dt)
        tau_law, info, cstate = call_law(law, t, eta_m, nu_m, ref, model, gains, cstate)
        tau_cmd = act.mask * tau_law  # no force where the controller commands none
        V_c = Vec4(U[CURRENT, j], U[CURRENT + 1, j], 0.0, 0.0)
        nu_r = nu - body_current(rotation(eta[3]), V_c)
        tau_lim, tau_act, tau_out = actuate(parts, act, tau_cmd, tau_lim_prev, tau_act, nu_r, s, work, step)
        write4(R, j, ETA, eta)
        write4(R, j, NU, nu)
        write4(R, j, TAU_CMD, tau_cmd)
        write4(R, j, TAU_ACT, tau_out)
        record_parts(parts, R, j, work, nu_r)
        record_guidance(mission, gstate, ref, R, j, store_all(R, j, info_at, info))
        done[0] = j + 1
        if pending != 0:
            return pending, j + 1, Carry(eta, nu, tau_act, tau_lim, s, cstate, gstate, pending, pending_value)
        if not all_finite(tau_cmd):
            return 4, j + 1, Carry(eta, nu, tau_act, tau_lim, s, cstate, gstate, 4, math.nan)
        if k == k_last:
            break
        eta_n, nu_n, act_n = rk4_step(
            plant, act, parts, work.stage, eta, nu, tau_act, tau_lim, read4(U, j, TAU_DIST), V_c, dt
        )
        if not (all_finite(eta_n) and all_finite(nu_n) and all_finite(act_n)):
            return 5, j + 1, Carry(eta, nu, tau_act, tau_lim, s, cstate, gstate, 5, math.nan)
        for i in range(n_parts):
            s[i] = work.stage[2, i]  # the outputs at the end of the step (their exact lag)
        pending, pending_value = out_of_bounds(eta_n, nu_n, limits)
        eta, nu, tau_act, tau_lim_prev = eta_n, nu_n, act_n, tau_lim
    return 0, n, Carry(eta, nu, tau_act, tau_lim_prev, s, cstate, gstate, pending, pending_value)


__all__ = ["Carry", "run_block"]

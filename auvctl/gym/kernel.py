"""One control period of many environments at once, compiled: the step the single and the vector environment share.

:func:`step_batch` advances a range of a batch's environments by one control period (``repeat``
plant samples, the action held), without the GIL, so threads step a batch's chunks at once
(:class:`auvctl.gym.batch.EnvBatch`).
Each plant sample is the simulation loop's (:mod:`auvctl.sim.loop`), called piece by piece:

1. the action becomes a command: ``tau_cmd = a * gain`` on the actuated DOFs (``drive = FORCE``),
   or each part's command (``drive = PARTS``, below);
2. the actuators carry it out as in a run: the per-DOF chain (saturation, rate limit, lag) or the
   allocation over the parts (:func:`auvctl.sim.actuation.actuate`); with ``drive = PARTS`` the parts'
   commands bypass the allocation and their outputs follow their lags exactly
   (:func:`auvctl.model.parts.stage_outputs`);
3. RK4 integrates the plant over the sample with the disturbance and the current held
   (:func:`auvctl.sim.rk4.rk4_step`);
4. the divergence checks of a run (:func:`auvctl.sim.divergence.out_of_bounds`): a state beyond the
   scenario's limits, or a non-finite step (the state before the step is kept), ends the episode
   (``terminated``).

A part's command from its action ``a`` in [-1, 1]: ``a hi`` for ``a >= 0`` and ``-a lo`` below
(zero action, zero output) when ``lo < 0 < hi``; else the affine map of [-1, 1] onto [lo, hi].

An environment whose ``reset`` flag is set is reset instead (the action ignored): the scenario's
initial state, actuators at rest, sample 0; its observation is written, its reward is 0 and its
flags are False (Gymnasium's next-step autoreset). After a step, ``reset`` is set where the
episode ended (``terminated or truncated``).

The observation and the reward are defined in :mod:`auvctl.gym.env`; the inputs arrive as two
tables: the signals shared by every environment, one row per sample (``SIGNALS``: eta_d, its
derivative, the disturbance), and each environment's random inputs over a window of samples
(``RANDOM``: measurement noise, current).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from auvctl.jit import entry, njit
from auvctl.model.parts import HI, LO, NoParts, stage_outputs
from auvctl.model.plant import Actuators, Plant, body_current, rotation, ssa
from auvctl.model.vec import ZERO, Vec4, all_finite
from auvctl.sim.actuation import actuate, scratch
from auvctl.sim.divergence import Limits, out_of_bounds
from auvctl.sim.rk4 import rk4_step

FORCE, PARTS = 0, 1  # the compiled codes of ActionMode

# Columns of the signals table (one row per sample, shared by every environment):
SIG_ETA_D = 0  # eta_d [m, m, m, rad] (4)
SIG_ETA_D_DOT = 4  # d/dt eta_d [m/s, m/s, m/s, rad/s] (4)
SIG_DIST = 8  # the disturbance Delta [N, N, N, N m] (4)
SIGNALS = 12
# Columns of the random table (environment, sample in the window, column):
RND_NOISE = 0  # measurement noise on eta (4), then on nu (4)
RND_CURRENT = 8  # V_c, world frame, x and y [m/s] (2)
RANDOM = 10


class Consts(NamedTuple):
    """What every environment of a batch shares, as the kernel reads it.

    Attributes
    ----------
    dt : float
        The plant's step [s] (the scenario's ``dt``).
    repeat : int
        Plant samples per control period (``action_repeat``).
    horizon : int
        Control periods per episode (truncation after that many).
    drive : int
        FORCE or PARTS.
    random : bool
        Whether the random table has one window per environment (noise or current); else one
        row of zeros (column 0) serves every environment.
    eta0, nu0 : Vec4
        The initial state [m, m, m, rad], [m/s, m/s, m/s, rad/s].
    w_e : Vec4
        The reward's weight on each squared error [1/m^2, ..., 1/rad^2].
    w_u : float
        The reward's weight on the squared action (dimensionless).
    ref_vel : bool
        Whether the observation ends with d/dt eta_d.
    gain : numpy.ndarray
        (4,): the force per unit action on each DOF [N, N, N, N m] (FORCE).
    pick : numpy.ndarray
        (4,) int64: the action's entry commanding each DOF, -1 for none (FORCE).
    off, pos, neg : numpy.ndarray
        (n_parts,): a part's command is ``off + a pos`` (a >= 0) or ``off + a neg`` (PARTS).
    low, high : numpy.ndarray
        (obs_dim,): the observation's bounds (the observation, and the errors in the reward, are
        clipped to them).
    """

    dt: float
    repeat: int
    horizon: int
    drive: int
    random: bool
    eta0: Vec4
    nu0: Vec4
    w_e: Vec4
    w_u: float
    ref_vel: bool
    gain: np.ndarray
    pick: np.ndarray
    off: np.ndarray
    pos: np.ndarray
    neg: np.ndarray
    low: np.ndarray
    high: np.ndarray


@njit(inline="always")
def _within(x: float, lo: float, hi: float) -> float:
    """x clipped to [lo, hi] (NaN to lo)."""
    if not x >= lo:
        return lo
    return hi if x > hi else x


def command_parts(parts: Any, off: np.ndarray, pos: np.ndarray, neg: np.ndarray, a: np.ndarray, work: Any) -> None:
    """Each part's command from the action (the module docstring), clipped to its limits, into ``work.cmd``.

    Nothing without parts (their action mode is refused before a kernel runs).

    Parameters
    ----------
    parts : Parts or NoParts
        The vehicle's parts.
    off, pos, neg : numpy.ndarray
        A part's command is ``off + a pos`` (a >= 0) or ``off + a neg``.
    a : numpy.ndarray
        The action, in [-1, 1].
    work : Work
        The allocation's scratch arrays (``cmd`` written).
    """
    if not isinstance(parts, NoParts):
        _command_parts(parts, off, pos, neg, a, work)


@njit
def _command_parts(parts, off, pos, neg, a, work):
    """``command_parts`` on a vehicle with parts; their outputs over the sample follow their exact lag."""
    for j in range(len(a)):
        x = a[j]
        cmd = off[j] + x * (pos[j] if x >= 0.0 else neg[j])
        work.cmd[j] = min(max(cmd, parts.table[j, LO]), parts.table[j, HI])


@overload(command_parts)
def _typed_command_parts(parts, off, pos, neg, a, work):
    if isinstance(parts, types.BaseNamedTuple) and parts.instance_class is NoParts:
        return lambda parts, off, pos, neg, a, work: None
    return lambda parts, off, pos, neg, a, work: _command_parts(parts, off, pos, neg, a, work)


def lag_parts(parts: Any, s: np.ndarray, work: Any) -> None:
    """The parts' outputs over the sample for the commands in ``work.cmd`` (:func:`auvctl.model.parts.stage_outputs`).

    Parameters
    ----------
    parts : Parts or NoParts
        The vehicle's parts (nothing without).
    s : numpy.ndarray
        Their outputs at the sample.
    work : Work
        ``stage`` written.
    """
    if not isinstance(parts, NoParts):
        stage_outputs(parts, s, work.cmd, work.stage)


@overload(lag_parts)
def _typed_lag_parts(parts, s, work):
    if isinstance(parts, types.BaseNamedTuple) and parts.instance_class is NoParts:
        return lambda parts, s, work: None
    return lambda parts, s, work: stage_outputs(parts, s, work.cmd, work.stage)


@entry
def step_batch(
    plant: Plant,
    act: Actuators,
    parts: Any,
    limits: Limits,
    c: Consts,
    S: np.ndarray,
    R: np.ndarray,
    base: np.ndarray,
    eta_a: np.ndarray,
    nu_a: np.ndarray,
    act_a: np.ndarray,
    lim_a: np.ndarray,
    s: np.ndarray,
    k_a: np.ndarray,
    n: np.ndarray,
    reset: np.ndarray,
    actions: np.ndarray,
    obs: np.ndarray,
    rew: np.ndarray,
    term: np.ndarray,
    trunc: np.ndarray,
    lo: int,
    hi: int,
) -> None:
    """Advance (or reset) environments lo .. hi - 1 by one control period (see the module docstring).

    Releases the GIL: threads may step disjoint ranges of one batch at once.

    Parameters
    ----------
    plant : Plant
        The vehicle simulated.
    act : Actuators
        The per-DOF actuator chain.
    parts : Parts or NoParts
        The vehicle's parts and their allocation.
    limits : Limits
        The divergence bounds.
    c : Consts
        The batch's constants.
    S : numpy.ndarray
        The signals, (samples, SIGNALS): row k at t = k dt.
    R : numpy.ndarray
        The random inputs, (N, W, RANDOM): environment i's samples base[i] .. base[i] + W - 1
        (``c.random``), else (1, 1, RANDOM) zeros.
    base : numpy.ndarray
        (N,) int64: the first sample of each environment's window.
    eta_a, nu_a, act_a, lim_a : numpy.ndarray
        (N, 4): each environment's state and its actuators' (updated).
    s : numpy.ndarray
        (N, n_parts): the parts' outputs (updated).
    k_a : numpy.ndarray
        (N,) int64: each environment's sample (updated).
    n : numpy.ndarray
        (N,) int64: control periods since its reset (updated).
    reset : numpy.ndarray
        (N,) bool: reset instead of stepping; set on return where the episode ended.
    actions : numpy.ndarray
        (N, action_dim): the actions, finite, clipped to [-1, 1] here.
    obs : numpy.ndarray
        (N, obs_dim): written.
    rew : numpy.ndarray
        (N,): written.
    term, trunc : numpy.ndarray
        (N,) bool: written.
    lo, hi : int
        The environments stepped (a thread's share).
    """
    # Written as one body: a helper taking arrays would take and drop a reference to each on every call
    # (atomic operations), which cost more than the plant's step here.
    work = scratch(parts, s.shape[1])
    a = np.empty(actions.shape[1])
    gain, pick, off, pos, neg, low, high = c.gain, c.pick, c.off, c.pos, c.neg, c.low, c.high
    step = act.rate * c.dt
    for i in range(lo, hi):
        ri = i if c.random else 0
        si = s[i]
        if reset[i]:  # the scenario's initial state, actuators and parts at rest (as a run starts)
            eta, nu, tau_act, tau_lim_prev = c.eta0, c.nu0, ZERO, ZERO
            for j in range(len(si)):
                si[j] = 0.0
            k = 0
            n[i] = 0
            terminated = False
            effort = 0.0
        else:
            eta = Vec4(eta_a[i, 0], eta_a[i, 1], eta_a[i, 2], eta_a[i, 3])
            nu = Vec4(nu_a[i, 0], nu_a[i, 1], nu_a[i, 2], nu_a[i, 3])
            tau_act = Vec4(act_a[i, 0], act_a[i, 1], act_a[i, 2], act_a[i, 3])
            tau_lim_prev = Vec4(lim_a[i, 0], lim_a[i, 1], lim_a[i, 2], lim_a[i, 3])
            k = k_a[i]
            effort = 0.0
            for j in range(len(a)):
                a[j] = min(max(actions[i, j], -1.0), 1.0)
                effort += a[j] * a[j]
            tau_cmd = Vec4(
                a[pick[0]] * gain[0] if pick[0] >= 0 else 0.0,
                a[pick[1]] * gain[1] if pick[1] >= 0 else 0.0,
                a[pick[2]] * gain[2] if pick[2] >= 0 else 0.0,
                a[pick[3]] * gain[3] if pick[3] >= 0 else 0.0,
            )
            terminated = False
            for _ in range(c.repeat):
                col = k - base[i] if c.random else 0
                V_c = Vec4(R[ri, col, RND_CURRENT], R[ri, col, RND_CURRENT + 1], 0.0, 0.0)
                nu_r = nu - body_current(rotation(eta[3]), V_c)
                if c.drive == PARTS:
                    command_parts(parts, off, pos, neg, a, work)
                    lag_parts(parts, si, work)
                    tau_lim = ZERO
                else:
                    tau_lim, tau_act, _ = actuate(parts, act, tau_cmd, tau_lim_prev, tau_act, nu_r, si, work, step)
                dist = Vec4(S[k, SIG_DIST], S[k, SIG_DIST + 1], S[k, SIG_DIST + 2], S[k, SIG_DIST + 3])
                eta_n, nu_n, act_n = rk4_step(plant, act, parts, work.stage, eta, nu, tau_act, tau_lim, dist, V_c, c.dt)
                if not (all_finite(eta_n) and all_finite(nu_n) and all_finite(act_n)):
                    terminated = True  # a non-finite step: the state before it is kept (as a run records it)
                    break
                for j in range(len(si)):
                    si[j] = work.stage[2, j]  # the outputs at the end of the sample (their exact lag)
                eta, nu, tau_act, tau_lim_prev = eta_n, nu_n, act_n, tau_lim
                k += 1
                if out_of_bounds(eta, nu, limits)[0] != 0:
                    terminated = True
                    break
            n[i] += 1
        for d in range(4):
            eta_a[i, d], nu_a[i, d], act_a[i, d], lim_a[i, d] = eta[d], nu[d], tau_act[d], tau_lim_prev[d]
        k_a[i] = k
        # the observation (measured: noise column col of the window) and the true errors' cost
        col = k - base[i] if c.random else 0
        cost = 0.0
        for d in range(4):
            e = eta[d] - S[k, SIG_ETA_D + d]
            m = e + R[ri, col, RND_NOISE + d]
            if d == 3:
                e, m = ssa(e), ssa(m)
            e = _within(e, low[d], high[d])
            cost += c.w_e[d] * (e * e)
            obs[i, d] = _within(m, low[d], high[d])
            obs[i, 4 + d] = _within(nu[d] + R[ri, col, RND_NOISE + 4 + d], low[4 + d], high[4 + d])
            if c.ref_vel:
                obs[i, 8 + d] = _within(S[k, SIG_ETA_D_DOT + d], low[8 + d], high[8 + d])
        if reset[i]:
            rew[i], term[i], trunc[i], reset[i] = 0.0, False, False, False
        else:
            truncated = (not terminated) and n[i] >= c.horizon
            rew[i], term[i], trunc[i] = -(cost + c.w_u * effort), terminated, truncated
            reset[i] = terminated or truncated


__all__ = [
    "FORCE",
    "PARTS",
    "RANDOM",
    "RND_CURRENT",
    "RND_NOISE",
    "SIGNALS",
    "SIG_DIST",
    "SIG_ETA_D",
    "SIG_ETA_D_DOT",
    "Consts",
    "command_parts",
    "lag_parts",
    "step_batch",
]

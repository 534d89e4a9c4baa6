"""A scenario made into a control task, with the environment's options: its spaces and its constants.

:func:`make_task` reads the scenario (:func:`auvctl.app.plan.build` with the ``openloop``
controller: the vehicle, the actuators, the parts and their allocation, the signals, exactly as a
run of the scenario has them) and the environment's options into a :class:`Task`, what the
compiled step reads; :class:`auvctl.gym.batch.EnvBatch` holds the state of N environments of a
task and steps them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from auvctl.app.plan import build
from auvctl.dofs import DOFS
from auvctl.gym import kernel
from auvctl.model.parts import NoParts
from auvctl.scenario import load
from auvctl.sim import channels
from auvctl.sim.inputs import InputStream
from auvctl.sim.spec import RunSpec

# The scale of a = +-1 on an actuated DOF the scenario sets no saturation for [N, N, N, N m]:
# not in the sources: chosen as one Blue Robotics T200's 40-51 N forward thrust (case1-thrusters.toml,
# bluerov2-heavy.toml) on surge, sway and heave, and that thrust on a 0.2 m arm in yaw.
DEFAULT_MAX_FORCE = (50.0, 50.0, 50.0, 10.0)
DEFAULT_ERROR_WEIGHT = 1.0  # per squared error [1/m^2, 1/rad^2]: not in the sources, the plain sum of squares
DEFAULT_EFFORT_WEIGHT = (
    0.01  # per squared action: not in the sources, chosen so a full action (1) weighs as 0.1 m of error
)
WINDOW = 256  # samples of random inputs drawn per environment at a time (plus one: the next window's first)
OBS_NAMES: tuple[str, ...] = ("e_x", "e_y", "e_z", "e_psi", "u", "v", "w", "r")
OBS_UNITS: tuple[str, ...] = ("m", "m", "m", "rad", "m/s", "m/s", "m/s", "rad/s")
REF_NAMES = ("x_d_dot", "y_d_dot", "z_d_dot", "psi_d_dot")


class ActionMode(StrEnum):
    """What an action commands: ``force``, the generalised force on the actuated DOFs (through the
    scenario's actuators, or the allocation over a vehicle's parts); ``parts``, each part's
    command (thrust, fin angle, shaft speed) directly, on a vehicle with parts."""

    FORCE = "force"
    PARTS = "parts"


class GymOptionError(ValueError):
    """An environment option that is not allowed (the message names it and what is allowed)."""


@dataclass(frozen=True)
class Task:
    """A scenario as a control task (built by :func:`make_task`).

    Attributes
    ----------
    spec : RunSpec
        The scenario's run (vehicle, actuators, parts, signals, noise, current, limits).
    consts : Consts
        What the kernel reads.
    action_names : tuple of str
        The action's entries: DOF names (``force``) or part names (``parts``).
    action_units : tuple of str
        The unit of each entry's scale (N, N m, rad, rpm).
    action_scale : numpy.ndarray
        Each entry's output at a = +1.
    obs_names, obs_units : tuple of str
        The observation's entries and their units.
    signals : numpy.ndarray
        (samples, SIGNALS): eta_d, its derivative and the disturbance at every sample.
    window : int
        Samples of random inputs drawn at a time (a multiple of ``action_repeat``).
    """

    spec: RunSpec
    consts: kernel.Consts
    action_names: tuple[str, ...]
    action_units: tuple[str, ...]
    action_scale: np.ndarray
    obs_names: tuple[str, ...]
    obs_units: tuple[str, ...]
    signals: np.ndarray
    window: int

    @property
    def random(self) -> bool:
        """Whether the scenario has measurement noise or a current (random inputs per environment)."""
        return self.spec.noise is not None or self.spec.current is not None

    @property
    def dt(self) -> float:
        """The control period: action_repeat x the scenario's dt [s]."""
        return self.consts.repeat * self.spec.dt


def _fail(option: str, got: Any, allowed: str) -> GymOptionError:
    return GymOptionError(f"auvctl.gym: option `{option}` = {got!r} is not allowed; {allowed}")


def _weights(value: float | Sequence[float], option: str) -> np.ndarray:
    w = np.broadcast_to(np.asarray(value, dtype=float), (4,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if w.shape != (4,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise _fail(option, value, "give one number >= 0 or four (x, y, z, psi)")
    return np.array(w, dtype=float)


def make_task(
    scenario: str,
    overrides: Sequence[str] = (),
    action: str = "force",
    max_force: float | Sequence[float] | None = None,
    action_repeat: int = 1,
    reference_velocity: bool = True,
    error_weight: float | Sequence[float] = DEFAULT_ERROR_WEIGHT,
    effort_weight: float = DEFAULT_EFFORT_WEIGHT,
) -> Task:
    """The task of a scenario with the environment's options (documented in :mod:`auvctl.gym.env`).

    Parameters
    ----------
    scenario : str
        A scenario name or path.
    overrides : sequence of str
        ``dotted.path=value`` assignments (as ``--set``).
    action : str
        ``force`` or ``parts`` (:class:`ActionMode`).
    max_force : float or sequence of float, optional
        The force at a = +1 on each actuated DOF [N, N m] (``force`` only).
    action_repeat : int
        Plant samples per control period.
    reference_velocity : bool
        Whether the observation ends with d/dt eta_d.
    error_weight : float or sequence of 4 float
        The reward's weights on the squared errors.
    effort_weight : float
        The reward's weight on the squared action.

    Returns
    -------
    Task

    Raises
    ------
    ScenarioError
        The scenario cannot be read or run.
    GymOptionError
        An option out of its allowed values.
    """
    try:
        mode = ActionMode(action)
    except ValueError:
        raise _fail("action", action, "allowed: force, parts") from None
    if isinstance(action_repeat, bool) or not isinstance(action_repeat, int | np.integer) or action_repeat < 1:
        raise _fail("action_repeat", action_repeat, "give an integer >= 1")
    w_e = _weights(error_weight, "error_weight")
    if not (isinstance(effort_weight, int | float) and math.isfinite(effort_weight) and effort_weight >= 0):
        raise _fail("effort_weight", effort_weight, "give a finite number >= 0")
    loaded = load(scenario, list(overrides))
    spec = build(loaded.scenario, "openloop", loaded.file, loaded.text).spec
    repeat = int(action_repeat)
    horizon = spec.steps // repeat
    if horizon < 1:
        raise _fail("action_repeat", action_repeat, f"at most the scenario's {spec.steps} steps (duration / dt)")
    has_parts = not isinstance(spec.parts, NoParts)
    n_parts = len(spec.part_list)
    actuated = [d for d in range(4) if spec.actuators.mask[d] != 0.0]
    gain, pick = np.zeros(4), np.full(4, -1, dtype=np.int64)
    off, pos, neg = np.zeros(n_parts), np.zeros(n_parts), np.zeros(n_parts)
    if mode is ActionMode.FORCE:
        if max_force is None:
            scale = np.array([spec.actuators.max[d] if math.isfinite(spec.actuators.max[d]) else DEFAULT_MAX_FORCE[d]
                              for d in actuated])  # fmt: skip
        else:
            given = np.asarray(max_force, dtype=float)
            scale = np.full(len(actuated), float(given)) if given.ndim == 0 else given
        if scale.shape != (len(actuated),) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise _fail("max_force", max_force, f"give one number > 0 or {len(actuated)} (one per actuated DOF: "
                        f"{', '.join(DOFS[d] for d in actuated)})")  # fmt: skip
        for j, d in enumerate(actuated):
            gain[d], pick[d] = scale[j], j
        names: tuple[str, ...] = tuple(DOFS[d] for d in actuated)
        units = tuple("N m" if d == 3 else "N" for d in actuated)
    else:
        if not has_parts:
            raise _fail(
                "action", action, f"`parts` needs a vehicle with parts; scenario {spec.name!r} has none (use force)"
            )
        if max_force is not None:
            raise _fail("max_force", max_force, "it scales `force` actions only (a part's action spans its own limits)")
        for j, part in enumerate(spec.part_list):
            lo, hi = part.lo, part.hi
            if lo < 0.0 < hi:
                pos[j], neg[j] = hi, -lo
            else:
                off[j], pos[j] = (lo + hi) / 2, (hi - lo) / 2
                neg[j] = pos[j]
        scale = np.array([p.hi for p in spec.part_list])
        names = tuple(p.name for p in spec.part_list)
        units = tuple(p.unit for p in spec.part_list)

    U = InputStream(dataclasses.replace(spec, noise=None, current=None)).block(0, spec.samples)
    signals = np.ascontiguousarray(
        np.vstack(
            [
                U[channels.ETA_D : channels.ETA_D + 4],
                U[channels.ETA_D_DOT : channels.ETA_D_DOT + 4],
                U[channels.TAU_DIST : channels.TAU_DIST + 4],
            ]
        ).T
    )
    lim = spec.limits
    e_bound = lim.max_position + np.max(np.abs(signals[:, kernel.SIG_ETA_D : kernel.SIG_ETA_D + 3]), axis=0)
    high = [*e_bound, math.pi, *([lim.max_velocity] * 4)]
    obs_names, obs_units = OBS_NAMES, OBS_UNITS
    if reference_velocity:
        ref_dot = np.max(np.abs(signals[:, kernel.SIG_ETA_D_DOT : kernel.SIG_ETA_D_DOT + 4]), axis=0)
        high += list(np.maximum(ref_dot, lim.max_velocity))
        obs_names, obs_units = obs_names + REF_NAMES, obs_units + OBS_UNITS[4:]
    hi_arr = np.array(high, dtype=float)
    consts = kernel.Consts(
        dt=float(spec.dt),
        repeat=repeat,
        horizon=int(horizon),
        drive=kernel.FORCE if mode is ActionMode.FORCE else kernel.PARTS,
        random=spec.noise is not None or spec.current is not None,
        eta0=spec.eta0,
        nu0=spec.nu0,
        w_e=type(spec.eta0)(*(float(x) for x in w_e)),
        w_u=float(effort_weight),
        ref_vel=bool(reference_velocity),
        gain=gain,
        pick=pick,
        off=off,
        pos=pos,
        neg=neg,
        low=-hi_arr,
        high=hi_arr,
    )
    window = repeat * max(1, WINDOW // repeat)
    return Task(spec, consts, names, units, scale, obs_names, obs_units, signals, window)


__all__ = [
    "DEFAULT_EFFORT_WEIGHT",
    "DEFAULT_ERROR_WEIGHT",
    "DEFAULT_MAX_FORCE",
    "ActionMode",
    "GymOptionError",
    "Task",
    "make_task",
]

"""A run, as the simulation sees it: a plain, frozen specification.

Built from a validated scenario by the app layer (:func:`auvctl.app.plan.plan_run`), so the
simulation never sees the scenario's Pydantic models: only numbers, compiled-model constants,
the controller object and the signals (anything with ``evaluate(t, order)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from auvctl.controllers.base import Controller
from auvctl.guidance import NoMission
from auvctl.model.parts import NoParts, Part
from auvctl.model.plant import Actuators, Plant
from auvctl.model.vec import Vec4
from auvctl.sim.divergence import Limits


class Signal(Protocol):
    """A function of time with analytic derivatives (the scenario's signals are)."""

    def evaluate(self, t: np.ndarray, order: int = 0) -> np.ndarray:
        """The ``order``-th time derivative at the times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], any shape.
        order : int
            0 for the value, 1 and 2 for the first and second time derivatives (analytic).

        Returns
        -------
        numpy.ndarray
            Same shape as ``t``.
        """
        ...


NO_PARTS, NO_MISSION = NoParts(), NoMission()  # immutable named tuples: shared defaults
DEFAULT_LIMITS = Limits(max_position=1e4, max_velocity=1e3)  # the scenario's defaults


@dataclass(frozen=True)
class NoiseSpec:
    """Gaussian measurement noise on [eta, nu] (what the controller sees, not the plant).

    Attributes
    ----------
    std : tuple of float
        8 standard deviations, in the order x, y, z, psi, u, v, w, r [m, rad, m/s, rad/s];
        0 for no noise on that state.
    seed : int
        Seed of the noise's generator (the current's generator derives from it too).
    """

    std: tuple[float, ...]  # 8 standard deviations, in the order x, y, z, psi, u, v, w, r
    seed: int


@dataclass(frozen=True)
class CurrentSpec:
    """A horizontal ocean current in the world frame (see :class:`~auvctl.sim.inputs.CurrentProcess`).

    Attributes
    ----------
    speed : float
        Nominal speed V [m/s]: the constant speed, or the mean the Gauss-Markov process
        fluctuates around.
    direction : float
        Direction beta the current flows toward, from +x toward +y [rad].
    gauss_markov : bool
        False: constant speed; True: a first-order Gauss-Markov speed (the fields below).
    mu : float
        Its rate constant in x_dot + mu x = w [1/s] (0: a random walk).
    sigma : float
        Standard deviation of the white noise w [m/s^2].
    speed_min, speed_max : float
        Bounds the speed is kept within [m/s].
    seed : int
        Seed; the current's generator is ``default_rng([seed, CURRENT_STREAM])``.
    """

    speed: float  # [m/s] nominal (constant) speed
    direction: float  # [rad] from +x toward +y
    gauss_markov: bool = False
    mu: float = 0.0  # [1/s]
    sigma: float = 0.0  # [m/s^2] standard deviation of the white noise w
    speed_min: float = 0.0  # [m/s]
    speed_max: float = np.inf  # [m/s]
    seed: int = 0


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, and nothing of where it came from.

    Attributes
    ----------
    name : str
        The scenario's name.
    controller : Controller
        Built, with its gains; ``controller.split`` is the split of the vehicle it is designed on.
    plant : Plant
        The vehicle simulated.
    model : Plant
        The vehicle the controller's law is built on (the plant itself unless the scenario
        gives a different ``model``: model error).
    dt : float
        Time step of RK4 and of the control, held over each step [s].
    steps : int
        RK4 steps; the run has ``steps + 1`` samples, t = 0 .. steps dt.
    eta0 : Vec4
        Initial position and heading [x, y, z, psi] [m, m, m, rad].
    nu0 : Vec4
        Initial body velocity [u, v, w, r] [m/s, m/s, m/s, rad/s].
    reference : tuple of 4 Signal
        eta_d for x, y, z, psi, with analytic derivatives.
    actuators : Actuators
        The actuator chain on each DOF (the paper's pass-through: :func:`no_limits`).
    disturbance : dict of int to Signal
        DOF index -> the disturbance Delta added to that input (Section 4) [N, N m].
    noise : NoiseSpec or None
        Measurement noise; None for exact measurements.
    current : CurrentSpec or None
        Ocean current; None for still water.
    limits : Limits
        Bounds past which the run counts as diverged.
    parts : Parts or NoParts
        The vehicle's parts compiled with their allocation (:func:`~auvctl.model.assembly.compile_parts`);
        ``NoParts()`` for a vehicle without parts (the per-DOF ``actuators`` apply).
    part_list : tuple of Part
        The same parts described (names and units of their log columns).
    mission : Mission or NoMission
        The mission guidance flies (:mod:`auvctl.guidance`); ``NoMission()`` for a trajectory.
    """

    name: str  # the scenario's name
    controller: Controller  # built, with its gains; controller.split is the model's split
    plant: Plant  # the vehicle simulated
    model: Plant  # the vehicle the controller's law is built on
    dt: float  # [s]
    steps: int  # RK4 steps; the run has steps + 1 samples
    eta0: Vec4
    nu0: Vec4
    reference: tuple[Signal, Signal, Signal, Signal]  # eta_d for x, y, z, psi
    actuators: Actuators  # the actuator chain on each DOF (no limits: see no_limits)
    disturbance: dict[int, Signal] = field(default_factory=dict)  # DOF index -> Delta on that input
    noise: NoiseSpec | None = None
    current: CurrentSpec | None = None
    limits: Limits = DEFAULT_LIMITS
    parts: Any = NO_PARTS
    part_list: tuple[Part, ...] = ()
    mission: Any = NO_MISSION

    @property
    def samples(self) -> int:
        """steps + 1."""
        return self.steps + 1


def no_limits(mask: Vec4) -> Actuators:
    """The actuator chain of the paper: the command passes through on the DOFs of ``mask``.

    Parameters
    ----------
    mask : Vec4
        1 on the actuated DOFs, 0 elsewhere (``split.mask_a``).

    Returns
    -------
    Actuators
        No saturation or rate limit (infinite) and no lag.
    """
    from auvctl.model.vec import INF, ZERO

    return Actuators(mask=mask, max=INF, rate=INF, lagged=ZERO, inv_T=ZERO)


__all__ = ["CurrentSpec", "NoiseSpec", "RunSpec", "Signal", "no_limits"]

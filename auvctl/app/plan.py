"""From a validated scenario to a run the simulation can execute (:class:`~auvctl.sim.spec.RunSpec`).

:func:`build` makes the vehicle, the split, the controller with the scenario's gains, and the
plain run specification; it fails before anything is written if the scenario or the
controller's preconditions are wrong (a :class:`~auvctl.scenario.ScenarioError`, exit 2). The
controller's part (its name, its gains, building it) is in :mod:`auvctl.app.plan_controller`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvctl.app.plan_controller import (
    DEFAULT_CONTROLLER,
    build_controller,
    check_gains,
    check_mission,
    controller_params,
    planned_controller,
    resolve_controller,
)
from auvctl.controllers import Controller
from auvctl.dofs import DOFS, POSITIONS, STATE
from auvctl.model import Actuators, ModelError, Split, Vehicle
from auvctl.model.assembly import compile_parts
from auvctl.model.parts import NoParts
from auvctl.model.vec import as_array, vec4
from auvctl.scenario import Scenario, ScenarioError
from auvctl.scenario.vehicle import VehicleParams
from auvctl.sim.divergence import Limits
from auvctl.sim.spec import CurrentSpec, NoiseSpec, RunSpec


@dataclass(frozen=True)
class Plan:
    """A run ready to start: the validated scenario, its model, its controller and its spec.

    ``vehicle`` is the plant; ``split`` the actuated/unactuated split of the vehicle the controller
    is built on (the scenario's ``model``, else ``vehicle``). ``gains`` holds, for every controller
    the scenario configures, its parameters with the defaults filled in: what the manifest records
    as the scenario's ``controllers``; ``limits`` each actuated input's saturation limit, as the
    metrics read it (:func:`actuator_limits`).
    """

    scenario: Scenario
    vehicle: Vehicle
    split: Split
    controller: Controller
    controller_name: str
    spec: RunSpec
    gains: dict[str, dict[str, Any]] = field(default_factory=dict)
    limits: dict[str, float | None] | None = None


def actuators(scenario: Scenario, split: Split) -> Actuators:
    """The actuator chain per DOF from ``scenario.actuators``, masked by the split's actuated DOFs.

    ``max`` [N, N m] and ``rate`` [N/s, N m/s] are inf where unset; ``lagged`` is 1 where
    ``time_constant > 0``, ``inv_T`` 1 / time_constant [1/s] (else 0).
    """
    mx, rate, lagged, inv_T = [math.inf] * 4, [math.inf] * 4, [0.0] * 4, [0.0] * 4
    for dof, a in scenario.actuators.items():
        i = DOFS.index(dof)
        mx[i] = a.max if a.max is not None else math.inf
        rate[i] = a.rate if a.rate is not None else math.inf
        if a.time_constant > 0:
            lagged[i], inv_T[i] = 1.0, 1.0 / a.time_constant
    return Actuators(mask=split.mask_a, max=vec4(mx), rate=vec4(rate), lagged=vec4(lagged), inv_T=vec4(inv_T))


def actuator_limits(scenario: Scenario) -> dict[str, float | None] | None:
    """Input -> its saturation ``max`` [N, N m] (None where only a rate or lag is set), for the
    actuator metrics; None when the scenario limits no actuator (the paper's plant).
    """
    return {dof: a.max for dof, a in scenario.actuators.items()} or None


def run_spec(scenario: Scenario, vehicle: Vehicle, controller: Controller) -> RunSpec:
    """The plain specification of one run of ``scenario`` (see :class:`~auvctl.sim.spec.RunSpec`).

    The noise seed (0 without a ``[noise]`` table) seeds both the measurement noise and the
    Gauss-Markov current (each with its own stream); the current's direction goes from degrees
    to radians. The controller's ``split`` carries the model the law is built on.
    """
    split = controller.split
    noise_seed = scenario.noise.seed if scenario.noise is not None else 0
    noise = None
    if scenario.noise is not None and scenario.noise.std:
        noise = NoiseSpec(std=tuple(float(scenario.noise.std.get(s, 0.0)) for s in STATE), seed=noise_seed)
    current = None
    if scenario.current is not None:
        c = scenario.current
        current = CurrentSpec(
            speed=c.speed,
            direction=math.radians(c.direction),
            gauss_markov=c.kind == "gauss-markov",
            mu=c.mu,
            sigma=c.sigma,
            speed_min=c.speed_min,
            speed_max=c.speed_max,
            seed=noise_seed,
        )
    init = scenario.initial.vector()
    return RunSpec(
        name=scenario.name,
        controller=controller,
        plant=vehicle.plant,
        model=split.vehicle.plant,
        dt=scenario.dt,
        steps=scenario.steps,
        eta0=vec4(init[:4]),
        nu0=vec4(init[4:]),
        reference=tuple(scenario.reference_signal(p) for p in POSITIONS),
        actuators=actuators(scenario, split),
        disturbance={DOFS.index(dof): signal for dof, signal in scenario.disturbance.items()},
        noise=noise,
        current=current,
        limits=Limits(scenario.limits.max_position, scenario.limits.max_velocity),
        parts=compile_parts(vehicle.parts, as_array(split.mask_a), scenario.dt) if vehicle.parts else NoParts(),
        part_list=vehicle.parts,
        mission=mission_spec(scenario),
    )


def mission_spec(scenario: Scenario) -> Any:
    """The compiled mission of the scenario's ``[mission]`` (``NoMission()`` without one)."""
    from auvctl.guidance import NoMission
    from auvctl.guidance.los import Law, mission

    m = scenario.mission
    if m is None:
        return NoMission()
    law = Law[m.guidance.name]  # GuidanceLaw and Law share member names
    return mission(m.waypoints, law, m.lookahead, m.switch_radius, m.speed, m.kappa, m.gamma, m.observer_gain)


def vehicle_and_split(scenario: Scenario, file: Path | None = None) -> tuple[Vehicle, Split]:
    """The plant's vehicle, and the split of the vehicle the controller is built on (the
    scenario's ``model``, else the same vehicle) by ``actuated``.

    Raises ScenarioError for a vehicle whose M or D is unusable (field ``vehicle`` or ``model``), or
    a split refused (field ``actuated``).
    """
    try:
        vehicle = _vehicle(scenario.vehicle.model_dump_json())
    except ModelError as exc:
        raise ScenarioError(str(exc), file=file, field="vehicle") from None
    model = scenario.vehicle.model_dump_json()
    if scenario.model is not None:
        model = scenario.model.model_dump_json()
        try:
            _vehicle(model)
        except ModelError as exc:
            raise ScenarioError(str(exc), file=file, field="model") from None
    try:
        split = _split(model, tuple(scenario.actuated))
    except ModelError as exc:
        raise ScenarioError(str(exc), file=file, field="actuated") from None
    return vehicle, split


# A sweep or a tuning study builds thousands of runs of a handful of vehicles (the nominal model
# of every run, the same plant on every grid point): each distinct vehicle and split is built
# once per process. Both are frozen, their arrays read-only, so sharing them is safe; a
# ModelError is not cached (it is raised again for the next run that asks).
# The key is the vehicle's JSON: every field (coefficients, form, axes, parts) in one string.
@functools.lru_cache(maxsize=256)
def _vehicle(params: str) -> Vehicle:
    return Vehicle.of(VehicleParams.model_validate_json(params))


@functools.lru_cache(maxsize=256)
def _split(model: str, actuated: tuple[str, ...]) -> Split:
    return Split.of(_vehicle(model), actuated)


def build(scenario: Scenario, controller_name: str, file: Path | None = None, text: str | None = None) -> Plan:
    """Model, controller and run specification for a scenario; raises ScenarioError on bad input.

    ``file`` and ``text`` (the scenario file and its source) let errors name the line. Refused:
    invalid gains in any ``[controllers]`` table, an unusable vehicle or model, a split refused,
    an unknown controller or one whose preconditions fail.
    """
    vehicle, split = vehicle_and_split(scenario, file)
    controller, gains = planned_controller(scenario, controller_name, split, file, text)
    spec = run_spec(scenario, vehicle, controller)
    return Plan(scenario, vehicle, split, controller, controller_name, spec, gains, actuator_limits(scenario))


__all__ = [
    "DEFAULT_CONTROLLER",
    "Plan",
    "actuator_limits",
    "actuators",
    "build",
    "build_controller",
    "check_gains",
    "check_mission",
    "controller_params",
    "mission_spec",
    "resolve_controller",
    "run_spec",
    "vehicle_and_split",
]

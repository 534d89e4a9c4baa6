"""From a validated scenario to a run the simulation can execute (:class:`~auvctl.sim.spec.RunSpec`).

:func:`build` makes the vehicle, the split, the controller with the scenario's gains, and the
plain run specification; it fails before anything is written if the scenario or the
controller's preconditions are wrong (a :class:`~auvctl.scenario.ScenarioError`, exit 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from auvctl import controllers
from auvctl.controllers import Controller, PreconditionError
from auvctl.dofs import DOFS, POSITIONS, STATE
from auvctl.model import Actuators, ModelError, Split, Vehicle
from auvctl.model.vec import vec4
from auvctl.scenario import Scenario, ScenarioError
from auvctl.sim.loop import Limits
from auvctl.sim.spec import CurrentSpec, NoiseSpec, RunSpec


@dataclass(frozen=True)
class Plan:
    """A run ready to start: the validated scenario, its model, its controller and its spec."""

    scenario: Scenario
    vehicle: Vehicle
    split: Split
    controller: Controller
    controller_name: str
    spec: RunSpec


def build_controller(scenario: Scenario, controller_name: str, split: Split, file: Path | None = None) -> Controller:
    """The named controller with the scenario's gains, checked against ``split``."""
    try:
        cls = controllers.get(controller_name)
    except controllers.UnknownController as exc:
        raise ScenarioError(str(exc), field="--controller") from None
    gains = scenario.controllers.get(controller_name, {})
    try:
        params = cls.Params.model_validate(gains)
        return cls(params, split)
    except PreconditionError as exc:
        raise ScenarioError(
            f"controller `{controller_name}` cannot run this scenario: {exc}", file=file, field="actuated"
        ) from None
    except ValueError as exc:  # pydantic's ValidationError is a ValueError
        raise ScenarioError(
            f"controller `{controller_name}`: {exc}", file=file, field=f"controllers.{controller_name}"
        ) from None


def actuators(scenario: Scenario, split: Split) -> Actuators:
    """The actuator chain per DOF from ``scenario.actuators`` (no limit where none is set)."""
    mx, rate, lagged, inv_T = [math.inf] * 4, [math.inf] * 4, [0.0] * 4, [0.0] * 4
    for dof, a in scenario.actuators.items():
        i = DOFS.index(dof)
        mx[i] = a.max if a.max is not None else math.inf
        rate[i] = a.rate if a.rate is not None else math.inf
        if a.time_constant > 0:
            lagged[i], inv_T[i] = 1.0, 1.0 / a.time_constant
    return Actuators(mask=split.mask_a, max=vec4(mx), rate=vec4(rate), lagged=vec4(lagged), inv_T=vec4(inv_T))


def run_spec(scenario: Scenario, vehicle: Vehicle, controller: Controller) -> RunSpec:
    """The plain specification of one run of ``scenario`` (see :class:`~auvctl.sim.spec.RunSpec`)."""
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
        reference=tuple(scenario.reference_signal(p) for p in POSITIONS),  # type: ignore[arg-type]
        actuators=actuators(scenario, split),
        disturbance={DOFS.index(dof): signal for dof, signal in scenario.disturbance.items()},
        noise=noise,
        current=current,
        limits=Limits(scenario.limits.max_position, scenario.limits.max_velocity),
    )


def build(scenario: Scenario, controller_name: str, file: Path | None = None) -> Plan:
    """Model, controller and run specification for a scenario; raises ScenarioError on bad input."""
    try:
        vehicle = Vehicle.from_params(scenario.vehicle.coefficients())
    except ModelError as exc:
        raise ScenarioError(str(exc), file=file, field="vehicle") from None
    try:
        split = Split.of(vehicle, scenario.actuated)
    except ModelError as exc:
        raise ScenarioError(str(exc), file=file, field="actuated") from None
    controller = build_controller(scenario, controller_name, split, file)
    return Plan(scenario, vehicle, split, controller, controller_name, run_spec(scenario, vehicle, controller))


__all__ = ["Plan", "actuators", "build", "build_controller", "run_spec"]

"""The controller of a run's plan: which one, its gains from the scenario, built on the split.

:func:`resolve_controller` picks the controller's name, :func:`controller_params` and
:func:`check_gains` validate the scenario's ``[controllers.NAME]`` tables with each controller's
own model, :func:`check_mission` refuses a mission to a law that cannot fly one, and
:func:`build_controller` builds it (once per distinct gains and split) with its preconditions
checked. :func:`auvctl.app.plan.build` puts them together.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from auvctl import controllers
from auvctl.controllers import Controller, Gains, PreconditionError
from auvctl.model import Split
from auvctl.scenario import Scenario, ScenarioError
from auvctl.scenario.errors import describe

# What runs when neither the command line nor the scenario names a controller.
DEFAULT_CONTROLLER = "openloop"


def resolve_controller(scenario: Scenario, given: str | None, file: Path | None = None, text: str | None = None) -> str:
    """The controller to run: ``given`` (the command line's, unchecked), else the scenario's
    ``controller``, else ``openloop`` (the plant under the scenario's open-loop forces, if any).

    Raises ScenarioError, naming its line, when the scenario's ``controller`` is not registered.
    """
    if given:
        return given
    name = scenario.controller
    if name is None:
        return DEFAULT_CONTROLLER
    if name not in controllers.names():
        from auvctl.scenario.errors import locate

        line = locate(text, ("controller",)) if text else None
        raise ScenarioError(
            f"unknown controller {name!r}; available: {', '.join(controllers.names())}",
            file=file,
            field="controller",
            line=line,
        )
    return name


def controller_params(
    scenario: Scenario, name: str, file: Path | None = None, text: str | None = None, cli: bool = False
) -> Gains:
    """The gains the scenario gives controller ``name``, validated by the controller's ``Params`` model.

    ``cli``: ``name`` came from ``--controller``, the field an unknown name is blamed on (else its
    ``[controllers]`` table). Raises ScenarioError for an unknown controller or invalid gains, with
    the file, the field, its line and what is allowed.
    """
    try:
        cls = controllers.get(name)
    except controllers.UnknownController as exc:
        if cli:
            raise ScenarioError(str(exc), field="--controller") from None
        raise ScenarioError(str(exc), file=file, field=f"controllers.{name}") from None
    try:
        return cls.Params.model_validate(scenario.controllers.get(name, {}))
    except ValidationError as exc:
        raise describe(exc, file, cls.Params, text=text, prefix=("controllers", name)) from None


def check_gains(scenario: Scenario, file: Path | None = None, text: str | None = None) -> dict[str, dict[str, Any]]:
    """Every ``[controllers.NAME]`` table of the scenario, validated; NAME -> gains with defaults (JSON)."""
    return {
        name: controller_params(scenario, name, file, text).model_dump(mode="json") for name in scenario.controllers
    }


_CONTROLLERS: dict[tuple[Any, ...], Controller] = {}


def build_controller(
    scenario: Scenario, controller_name: str, split: Split, file: Path | None = None, text: str | None = None
) -> Controller:
    """The named controller with the scenario's gains, checked against ``split`` and the scenario's mission.

    Raises ScenarioError for an unknown controller, invalid gains, a mission it cannot fly
    (:func:`check_mission`), or a precondition ``split`` fails
    (field ``actuated``); ControllerError when building it raised anything else (a bug in its
    ``check`` or ``make_gains``).
    """
    check_mission(scenario, controller_name, file)
    params = controller_params(scenario, controller_name, file, text, cli=True)
    cls = controllers.get(controller_name)
    # Controllers are stateless (gains computed once, from the parameters and the split): runs
    # with equal gains on an equal split share one, as a sweep of drawn plants on the nominal model does.
    key = (
        cls,
        json.dumps(params.model_dump(mode="json"), sort_keys=True),
        split.a,
        tuple(split.vehicle.params.items()),
    )
    controller = _CONTROLLERS.get(key)
    if controller is None:
        try:
            controller = cls(params, split)
        except PreconditionError as exc:
            raise ScenarioError(
                f"controller `{controller_name}` cannot run this scenario: {exc}", file=file, field="actuated"
            ) from None
        except Exception as exc:  # its check or make_gains has a bug: the controller's fault, not the input's
            raise controllers.fault(
                controller_name, f"building it (its check or make_gains) raised {type(exc).__name__}: {exc}"
            ) from exc
        if len(_CONTROLLERS) >= 256:  # a grid over gains builds many: start again (one atomic call)
            _CONTROLLERS.clear()
        _CONTROLLERS[key] = controller
    return controller


def planned_controller(
    scenario: Scenario, controller_name: str, split: Split, file: Path | None = None, text: str | None = None
) -> tuple[Controller, dict[str, dict[str, Any]]]:
    """What a plan takes of the controllers, in one visit: the named controller built on ``split``
    (:func:`build_controller`) and every configured controller's gains, checked (:func:`check_gains`)."""
    gains = check_gains(scenario, file, text)
    return build_controller(scenario, controller_name, split, file, text), gains


def check_mission(scenario: Scenario, controller_name: str, file: Path | None = None) -> None:
    """Refuse (ScenarioError) a ``[mission]`` for a controller that cannot fly one (``Controller.missions`` false)."""
    if scenario.mission is None:
        return
    cls = controllers.get(controller_name)
    if not cls.missions:
        fliers = [n for n in controllers.names() if controllers.get(n).missions]
        raise ScenarioError(
            f"controller `{controller_name}` cannot run this scenario: it does not fly a [mission]. A mission "
            "gives the law a surge speed, a depth and a heading to track (Reference.track = (0, 0, 1, 1)), and this "
            "law tracks a position and heading in time on every actuated DOF; controllers that fly missions: "
            f"{', '.join(fliers) or 'none installed'}. Choose one with -c, or remove the [mission] and give a "
            "[reference]",
            file=file,
            field="mission",
        )


__all__ = [
    "DEFAULT_CONTROLLER",
    "build_controller",
    "check_gains",
    "check_mission",
    "controller_params",
    "planned_controller",
    "resolve_controller",
]

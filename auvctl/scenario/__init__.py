"""Scenario layer: Pydantic models, typed signals, the scenario and vehicle libraries, safe
reading with overrides, the checks that make a valid scenario runnable, readable errors."""

from auvctl.scenario.errors import ScenarioError
from auvctl.scenario.library import available, find, vehicles
from auvctl.scenario.loading import Loaded, from_document, load
from auvctl.scenario.models import Scenario, VehicleParams

__all__ = [
    "Loaded",
    "Scenario",
    "ScenarioError",
    "VehicleParams",
    "available",
    "find",
    "from_document",
    "load",
    "vehicles",
]

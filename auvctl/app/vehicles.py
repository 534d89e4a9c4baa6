"""The vehicle library for ``auvctl vehicles``: what ships, and every number of one vehicle with its
unit and its source (the comment the file gives it)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomlkit
from pydantic import BaseModel, ValidationError

from auvctl.model.allocation import allocation_matrix
from auvctl.model.parts import UNITS as PART_UNITS
from auvctl.model.vehicle import Vehicle
from auvctl.scenario import ScenarioError
from auvctl.scenario.errors import describe
from auvctl.scenario.files import read_toml
from auvctl.scenario.library import find_vehicle, vehicles
from auvctl.scenario.vehicle import VehicleParams
from auvctl.vocab import PartKind

_UNIT = re.compile(r"^\[([^\]]*)\]")


@dataclass(frozen=True)
class Entry:
    """One vehicle of the library: ``name``, ``description``, ``source`` as its file gives them, its
    actuators in one line (``parts``: ``8 thrusters``; empty for per-DOF actuators), and its file.
    """

    name: str
    description: str
    source: str
    parts: str
    path: Path


@dataclass(frozen=True)
class Parameter:
    """One number of a vehicle file: ``key`` (``X_udot``, ``thrusters.T1.max``), its value, unit and source.

    ``value`` is as validated (a thruster's direction normalised); ``unit`` comes from the field's
    declaration (empty when unit-free); ``source`` is the file's comment on that line.
    """

    key: str
    value: Any
    unit: str
    source: str


def load_vehicle(reference: str) -> tuple[VehicleParams, Path, str]:
    """A vehicle by library name or path, validated, with its file and text; ScenarioError (one
    paragraph) for an unknown name, an unreadable file or an invalid vehicle.
    """
    path = find_vehicle(reference, Path.cwd(), "auvctl vehicles", "vehicle")
    doc, text = read_toml(path, "vehicle file")
    try:
        return VehicleParams.model_validate(doc), path, text
    except ValidationError as exc:
        raise describe(exc, path, VehicleParams, text=text) from None


def _summary(params: VehicleParams) -> str:
    counts = [(len(params.thrusters), "thruster"), (len(params.fins), "fin"), (len(params.propellers), "propeller")]
    return ", ".join(f"{n} {what}{'s' if n > 1 else ''}" for n, what in counts if n)


def library() -> list[Entry]:
    """Every vehicle the library finds, by name (an invalid file is listed with its error)."""
    out = []
    for name, path in vehicles().items():
        try:
            params, _, _ = load_vehicle(str(path))
            out.append(Entry(name, params.description, params.reference or "", _summary(params), path))
        except ScenarioError as exc:
            out.append(Entry(name, f"invalid: {exc}", "", "", path))
    return out


def _unit(model: type[BaseModel], field: str) -> str:
    info = model.model_fields.get(field)
    match = _UNIT.match(info.description or "") if info else None
    return match.group(1) if match else ""


def _comment(table: Any, key: str) -> str:
    try:
        return str(table.item(key).trivia.comment).lstrip("# ").strip()
    except (KeyError, AttributeError):
        return ""


def parameters(params: VehicleParams, text: str) -> list[Parameter]:
    """Every number the vehicle's file ``text`` sets, in file order, then the coefficients it leaves at 0."""
    doc = tomlkit.parse(text)
    rows = []
    for key in doc:
        if key in ("thrusters", "fins", "propellers"):
            for part, table in zip(getattr(params, key), doc[key], strict=True):
                for sub in table:
                    if sub != "name":
                        unit = _unit(type(part), sub)
                        rows.append(
                            Parameter(f"{key}.{part.name}.{sub}", getattr(part, sub), unit, _comment(table, sub))
                        )
            continue
        if key in ("name", "description", "reference", "source"):
            continue
        rows.append(Parameter(key, getattr(params, key), _unit(VehicleParams, key), _comment(doc, key)))
    given = set(doc)
    for key in params.coefficients():
        if key not in given:
            rows.append(Parameter(key, 0.0, _unit(VehicleParams, key), "not in the file: 0"))
    return rows


__all__ = ["Entry", "Parameter", "library", "load_vehicle", "parameters"]


def vehicle_facts(vehicle: Vehicle, parts: Any, name: str, reference: str | None) -> dict[str, Any]:
    """What a run's manifest records of its vehicle (``vehicle``): its actuators and their allocation.

    ``actuators``: per part ``name``, ``kind``, ``min``, ``max`` and ``unit`` (of its output: N,
    rad or rpm); ``allocation``: ``B``, the 4 x n matrix tau = B u at rest relative to the water
    (rows surge, sway, heave, yaw; column j per unit of part j's allocation variable: thrust [N] or
    fin angle [rad]), whether it depends on the speed (fins: 0.5 rho A C_L U^2; propellers'
    bounds), and ``B_at_1_m_s`` when it does (at u_r = 1 m/s). Without parts both are None (the
    scenario's per-DOF ``[actuators]`` limits apply).
    """
    facts: dict[str, Any] = {"name": name, "reference": reference, "form": vehicle.form.value,
                             "axes": vehicle.axes.value, "actuators": None, "allocation": None}  # fmt: skip
    if not vehicle.parts:
        return facts
    facts["actuators"] = [
        {"name": p.name, "kind": p.kind.value, "min": p.lo, "max": p.hi, "unit": PART_UNITS[p.kind]}
        for p in vehicle.parts
    ]
    varies = any(p.kind is not PartKind.THRUSTER for p in vehicle.parts)
    facts["allocation"] = {
        "B": allocation_matrix(parts, np.zeros(4)).tolist(),
        "speed_dependent": varies,
        "B_at_1_m_s": allocation_matrix(parts, np.array([1.0, 0.0, 0.0, 0.0])).tolist() if varies else None,
    }
    return facts

"""Controllers by name. Each is a small module consuming the model's decomposition.

Built in: ``openloop``, ``backstepping`` (Eqs. 12-18), ``hsmc`` (Eqs. 21-28). Other packages add
controllers through the entry-point group ``auvctl.controllers`` (name = "module:Class").
"""

from __future__ import annotations

from functools import lru_cache
from importlib import import_module
from importlib.metadata import entry_points

from auvctl.controllers.base import Controller, Gains, PreconditionError, Reference

_BUILTIN = {
    "openloop": "auvctl.controllers.openloop:OpenLoop",
    "backstepping": "auvctl.controllers.backstepping:Backstepping",
    "hsmc": "auvctl.controllers.hsmc:HSMC",
}


class UnknownController(ValueError):
    def __init__(self, name: str):
        super().__init__(name)
        self.name = name

    def __str__(self) -> str:
        return f"unknown controller {self.name!r}; available: {', '.join(names())}"


@lru_cache(maxsize=1)
def _plugins() -> tuple[tuple[str, str], ...]:
    """Controllers other installed packages declare (read once: scanning them costs milliseconds)."""
    return tuple((ep.name, ep.value) for ep in entry_points(group="auvctl.controllers"))


def _targets() -> dict[str, str]:
    targets = dict(_BUILTIN)
    for name, value in _plugins():
        targets.setdefault(name, value)
    return targets


def names() -> list[str]:
    """Names of every controller available, built-in first."""
    return list(_targets())


def origin(name: str) -> str:
    """Where controller ``name`` comes from: ``built in``, or the module an entry point names."""
    if name in _BUILTIN:
        return "built in"
    target = _targets().get(name)
    if target is None:
        raise UnknownController(name)
    return target.partition(":")[0]


def get(name: str) -> type[Controller]:
    """The controller class registered under ``name``."""
    target = _targets().get(name)
    if target is None:
        raise UnknownController(name)
    module, _, attr = target.partition(":")
    return getattr(import_module(module), attr)


__all__ = [
    "Controller",
    "Gains",
    "PreconditionError",
    "Reference",
    "UnknownController",
    "get",
    "names",
    "origin",
]

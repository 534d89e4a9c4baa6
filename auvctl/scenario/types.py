"""The value types of scenario files: strict numbers, integers and names.

A scenario is data: ``dt = true`` or ``dt = "0.01"`` is a mistake, not a number, so numbers are
validated strictly (Pydantic's strict mode: an ``int`` is accepted where a float is expected, a
``bool`` or a string is not). Numbers must be finite. ``-0.0`` is kept as given: every check
treats it as 0 (``-0.0 > 0`` is false, ``-0.0 >= 0`` true), so it validates and runs as 0 does.
Controllers' gain models may use these types too (``auvctl.controllers`` may import the
scenario layer; not the reverse).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, Strict

Number = Annotated[float, Strict(), Field(allow_inf_nan=False)]
"""A finite float; an int is accepted (and converted), a bool or a string is not."""

PositiveNumber = Annotated[Number, Field(gt=0)]
"""A finite float > 0."""

NonNegativeNumber = Annotated[Number, Field(ge=0)]
"""A finite float >= 0."""

Integer = Annotated[int, Strict()]
"""An int; a bool, a float (even ``2e7``) or a string is not one."""

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"
"""A scenario's name: it names the run directories, so letters, digits, ``_``, ``.`` and ``-`` only."""

CONTROLLER_PATTERN = r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$"

PATTERN_HELP = {
    NAME_PATTERN: "may hold only letters, digits, `_`, `.` and `-` (it names the run directories)",
    CONTROLLER_PATTERN: "must be a controller's name (letters, digits, `_`, `.`, `-`; e.g. hsmc)",
}
"""What each pattern allows, in words (for error messages)."""

ControllerName = Annotated[str, Strict(), Field(min_length=1, max_length=64, pattern=CONTROLLER_PATTERN)]
"""A controller's registry name (``hsmc``; an entry-point name, ``[A-Za-z0-9_.-]``); whether a
controller of that name exists is the app layer's check."""

__all__ = [
    "CONTROLLER_PATTERN",
    "NAME_PATTERN",
    "PATTERN_HELP",
    "ControllerName",
    "Integer",
    "NonNegativeNumber",
    "Number",
    "PositiveNumber",
]

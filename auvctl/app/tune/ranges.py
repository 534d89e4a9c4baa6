"""What the tuner knows of a gain before any ``--space``, beside the controller's own ranges
(:attr:`Controller.tuning <auvctl.controllers.base.Controller.tuning>`, :mod:`auvctl.controllers.tuning`):
:func:`gain_kind`, its type and ``Field`` bounds from the parameter model; :func:`generic_range`,
the default of a gain with no entry.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import Any

import annotated_types
from pydantic.fields import FieldInfo

GENERIC_DECADES = 2.0  # a gain with no tuning entry and a positive lower bound: value * 10^(+-2), log


@dataclass(frozen=True)
class Bounds:
    """A gain's hard limits from its Field (None: unbounded; ``*_open``: gt/lt rather than ge/le)."""

    low: float | None = None
    low_open: bool = False
    high: float | None = None
    high_open: bool = False

    def admits(self, x: float) -> bool:
        """Whether ``x`` satisfies the limits."""
        if self.low is not None and (x <= self.low if self.low_open else x < self.low):
            return False
        return not (self.high is not None and (x >= self.high if self.high_open else x > self.high))

    def text(self) -> str:
        """The limits in words, e.g. ``> 0``."""
        parts = [f"{'>' if self.low_open else '>='} {self.low:g}"] if self.low is not None else []
        parts += [f"{'<' if self.high_open else '<='} {self.high:g}"] if self.high is not None else []
        return " and ".join(parts) or "any finite number"


class Kind(StrEnum):
    """A gain to the tuner: a number (a float range), a choice (categorical), or neither."""

    FLOAT = "float"
    CHOICE = "choice"
    OTHER = "other"


@dataclass(frozen=True)
class GainKind:
    """What the parameter model says of a gain: kind, per axis or not, bounds, choices."""

    kind: Kind
    per_axis: bool = False
    bounds: Bounds = Bounds()
    choices: tuple[Any, ...] = ()


def _bounds_of(metadata: list[Any]) -> Bounds:
    """The gt/ge/lt/le of annotated_types metadata (a nested FieldInfo's included)."""
    low = high = None
    low_open = high_open = False
    for m in [x for item in metadata for x in (item.metadata if isinstance(item, FieldInfo) else [item])]:
        if isinstance(m, annotated_types.Gt | annotated_types.Ge):
            low, low_open = float(getattr(m, "gt", getattr(m, "ge", 0.0))), isinstance(m, annotated_types.Gt)
        elif isinstance(m, annotated_types.Lt | annotated_types.Le):
            high, high_open = float(getattr(m, "lt", getattr(m, "le", 0.0))), isinstance(m, annotated_types.Lt)
    return Bounds(low, low_open, high, high_open)


def gain_kind(info: FieldInfo) -> GainKind:
    """A gain's kind from its Pydantic field: an enum, bool or Literal is a choice; a (per-axis) number a float."""
    ann = info.annotation
    if isinstance(ann, type) and issubclass(ann, Enum):
        return GainKind(Kind.CHOICE, choices=tuple(m.value for m in ann))
    if ann is bool:
        return GainKind(Kind.CHOICE, choices=(False, True))
    if typing.get_origin(ann) is typing.Literal:
        return GainKind(Kind.CHOICE, choices=typing.get_args(ann))
    if ann in (float, int):  # pydantic has unwrapped an Annotated field into its metadata
        return GainKind(Kind.FLOAT, bounds=_bounds_of(list(info.metadata)))
    args = typing.get_args(ann)
    scalars = [a for a in args if typing.get_origin(a) is typing.Annotated and typing.get_args(a)[0] in (float, int)]
    if scalars:  # a scalar or a list of them: the scalar's own constraints and the field's
        per_axis = any(typing.get_origin(a) is list for a in args)
        return GainKind(Kind.FLOAT, per_axis, _bounds_of(list(typing.get_args(scalars[0])[1:]) + list(info.metadata)))
    return GainKind(Kind.OTHER)


def generic_range(kind: GainKind, start: Any) -> tuple[float, float, bool, str] | None:
    """``(low, high, log, reason)`` for a gain without a tuning entry: its Field's bounds (linear, an open
    one a float inside), else GENERIC_DECADES either side of a positive start (log); None: held."""
    b = kind.bounds  # its closed interval: an open bound moved one float inside
    lo = math.nextafter(b.low, math.inf) if b.low is not None and b.low_open else b.low
    hi = math.nextafter(b.high, -math.inf) if b.high is not None and b.high_open else b.high
    if lo is not None and hi is not None:
        return lo, hi, False, "the Field's own bounds, linear"
    v = start[0] if isinstance(start, list) and start else start
    if b.low is not None and b.low >= 0 and isinstance(v, int | float) and not isinstance(v, bool) and v > 0:
        f = 10.0**GENERIC_DECADES
        top = v * f if hi is None else min(v * f, hi)
        return v / f, top, True, f"two decades either side of the scenario's value {v:g}, log"
    return None


__all__ = ["GENERIC_DECADES", "Bounds", "GainKind", "Kind", "gain_kind", "generic_range"]

"""A sweep's ``--vary`` and ``--grid`` options as values: parsed, checked, resolved.

``--vary PATH=10%`` (or ``PATH=0.5``) is a :class:`VarySpec`, whose nominal value
:func:`resolve_vary` reads from the validated nominal scenario (:func:`lookup`); ``--grid
PATH=v1,v2,...`` is a :class:`GridSpec` (:func:`split_values` splits its TOML values). Each
mistake is a :class:`SweepError` naming the option. :mod:`auvctl.app.sweep.plan` draws the
runs from them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from auvctl.scenario.errors import ScenarioError


class SweepError(ScenarioError):
    """A malformed --vary/--grid option (exit code 2, like any bad input).

    Constructed as :class:`~auvctl.scenario.ScenarioError` (``message``, ``file``, ``field``,
    ``line``); ``field`` names the option at fault (``--vary``, ``--grid``, ``--runs``...).
    """


@dataclass(frozen=True)
class VarySpec:
    """``path=spread`` (absolute) or ``path=spread%`` (relative to the nominal value).

    ``spread`` is the half-width of the uniform draw, or one standard deviation of the normal draw
    (>= 0), in percent of ``|nominal|`` when ``relative``, else in the field's unit. ``nominal`` is
    set by :func:`resolve_vary` (0 until then, so a relative spec's :attr:`half_width` is 0).
    """

    path: str
    spread: float
    relative: bool
    nominal: float = 0.0

    @property
    def half_width(self) -> float:
        """The spread in the field's unit: ``|nominal| spread / 100`` when relative, else ``spread``."""
        return abs(self.nominal) * self.spread / 100.0 if self.relative else self.spread

    @classmethod
    def parse(cls, text: str) -> VarySpec:
        """Read one ``--vary`` option, ``PATH=SPREAD`` or ``PATH=SPREAD%`` (``nominal`` not yet resolved).

        Raises SweepError for no ``=``, an empty path or spread, or a spread that is not a finite number >= 0.
        """
        path, sep, raw = text.partition("=")
        path, raw = path.strip(), raw.strip()
        if not sep or not path or not raw:
            raise SweepError(
                f"--vary {text!r}: expected PATH=SPREAD, e.g. vehicle.m=10% or initial.x=0.5", field="--vary"
            )
        relative = raw.endswith("%")
        try:
            spread = float(raw[:-1] if relative else raw)
        except ValueError:
            raise SweepError(f"--vary {text!r}: {raw!r} is not a number (or a percentage)", field="--vary") from None
        if not math.isfinite(spread) or spread < 0:
            raise SweepError(f"--vary {text!r}: the spread must be a finite number >= 0", field="--vary")
        return cls(path, spread, relative)

    def text(self) -> str:
        """The option as it would be typed, e.g. ``vehicle.m=10%`` (the spread to 6 significant digits, ``:g``)."""
        return f"{self.path}={self.spread:g}{'%' if self.relative else ''}"


def split_values(raw: str) -> list[str]:
    """Split ``1,2,[3, 4],{a = 1, b = 2}`` at top-level commas; empty values are dropped.

    Commas inside brackets, braces or quotes do not split; brackets are not checked for balance
    (the TOML parser reports a malformed value when it is applied).
    """
    out: list[str] = []
    cur: list[str] = []
    depth = 0
    quote = None
    for ch in raw:
        if quote:
            cur.append(ch)
            if ch == quote:
                quote = None
            continue
        if ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return [v for v in out if v]


@dataclass(frozen=True)
class GridSpec:
    """``path=v1,v2,...`` (each value's TOML text, as for ``--set``, parsed only when a run is built)."""

    path: str
    values: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> GridSpec:
        """Read one ``--grid`` option, ``PATH=V1,V2,...`` (a list value is kept whole, see :func:`split_values`).

        Raises SweepError for no ``=``, an empty path, or no value.
        """
        path, sep, raw = text.partition("=")
        path = path.strip()
        values = tuple(split_values(raw))
        if not sep or not path or not values:
            raise SweepError(f"--grid {text!r}: expected PATH=V1,V2,..., e.g. controllers.hsmc.k=1,2,5", field="--grid")
        return cls(path, values)

    def text(self) -> str:
        """The option as it would be typed, e.g. ``controllers.hsmc.k=1,2,5``."""
        return f"{self.path}={','.join(self.values)}"


def lookup(doc: Any, path: str) -> Any:
    """The value at a dotted path of a scenario document (an all-digit part indexes a list).

    Raises KeyError(path) when a part of it is not in the document.
    """
    node = doc
    for key in path.split("."):
        if isinstance(node, dict) and key in node:
            node = node[key]
        elif isinstance(node, list) and key.isdigit() and int(key) < len(node):
            node = node[int(key)]
        else:
            raise KeyError(path)
    return node


# Fields that set the time grid: drawn at random they would not give whole steps (--grid them).
TIME_GRID = ("dt", "duration")


def resolve_vary(specs: Sequence[VarySpec], nominal_doc: dict[str, Any]) -> list[VarySpec]:
    """The specs, in order, with ``nominal`` read from the validated nominal scenario document.

    Raises SweepError for a path that sets the time grid (``dt``, ``duration``: grid those instead),
    a path not in the scenario, a field that is not a number, or a relative spread on a field whose
    nominal value is 0.
    """
    out = []
    for s in specs:
        if s.path in TIME_GRID:
            raise SweepError(
                f"--vary {s.text()}: `{s.path}` sets the time grid, and a drawn value would almost never make "
                "duration a whole number of steps; give the values with --grid instead "
                f"(e.g. --grid dt=0.02,0.01,0.005)",
                field="--vary",
            )
        try:
            value = lookup(nominal_doc, s.path)
        except KeyError:
            raise SweepError(
                f"--vary {s.text()}: the scenario has no field `{s.path}` (give a dotted path such as "
                "vehicle.m, initial.x, disturbance.surge.amplitude, controllers.hsmc.k1)",
                field="--vary",
            ) from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = " (a list: vary one item, e.g. `.0`)" if isinstance(value, list) else ""
            raise SweepError(f"--vary {s.text()}: `{s.path}` is {value!r}, not a number{hint}", field="--vary")
        if s.relative and value == 0 and s.spread > 0:
            raise SweepError(
                f"--vary {s.text()}: the nominal value of `{s.path}` is 0, so a relative spread varies "
                "nothing; give an absolute spread (without %)",
                field="--vary",
            )
        out.append(VarySpec(s.path, s.spread, s.relative, float(value)))
    return out


__all__ = ["TIME_GRID", "GridSpec", "SweepError", "VarySpec", "lookup", "resolve_vary", "split_values"]

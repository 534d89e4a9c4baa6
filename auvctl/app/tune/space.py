"""The search space of ``auvctl tune`` as Optuna distributions, built from the controller's parameter model.

A gain's ``Field`` bounds are hard limits; its controller's ``tuning`` table
(:mod:`auvctl.controllers.tuning`) gives it a range and scale (a gain with no entry:
:func:`~auvctl.app.tune.ranges.generic_range`); a
per-axis gain is tuned per axis of the split (``k1.x``); unused and discrete gains are held unless
``--space`` names them. ``--space`` (docs/tune.md, "The space") is parsed onto Optuna distributions::

    controllers.hsmc.k=0.1:10:log     a range (":linear", or nothing: linear)
    controllers.hsmc.k1.y=0.2:2       one axis of a per-axis gain
    controllers.hsmc.lam=1.0          held at this value
    controllers.hsmc.switching=sign,sat,tanh   a categorical choice
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution
from pydantic import BaseModel

from auvctl import controllers
from auvctl.app.tune.ranges import GainKind, Kind, gain_kind, generic_range
from auvctl.controllers.tuning import GainRange
from auvctl.model import Split
from auvctl.scenario.errors import ScenarioError
from auvctl.scenario.loading import parse_value


class SpaceError(ScenarioError):
    """A malformed ``--space`` option, or a gain that cannot be tuned as asked (exit 2)."""


def _bad(text: str, why: str) -> SpaceError:
    """The error of the ``--space`` option ``text``."""
    return SpaceError(f"--space {text!r}: {why}")


@dataclass(frozen=True)
class Dimension:
    """One tuned coordinate: an Optuna parameter, the distribution it is sampled from, where that comes from and why."""

    name: str  # k1.x: one axis of the gain k1; k
    gain: str
    axis: str | None
    distribution: BaseDistribution
    source: str = "table"  # or --space, field constraints
    reason: str = ""

    def _clip(self, value: Any) -> tuple[Any, bool]:
        """``value`` moved into the distribution (the first choice if not one), and whether it moved."""
        d = self.distribution
        if isinstance(d, CategoricalDistribution):
            return (value, False) if value in d.choices else (d.choices[0], True)
        assert isinstance(d, FloatDistribution)
        x = min(max(float(value), d.low), d.high)
        return x, x != float(value)

    def describe(self) -> dict[str, Any]:
        """JSON-ready: name, gain, axis, the range and scale (or choices), source and reason."""
        out: dict[str, Any] = {"name": self.name, "gain": self.gain, "axis": self.axis}
        d = self.distribution
        if isinstance(d, CategoricalDistribution):
            out["choices"] = list(d.choices)
        else:
            assert isinstance(d, FloatDistribution)
            out.update(low=d.low, high=d.high, scale="log" if d.log else "linear")
        return out | {"source": self.source, "reason": self.reason}


@dataclass(frozen=True)
class Space:
    """The search space of ``controller`` on a split: its tuned gains' slots, and the gains held (and why)."""

    controller: str
    slots: dict[str, tuple[Any, ...]]  # a gain with a tuned part -> one part per axis (or one): Dimension or held value
    per_axis: frozenset[str]  # the gains whose value is a list
    held: dict[str, Any]
    held_reasons: dict[str, str] = field(default_factory=dict)

    @property
    def dimensions(self) -> tuple[Dimension, ...]:
        """Every tuned coordinate, in the parameter model's order of gains and the split's of axes."""
        return tuple(p for parts in self.slots.values() for p in parts if isinstance(p, Dimension))

    @property
    def distributions(self) -> dict[str, BaseDistribution]:
        """Parameter name -> its Optuna distribution, in the order of :attr:`dimensions`."""
        return {d.name: d.distribution for d in self.dimensions}

    def tuned_gains(self, params: dict[str, Any]) -> dict[str, Any]:
        """Each gain with a tuned part -> its value for a trial's ``params`` (what best.toml rewrites)."""
        out = {}
        for gain, parts in self.slots.items():
            vals = [params[p.name] if isinstance(p, Dimension) else p for p in parts]
            out[gain] = vals if gain in self.per_axis else vals[0]
        return out

    def gains(self, params: dict[str, Any]) -> dict[str, Any]:
        """The controller's whole gain table for a trial's ``params``."""
        return {**self.held, **self.tuned_gains(params)}

    def start(self, gains: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
        """The scenario's ``gains`` as parameters clipped into the space, and the names clipped
        (:class:`SpaceError`: a per-axis gain without one value per axis)."""
        params, clipped = {}, []
        for gain, parts in self.slots.items():
            value = gains[gain]
            if isinstance(value, list) and len(value) != len(parts):
                raise SpaceError(
                    f"the scenario's `{gain}` has {len(value)} value(s), but this split has {len(parts)} axes "
                    f"({', '.join(str(p.axis) for p in parts if isinstance(p, Dimension))})"
                )
            for i, p in enumerate(parts):
                if isinstance(p, Dimension):
                    params[p.name], moved = p._clip(value[i] if isinstance(value, list) else value)
                    clipped += [p.name] if moved else []
        return params, clipped

    def describe(self) -> dict[str, Any]:
        """JSON-ready: the dimensions with their ranges and reasons, and the held gains with theirs."""
        return {
            "dimensions": [d.describe() for d in self.dimensions],
            "held": {g: {"value": v, "reason": self.held_reasons.get(g, "")} for g, v in self.held.items()},
        }


@dataclass(frozen=True)
class SpaceSpec:
    """One ``--space`` option (``text``): a gain, or one ``axis`` of it, and its distribution or held ``value``."""

    text: str
    gain: str
    axis: str | None
    distribution: BaseDistribution | None = None
    value: Any = None

    @classmethod
    def parse(cls, text: str, controller: str) -> SpaceSpec:
        """Parse ``[controllers.NAME.]GAIN[.AXIS]=LOW:HIGH[:log|:linear]``, ``=VALUE`` or ``=A,B,C``
        (:class:`SpaceError` when malformed); :func:`build_space` checks it against the parameter model."""
        path, sep, raw = (s.strip() for s in text.partition("="))
        example = f"e.g. --space controllers.{controller}.k=0.1:10:log"
        if not sep or not path or not raw:
            raise _bad(text, f"expected PATH=LOW:HIGH[:log], PATH=VALUE or PATH=A,B,...; {example}")
        keys = path.split(".")
        if keys[0] == "controllers":
            if len(keys) < 3:
                raise _bad(text, f"expected controllers.{controller}.GAIN; {example}")
            if keys[1] != controller:
                raise _bad(text, f"names controller `{keys[1]}`, but the controller tuned is `{controller}`")
            keys = keys[2:]
        if len(keys) > 2 or not all(keys):
            raise _bad(text, f"expected GAIN or GAIN.AXIS after controllers.{controller}.")
        gain, axis = keys[0], (keys[1] if len(keys) == 2 else None)
        if ":" in raw and not raw.startswith(("[", "{", '"', "'")):
            bits = [b.strip() for b in raw.split(":")]
            scale = bits[2].lower() if len(bits) == 3 else "linear"
            if len(bits) not in (2, 3) or scale not in ("log", "linear"):
                raise _bad(text, "a range is LOW:HIGH, LOW:HIGH:log or LOW:HIGH:linear")
            try:
                low, high = float(bits[0]), float(bits[1])
            except ValueError:
                raise _bad(text, "LOW and HIGH must be numbers") from None
            if not (math.isfinite(low) and math.isfinite(high)) or not low < high:
                raise _bad(text, f"need finite LOW < HIGH, got {bits[0]}:{bits[1]}")
            if scale == "log" and low <= 0:
                raise _bad(text, f"a log scale needs LOW > 0 (give :linear for a range from {low:g})")
            return cls(text, gain, axis, FloatDistribution(low, high, log=scale == "log"))
        if "," in raw and not raw.startswith(("[", "{")):
            from auvctl.app.sweep.specs import split_values

            return cls(text, gain, axis, CategoricalDistribution([parse_value(v) for v in split_values(raw)]))
        return cls(text, gain, axis, value=parse_value(raw))


def _check(s: SpaceSpec, name: str, kind: GainKind, axes: tuple[str, ...] | None) -> None:
    """One --space option against the gain's parameter model and the split's axes."""
    if s.axis is not None and axes is None:
        raise _bad(s.text, f"`{name}` is not tuned per axis here; drop `.{s.axis}`")
    if s.axis is not None and axes is not None and s.axis not in axes:
        raise _bad(s.text, f"`{name}` has the axes {', '.join(axes)}, not `{s.axis}`")
    d = s.distribution
    if isinstance(d, FloatDistribution):
        if kind.kind is not Kind.FLOAT:
            raise _bad(s.text, f"`{name}` is not a number; give its choices A,B,...")
        values: list[Any] = [d.low, d.high]
    elif isinstance(d, CategoricalDistribution):
        values = list(d.choices)
    else:
        values = list(s.value) if isinstance(s.value, list) else [s.value]
        if isinstance(s.value, list) and (axes is None or s.axis is not None or len(s.value) != len(axes)):
            n = 1 if axes is None or s.axis is not None else len(axes)
            raise _bad(s.text, f"`{name}` takes {n} value(s) here, got {len(s.value)}")
    for v in values:
        if kind.kind is Kind.FLOAT and (
            isinstance(v, bool) or not isinstance(v, int | float) or not kind.bounds.admits(float(v))
        ):
            raise _bad(s.text, f"{v!r} leaves what `{name}` allows ({kind.bounds.text()}, from its parameter model)")
        if kind.kind is Kind.CHOICE and v not in kind.choices:
            raise _bad(s.text, f"{v!r} is not allowed for `{name}`; allowed: {', '.join(map(str, kind.choices))}")


def _held_by_default(rule: GainRange | None, kind: GainKind, split: Split, boundary_layer: bool) -> str:
    """Why a gain is held when --space does not name it ("" when it is tuned by default)."""
    if kind.kind is Kind.OTHER:
        return "neither a number nor a choice: it cannot be tuned"
    if kind.kind is not Kind.FLOAT:
        return "discrete: tuned only when --space lists its choices"
    if rule is None:
        return ""
    if rule.needs_subsystem2 and not split.b:
        return "unused: a fully actuated split has no subsystem 2"
    if rule.with_boundary_layer and not boundary_layer:
        return "unused with switching = sign (tuned when switching is sat/tanh, or its choices are tuned)"
    return rule.held


def _axis_value(value: Any, i: int, n: int) -> float:
    """Axis ``i`` of a per-axis value (a scalar applies to every axis)."""
    if isinstance(value, list) and len(value) != n:
        raise SpaceError(
            f"a per-axis gain has {len(value)} value(s) where the split has {n} axes: give {n} or one scalar",
            field="--space",
        )
    return float(value[i] if isinstance(value, list) else value)


def build_space(controller: str, params_cls: type[BaseModel], start: dict[str, Any], split: Split, specs=()) -> Space:
    """The search space of ``controller`` (its parameter model ``params_cls``) on ``split``, from the
    scenario's gains ``start`` and the ``--space`` options ``specs``; a SpaceError for an unknown gain
    or axis, a value the gain refuses, a gain given twice, or nothing left to tune."""
    fields = params_cls.model_fields
    table = controllers.get(controller).tuning
    by_gain: dict[str, list[SpaceSpec]] = {}
    s: SpaceSpec | None
    for s in specs:
        if s.gain not in fields:
            near = difflib.get_close_matches(s.gain, list(fields), n=1)
            hint = f" (did you mean `{near[0]}`?)" if near else ""
            raise _bad(s.text, f"`{controller}` has no gain `{s.gain}`{hint}; its gains: {', '.join(fields)}")
        by_gain.setdefault(s.gain, []).append(s)
    switching = by_gain.get("switching", [])
    boundary_layer = any(s.distribution is not None for s in switching) or start.get("switching") in ("sat", "tanh")
    slots: dict[str, tuple[Any, ...]] = {}
    per_axis, held, reasons = set(), {}, {}
    for name, info in fields.items():
        kind, rule, given = gain_kind(info), table.get(name), by_gain.get(name, [])
        axes = None
        if kind.per_axis and rule is not None and rule.axes is not None:
            axes = tuple(split.actuated) if rule.axes == "actuated" else tuple(split.labels()[rule.axes])
        for s in given:
            _check(s, name, kind, axes)
        whole = [s for s in given if s.axis is None]
        per: dict[str | None, SpaceSpec] = {s.axis: s for s in given if s.axis is not None}
        if len(whole) > 1 or len(per) < len(given) - len(whole):
            raise SpaceError(f"--space: `{name}` is given more than once ({', '.join(repr(s.text) for s in given)})")
        why_not = _held_by_default(rule, kind, split, boundary_layer)
        rng = None
        if kind.kind is Kind.FLOAT:
            rng = (rule.low, rule.high, rule.log, rule.reason) if rule is not None else generic_range(kind, start[name])
            if rng is None and not why_not:
                why_not = "no default range (its Field gives no usable bound): give one with --space"
        if not given and why_not:
            held[name], reasons[name] = start.get(name), why_not
            continue
        parts: list[Any] = []
        for i, ax in enumerate(axes or (None,)):
            s = per.get(ax, whole[0] if whole else None)
            pname, n = (f"{name}.{ax}" if ax is not None else name), len(axes or (None,))
            if s is None and why_not:  # held by default while another axis is named
                parts.append(_axis_value(start.get(name), i, n))
            elif s is None:
                assert rng is not None
                src = "table" if rule is not None else "field constraints"
                parts.append(Dimension(pname, name, ax, FloatDistribution(rng[0], rng[1], log=rng[2]), src, rng[3]))
            elif s.distribution is None:
                parts.append(_axis_value(s.value, i, n) if kind.kind is Kind.FLOAT else s.value)
            else:
                parts.append(Dimension(pname, name, ax, s.distribution, "--space", f"--space {s.text}"))
        if not any(isinstance(p, Dimension) for p in parts):
            held[name] = parts if axes is not None else parts[0]
            reasons[name] = "held by " + ", ".join(f"--space {s.text}" for s in given)
            continue
        slots[name] = tuple(parts)
        if axes is not None:
            per_axis.add(name)
    space = Space(controller, slots, frozenset(per_axis), held, reasons)
    if not space.dimensions:
        why = "; ".join(f"{k}: {v}" for k, v in reasons.items())
        raise SpaceError(f"nothing to tune: every gain of `{controller}` is held ({why})", field="--space")
    return space


__all__ = ["SpaceError"]

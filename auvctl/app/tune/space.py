"""The search space of ``auvctl tune``: which gains are tuned, over which range, on which scale.

The space comes from the controller's own parameter model (``controllers.get(name).Params``):

- the bounds of a gain's ``Field`` (``gt``/``ge``/``lt``/``le``) are hard limits no range may cross;
- :data:`~auvctl.app.tune.ranges.RANGES` gives each built-in gain a sensible range and scale, with its
  reason (listed in docs/tune.md); a gain of another controller with a positive lower bound gets two
  decades either side of the scenario's value, log scale; anything else is held unless ``--space``
  gives a range;
- a per-axis gain (a float or a list with one value per axis) is tuned per axis: one dimension
  per axis of the split (``k1.x``, ``k1.y``), the axes named as the controller's equations do;
- gains the split does not use (subsystem 2's on a fully actuated split, the boundary layer with
  ``sign`` switching) and discrete ones (``switching``) are held at the scenario's value unless
  ``--space`` names them.

``--space`` (repeatable) overrides one gain, or one axis of a per-axis gain::

    controllers.hsmc.k=0.1:10:log     a range, log scale (":linear" or nothing: linear)
    controllers.hsmc.k1.y=0.2:2       one axis of a per-axis gain
    controllers.hsmc.lam=1.0          held at this value (a list holds every axis)
    controllers.hsmc.switching=sign,sat,tanh   a categorical choice

The ``controllers.NAME.`` prefix may be left out; if given, NAME must be the controller tuned.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, NamedTuple

from pydantic import BaseModel

from auvctl.app.tune.ranges import RANGES, GainKind, Kind, Rule, gain_kind, generic_range
from auvctl.model import Split
from auvctl.scenario.errors import ScenarioError
from auvctl.scenario.loading import parse_value


class SpaceError(ScenarioError):
    """A malformed ``--space`` option, or a gain that cannot be tuned as asked (exit 2)."""


class Source(StrEnum):
    """Where a dimension's range comes from."""

    TABLE = "table"  # RANGES
    SPACE = "--space"
    FIELD = "field constraints"  # generic_range, from the Field's bounds


class Form(StrEnum):
    """What one --space option gives: a range, a held value, or choices."""

    RANGE = "range"
    HELD = "held"
    CHOICES = "choices"


@dataclass(frozen=True)
class Dimension:
    """One tuned coordinate: an Optuna parameter (``name``) and where it goes (``gain``, ``axis``).

    Attributes
    ----------
    name : str
        The Optuna parameter's name: ``GAIN.AXIS`` for one axis of a per-axis gain (``k1.x``),
        ``GAIN`` for a scalar gain (``k``).
    gain : str
        The controller's gain this coordinate sets.
    axis : str or None
        The split's axis label of a per-axis gain; None for a scalar gain.
    low, high : float
        The range, in the gain's unit (unused for a categorical dimension).
    log : bool
        Sample on a log scale (then ``low > 0``).
    choices : tuple
        Non-empty: a categorical dimension over these values; ``low``/``high``/``log`` unused.
    source : Source
        Where the range comes from: the built-in table, ``--space``, or the Field's bounds.
    reason : str
        Why this range (the table's reason, or the ``--space`` option that gave it).
    """

    name: str  # "k1.x", or "k" for a scalar gain
    gain: str
    axis: str | None
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    choices: tuple[Any, ...] = ()  # non-empty: categorical
    source: Source = Source.TABLE
    reason: str = ""

    def suggest(self, trial) -> Any:
        """The value Optuna's ``trial`` suggests for this dimension.

        Parameters
        ----------
        trial : optuna.Trial
            The trial being asked (``suggest_categorical`` or ``suggest_float`` under ``name``).

        Returns
        -------
        Any
            One of ``choices``, or a float in ``[low, high]``.
        """
        if self.choices:
            return trial.suggest_categorical(self.name, list(self.choices))
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)

    def clip(self, value: Any) -> tuple[Any, bool]:
        """``value`` moved into the range (for the starting trial), and whether it had to move.

        Parameters
        ----------
        value : Any
            The scenario's value of this coordinate: a number, or for a categorical dimension
            any value (one not among ``choices`` is replaced by the first choice).

        Returns
        -------
        value : Any
            ``value`` clamped to ``[low, high]`` (as a float), or the choice.
        moved : bool
            Whether it differs from the value given.
        """
        if self.choices:
            return (value, False) if value in self.choices else (self.choices[0], True)
        x = min(max(float(value), self.low), self.high)
        return x, x != float(value)

    def describe(self) -> dict[str, Any]:
        """JSON-ready: name, gain, axis, the range and scale (or choices), source and reason."""
        out: dict[str, Any] = {"name": self.name, "gain": self.gain, "axis": self.axis}
        if self.choices:
            out["choices"] = list(self.choices)
        else:
            out.update(low=self.low, high=self.high, scale="log" if self.log else "linear")
        return out | {"source": self.source.value, "reason": self.reason}


@dataclass(frozen=True)
class Slot:
    """A tuned gain: one part per axis (per-axis gain) or one part, each a Dimension or a held value.

    Attributes
    ----------
    gain : str
        The controller's gain.
    axes : tuple of str or None
        The split's axes of a per-axis gain, in order (one part each); None for a scalar gain.
    parts : tuple
        One entry per axis (or one): a :class:`Dimension` when tuned, else the value held.
    """

    gain: str
    axes: tuple[str, ...] | None
    parts: tuple[Any, ...]

    def value(self, params: dict[str, Any]) -> Any:
        """The gain's value for the Optuna parameters ``params`` (a list for a per-axis gain).

        Parameters
        ----------
        params : dict of str to Any
            Optuna parameter name -> value (a trial's ``params``), with every dimension of the slot.

        Returns
        -------
        Any
            The scalar value, or one value per axis in the order of ``axes``.
        """
        vals = [params[p.name] if isinstance(p, Dimension) else p for p in self.parts]
        return vals if self.axes is not None else vals[0]


@dataclass(frozen=True)
class Space:
    """The whole search space of one controller on one split (see the module docstring).

    Attributes
    ----------
    controller : str
        The controller's registered name.
    slots : tuple of Slot
        The gains with at least one tuned part, in the parameter model's order.
    held : dict of str to Any
        The gains not tuned at all -> their value (JSON-ready).
    held_reasons : dict of str to str
        Why each gain of ``held`` is held (e.g. "unused: a fully actuated split has no subsystem 2").
    """

    controller: str
    slots: tuple[Slot, ...]
    held: dict[str, Any]  # gains not tuned -> their value (JSON-ready)
    held_reasons: dict[str, str] = field(default_factory=dict)

    @property
    def dimensions(self) -> tuple[Dimension, ...]:
        """Every tuned coordinate, in the parameter model's order of gains and the split's of axes."""
        return tuple(p for s in self.slots for p in s.parts if isinstance(p, Dimension))

    def suggest(self, trial) -> dict[str, Any]:
        """Ask ``trial`` for every dimension, in a fixed order; returns the Optuna parameters.

        Parameters
        ----------
        trial : optuna.Trial
            The trial being asked.

        Returns
        -------
        dict of str to Any
            Dimension name -> suggested value, in the order of :attr:`dimensions`.
        """
        return {d.name: d.suggest(trial) for d in self.dimensions}

    def gains(self, params: dict[str, Any]) -> dict[str, Any]:
        """The controller's whole parameter table for the Optuna parameters ``params``.

        Parameters
        ----------
        params : dict of str to Any
            Optuna parameter name -> value, with every dimension of the space.

        Returns
        -------
        dict of str to Any
            Every gain: the held ones at their value, the tuned ones from ``params`` (lists per axis).
        """
        return {**self.held, **{s.gain: s.value(params) for s in self.slots}}

    def tuned_gains(self, params: dict[str, Any]) -> dict[str, Any]:
        """Only the gains that have a tuned part (what best.toml rewrites).

        Parameters
        ----------
        params : dict of str to Any
            Optuna parameter name -> value, with every dimension of the space.

        Returns
        -------
        dict of str to Any
            Gain -> value for each slot (a held axis of a partly tuned gain keeps its held value).
        """
        return {s.gain: s.value(params) for s in self.slots}

    def start(self, gains: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
        """The Optuna parameters of the gains ``gains`` (the scenario's), clipped into the space.

        Parameters
        ----------
        gains : dict of str to Any
            The scenario's gains with the defaults filled in; a per-axis gain a scalar or one
            value per axis.

        Returns
        -------
        params : dict of str to Any
            Optuna parameter name -> value, for every dimension (an enqueueable trial).
        clipped : list of str
            The names of the parameters that had to be moved into their range.

        Raises
        ------
        SpaceError
            A per-axis gain of ``gains`` has not one value per axis of the split.
        """
        params, clipped = {}, []
        for s in self.slots:
            value = gains[s.gain]
            for i, p in enumerate(s.parts):
                if not isinstance(p, Dimension):
                    continue
                if isinstance(value, list) and len(value) != len(s.parts):
                    raise SpaceError(
                        f"the scenario's `{s.gain}` has {len(value)} value(s), but this split has "
                        f"{len(s.parts)} axes ({', '.join(s.axes or ())})"
                    )
                v = value[i] if isinstance(value, list) else value
                params[p.name], moved = p.clip(v)
                if moved:
                    clipped.append(p.name)
        return params, clipped

    def describe(self) -> dict[str, Any]:
        """JSON-ready: the dimensions with their ranges and reasons, and the held gains with theirs."""
        return {
            "dimensions": [d.describe() for d in self.dimensions],
            "held": {g: {"value": v, "reason": self.held_reasons.get(g, "")} for g, v in self.held.items()},
        }


# -- --space ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SpaceSpec:
    """One ``--space`` option: a gain (or one axis of it) and a range, a held value or choices.

    Attributes
    ----------
    text : str
        The option as given, for the error messages and the dimension's reason.
    gain : str
        The gain named (the ``controllers.NAME.`` prefix removed).
    axis : str or None
        The axis named (``GAIN.AXIS``); None: the whole gain.
    low, high : float or None
        The range ``LOW:HIGH`` (finite, ``low < high``); None unless a range was given.
    log : bool
        ``:log``: sample on a log scale (then ``low > 0``).
    value : Any
        The held value of ``=VALUE`` (parsed as a TOML value: a number, string, list...).
    choices : tuple
        The values of ``=A,B,C``, each parsed as a TOML value; empty otherwise.
    """

    text: str
    gain: str
    axis: str | None
    low: float | None = None
    high: float | None = None
    log: bool = False
    value: Any = None
    choices: tuple[Any, ...] = ()

    @property
    def kind(self) -> Form:
        """What the option gives (see :class:`Form`)."""
        return Form.CHOICES if self.choices else (Form.RANGE if self.low is not None else Form.HELD)

    @classmethod
    def parse(cls, text: str, controller: str) -> SpaceSpec:
        """Parse ``[controllers.NAME.]GAIN[.AXIS]=LOW:HIGH[:log|:linear]`` (or ``=VALUE``, ``=A,B,C``).

        Parameters
        ----------
        text : str
            One ``--space`` option.
        controller : str
            The controller tuned: a ``controllers.NAME.`` prefix must name it.

        Returns
        -------
        SpaceSpec
            Not yet checked against the gain's parameter model (:func:`build_space` does that).

        Raises
        ------
        SpaceError
            No ``=``, a path that is not ``[controllers.NAME.]GAIN[.AXIS]``, another controller,
            or a range that is not ``LOW:HIGH[:log|:linear]`` with finite ``LOW < HIGH`` (and
            ``LOW > 0`` for log).
        """
        path, sep, raw = text.partition("=")
        path, raw = path.strip(), raw.strip()
        example = f"e.g. --space controllers.{controller}.k=0.1:10:log"
        if not sep or not path or not raw:
            raise SpaceError(f"--space {text!r}: expected PATH=LOW:HIGH[:log], PATH=VALUE or PATH=A,B,...; {example}")
        keys = path.split(".")
        if keys[0] == "controllers":
            if len(keys) < 3:
                raise SpaceError(f"--space {text!r}: expected controllers.{controller}.GAIN; {example}")
            if keys[1] != controller:
                raise SpaceError(
                    f"--space {text!r}: names controller `{keys[1]}`, but the controller tuned is `{controller}`"
                )
            keys = keys[2:]
        if len(keys) > 2 or not all(keys):
            raise SpaceError(f"--space {text!r}: expected GAIN or GAIN.AXIS after controllers.{controller}.")
        gain, axis = keys[0], (keys[1] if len(keys) == 2 else None)
        if ":" in raw and not raw.startswith(("[", "{", '"', "'")):
            bits = [b.strip() for b in raw.split(":")]
            scale = bits[2].lower() if len(bits) == 3 else "linear"
            if len(bits) not in (2, 3) or scale not in ("log", "linear"):
                raise SpaceError(f"--space {text!r}: a range is LOW:HIGH, LOW:HIGH:log or LOW:HIGH:linear")
            try:
                low, high = float(bits[0]), float(bits[1])
            except ValueError:
                raise SpaceError(f"--space {text!r}: LOW and HIGH must be numbers") from None
            if not (math.isfinite(low) and math.isfinite(high)) or not low < high:
                raise SpaceError(f"--space {text!r}: need finite LOW < HIGH, got {bits[0]}:{bits[1]}")
            if scale == "log" and low <= 0:
                raise SpaceError(f"--space {text!r}: a log scale needs LOW > 0 (give :linear for a range from {low:g})")
            return cls(text, gain, axis, low, high, scale == "log")
        if "," in raw and not raw.startswith(("[", "{")):
            from auvctl.app.sweep.plan import split_values

            choices = tuple(parse_value(v) for v in split_values(raw))
            return cls(text, gain, axis, choices=choices)
        return cls(text, gain, axis, value=parse_value(raw))


# -- building the space ------------------------------------------------------------------------------


def _axes(rule: Rule | None, kind: GainKind, split: Split) -> tuple[str, ...] | None:
    if not kind.per_axis or rule is None or rule.axes is None:
        return None
    return tuple(split.actuated) if rule.axes == "actuated" else tuple(split.labels()[rule.axes])


def _validate(s: SpaceSpec, name: str, kind: GainKind, axes: tuple[str, ...] | None) -> None:
    """Check one --space option against the gain's parameter model and the split's axes."""
    if s.axis is not None:
        if axes is None:
            raise SpaceError(f"--space {s.text!r}: `{name}` is not tuned per axis here; drop `.{s.axis}`")
        if s.axis not in axes:
            raise SpaceError(f"--space {s.text!r}: `{name}` has the axes {', '.join(axes)}, not `{s.axis}`")
    values: list[Any] = []
    if s.kind is Form.RANGE:
        if kind.kind is not Kind.FLOAT:
            raise SpaceError(f"--space {s.text!r}: `{name}` is not a number; give its choices A,B,...")
        values = [s.low, s.high]
    elif s.kind is Form.CHOICES:
        values = list(s.choices)
    else:
        values = list(s.value) if isinstance(s.value, list) else [s.value]
        if isinstance(s.value, list) and (axes is None or s.axis is not None or len(s.value) != len(axes)):
            n = 1 if axes is None or s.axis is not None else len(axes)
            raise SpaceError(f"--space {s.text!r}: `{name}` takes {n} value(s) here, got {len(s.value)}")
    for v in values:
        if kind.kind is Kind.FLOAT:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not kind.bounds.admits(float(v)):
                raise SpaceError(
                    f"--space {s.text!r}: {v!r} leaves what `{name}` allows ({kind.bounds.text()}, from its "
                    "parameter model)"
                )
        elif kind.kind is Kind.CHOICE and v not in kind.choices:
            raise SpaceError(
                f"--space {s.text!r}: {v!r} is not allowed for `{name}`; allowed: {', '.join(map(str, kind.choices))}"
            )


def _default_reason_held(rule: Rule | None, kind: GainKind, split: Split, boundary_layer: bool) -> str:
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


def build_space(
    controller: str,
    params_cls: type[BaseModel],
    start: dict[str, Any],
    split: Split,
    specs: list[SpaceSpec] | tuple[SpaceSpec, ...] = (),
) -> Space:
    """The search space of ``controller`` on ``split``, starting from the gains ``start``.

    Parameters
    ----------
    controller : str
        The controller's registered name (selects its :data:`RANGES` table).
    params_cls : type
        The controller's parameter model (``controllers.get(name).Params``).
    start : dict
        The scenario's gains with the defaults filled in (``Params.model_dump(mode="json")``).
    split : Split
        The model's decomposition: the axes of per-axis gains, and whether there is a subsystem 2.
    specs : list of SpaceSpec
        The ``--space`` options.

    Returns
    -------
    Space

    Raises
    ------
    SpaceError
        A ``--space`` option names an unknown gain or axis, leaves the gain's bounds, gives a
        choice the gain does not allow, or nothing at all is left to tune.
    """
    fields = params_cls.model_fields
    table = RANGES.get(controller, {})
    by_gain: dict[str, list[SpaceSpec]] = {}
    for s in specs:
        if s.gain not in fields:
            near = difflib.get_close_matches(s.gain, list(fields), n=1)
            hint = f" (did you mean `{near[0]}`?)" if near else ""
            raise SpaceError(
                f"--space {s.text!r}: `{controller}` has no gain `{s.gain}`{hint}; its gains: {', '.join(fields)}"
            )
        by_gain.setdefault(s.gain, []).append(s)
    boundary_layer = any(s.choices for s in by_gain.get("switching", [])) or str(start.get("switching")) in (
        "sat",
        "tanh",
    )

    slots: list[Slot] = []
    held: dict[str, Any] = {}
    reasons: dict[str, str] = {}
    for name, info in fields.items():
        kind = gain_kind(info)
        rule = table.get(name)
        axes = _axes(rule, kind, split)
        given = by_gain.get(name, [])
        for s in given:
            _validate(s, name, kind, axes)
        whole = [s for s in given if s.axis is None]
        per = {s.axis: s for s in given if s.axis is not None}
        if len(whole) > 1 or len(per) < len(given) - len(whole):
            raise SpaceError(f"--space: `{name}` is given more than once ({', '.join(repr(s.text) for s in given)})")
        spec = whole[0] if whole else None
        why_not = _default_reason_held(rule, kind, split, boundary_layer)
        rng: tuple[float, float, bool, str] | None = None
        if kind.kind is Kind.FLOAT:
            rng = (rule.low, rule.high, rule.log, rule.reason) if rule is not None else generic_range(kind, start[name])
            if rng is None and not why_not:
                why_not = "no default range (its Field gives no usable bound): give one with --space"
        value = start.get(name)
        if not given and why_not:
            held[name], reasons[name] = value, why_not
            continue

        g = _Gain(name, kind, rule, why_not, value, rng)
        if axes is None:
            parts: tuple[Any, ...] = (_part(g, spec, None, 0, 1),)
        else:
            parts = tuple(_part(g, per.get(ax, spec), ax, i, len(axes)) for i, ax in enumerate(axes))
        if not any(isinstance(p, Dimension) for p in parts):
            held[name] = list(parts) if axes is not None else parts[0]
            reasons[name] = "held by " + ", ".join(f"--space {s.text}" for s in given)
            continue
        slots.append(Slot(name, axes, parts))
    space = Space(controller, tuple(slots), held, reasons)
    if not space.dimensions:
        raise SpaceError(
            f"nothing to tune: every gain of `{controller}` is held "
            f"({'; '.join(f'{k}: {v}' for k, v in reasons.items())})",
            field="--space",
        )
    return space


class _Gain(NamedTuple):
    """One gain while the space is built: its model, its default rule and range, the start."""

    name: str
    kind: GainKind
    rule: Rule | None
    why_not: str  # why it is held by default ("" when tuned)
    value: Any  # the scenario's value
    rng: tuple[float, float, bool, str] | None  # default (low, high, log, reason)


def _part(g: _Gain, s: SpaceSpec | None, axis: str | None, i: int, n: int) -> Any:
    """One axis (or the whole) of a gain: a Dimension, or the value it is held at."""
    pname = f"{g.name}.{axis}" if axis is not None else g.name
    if s is None:
        if g.why_not:  # held by default while another axis is named
            return _axis_value(g.value, i, n)
        assert g.rng is not None
        src = Source.TABLE if g.rule is not None else Source.FIELD
        return Dimension(pname, g.name, axis, g.rng[0], g.rng[1], g.rng[2], source=src, reason=g.rng[3])
    if s.kind is Form.HELD:
        return _axis_value(s.value, i, n) if g.kind.kind is Kind.FLOAT else s.value
    if s.kind is Form.CHOICES:
        return Dimension(pname, g.name, axis, choices=s.choices, source=Source.SPACE, reason=f"--space {s.text}")
    assert s.low is not None and s.high is not None
    return Dimension(pname, g.name, axis, s.low, s.high, s.log, source=Source.SPACE, reason=f"--space {s.text}")


def _axis_value(value: Any, i: int, n: int) -> float:
    """Axis ``i`` of a per-axis value (a scalar applies to every axis)."""
    if isinstance(value, list):
        if len(value) != n:
            raise SpaceError(
                f"a per-axis gain has {len(value)} value(s) where the split has {n} axes: give {n} or one scalar",
                field="--space",
            )
        return float(value[i])
    return float(value)


__all__ = ["Dimension", "Form", "Slot", "Source", "Space", "SpaceError", "SpaceSpec", "build_space"]

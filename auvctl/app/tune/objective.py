"""What ``auvctl tune`` minimises: the terms of one run, their weighted sums, and the robust aggregate.

Terms of one run (docs/tune.md, section "Objectives"; T = t[n-1] - t[0], the run's horizon)::

    tracking   = (1/T) int_0^T sum_{i in axes} e_i(t)^2 dt        trapezoid over the samples   [m^2, rad^2]
    effort     = (1/T) sum_{k<n-1} sum_{j in actuated} tau_j[k]^2 dt_k   (zero-order hold)   [N^2, (N m)^2]
    chattering = (1/T) sum_{k<n-2} sum_{j in actuated} |tau_j[k+1] - tau_j[k]|               [N/s, N m/s]

``e = eta - eta_d`` (the heading error is not wrapped, as in :mod:`auvctl.metrics`), ``tau`` the
controller's command ``tau_cmd`` (the actuator output ``tau_act`` for chattering when the scenario
limits its actuators), held over each step, its last sample never applied
(:mod:`auvctl.sim.trajectory`). ``axes`` are the position axes the model can reach
(:func:`reachable_axes`). The terms are computed by :func:`auvctl.metrics.objective_terms`
(docs/metrics.md), the one definition the sweep and the tuner share.

An objective is a weighted sum of terms (``tracking=1,effort=1e-4``); one objective gives a
scalar study, two a Pareto front. Over the K draws of a robust study, a candidate's value of each
objective is ``aggregate(values of the draws that finished) + penalty * (draws that did not)``
(:func:`combine`): a run that diverges (or fails) on any draw costs at least ``penalty``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from auvctl.dofs import POSITIONS
from auvctl.scenario.errors import ScenarioError


class Term(StrEnum):
    """The terms an objective may weigh (see the module docstring)."""

    TRACKING = "tracking"
    EFFORT = "effort"
    CHATTERING = "chattering"


# A draw that diverged or failed adds this to every objective (docs/tune.md, "Robustness").
DEFAULT_PENALTY = 1e6


class ObjectiveError(ScenarioError):
    """A malformed --objective or --aggregate option (exit 2)."""


@dataclass(frozen=True)
class Terms:
    """The terms of one run, and whether it reached the horizon (``finished``: status ok).

    Attributes
    ----------
    tracking : float
        Mean squared position error over the reachable axes [m^2, rad^2 for psi] (NaN when
        not computable).
    effort : float
        Mean squared command over the actuated inputs [N^2, (N m)^2].
    chattering : float
        Mean absolute step-to-step change of the command [N/s, N m/s].
    finished : bool
        The run's status is ``ok``, it did not diverge, and every term is finite; a draw not
        finished costs the penalty (:func:`combine`).
    status : str
        The run's status word (``ok``, ``diverged``, ``error``...).
    t_end : float
        Time of the last sample recorded [s].
    """

    tracking: float
    effort: float
    chattering: float
    finished: bool
    status: str = "ok"
    t_end: float = 0.0

    def get(self, term: Term) -> float:
        """The value of ``term``.

        Parameters
        ----------
        term : Term
            Which term.

        Returns
        -------
        float
        """
        return float(getattr(self, str(term)))


def objective_terms(
    traj, axes: Sequence[str], actuated: Sequence[str], limits: Mapping[str, float | None] | None = None
) -> Terms:
    """The terms of one run: :func:`auvctl.metrics.objective_terms` (the one definition), summed
    over the axes and inputs.

    Parameters
    ----------
    traj : Trajectory
        Any object with ``t`` (n,), ``error`` and ``tau_cmd`` (n, 4) (``tau_act`` with
        ``limits``), ``status`` and ``t_end``.
    axes : sequence of str
        Position axes of the tracking term (names from :data:`auvctl.dofs.POSITIONS`).
    actuated : sequence of str
        The inputs of the effort and chattering terms (names from :data:`auvctl.dofs.DOFS`).
    limits : mapping, optional
        The scenario's actuator saturation per input (:func:`auvctl.app.plan.actuator_limits`):
        chattering is then that of the actuator output.

    Returns
    -------
    Terms
        ``finished`` is False unless the run's status is ``ok`` and every term is finite; the
        terms are then over the samples recorded (the aggregate replaces them by the penalty).
    """
    from auvctl.metrics import objective_terms as measure

    status = str(getattr(traj, "status", "ok"))
    t_end = float(getattr(traj, "t_end", traj.t[-1] if len(traj.t) else 0.0))
    o = measure(traj, axes, actuated, limits)
    values = [o["tracking_cost"], o["effort_cost"], o["chattering_cost"]]
    tracking, effort, chattering = (math.nan if v is None else float(v) for v in values)
    finished = status == "ok" and not o["diverged"] and all(math.isfinite(x) for x in (tracking, effort, chattering))
    return Terms(tracking, effort, chattering, finished, status, t_end)


@dataclass(frozen=True)
class Objective:
    """A weighted sum of terms, e.g. ``tracking=1,effort=1e-4``.

    Attributes
    ----------
    weights : tuple of (Term, float)
        Each term given and its weight (finite, >= 0; at least one > 0), in the option's order.
    """

    weights: tuple[tuple[Term, float], ...]

    @classmethod
    def parse(cls, text: str) -> Objective:
        """Parse ``TERM[=WEIGHT],...`` (a term without a weight has weight 1).

        Parameters
        ----------
        text : str
            One ``--objective`` option, e.g. ``tracking=1,effort=1e-4``.

        Returns
        -------
        Objective

        Raises
        ------
        ObjectiveError
            An unknown term, a weight that is not a finite number >= 0, a term given twice, or
            no term with a positive weight.
        """
        out: dict[Term, float] = {}
        for part in [p.strip() for p in text.split(",") if p.strip()]:
            name, sep, raw = part.partition("=")
            name = name.strip()
            try:
                term = Term(name)
            except ValueError:
                raise ObjectiveError(
                    f"--objective {text!r}: unknown term `{name}`; terms: {', '.join(t.value for t in Term)}",
                    field="--objective",
                ) from None
            try:
                w = float(raw) if sep else 1.0
            except ValueError:
                raise ObjectiveError(
                    f"--objective {text!r}: weight {raw!r} is not a number", field="--objective"
                ) from None
            if not math.isfinite(w) or w < 0:
                raise ObjectiveError(f"--objective {text!r}: weights must be finite and >= 0", field="--objective")
            if term in out:
                raise ObjectiveError(f"--objective {text!r}: `{name}` is given twice", field="--objective")
            out[term] = w
        if not out or all(w == 0 for w in out.values()):
            raise ObjectiveError(
                f"--objective {text!r}: give at least one term with a positive weight, e.g. tracking=1,effort=1e-4",
                field="--objective",
            )
        return cls(tuple(out.items()))

    def value(self, terms: Terms) -> float:
        """sum_i w_i term_i of one run.

        Parameters
        ----------
        terms : Terms
            The run's terms (a zero weight skips its term, so a NaN there does not spread).

        Returns
        -------
        float
        """
        return float(sum(w * terms.get(t) for t, w in self.weights if w != 0))

    def text(self) -> str:
        """The option's text, weights by ``%g`` (as recorded in tune.json)."""
        return ",".join(f"{t.value}={w:g}" for t, w in self.weights)


@dataclass(frozen=True)
class Aggregate:
    """How the draws of a candidate combine: their mean, or their q-th percentile (``p90``).

    Attributes
    ----------
    q : float or None
        The percentile, 0 <= q <= 100 (``p90``: 90); None: the mean.
    """

    q: float | None = None  # None: the mean

    @classmethod
    def parse(cls, text: str) -> Aggregate:
        """Parse ``mean`` or ``pQ`` (0 <= Q <= 100).

        Parameters
        ----------
        text : str
            The ``--aggregate`` option (case and surrounding blanks ignored).

        Returns
        -------
        Aggregate

        Raises
        ------
        ObjectiveError
            Neither ``mean`` nor ``p`` followed by a number in [0, 100].
        """
        text = text.strip().lower()
        if text == "mean":
            return cls(None)
        if text.startswith("p"):
            try:
                q = float(text[1:])
            except ValueError:
                q = -1.0
            if 0 <= q <= 100:
                return cls(q)
        raise ObjectiveError(
            f"--aggregate {text!r}: give mean or pQ with 0 <= Q <= 100 (e.g. p90)", field="--aggregate"
        )

    def __call__(self, values: Sequence[float]) -> float:
        """The aggregate of ``values`` (numpy's percentile, linear interpolation)."""
        a = np.asarray(values, dtype=float)
        return float(a.mean() if self.q is None else np.percentile(a, self.q))

    def text(self) -> str:
        """``mean`` or ``pQ``."""
        return "mean" if self.q is None else f"p{self.q:g}"


def combine(
    objectives: Sequence[Objective], draws: Sequence[Terms], aggregate: Aggregate, penalty: float
) -> tuple[list[float], int]:
    """The values a candidate is scored with, over its draws (see the module docstring).

    Parameters
    ----------
    objectives : sequence of Objective
        One (a scalar study) or two (a Pareto front).
    draws : sequence of Terms
        The candidate's terms on each of its K draws.
    aggregate : Aggregate
        How the finished draws' values combine (mean or a percentile).
    penalty : float
        Added to every objective once per draw that did not finish (default
        :data:`DEFAULT_PENALTY`).

    Returns
    -------
    values : list of float
        One per objective: ``aggregate(finished draws) + penalty * failed`` (0 + penalty * K
        when no draw finished).
    failed : int
        Draws that diverged or failed.
    """
    done = [d for d in draws if d.finished]
    failed = len(draws) - len(done)
    values = []
    for obj in objectives:
        base = aggregate([obj.value(d) for d in done]) if done else 0.0
        values.append(base + penalty * failed)
    return values, failed


# -- the axes the model can reach --------------------------------------------------------------------


def reachable_axes(scenario) -> tuple[list[str], dict[str, str]]:
    """The position axes the tracking term covers, and why each other axis is left out.

    From :meth:`auvctl.analysis.Analysis.unreachable_axes`: an axis is left out when an
    invariant of its unactuated DOF makes its constant reference impossible to hold at rest
    (e.g. case 1's z = -10 m), or when, with the heading held, an unactuated surge or sway pins
    the world component its reference moves along.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario tuned (its model, split and reference are analysed).

    Returns
    -------
    axes : list of str
        In the order x, y, z, psi.
    left_out : dict of str to str
        Axis -> the analysis's sentence.
    """
    from auvctl.analysis import analyze

    left: dict[str, str] = {}
    for u in analyze(scenario).unreachable_axes():
        for axis in u.axes:
            left.setdefault(axis, u.text())
    return [p for p in POSITIONS if p not in left], left


def json_terms(t: Terms) -> dict[str, Any]:
    """A run's terms as JSON (None for a non-finite value).

    Parameters
    ----------
    t : Terms
        One run's terms.

    Returns
    -------
    dict of str to Any
        ``tracking``, ``effort``, ``chattering``, ``status`` and ``t_end`` (``finished`` is left out).
    """
    return {
        k: (v if not isinstance(v, float) or math.isfinite(v) else None)
        for k, v in (
            ("tracking", t.tracking),
            ("effort", t.effort),
            ("chattering", t.chattering),
            ("status", t.status),
            ("t_end", t.t_end),
        )
    }


__all__ = [
    "DEFAULT_PENALTY",
    "Aggregate",
    "Objective",
    "ObjectiveError",
    "Term",
    "Terms",
    "combine",
    "json_terms",
    "objective_terms",
    "reachable_axes",
]

"""Planning a sweep: many runs of one scenario with Monte Carlo draws and gain grids, fixed up front.

A sweep is planned entirely in the client, from one seeded generator, before any run starts:

- ``--vary PATH=10%``: each run draws the field at ``PATH`` (a dotted scenario path, as for
  ``--set``) around its nominal value, within +-10 % of it (relative), or ``PATH=0.5`` within
  +-0.5 in the field's unit (absolute). ``distribution="uniform"`` (default) draws uniformly
  in [nominal - s, nominal + s); ``"normal"`` draws nominal + s N(0, 1), s being one standard
  deviation.
- ``--grid PATH=v1,v2,...``: a list of values (TOML values; ``[a, b]`` lists are kept whole);
  several grids make a cartesian product. Every grid point gets the same ``runs`` draws
  (common random numbers), so grid points differ only by the gridded values.
- noise seeds: ``"scenario"`` keeps the scenario's ``noise.seed``; ``"random"`` draws one per
  run; an integer ``S`` gives draw ``d`` the seed ``S + d``.

Seeds: ``numpy.random.default_rng(seed)`` draws one 63-bit seed per draw index; draw ``d``'s
values come, in the order of the ``--vary`` options, from ``default_rng(run_seed[d])``. A row
of the results therefore reproduces from its ``seed`` column alone. Each run is the nominal
scenario's document with the run's ``--set``-style assignments (:meth:`SweepRun.overrides`),
validated when it is executed (:mod:`auvctl.app.sweep.execute`).
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvctl.app.plan import build, resolve_controller
from auvctl.app.sweep.options import SweepOptions
from auvctl.app.sweep.specs import GridSpec, SweepError, VarySpec, resolve_vary
from auvctl.scenario import Loaded
from auvctl.vocab import Distribution, ModelChoice


@dataclass
class SweepRun:
    """One run of the sweep, fully determined before anything is simulated.

    ``run`` is ``grid_point * runs + draw`` (the row order of ``runs.csv``); the last ``--grid``
    varies fastest. A draw index has the same drawn values, ``seed`` and ``noise_seed`` at every
    grid point (common random numbers); the drawn values reproduce from ``seed`` alone.
    ``noise_seed`` None keeps the scenario's own; ``grid`` maps a path to its value's TOML text,
    ``drawn`` to the value drawn, in the field's unit.
    """

    run: int
    grid_point: int
    draw: int
    seed: int
    noise_seed: int | None
    grid: dict[str, str]
    drawn: dict[str, float]

    def overrides(self) -> list[str]:
        """The run's ``--set``-style ``path=value`` assignments: grid values, drawn values (``repr``, so
        the float reads back exactly), then ``noise.seed=N`` when the run sets one.
        """
        out = [f"{p}={v}" for p, v in self.grid.items()]
        out += [f"{p}={v!r}" for p, v in self.drawn.items()]
        if self.noise_seed is not None:
            out.append(f"noise.seed={self.noise_seed}")
        return out


def plan_runs(
    nominal_doc: dict[str, Any],
    runs: int,
    seed: int,
    vary: Sequence[VarySpec] = (),
    grid: Sequence[GridSpec] = (),
    distribution: str = "uniform",
    noise_seed: str | int = "scenario",
) -> list[SweepRun]:
    """Every run of the sweep, drawn up front from ``default_rng(seed)`` (see the module doc).

    ``noise_seed="random"`` draws from the draw's generator after its ``vary`` values, so adding
    a ``--vary`` changes these seeds. Raises SweepError for an unknown ``distribution``,
    ``runs < 1``, or a ``vary`` spec :func:`resolve_vary` refuses.
    """
    try:
        distribution = Distribution(distribution)
    except ValueError:
        allowed = ", ".join(d.value for d in Distribution)
        raise SweepError(
            f"--distribution must be one of {allowed}, got {distribution!r}", field="--distribution"
        ) from None
    if runs < 1:
        raise SweepError("--runs must be at least 1", field="--runs")
    vary = resolve_vary(vary, nominal_doc)
    master = np.random.default_rng(seed)
    if noise_seed not in ("random", "scenario"):
        try:
            int(noise_seed)
        except (TypeError, ValueError):
            raise SweepError(
                f"noise seed must be scenario, random or an integer, got {noise_seed!r}", field="--noise-seed"
            ) from None
    run_seeds = master.integers(0, 2**63 - 1, size=runs, dtype=np.int64)
    draws: list[tuple[int, dict[str, float], int | None]] = []
    for d in range(runs):
        rng = np.random.default_rng(int(run_seeds[d]))
        drawn = {}
        for s in vary:
            u = rng.uniform(-1.0, 1.0) if distribution is Distribution.UNIFORM else rng.standard_normal()
            drawn[s.path] = float(s.nominal + s.half_width * u)
        if noise_seed == "random":
            ns: int | None = int(rng.integers(0, 2**32))
        elif noise_seed == "scenario":
            ns = None
        else:
            ns = int(noise_seed) + d
        draws.append((int(run_seeds[d]), drawn, ns))
    points = list(itertools.product(*[g.values for g in grid])) if grid else [()]
    out = []
    for g, values in enumerate(points):
        gd = {spec.path: v for spec, v in zip(grid, values)}
        for d, (run_seed, drawn, ns) in enumerate(draws):
            out.append(SweepRun(g * runs + d, g, d, run_seed, ns, gd, dict(drawn)))
    return out


@dataclass(frozen=True)
class SweepPlan:
    """A sweep planned and checked, nothing run yet (see :func:`plan_sweep`)."""

    controller: str
    nominal: dict[str, Any]  # the nominal scenario, validated, as a document
    runs_doc: dict[str, Any]  # what each run's overrides apply to (the model pinned for ModelChoice.NOMINAL)
    model: ModelChoice
    vary: list[VarySpec]
    grid: list[GridSpec]
    runs: list[SweepRun]

    @property
    def warnings(self) -> list[str]:
        """What the user should know before the runs start: runs that are copies of each other.

        The runs of a grid point are identical when they set the same values and their noise
        seeds either agree or do not matter (a scenario without measurement noise or a
        Gauss-Markov current); ``--runs N`` then computes one result N times.
        """
        random = _stochastic(self.nominal)
        points: dict[int, set[tuple[str, ...]]] = {}
        sizes: dict[int, int] = {}
        for r in self.runs:
            keep = tuple(o for o in r.overrides() if random or not o.startswith("noise.seed="))
            points.setdefault(r.grid_point, set()).add(keep)
            sizes[r.grid_point] = sizes.get(r.grid_point, 0) + 1
        if not points or max(sizes.values()) < 2 or any(len(v) > 1 for v in points.values()):
            return []
        n = max(sizes.values())
        why = "no --vary" + ("" if random else ", and the scenario has no noise or random current")
        each = " of each grid point" if len(points) > 1 else ""
        return [
            f"the {n} runs{each} are identical ({why}): each result is computed {n} times; use --runs 1, "
            "or draw with --vary PATH=SPREAD" + (" or --noise-seed random" if random else "")
        ]


def _stochastic(doc: dict[str, Any]) -> bool:
    """Whether a scenario document draws random numbers (measurement noise, a Gauss-Markov current)."""
    noise = doc.get("noise") or {}
    current = doc.get("current") or {}
    return any(v for v in (noise.get("std") or {}).values()) or current.get("kind") == "gauss-markov"


def pin_model(doc: dict[str, Any]) -> dict[str, Any]:
    """The scenario document with the controller's model fixed to its vehicle as it stands, so
    that drawing ``vehicle.*`` changes the plant only (:attr:`ModelChoice.NOMINAL`); ``doc`` is kept.
    """
    if doc.get("model") is not None:
        return doc
    return {**doc, "model": copy.deepcopy(doc["vehicle"])}  # a copy: a draw of vehicle.* must not reach it


def plan_sweep(loaded: Loaded, controller: str | None, options: SweepOptions) -> SweepPlan:
    """Every run of a sweep drawn up front and the nominal scenario checked, before anything runs.

    Raises ScenarioError for a malformed --vary/--grid or --metrics, or a nominal scenario the
    controller cannot run.
    """
    if options.metrics not in ("full", "light"):
        raise SweepError(f"--metrics must be full or light, got {options.metrics!r}", field="--metrics")
    controller = resolve_controller(loaded.scenario, controller, loaded.file, loaded.text)
    nominal = loaded.scenario.model_dump(mode="json")
    vary = resolve_vary([VarySpec.parse(v) for v in options.vary], nominal)
    grid = [GridSpec.parse(g) for g in options.grid]
    runs = plan_runs(nominal, options.runs, options.seed, vary, grid, options.distribution, options.noise_seed)
    build(loaded.scenario, controller, loaded.file, loaded.text)  # the nominal scenario must run
    model = ModelChoice(options.model)
    runs_doc = pin_model(nominal) if model is ModelChoice.NOMINAL else nominal
    return SweepPlan(controller, nominal, runs_doc, model, vary, grid, runs)


__all__ = ["Distribution", "SweepPlan", "SweepRun", "pin_model", "plan_runs", "plan_sweep"]

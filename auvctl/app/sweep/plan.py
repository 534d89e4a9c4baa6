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
of the results therefore reproduces from its ``seed`` column alone.

Each run's scenario is the nominal scenario's document with ``--set``-style assignments
applied (:func:`auvctl.scenario.loading.from_document`), then validated, so a drawn run is as
valid as a file; a draw that fails validation is recorded as ``invalid`` with the reason.

Execution: chunks of runs, each simulated as one batch (:func:`auvctl.sim.batch.simulate_batch`,
the compiled loop on threads), locally or as tasks on a Dask cluster. The chunk function is the same in both cases
and gets everything it needs in its arguments, so the results are identical.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvctl.scenario.errors import ScenarioError
from auvctl.vocab import Distribution


class SweepError(ScenarioError):
    """A malformed --vary/--grid option (exit code 2, like any bad input).

    Constructed as :class:`~auvctl.scenario.ScenarioError` (``message``, ``file``, ``field``,
    ``line``); ``field`` names the option at fault (``--vary``, ``--grid``, ``--runs``...).
    """


@dataclass(frozen=True)
class VarySpec:
    """``path=spread`` (absolute) or ``path=spread%`` (relative to the nominal value).

    Attributes
    ----------
    path : str
        The dotted scenario path drawn (as for ``--set``), e.g. ``vehicle.m``, ``initial.x``,
        ``controllers.hsmc.k1``; a list item by its index (``PATH.0`` for the first).
    spread : float
        Half-width of the uniform draw, or one standard deviation of the normal draw (>= 0):
        in percent of ``|nominal|`` when ``relative``, else in the field's own unit.
    relative : bool
        Whether ``spread`` is a percentage (the option ended in ``%``).
    nominal : float
        The field's value in the validated nominal scenario, set by :func:`resolve_vary`
        (0 until then, so :attr:`half_width` of a relative spec is 0 before it is resolved).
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
        """Read one ``--vary`` option.

        Parameters
        ----------
        text : str
            ``PATH=SPREAD`` (absolute, in the field's unit) or ``PATH=SPREAD%`` (relative), e.g.
            ``vehicle.m=10%`` or ``initial.x=0.5``.

        Returns
        -------
        VarySpec
            Not yet resolved: ``nominal`` is 0 (see :func:`resolve_vary`).

        Raises
        ------
        SweepError
            No ``=``, an empty path or spread, a spread that is not a number, or one that is
            negative or not finite.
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
    """Split ``1,2,[3, 4],{a = 1, b = 2}`` at top-level commas.

    Commas inside brackets, braces or quotes do not split; brackets are not checked for balance
    (the TOML parser reports a malformed value when it is applied).

    Parameters
    ----------
    raw : str
        The values of a ``--grid`` option, after its ``=``.

    Returns
    -------
    list of str
        Each value's TOML text, stripped; empty values (``1,,2``, a trailing comma) are dropped.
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
    """``path=v1,v2,...`` (each value a TOML value, as for ``--set``).

    Attributes
    ----------
    path : str
        The dotted scenario path gridded, e.g. ``controllers.hsmc.k`` or ``dt``.
    values : tuple of str
        The TOML text of each value, in the order given (:func:`split_values`); parsed and
        validated only when a run's scenario is built from it.
    """

    path: str
    values: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> GridSpec:
        """Read one ``--grid`` option.

        Parameters
        ----------
        text : str
            ``PATH=V1,V2,...``, e.g. ``controllers.hsmc.k=1,2,5``, or
            ``actuated=["surge", "sway"],["surge", "yaw"]`` (a list value is kept whole, see
            :func:`split_values`).

        Returns
        -------
        GridSpec

        Raises
        ------
        SweepError
            No ``=``, an empty path, or no value.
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


@dataclass
class SweepRun:
    """One run of the sweep, fully determined before anything is simulated.

    Attributes
    ----------
    run : int
        The run's index over the whole sweep, ``grid_point * runs + draw`` (the row order of
        ``runs.csv``).
    grid_point : int
        Index of the grid point in the cartesian product of the ``--grid`` values (the last
        ``--grid`` varying fastest); 0 without a grid.
    draw : int
        Index of the draw within its grid point, ``0 .. runs - 1``: the same draw index has the
        same drawn values, ``seed`` and ``noise_seed`` at every grid point (common random numbers).
    seed : int
        The 63-bit seed of the draw's generator, ``default_rng(seed)``: the drawn values reproduce
        from it alone.
    noise_seed : int or None
        The run's ``noise.seed`` override; None keeps the scenario's own.
    grid : dict of str to str
        Path -> the TOML text of this grid point's value.
    drawn : dict of str to float
        Path -> the value drawn for it, in the field's unit.
    """

    run: int
    grid_point: int
    draw: int
    seed: int
    noise_seed: int | None
    grid: dict[str, str]
    drawn: dict[str, float]

    def overrides(self) -> list[str]:
        """The run's ``--set``-style assignments to the nominal scenario document.

        Returns
        -------
        list of str
            ``path=value``: the grid values first, then the drawn values (``repr``: the float
            read back exactly), then ``noise.seed=N`` when the run sets one.
        """
        out = [f"{p}={v}" for p, v in self.grid.items()]
        out += [f"{p}={v!r}" for p, v in self.drawn.items()]
        if self.noise_seed is not None:
            out.append(f"noise.seed={self.noise_seed}")
        return out


def lookup(doc: Any, path: str) -> Any:
    """The value at a dotted path of a scenario document (list items by index).

    Parameters
    ----------
    doc : dict
        A scenario document: nested dicts and lists, as ``Scenario.model_dump(mode="json")``.
    path : str
        Dotted keys, e.g. ``vehicle.m``; an all-digit part indexes a list (``PATH.0``).

    Returns
    -------
    Any
        The value there (a number, a string, a list, a table...).

    Raises
    ------
    KeyError
        ``path`` (whole) when a part of it is not in the document.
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
    """Attach each spec's nominal value, read from the validated nominal scenario.

    Parameters
    ----------
    specs : sequence of VarySpec
        The parsed ``--vary`` options (:meth:`VarySpec.parse`), in order.
    nominal_doc : dict
        The validated nominal scenario as a document (``model_dump(mode="json")``).

    Returns
    -------
    list of VarySpec
        The same specs, in the same order, with ``nominal`` set (as a float).

    Raises
    ------
    SweepError
        A path that sets the time grid (``dt``, ``duration``: grid those instead), a path not in
        the scenario, a field that is not a number (a boolean, a list, a string...), or a
        relative spread on a field whose nominal value is 0.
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

    Parameters
    ----------
    nominal_doc : dict
        The validated nominal scenario as a document; the ``vary`` nominals are read from it.
    runs : int
        Draws per grid point (>= 1).
    seed : int
        The master seed: it draws one 63-bit seed per draw index.
    vary : sequence of VarySpec
        The ``--vary`` specs, resolved here (:func:`resolve_vary`); each draw's values are drawn
        in this order.
    grid : sequence of GridSpec
        The ``--grid`` specs; several make a cartesian product.
    distribution : {"uniform", "normal"}
        Uniform in ``[nominal - s, nominal + s)``, or ``nominal + s N(0, 1)``; ``s`` is
        :attr:`VarySpec.half_width`.
    noise_seed : {"scenario", "random"} or int
        ``"scenario"``: keep the scenario's ``noise.seed``; ``"random"``: draw one in
        ``[0, 2**32)`` per draw, from the draw's generator after its ``vary`` values (so adding
        a ``--vary`` changes these seeds); an integer ``S``: draw ``d`` gets ``S + d``.

    Returns
    -------
    list of SweepRun
        ``len(grid points) * runs`` runs, ordered by :attr:`SweepRun.run`.

    Raises
    ------
    SweepError
        An unknown ``distribution``, ``runs < 1``, or a ``vary`` spec :func:`resolve_vary` refuses.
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


__all__ = [
    "Distribution",
    "GridSpec",
    "SweepError",
    "SweepRun",
    "VarySpec",
    "lookup",
    "plan_runs",
    "resolve_vary",
    "split_values",
]

"""Monte Carlo and grid sweeps: many runs of one scenario with drawn parameters and gain grids.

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

import csv
import itertools
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvctl.dofs import POSITIONS
from auvctl.scenario.errors import ScenarioError

DISTRIBUTIONS = ("uniform", "normal")
STATUSES = ("ok", "diverged", "invalid", "error")


class SweepError(ScenarioError):
    """A malformed --vary/--grid option (exit code 2, like any bad input)."""


# -- specs ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class VarySpec:
    """``path=spread`` (absolute) or ``path=spread%`` (relative to the nominal value)."""

    path: str
    spread: float
    relative: bool
    nominal: float = 0.0

    @property
    def half_width(self) -> float:
        return abs(self.nominal) * self.spread / 100.0 if self.relative else self.spread

    @classmethod
    def parse(cls, text: str) -> VarySpec:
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
        return f"{self.path}={self.spread:g}{'%' if self.relative else ''}"


def split_values(raw: str) -> list[str]:
    """Split ``1,2,[3, 4],{a = 1, b = 2}`` at top-level commas."""
    out, depth, cur = [], 0, []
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
    """``path=v1,v2,...`` (each value a TOML value, as for ``--set``)."""

    path: str
    values: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> GridSpec:
        path, sep, raw = text.partition("=")
        path = path.strip()
        values = tuple(split_values(raw))
        if not sep or not path or not values:
            raise SweepError(f"--grid {text!r}: expected PATH=V1,V2,..., e.g. controllers.hsmc.k=1,2,5", field="--grid")
        return cls(path, values)

    def text(self) -> str:
        return f"{self.path}={','.join(self.values)}"


@dataclass
class RunSpec:
    """One run of the sweep, fully determined before anything is simulated."""

    run: int
    grid_point: int
    draw: int
    seed: int
    noise_seed: int | None
    grid: dict[str, str]
    drawn: dict[str, float]

    def overrides(self) -> list[str]:
        out = [f"{p}={v}" for p, v in self.grid.items()]
        out += [f"{p}={v!r}" for p, v in self.drawn.items()]
        if self.noise_seed is not None:
            out.append(f"noise.seed={self.noise_seed}")
        return out


def lookup(doc: Any, path: str) -> Any:
    """The value at a dotted path of a scenario document (list items by index)."""
    node = doc
    for key in path.split("."):
        if isinstance(node, dict) and key in node:
            node = node[key]
        elif isinstance(node, list) and key.isdigit() and int(key) < len(node):
            node = node[int(key)]
        else:
            raise KeyError(path)
    return node


def resolve_vary(specs: Sequence[VarySpec], nominal_doc: dict[str, Any]) -> list[VarySpec]:
    """Attach each spec's nominal value, read from the validated nominal scenario."""
    out = []
    for s in specs:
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


def plan(
    nominal_doc: dict[str, Any],
    runs: int,
    seed: int,
    vary: Sequence[VarySpec] = (),
    grid: Sequence[GridSpec] = (),
    distribution: str = "uniform",
    noise_seed: str | int = "scenario",
) -> list[RunSpec]:
    """Every run of the sweep, drawn up front from ``default_rng(seed)`` (see the module doc)."""
    if distribution not in DISTRIBUTIONS:
        raise SweepError(f"--distribution must be one of {DISTRIBUTIONS}, got {distribution!r}", field="--distribution")
    if runs < 1:
        raise SweepError("--runs must be at least 1", field="--runs")
    vary = resolve_vary(vary, nominal_doc)
    master = np.random.default_rng(seed)
    run_seeds = master.integers(0, 2**63 - 1, size=runs, dtype=np.int64)
    draws: list[tuple[int, dict[str, float], int | None]] = []
    for d in range(runs):
        rng = np.random.default_rng(int(run_seeds[d]))
        drawn = {}
        for s in vary:
            u = rng.uniform(-1.0, 1.0) if distribution == "uniform" else rng.standard_normal()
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
        for d, (s, drawn, ns) in enumerate(draws):
            out.append(RunSpec(g * runs + d, g, d, s, ns, gd, dict(drawn)))
    return out


# -- running ----------------------------------------------------------------------------------------


def _metric_row(traj, actuated: Sequence[str], band: float) -> dict[str, float | None]:
    """Flatten tracking_metrics to CSV columns."""
    from auvctl.metrics import tracking_metrics

    row: dict[str, float | None] = {}
    if traj is None or len(traj.t) < 2:
        return row
    m = tracking_metrics(traj, band=band, actuated=actuated)
    for p in POSITIONS:
        d = m["dofs"][p]
        row[f"{p}_iae"] = d["iae"]
        row[f"{p}_settling_time"] = d["settling_time"]
        row[f"{p}_overshoot"] = d["overshoot"]
    row["e3d_rms"] = m["position_error_3d"]["rms"]
    row["e3d_final"] = m["position_error_3d"]["final"]
    for dof, c in m["control"].items():
        row[f"{dof}_int_tau_sq"] = c["int_tau_sq"]
        row[f"{dof}_max_abs_tau"] = c["max_abs_tau"]
    return row


def _light(final, mx, rms) -> dict[str, float]:
    row = {}
    for i, p in enumerate(POSITIONS):
        row[f"{p}_final"] = float(final[i])
        row[f"{p}_max"] = float(mx[i])
        row[f"{p}_rms"] = float(rms[i])
    return row


def run_chunk(
    nominal_doc: dict[str, Any],
    controller: str,
    specs: Sequence[dict[str, Any]],
    metrics: str = "full",
    band: float = 0.02,
    threads: int | None = None,
) -> list[dict[str, Any]]:
    """Build, simulate and measure a chunk of runs; one result row per spec (the Dask task).

    ``specs`` are :class:`RunSpec` as dicts (plain data, cheap to ship). Rows hold the run's
    identification, status, t_end, message and metrics; never wall times, so they are the same
    wherever they were computed.
    """
    from auvctl.app.plan import build
    from auvctl.scenario.loading import from_document
    from auvctl.sim.batch import simulate_batch

    rows: list[dict[str, Any]] = []
    plans, where = [], []
    for d in specs:
        spec = RunSpec(**d)
        row: dict[str, Any] = {
            "run": spec.run,
            "grid_point": spec.grid_point,
            "draw": spec.draw,
            "seed": spec.seed,
            "noise_seed": spec.noise_seed,
            **spec.grid,
            **spec.drawn,
            "status": "invalid",
            "t_end": None,
            "samples": 0,
            "message": "",
        }
        rows.append(row)
        try:
            sc = from_document(nominal_doc, overrides=spec.overrides())
            p = build(sc, controller)
        except ScenarioError as exc:
            row["message"] = str(exc).replace("\n", " ")
            continue
        plans.append(p)
        where.append(len(rows) - 1)
    if not plans:
        return rows
    actuated = plans[0].split.actuated

    def measure(traj):
        try:
            return _metric_row(traj, actuated, band) if metrics == "full" else {}
        except Exception as exc:
            return {"metrics_error": f"metrics failed: {exc}"}

    res = simulate_batch([p.spec for p in plans], threads=threads, reduce=measure)
    for j, i in enumerate(where):
        row = rows[i]
        row.update(
            status=str(res.status[j].value),
            t_end=float(res.t_end[j]),
            samples=int(res.samples[j]),
            message=res.message[j],
        )
        row.update(_light(res.final_abs_error[j], res.max_abs_error[j], res.rms_error[j]))
        extra = dict(res.rows[j]) if res.rows else {}
        err = extra.pop("metrics_error", None)
        row.update(extra)
        if err:
            row["message"] = (row["message"] + "; " + err).strip("; ")
    return rows


@dataclass
class SweepResult:
    rows: list[dict[str, Any]]
    summary: dict[str, Any]
    wall_time_s: float
    executor: dict[str, Any] = field(default_factory=dict)


def _chunks(specs: list[RunSpec], size: int) -> list[list[dict[str, Any]]]:
    return [[asdict(s) for s in specs[i : i + size]] for i in range(0, len(specs), size)]


def execute(
    nominal_doc: dict[str, Any],
    controller: str,
    specs: list[RunSpec],
    chunk_size: int = 50,
    metrics: str = "full",
    band: float = 0.02,
    threads: int | None = None,
    dask_address: str | None = None,
    workers: int | None = None,
    client: Any = None,
    progress: Callable[[int], None] | None = None,
) -> SweepResult:
    """Run every spec, locally or on Dask; rows come back sorted by run index."""
    t0 = time.perf_counter()
    chunks = _chunks(specs, max(1, chunk_size))
    rows: list[dict[str, Any]] = []
    info: dict[str, Any] = {"chunks": len(chunks), "chunk_size": chunk_size}
    if client is None and dask_address is None and workers is None:
        info["executor"] = "local"
        for ch in chunks:
            rows.extend(run_chunk(nominal_doc, controller, ch, metrics, band, threads))
            if progress:
                progress(len(ch))
    else:
        own = client is None
        cluster = None
        if own:
            try:
                from dask.distributed import Client, LocalCluster
            except ImportError:
                raise SweepError(
                    "--dask/--workers need the optional dependency dask.distributed: pip install 'auvctl[distributed]'",
                    field="--dask",
                ) from None
            if dask_address:
                client = Client(dask_address)
            else:
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
                client = Client(cluster)
        from dask.distributed import as_completed

        info["executor"] = "dask"
        info["scheduler"] = client.scheduler.address if getattr(client, "scheduler", None) else str(dask_address)
        try:
            doc = client.scatter(nominal_doc, broadcast=True)
            futures = {
                client.submit(run_chunk, doc, controller, ch, metrics, band, 1, pure=False): len(ch) for ch in chunks
            }
            for fut in as_completed(futures):
                rows.extend(fut.result())
                if progress:
                    progress(futures[fut])
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    rows.sort(key=lambda r: r["run"])
    wall = time.perf_counter() - t0
    return SweepResult(rows, {}, wall, info)


# -- summary, files ---------------------------------------------------------------------------------

ID_COLUMNS = ("run", "grid_point", "draw", "seed", "noise_seed")
STATE_COLUMNS = ("status", "t_end", "samples", "message")


def metric_columns(rows: Sequence[dict[str, Any]], specs_columns: Sequence[str]) -> list[str]:
    skip = set(ID_COLUMNS) | set(STATE_COLUMNS) | set(specs_columns)
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in skip and k not in cols:
                cols.append(k)
    return cols


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return dict.fromkeys(("mean", "std", "p5", "p50", "p95"), None) | {"n": 0}
    a = np.asarray(values, dtype=float)
    p5, p50, p95 = np.percentile(a, [5, 50, 95])
    return {
        "n": int(a.size),
        "mean": float(a.mean()),
        "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
        "p5": float(p5),
        "p50": float(p50),
        "p95": float(p95),
    }


def summarize(rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> dict[str, Any]:
    """Per grid point: run counts by status, divergence rate, and statistics of every metric.

    Statistics are over the runs that reached the horizon (status ok); the divergence rate is
    diverged / (ok + diverged) (invalid draws are counted apart).
    """
    cols = metric_columns(rows, [g.path for g in grid] + [v.path for v in vary])
    groups: dict[int, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r["grid_point"], []).append(r)
    out = []
    for g, rs in sorted(groups.items()):
        counts = {s: sum(1 for r in rs if r["status"] == s) for s in STATUSES}
        simulated = counts["ok"] + counts["diverged"]
        ok = [r for r in rs if r["status"] == "ok"]
        metrics = {}
        for c in cols:
            vals = [float(r[c]) for r in ok if r.get(c) is not None and math.isfinite(float(r[c]))]
            metrics[c] = _stats(vals)
        diverged_t = [float(r["t_end"]) for r in rs if r["status"] == "diverged"]
        out.append(
            {
                "grid_point": g,
                "grid": {spec.path: rs[0].get(spec.path) for spec in grid},
                "runs": len(rs),
                "counts": counts,
                "divergence_rate": counts["diverged"] / simulated if simulated else None,
                "divergence_time": _stats(diverged_t),
                "metrics": metrics,
            }
        )
    return {"statistics_over": "runs with status ok", "groups": out}


def write_csv(path: Path, rows: Sequence[dict[str, Any]], grid: Sequence[GridSpec], vary: Sequence[VarySpec]) -> None:
    gcols, vcols = [g.path for g in grid], [v.path for v in vary]
    cols = list(ID_COLUMNS) + gcols + vcols + list(STATE_COLUMNS) + metric_columns(rows, gcols + vcols)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(
                {k: ("" if r.get(k) is None else (repr(r[k]) if isinstance(r.get(k), float) else r[k])) for k in cols}
            )


def plot(path: Path, rows: Sequence[dict[str, Any]], title: str) -> None:
    """Histograms of the final |error| per position DOF, one colour per grid point (ok runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(14, 3.4))
    groups = sorted({r["grid_point"] for r in rows})
    for ax, p in zip(axes, POSITIONS):
        for g in groups[:8]:
            vals = [
                r[f"{p}_final"]
                for r in rows
                if r["grid_point"] == g and r["status"] == "ok" and r.get(f"{p}_final") is not None
            ]
            if vals:
                ax.hist(vals, bins=30, alpha=0.6, label=f"grid point {g}" if len(groups) > 1 else None)
        ax.set_xlabel(f"final |e_{p}| [{'rad' if p == 'psi' else 'm'}]")
        ax.set_ylabel("runs")
    if len(groups) > 1:
        axes[0].legend(fontsize="small")
    fig.suptitle(title, fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def json_safe(obj: Any) -> Any:
    """Replace non-finite floats by None, recursively (JSON has no nan/inf)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def dumps(obj: Any) -> str:
    return json.dumps(json_safe(obj), indent=2)

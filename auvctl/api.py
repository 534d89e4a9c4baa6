"""The Python API: runs, recorded runs and sweeps for notebooks and scripts.

Three functions, re-exported by the package (``import auvctl``):

- :func:`run`: one scenario with one controller, in memory (``out=None``, nothing written) or
  into a run directory (``out=PATH``: ``run.json``, ``run.rrd``, ``run.mcap``, as
  ``auvctl run --out PATH``);
- :func:`load_run`: a run directory written earlier, read back from its ``run.mcap``;
- :func:`sweep`: many runs with drawn parameters and gain grids, one row each, as a
  ``pandas.DataFrame`` (files only with ``out=PATH``, as ``auvctl sweep --out PATH``).

:func:`run` and :func:`load_run` return a :class:`Run`: its ``status``, ``metrics``
(docs/metrics.md), ``manifest`` (what ``run.json`` holds), ``trajectory`` (the arrays of
:class:`~auvctl.sim.trajectory.Trajectory`) and :meth:`Run.to_pandas`, the tidy table of
:mod:`auvctl.app.export` (one row per sample, columns ``t``, ``eta.x`` ... ``current.y``, units
in ``attrs["units"]``). Bad input raises :class:`~auvctl.scenario.ScenarioError` (an unknown
scenario, a bad override, gains a controller refuses) before anything runs or is written; an
unusable run directory raises :class:`~auvctl.app.recorded.CompareError`, an output that
exists :class:`~auvctl.app.files.OutputError`.

There is no ``Run.to_xarray()``: the table's columns already carry the labels and units, the
channels have different label sets (positions, velocities, DOFs, the current's x and y) that
would make a Dataset of several dimensions for no gain in what can be computed, and
``Run.to_pandas().set_index("t").to_xarray()`` gives one to whoever has xarray installed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from auvctl.vocab import Engine, Status

if TYPE_CHECKING:
    import pandas as pd

    from auvctl.scenario import Loaded, Scenario
    from auvctl.sim.trajectory import Trajectory

Overrides = Mapping[str, Any] | Sequence[str] | None


@dataclass(frozen=True, eq=False)
class Run:
    """One run: how it ended, its metrics, its manifest and its samples.

    Attributes
    ----------
    status : Status
        ``ok`` (reached the horizon), ``diverged``, ``interrupted`` or ``error``.
    message : str
        Why a run stopped early ("" when ok).
    metrics : dict or None
        The tracking metrics of docs/metrics.md (None for a run of one sample). For a run made
        here, those of ``run.json``; for a run read back, recomputed from ``run.mcap``.
    manifest : dict
        What ``run.json`` holds (for ``out=None``, what it would hold; ``files`` empty).
    trajectory : Trajectory or None
        Every sample recorded (None if the run recorded none).
    run_dir : Path or None
        The run directory (None for a run in memory).
    notices : tuple of str
        What the run or the reading had to say (a law run by the interpreter, a log file
        without some array...).
    source : {"memory", "run.mcap"}
        Where the samples come from: the simulation, or the log file read back.
    """

    status: Status
    message: str
    metrics: dict[str, Any] | None
    manifest: dict[str, Any]
    trajectory: Trajectory | None
    run_dir: Path | None = None
    notices: tuple[str, ...] = ()
    source: str = "memory"

    @property
    def controller(self) -> str:
        """The controller's name."""
        return str((self.manifest.get("controller") or {}).get("name", "?"))

    @property
    def scenario(self) -> str:
        """The scenario's name."""
        return str((self.manifest.get("scenario") or {}).get("name", "?"))

    def __repr__(self) -> str:
        n = 0 if self.trajectory is None else len(self.trajectory.t)
        where = f", run_dir={str(self.run_dir)!r}" if self.run_dir else ""
        return f"Run({self.scenario!r}, {self.controller!r}, status={self.status.value!r}, samples={n}{where})"

    def to_pandas(self, channels: Sequence[str] | None = None, info: bool = False) -> pd.DataFrame:
        """The samples as a tidy table: one row per sample, one column per channel column.

        Parameters
        ----------
        channels : sequence of str, optional
            Channels of :data:`auvctl.sim.trajectory.CHANNELS`, in order. Default
            :data:`auvctl.app.export.TABLE_CHANNELS`: ``eta``, ``nu``, ``ref``, ``error``,
            ``tau_cmd``, ``tau_act``, ``tau_dist``, ``tau``, ``current``. ``ref_dot`` and
            ``ref_ddot`` exist for a run in memory only (the log files do not record them).
        info : bool
            Add the controller's diagnostics as ``info.<name>.<label>`` columns (e.g. the
            HSMC's ``info.S.surge``), unit ``""``.

        Returns
        -------
        pandas.DataFrame
            Float64 columns ``t`` [s], then ``<channel>.<label>`` (``eta.x`` [m], ``nu.r``
            [rad/s], ``tau_cmd.surge`` [N], ``current.y`` [m/s]...); ``attrs["units"]`` maps
            each column to its unit, ``attrs["run"]`` names the run.

        Raises
        ------
        ValueError
            An unknown channel, or one these samples do not include.

        Examples
        --------
        >>> import auvctl
        >>> df = auvctl.run("case1", "hsmc", overrides={"duration": 2.0}).to_pandas()
        >>> len(df)  # t = 0, 0.01, ..., 2 s
        201
        >>> df.columns[:5].tolist()
        ['t', 'eta.x', 'eta.y', 'eta.z', 'eta.psi']
        >>> df.attrs["units"]["tau_cmd.yaw"], df.attrs["units"]["current.x"]
        ('N m', 'm/s')
        >>> bool((df["error.x"] == df["eta.x"] - df["ref.x"]).all())
        True
        """
        from auvctl.app.export import NOT_LOGGED, TABLE_CHANNELS, frame, run_meta
        from auvctl.sim.trajectory import CHANNELS

        channels = TABLE_CHANNELS if channels is None else tuple(channels)
        for c in channels:
            if c not in CHANNELS:
                raise ValueError(f"no channel {c!r}; channels: {', '.join(CHANNELS)}")
            if c in NOT_LOGGED and self.source != "memory":
                raise ValueError(
                    f"{c} is not in {self.source} (the log files do not record it); a run in memory has it"
                )
        where = "memory" if self.source == "memory" else str(Path(self.run_dir or ".") / self.source)
        return frame(self.trajectory, channels, info, run_meta(self.manifest, where))

    def export(self, path: str | Path, format: str | None = None) -> Path:
        """Write :meth:`to_pandas` to a new Parquet or CSV file (never over an existing one).

        Parameters
        ----------
        path : str or Path
            The file to create.
        format : {"parquet", "csv"}, optional
            Default: from the suffix of ``path`` (``.csv`` is CSV, anything else Parquet).

        Returns
        -------
        Path

        Raises
        ------
        OutputError
            ``path`` exists or cannot be created.

        Examples
        --------
        >>> import tempfile, pathlib, pandas, auvctl
        >>> run = auvctl.run("case1", "backstepping", overrides={"duration": 1.0})
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     path = run.export(pathlib.Path(tmp) / "case1.parquet")
        ...     back = pandas.read_parquet(path)
        >>> back.equals(run.to_pandas()), back.attrs["units"]["eta.psi"]
        (True, 'rad')
        """
        from auvctl.app.export import Format, write

        path = Path(path)
        fmt = Format(format) if format is not None else (Format.CSV if path.suffix == ".csv" else Format.PARQUET)
        return write(self.to_pandas(), path, fmt)


def _toml(value: Any) -> str:
    """A Python value as the TOML text ``--set`` reads (numbers, booleans, strings, lists, tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if hasattr(value, "item"):  # a numpy scalar
        return _toml(value.item())
    from auvctl.scenario import ScenarioError

    raise ScenarioError(f"override value {value!r}: a {type(value).__name__} has no TOML form (numbers, booleans, "
                        "strings, lists and tables do)")  # fmt: skip


def _assignments(overrides: Overrides) -> list[str]:
    """``{"dt": 0.005}`` or ``["dt=0.005"]`` as the ``--set`` assignments they stand for."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        return [f"{k}={_toml(v)}" for k, v in overrides.items()]
    return [str(o) for o in overrides]


def _load(scenario: str | Path | Scenario, overrides: Overrides) -> Loaded:
    """A scenario name, path or :class:`~auvctl.scenario.Scenario`, validated with the overrides."""
    from auvctl.scenario import Loaded, Scenario, from_document, load

    sets = _assignments(overrides)
    if isinstance(scenario, Scenario):
        doc = scenario.model_dump(mode="json")
        return Loaded(from_document(doc, overrides=sets) if sets else scenario, None, tuple(sets))
    return load(scenario, sets)


def run(
    scenario: str | Path | Scenario,
    controller: str = "hsmc",
    overrides: Overrides = None,
    out: str | Path | None = None,
    *,
    band: float = 0.02,
    engine: Engine | str = Engine.AUTO,
    force: bool = False,
    rerun: bool = True,
    mcap: bool = True,
    log_every: int = 1,
) -> Run:
    """Run a scenario with a controller: in memory, or into a run directory.

    Parameters
    ----------
    scenario : str, Path or Scenario
        A scenario name (``auvctl scenarios``), a path to a ``.toml`` file, or a validated
        :class:`~auvctl.scenario.Scenario`.
    controller : str
        A registered controller: ``"hsmc"``, ``"backstepping"``, ``"openloop"``.
    overrides : dict or list of str, optional
        Fields to change, as ``auvctl run --set`` does: ``{"dt": 0.005,
        "controllers.hsmc.k": 2}`` or ``["dt=0.005", "controllers.hsmc.k=2"]``; validated
        like the file.
    out : str or Path, optional
        A run directory to write (``run.json``, ``run.rrd``, ``run.mcap``); it must not exist
        or be empty (unless ``force``). None (default): nothing is written.
    band : float
        Settling band of the metrics, a fraction (0.02 = 2 %; the paper's 5 % is 0.05).
    engine : {"auto", "compiled", "python"}
        Where the control law runs (``auvctl run --engine``).
    force : bool
        With ``out``: replace the files auvctl writes in an existing directory.
    rerun, mcap : bool
        With ``out``: write ``run.rrd``, ``run.mcap``.
    log_every : int
        With ``out``: log every N-th step.

    Returns
    -------
    Run
        Its status says how the run ended: a run that diverged or whose law raised is a result
        (``diverged``, ``error``), not an exception.

    Raises
    ------
    ScenarioError
        Bad input: an unknown scenario or controller, a bad override, gains the controller
        refuses, a run over the scenario's memory or disk budget. Nothing runs then.
    OutputError
        ``out`` exists and is not empty (without ``force``), or cannot be written.

    Examples
    --------
    >>> import auvctl
    >>> run = auvctl.run("case1", "hsmc", overrides={"duration": 2.0})
    >>> print(run.status, run.run_dir)
    ok None
    >>> run.trajectory.eta.shape  # 2 s at dt = 0.01 s: 201 samples of (x, y, z, psi)
    (201, 4)
    >>> sorted(run.metrics["dofs"])
    ['psi', 'x', 'y', 'z']
    """
    from auvctl.app.run import Keep, RunOptions, SinkOptions, execute, simulate

    loaded = _load(scenario, overrides)
    if out is None:
        result = simulate(loaded, controller, RunOptions(band=band, engine=Engine(engine), keep=Keep.ALL))
    else:
        sinks = SinkOptions(rerun=rerun, mcap=mcap, log_every=log_every)
        options = RunOptions(out=Path(out), force=force, sinks=sinks, band=band, engine=Engine(engine), keep=Keep.ALL)
        result = execute(loaded, controller, options)
    m = result.manifest
    return Run(Status(result.status), str(m.get("message", "")), m.get("metrics"), m, result.trajectory,
               result.run_dir, tuple(result.notices))  # fmt: skip


def load_run(path: str | Path, band: float = 0.02) -> Run:
    """A run directory written earlier (``auvctl run``, :func:`run` with ``out``), read back.

    The samples come from ``run.mcap`` (every logged sample; ``ref_dot`` and ``ref_ddot`` are
    not in it), the status and the manifest from ``run.json``; the metrics are recomputed from
    the samples with ``band``, as ``auvctl compare`` does with run directories.

    Parameters
    ----------
    path : str or Path
        The run directory.
    band : float
        Settling band of the metrics, a fraction.

    Returns
    -------
    Run

    Raises
    ------
    CompareError
        Not a run directory, no ``run.mcap``, or an unreadable one.

    Examples
    --------
    >>> import tempfile, auvctl
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     made = auvctl.run("case1", "hsmc", overrides={"duration": 1.0}, out=tmp + "/r", rerun=False)
    ...     back = auvctl.load_run(tmp + "/r")
    >>> print(back.status, back.controller, len(back.trajectory.t))
    ok hsmc 101
    >>> bool((back.trajectory.eta == made.trajectory.eta).all())  # run.mcap holds every float exactly
    True
    """
    from auvctl.app.export import read_run

    rec = read_run(Path(path), band)
    m = rec.manifest
    try:
        status = Status(str(m.get("status")))
    except ValueError:  # a manifest of another version: never claim ok for it
        status = Status.ERROR
    return Run(status, str(m.get("message", "")), rec.metrics, m, rec.trajectory, rec.run_dir, tuple(rec.notices),
               "run.mcap")  # fmt: skip


def _specs(items: Mapping[str, Any] | Sequence[str] | str | None, grid: bool) -> tuple[str, ...]:
    """``{"vehicle.m": "10%"}`` / ``{"controllers.hsmc.k": [1, 2]}`` or their ``PATH=...`` texts."""
    if items is None:
        return ()
    if isinstance(items, str):
        return (items,)
    if isinstance(items, Mapping):
        out = []
        for k, v in items.items():
            if grid:
                values = v if isinstance(v, (list, tuple)) else [v]
                out.append(f"{k}={','.join(_toml(x) for x in values)}")
            else:
                out.append(f"{k}={v}" if isinstance(v, str) else f"{k}={_toml(v)}")
        return tuple(out)
    return tuple(str(i) for i in items)


def sweep(
    scenario: str | Path | Scenario,
    controller: str = "hsmc",
    vary: Mapping[str, Any] | Sequence[str] | None = None,
    runs: int = 100,
    *,
    grid: Mapping[str, Any] | Sequence[str] | None = None,
    overrides: Overrides = None,
    seed: int = 0,
    distribution: str = "uniform",
    noise_seed: str | int = "scenario",
    metrics: str = "full",
    band: float = 0.02,
    threads: int | None = None,
    workers: int | None = None,
    dask: str | None = None,
    out: str | Path | None = None,
    force: bool = False,
) -> pd.DataFrame:
    """Many runs of one scenario with drawn parameters and/or a grid of gains, one row each.

    The same runs as ``auvctl sweep`` with the same options (same seed, same rows).

    Parameters
    ----------
    scenario : str, Path or Scenario
        The nominal scenario (a name, a path, or a :class:`~auvctl.scenario.Scenario`).
    controller : str
        A registered controller.
    vary : dict or list of str, optional
        Drawn fields: ``{"vehicle.m": "10%", "initial.x": 0.5}`` (relative with ``%``, else
        absolute in the field's unit) or ``["vehicle.m=10%", "initial.x=0.5"]``.
    runs : int
        Draws per grid point.
    grid : dict or list of str, optional
        Gridded fields: ``{"controllers.hsmc.k": [1, 2, 5]}`` or
        ``["controllers.hsmc.k=1,2,5"]``; several make a cartesian product.
    overrides : dict or list of str, optional
        Changes to the nominal scenario, as for :func:`run`.
    seed : int
        Seed of the generator every draw comes from.
    distribution : {"uniform", "normal"}
        Uniform within +-spread, or normal with spread as one standard deviation.
    noise_seed : "scenario", "random" or int
        The measurement-noise seed of each run (``auvctl sweep --noise-seed``).
    metrics : {"full", "light"}
        All tracking metrics per run, or the final/max/RMS errors only.
    band : float
        Settling band, a fraction.
    threads, workers, dask
        Where the runs execute (``auvctl sweep --threads/--workers/--dask``).
    out : str or Path, optional
        A sweep directory to write (``runs.csv``, ``runs.parquet``, ``summary.json``,
        ``sweep.json``, ``hist.png``). None (default): nothing is written.
    force : bool
        With ``out``: replace the files auvctl writes in an existing directory.

    Returns
    -------
    pandas.DataFrame
        One row per run, the columns of ``runs.csv`` typed (:func:`auvctl.app.export.sweep_frame`):
        ``run``, ``grid_point``, ``draw``, ``seed``, ``noise_seed``, the grid and drawn values,
        ``status``, ``t_end``, ``samples``, ``message``, then the metrics (``x_final``,
        ``x_rms``, ``e3d_rms``, ...). ``attrs["sweep"]`` holds the sweep's status, and its
        directory when ``out`` is given.

    Raises
    ------
    ScenarioError
        Bad input: a malformed ``vary``/``grid``, a nominal scenario the controller cannot run.
    OutputError
        ``out`` exists and is not empty (without ``force``), or cannot be written.

    Examples
    --------
    >>> import auvctl
    >>> df = auvctl.sweep("case1", "hsmc", vary={"vehicle.m": "10%"}, runs=3,
    ...                   grid={"controllers.hsmc.k": [1, 2]}, overrides={"duration": 2.0})
    >>> len(df), df["grid_point"].tolist(), df["controllers.hsmc.k"].tolist()
    (6, [0, 0, 0, 1, 1, 1], [1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
    >>> bool(((df["vehicle.m"] - 18.5).abs() <= 0.1 * 18.5).all())  # +-10 % around Table 2's m
    True
    """
    from auvctl.app.export import sweep_frame
    from auvctl.app.sweep import SweepOptions, files, run_sweep
    from auvctl.app.sweep.plan import Distribution, GridSpec, VarySpec

    loaded = _load(scenario, overrides)
    options = SweepOptions(runs=runs, seed=seed, vary=_specs(vary, False), grid=_specs(grid, True),
                           distribution=cast(Distribution, distribution), noise_seed=noise_seed, metrics=metrics,
                           band=band, threads=threads, workers=workers, dask=dask,
                           out=None if out is None else Path(out), force=force)  # fmt: skip
    if out is None:
        rows = _sweep_in_memory(loaded, controller, options)
        info = {"status": Status.OK.value, "message": "", "sweep_dir": None}
    else:
        outcome = run_sweep(loaded, controller, options)
        rows = outcome.rows
        info = {"status": outcome.status.value, "message": outcome.manifest.get("message", ""),
                "sweep_dir": str(outcome.out_dir)}  # fmt: skip
    grid_specs = [GridSpec.parse(g) for g in options.grid]  # parsed already: these cannot fail now
    vary_specs = [VarySpec.parse(v) for v in options.vary]
    df = sweep_frame(rows, files.row_columns(rows, grid_specs, vary_specs), [g.path for g in grid_specs])
    df.attrs["sweep"] = info
    return df


def _sweep_in_memory(loaded: Loaded, controller: str, options: Any) -> list[dict[str, Any]]:
    """The rows of a sweep without its directory: planned and executed as :func:`run_sweep` does."""
    from auvctl.app.executor import chunk_size, executor
    from auvctl.app.plan import build
    from auvctl.app.sweep import execute_runs
    from auvctl.app.sweep.plan import GridSpec, SweepError, VarySpec, plan_runs, resolve_vary

    if options.metrics not in ("full", "light"):
        raise SweepError(f"metrics must be full or light, got {options.metrics!r}", field="metrics")
    nominal = loaded.scenario.model_dump(mode="json")
    vary = resolve_vary([VarySpec.parse(v) for v in options.vary], nominal)
    grid = [GridSpec.parse(g) for g in options.grid]
    specs = plan_runs(nominal, options.runs, options.seed, vary, grid, options.distribution, options.noise_seed)
    build(loaded.scenario, controller, loaded.file, loaded.text)  # the nominal scenario must run
    with executor(options.workers, options.dask) as ex:
        size = chunk_size(len(specs), ex.workers, options.chunk_size)
        return execute_runs(nominal, controller, specs, ex, size, options.metrics, options.band, options.threads)


__all__ = ["Run", "load_run", "run", "sweep"]

"""One run from Python: :func:`run` (in memory, or into a run directory), :func:`load_run` (a run
directory read back), and the :class:`Run` both return (see :mod:`auvctl.api`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvctl.api.inputs import Overrides, load_scenario
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.vocab import Engine, Status

if TYPE_CHECKING:
    import pandas as pd

    from auvctl.scenario import Scenario
    from auvctl.sim.trajectory import Trajectory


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


def run(
    scenario: str | Path | Scenario,
    controller: str | None = None,
    overrides: Overrides = None,
    out: str | Path | None = None,
    *,
    band: float = DEFAULT_BAND,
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
    controller : str, optional
        A registered controller: ``"hsmc"``, ``"backstepping"``, ``"openloop"``; default: the
        scenario's ``controller`` (``case1``: hsmc), else ``"openloop"``.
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

    loaded = load_scenario(scenario, overrides)
    if out is None:
        result = simulate(loaded, controller, RunOptions(band=band, engine=Engine(engine), keep=Keep.ALL))
    else:
        sinks = SinkOptions(rerun=rerun, mcap=mcap, log_every=log_every)
        options = RunOptions(out=Path(out), force=force, sinks=sinks, band=band, engine=Engine(engine), keep=Keep.ALL)
        result = execute(loaded, controller, options)
    m = result.manifest
    return Run(Status(result.status), str(m.get("message", "")), m.get("metrics"), m, result.trajectory,
               result.run_dir, tuple(result.notices))  # fmt: skip


def load_run(path: str | Path, band: float = DEFAULT_BAND) -> Run:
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


__all__ = ["Run", "load_run", "run"]

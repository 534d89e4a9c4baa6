"""Run directories written earlier, read back: the status from run.json, the samples from run.mcap.

Metrics are **recomputed** from each ``run.mcap`` (``run.json``'s metrics are not trusted: they
may come from another version or another band).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from auvctl.app.manifest import ManifestError, read_manifest
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.report.comparison import Comparison, RunRecord, add_warnings, make_record, unique_labels
from auvctl.vocab import Status

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Trajectory


class CompareError(ValueError):
    """Bad input to a comparison or a report (exit 2)."""

    exit_code = 2


def is_run_dir(path: Path) -> bool:
    """True if ``path`` is a directory holding a ``run.json`` file (nothing read, ``run.mcap`` not looked for)."""
    return Path(path).is_dir() and (Path(path) / "run.json").is_file()


# the (n, 4) arrays of a Trajectory (CHANNELS but the current), NaN where the file lacks one
_FOUR_COLUMNS = ("eta", "nu", "ref", "ref_dot", "ref_ddot", "error", "tau_cmd", "tau_act", "tau_dist", "tau")


def trajectory_from_mcap(data: dict[str, Any]):
    """A :class:`~auvctl.sim.trajectory.Trajectory` from :func:`auvctl.sinks.read_mcap`'s dict.

    Arrays the MCAP does not hold (``ref_dot``, ``ref_ddot``) are NaN; an ``info`` entry of another
    length is dropped. It starts at sample 0, ``t_end`` the last logged time [s]; a status that is
    not a :class:`~auvctl.vocab.Status` word (or missing: a killed run) is ``error``.
    """
    from auvctl.sim.trajectory import Trajectory

    t = np.asarray(data["t"], dtype=float)
    n = t.size

    def arr(name):
        a = data.get(name)
        if a is None:
            return np.full((n, 4), np.nan)
        return np.asarray(a, dtype=float).reshape(n, 4)

    record = data.get("status")
    if isinstance(record, dict):
        status, message = record.get("status"), record.get("message", "")  # missing: error (read_status)
    else:
        status, message = record, data.get("message", "")
    info = data.get("info") or {}
    info = {k: np.asarray(v, dtype=float).reshape(n, -1) for k, v in info.items() if np.size(v) and np.shape(v)[0] == n}
    return Trajectory(
        start=0,
        t=t,
        **{name: arr(name) for name in _FOUR_COLUMNS},
        current=np.asarray(data["current"], dtype=float).reshape(n, 2),
        info=info,
        status=read_status(status),
        t_end=float(t[-1]) if n else 0.0,
        message=str(message or ""),
    )


def read_status(value: Any) -> Status:
    """A status word read from a file as a :class:`Status`; a word that is none (a file without
    its status record: a killed run) is ``error``, as for a manifest of another version: never ``ok``.
    """
    try:
        return Status(str(value))
    except ValueError:
        return Status.ERROR


def read_run_files(run_dir: Path, why: str) -> tuple[dict[str, Any], dict[str, Any], Trajectory]:
    """A run directory's ``run.json``, ``run.mcap``'s data and its samples, read and checked.

    ``why`` says what the samples are needed for when ``run.mcap`` is missing. Raises CompareError
    for no directory, ``run.json`` missing or unreadable, ``run.mcap`` missing, unreadable or
    without samples, or one whose arrays would take more memory than a read may use
    (``$AUVCTL_READ_MAX_MEMORY_MB``, default 4096 MB; docs/logs.md).
    """
    if not run_dir.is_dir():
        raise CompareError(f"{run_dir}: not a directory (expected a run directory with run.json and run.mcap)")
    try:
        manifest = read_manifest(run_dir)
    except ManifestError as exc:
        raise CompareError(str(exc)) from None
    mcap_path = run_dir / "run.mcap"
    if not mcap_path.is_file():
        raise CompareError(f"{run_dir}: no run.mcap ({why}; was the run made with --no-mcap?)")
    from auvctl.sinks import read_mcap
    from auvctl.sinks.mcap.reader import ReadBudgetError

    try:
        data = read_mcap(mcap_path)
    except ReadBudgetError as exc:  # the estimate, the budget and what to change: said as it is
        raise CompareError(str(exc)) from None
    except Exception as exc:
        raise CompareError(f"{mcap_path}: cannot read it ({type(exc).__name__}: {exc})") from None
    traj = trajectory_from_mcap(data)
    if len(traj.t) == 0:
        raise CompareError(f"{mcap_path}: holds no samples")
    traj.info_labels = {k: tuple(v) for k, v in (data.get("info_labels") or {}).items() if k in traj.info}
    return manifest, data, traj


@dataclass
class RecordedRun:
    """A run directory read back: its ``run.json``, its samples from ``run.mcap`` (as logged: every
    ``log_every``-th sample), its comparison record (metrics recomputed), and the file's warnings (``notices``).
    """

    run_dir: Path
    manifest: dict[str, Any]
    trajectory: Trajectory
    record: RunRecord
    notices: list[str] = field(default_factory=list)

    @property
    def metrics(self) -> dict[str, Any] | None:
        """The metrics recomputed from the samples."""
        return self.record.metrics


def read_run(run_dir: Path, band: float = DEFAULT_BAND, why: str = "the samples are read from it") -> RecordedRun:
    """One recorded run: status from run.json, arrays and metrics from run.mcap (CompareError if unreadable).

    Metrics are recomputed as ``auvctl compare`` does (:func:`auvctl.report.comparison.make_record`:
    over the samples before any non-finite one), the record labelled by the controller's name; ``why``
    says what the samples are needed for when run.mcap is missing. When run.mcap was logged every
    N-th step the record's message says so (the metrics are then from the logged samples only).
    """
    run_dir = Path(run_dir)
    manifest, data, traj = read_run_files(run_dir, why)
    sc = manifest.get("scenario") or {}
    ctrl = (manifest.get("controller") or {}).get("name", "?")
    actuated = (manifest.get("split") or {}).get("actuated") or sc.get("actuated") or ()
    status = read_status(manifest.get("status")).value  # a manifest without one: error, never ok
    rec = make_record(ctrl, ctrl, sc.get("name", "?"), status, manifest.get("message", ""),
                      run_dir, traj, band, actuated, sc.get("duration"), "run.mcap", sc or None)  # fmt: skip
    md = data.get("metadata") or {}
    run_md = md.get("run") if isinstance(md, dict) else None  # the MCAP's `run` metadata record
    log_every = run_md.get("log_every") if isinstance(run_md, dict) else None
    if log_every not in (None, 1, "1"):
        rec.message = (
            rec.message + "; " if rec.message else ""
        ) + f"run.mcap logged every {log_every} steps: metrics from the logged samples"
    return RecordedRun(run_dir, manifest, traj, rec, [str(w) for w in data.get("warnings") or ()])


def load_run(run_dir: Path, band: float = DEFAULT_BAND) -> RunRecord:
    """The comparison record of one recorded run (:func:`read_run`)."""
    return read_run(run_dir, band, "metrics are recomputed from it").record


def load_recorded(run_dirs: Sequence[Path], band: float = DEFAULT_BAND) -> Comparison:
    """Recorded runs, metrics recomputed from their run.mcap (see module docstring).

    One record per directory, labelled by controller (made unique when two share one), the
    scenario name taken from the first run, with the comparison's warnings added. CompareError for
    no directory given, or one that :func:`load_run` refuses.
    """
    if not run_dirs:
        raise CompareError("no run directories given")
    records = [load_run(Path(d), band) for d in run_dirs]
    for r, lab in zip(records, unique_labels([r.controller for r in records])):
        r.label = lab
    comp = Comparison(records, band, records[0].scenario_name)
    add_warnings(comp)
    return comp


__all__ = [
    "CompareError",
    "RecordedRun",
    "is_run_dir",
    "load_recorded",
    "load_run",
    "read_run",
    "read_run_files",
    "read_status",
    "trajectory_from_mcap",
]

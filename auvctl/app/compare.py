"""``compare``: several controllers on one scenario, or runs already recorded, side by side.

Two ways in, one result (:class:`~auvctl.report.comparison.Comparison`):

- :func:`run_controllers` runs each controller on the same loaded scenario, each into its own run
  directory ``DIR/<controller>/`` (:func:`auvctl.app.run.execute`), and takes the metrics from the
  in-memory trajectory;
- :func:`auvctl.app.recorded.load_recorded` reads run directories written earlier and recomputes
  the metrics from each ``run.mcap``.

:func:`write_outputs` writes ``compare.json`` (:func:`comparison_json`, with the table of
:mod:`auvctl.report.table`) and the overlay ``compare.rrd``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auvctl.app.compare_options import CompareOptions
from auvctl.app.files import output_dir, release, write_json_atomic
from auvctl.app.manifest import software, utc_iso, utc_stamp
from auvctl.app.plan import build
from auvctl.app.recorded import CompareError
from auvctl.app.run import execute
from auvctl.app.run_options import Keep, RunOptions
from auvctl.app.signals import Interrupted, Signals
from auvctl.report.comparison import Comparison, add_warnings, make_record
from auvctl.report.table import table_data
from auvctl.scenario import ScenarioError
from auvctl.vocab import Status

# Every name a comparison directory may hold besides its runs' directories (what --force removes).
COMPARE_FILES = ("compare.json", "compare.rrd")


def default_controllers(scenario) -> list[str]:
    """The controllers a scenario configures, in the file's order, without ``openloop`` unless it is the only one."""
    names = list(scenario.controllers)
    closed = [n for n in names if n != "openloop"]
    return closed or names


def check_names(names: Sequence[str]) -> list[str]:
    """The ``-c`` names asked for (blanks dropped, order kept; the registry is checked when each run is
    built); CompareError for no name, or a name given more than once.
    """
    names = [n.strip() for n in names if n.strip()]
    if not names:
        raise CompareError("-c: give at least one controller name, e.g. -c backstepping -c hsmc")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CompareError(f"-c: {', '.join(dup)} given more than once")
    return names


def outcome(comp: Comparison) -> tuple[Status, int]:
    """How a comparison ended: its status and exit code.

    ``interrupted`` (130) when a run was interrupted; ``failed`` when no run completed (exit 3
    when every run diverged, else 1); otherwise ``ok``, exit 0, or 1 when a run failed (an
    error is not a result, a divergence is).
    """
    statuses = [r.status for r in comp.runs]
    if comp.interrupted or Status.INTERRUPTED.value in statuses:
        return Status.INTERRUPTED, 130
    if statuses and Status.OK.value not in statuses:
        return Status.FAILED, 3 if all(s == Status.DIVERGED.value for s in statuses) else 1
    return Status.OK, comp.exit_code


def run_controllers(loaded, options: CompareOptions | None = None) -> tuple[Comparison, Path]:
    """Run each controller on ``loaded`` into ``out/<controller>/``; write the overlay and compare.json.

    ``options.controllers`` empty: :func:`default_controllers`; a controller among those
    defaults whose preconditions fail for this scenario is skipped (recorded in ``skipped``,
    with the reason); one named explicitly that cannot run is bad input
    (:class:`ScenarioError`, exit 2), found before anything is written. Raises CompareError for
    no controller to run, one named twice, or no default that can run; OutputError for an
    unusable output directory.
    """
    options = options or CompareOptions()
    sc = loaded.scenario
    explicit = bool(options.controllers)
    names = check_names(options.controllers) if explicit else default_controllers(sc)
    if not names:
        raise CompareError(
            f"scenario `{sc.name}` configures no controllers ([controllers.<name>] tables); "
            "name them with -c, e.g. -c backstepping -c hsmc"
        )
    skipped: list[dict[str, str]] = []
    runnable = []
    for name in names:  # validate all before writing anything
        try:
            build(sc, name, loaded.file, loaded.text)
        except ScenarioError as exc:
            if explicit:
                raise
            skipped.append({"controller": name, "reason": str(exc)})
            continue
        runnable.append(name)
    if not runnable:
        raise CompareError(
            f"none of the controllers of scenario `{sc.name}` can run it: "
            + "; ".join(f"{s['controller']}: {s['reason']}" for s in skipped)
        )
    out_dir = output_dir(options.out, f"compare-{sc.name}-{utc_stamp()}", None, options.force, "comparison",
                         COMPARE_FILES)  # fmt: skip
    records = []
    notices: list[str] = []  # the runs' own (the Python path taken, a log file's warning)
    interrupted = ""
    not_run: list[str] = []
    try:
        # a signal between runs is recorded here (during a run, the run's own handler acts on it):
        # the runs not started are listed as such and compare.json is written
        with Signals() as signals:
            for i, name in enumerate(runnable):
                each = RunOptions(out=out_dir / name, force=options.force, sinks=options.sinks, band=options.band,
                                  engine=options.engine, keep=Keep.ALL)  # fmt: skip
                try:
                    signals.check()
                    res = execute(loaded, name, each)
                except Interrupted as exc:
                    interrupted = f"interrupted by {exc.args[0]}"
                    res = None
                if res is not None:
                    records.append(_record(res, name, sc, options.band))
                    notices += [
                        f"{name}: {n.removeprefix('warning: ').removeprefix('note: ')}" for n in res.notices if n
                    ]
                    if res.status is Status.INTERRUPTED:
                        interrupted = res.manifest["message"]
                if interrupted:
                    not_run = runnable[i + 1 :] if res is not None else runnable[i:]
                    break
            comp = Comparison(records, options.band, sc.name, skipped=skipped, interrupted=interrupted)
            if not_run:
                comp.warnings.append(f"{interrupted}: not run: {', '.join(not_run)}")
            for s in skipped:
                comp.warnings.append(f"skipped {s['controller']}: {s['reason']}")
            comp.warnings.extend(notices)
            add_warnings(comp)
            write_outputs(comp, out_dir, overlay=options.overlay and options.sinks.rerun)  # a 2nd signal is recorded
    finally:
        release(out_dir)
    return comp, out_dir


def _record(res: Any, name: str, sc: Any, band: float) -> Any:
    """The comparison's record of one finished run."""
    m = res.manifest
    return make_record(name, name, sc.name, m["status"], m["message"], res.run_dir, res.trajectory, band,
                       sc.actuated, sc.duration, "memory", m["scenario"])  # fmt: skip


def comparison_json(comp: Comparison, out_dir: Path | None = None, files: dict | None = None) -> dict[str, Any]:
    """The content of ``compare.json``: the runs' summaries, the table, warnings and provenance.

    ``files`` maps a file written beside it to ``{"path": ..., "bytes": ...}``; ``interrupted`` says
    why it stopped early (or null).
    """
    status, code = outcome(comp)
    return {
        "kind": "auvctl.compare",
        "created_utc": utc_iso(),
        "scenario": comp.scenario_name,
        "scenarios": sorted({r.scenario_name for r in comp.runs}),
        "band": comp.band,
        "out_dir": str(out_dir) if out_dir else None,
        "status": status.value,
        "exit_code": code,
        "counts": {st.value: n for st in Status if (n := sum(r.status == st.value for r in comp.runs))},
        "interrupted": comp.interrupted or None,
        "warnings": list(comp.warnings),
        "skipped": list(comp.skipped),
        "runs": [r.summary() for r in comp.runs],
        "table": table_data(comp),
        "files": files or {},
        "software": software(),
    }


def write_outputs(comp: Comparison, out_dir: Path, overlay: bool = True) -> dict[str, Any]:
    """Write ``compare.rrd`` (when ``overlay``) and ``compare.json`` into ``out_dir``; returns its data.

    An overlay that cannot be written for lack of room (an ``OSError``) becomes a warning of
    ``comp`` (in ``compare.json``) rather than an error. The data returned lists ``compare.json``
    itself in ``files`` (the file on disk does not).
    """
    files: dict[str, Any] = {}
    if overlay:
        trajs = [(r.label, r.trajectory) for r in comp.runs if r.trajectory is not None and len(r.trajectory.t)]
        if trajs:
            from auvctl.sinks import write_overlay  # imports rerun: only when an overlay is written

            try:
                write_overlay(out_dir / "compare.rrd", trajs)
                files["compare.rrd"] = {"path": "compare.rrd", "bytes": (out_dir / "compare.rrd").stat().st_size}
            except OSError as exc:  # a full disk: the comparison itself still stands
                comp.warnings.append(f"compare.rrd not written: {exc.strerror or exc}")
    data = comparison_json(comp, out_dir, files)
    write_json_atomic(out_dir / "compare.json", data)
    data["files"]["compare.json"] = {"path": "compare.json"}
    return data


__all__ = [
    "COMPARE_FILES",
    "CompareError",
    "CompareOptions",
    "check_names",
    "comparison_json",
    "default_controllers",
    "outcome",
    "run_controllers",
    "write_outputs",
]

""":func:`run_sweep`: a sweep's runs planned, executed chunk by chunk and written, in a sweep
directory of its own (the package's docstring says which module does what).
"""

from __future__ import annotations

import contextlib
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from auvctl.app.executor import Executor, chunk_size, executor
from auvctl.app.files import disk_full, no_space, output_dir, release
from auvctl.app.libraries import describe
from auvctl.app.manifest import Manifest, software, utc_iso, utc_stamp
from auvctl.app.signals import Interrupted, Signals
from auvctl.app.sweep import files, stats
from auvctl.app.sweep.execute import run_chunk
from auvctl.app.sweep.options import SweepOptions
from auvctl.app.sweep.plan import SweepPlan, SweepRun, plan_sweep
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.safeio import write_new
from auvctl.scenario import Loaded
from auvctl.vocab import EXIT_CODES, Distribution, Status

SWEEP_FILES = ("sweep.json", "runs.csv", "runs.parquet", "summary.json", "hist.png")


@dataclass
class SweepOutcome:
    """A finished sweep: its directory, rows, summary and how it ended.

    ``rows`` (sorted by ``run``) are fewer than ``runs_total`` when the sweep was interrupted or
    failed; ``manifest`` is ``sweep.json``'s content as last written (non-finite floats are ``null``
    in the file only); ``status`` is ``ok`` (every run done, one at least ok), ``failed`` (no run ok),
    ``interrupted`` or ``error`` (a full disk, a failing cluster). ``wall_time_s`` [s] runs from the
    end of planning (a Dask cluster's start-up included) to the files written; ``files`` lists the
    files written into ``out_dir``, ``sweep.json`` last.
    """

    out_dir: Path
    rows: list[dict[str, Any]]
    summary: dict[str, Any]
    manifest: dict[str, Any]
    status: Status
    wall_time_s: float
    runs_total: int
    files: list[str] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """0 when the sweep ran every run and one at least succeeded, 3 when every run diverged,
        1 when none succeeded or the sweep failed, 130 interrupted (``sweep.json``'s ``exit_code``)."""
        return int(self.manifest.get("exit_code", EXIT_CODES[self.status]))


def _chunks(specs: list[SweepRun], size: int) -> list[list[dict[str, Any]]]:
    return [[asdict(s) for s in specs[i : i + size]] for i in range(0, len(specs), size)]


def execute_runs(
    nominal: dict[str, Any],
    controller: str,
    specs: list[SweepRun],
    ex: Executor,
    size: int,
    metrics: str = "full",
    band: float = DEFAULT_BAND,
    threads: int | None = None,
    check: Callable[[], None] | None = None,
    progress: Callable[[int], None] | None = None,
    rows: list[dict[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """Every run of ``specs`` on ``ex``, in chunks of ``size``; rows sorted by run index.

    ``rows`` (a list of the caller's) receives the rows as chunks complete, so a caller whose
    ``check`` raised (an interrupt) still holds every finished chunk. What ``check`` (called between
    chunks) raises cancels the chunks not yet done and propagates; ``progress`` is called with the
    number of runs of each chunk as it completes. A Dask task uses one thread whatever ``threads`` is.
    """
    rows = [] if rows is None else rows
    chunks = _chunks(specs, size)
    fn = partial(run_chunk, metrics=metrics, band=band, threads=threads if ex.client is None else 1)
    for i, chunk_rows in ex.results(fn, chunks, (nominal, controller), check):
        rows.extend(chunk_rows)
        if progress:
            progress(len(chunks[i]))
    rows.sort(key=lambda r: r["run"])
    return rows


def run_sweep(
    loaded: Loaded,
    controller: str | None,
    options: SweepOptions,
    progress: Callable[[int], None] | None = None,
    plan: SweepPlan | None = None,
) -> SweepOutcome:
    """Plan, run and summarise a sweep (see the module docstring); ``plan``: one planned already.

    The outcome is returned also when the sweep was interrupted or failed while running (its
    ``status`` says so); the files hold every chunk finished. Bad input or an unusable output
    directory raises ScenarioError or OutputError: exit 2, nothing written.
    """
    plan = plan or plan_sweep(loaded, controller, options)
    controller, nominal, vary, grid, specs = plan.controller, plan.nominal, plan.vary, plan.grid, plan.runs
    name = loaded.scenario.name
    t0 = time.perf_counter()
    with executor(options.workers, options.dask) as ex:
        out_dir = output_dir(options.out, f"sweep-{name}-{controller}-{utc_stamp()}", options.root, options.force,
                             "sweep", SWEEP_FILES)  # fmt: skip
        size = chunk_size(len(specs), ex.workers, options.chunk_size)
        manifest = Manifest(out_dir / "sweep.json", {
            "kind": "sweep",
            "status": Status.RUNNING.value,
            "message": "",
            "command": sys.argv,
            "scenario": name,
            "scenario_file": str(loaded.file) if loaded.file else None,
            "overrides": list(loaded.overrides),
            "controller": controller,
            "runs_per_grid_point": options.runs,
            "runs_total": len(specs),
            "runs_done": 0,
            "seed": options.seed,
            "distribution": Distribution(options.distribution).value,
            "noise_seed": options.noise_seed,
            "vary": [{"spec": v.text(), "path": v.path, "spread": v.spread, "relative": v.relative,
                      "nominal": v.nominal, "half_width": v.half_width} for v in vary],
            "grid": [{"spec": g.text(), "path": g.path, "values": list(g.values)} for g in grid],
            "model": plan.model.value,
            "metrics": options.metrics,
            "band": options.band,
            "chunk_size": size,
            "executor": ex.info,
            "nominal_scenario": nominal,
            "software": software(*(("dask", "distributed") if ex.info.get("executor") == "dask" else ())),
            "warnings": list(plan.warnings),
            "started_utc": utc_iso(),
        })  # fmt: skip
        try:  # a disk already full: nothing can hold a status, the command's error says it
            manifest.data = files.json_safe(manifest.data)
            manifest.write()
            manifest.reserve()
        except BaseException:
            release(out_dir)
            raise
        rows: list[dict[str, Any]] = []
        status, message = Status.ERROR, ""
        # signals are recorded from here to the manifest's last write: one that lands while the
        # files are being finished cannot leave them (or the manifest) half written
        with Signals() as signals:
            try:
                execute_runs(plan.runs_doc, controller, specs, ex, size, options.metrics, options.band,
                             options.threads, signals.check, progress, rows)  # fmt: skip
                status = Status.OK
            except Interrupted as exc:
                status, message = Status.INTERRUPTED, f"interrupted by {exc.args[0]} after {len(rows)} runs"
            except BaseException as exc:
                status = Status.ERROR
                if disk_full(exc):
                    message = no_space(exc, out_dir)  # type: ignore[arg-type]
                else:
                    message = describe(exc)  # one paragraph, its library named
                    manifest.data["traceback"] = traceback.format_exc()[-4000:]
            finally:
                try:
                    outcome = _finish(out_dir, manifest, rows, plan, options, name, status, message, t0)
                finally:
                    release(out_dir)  # whatever happened in _finish: no lock left behind
    return outcome


def _finish(
    out_dir: Path,
    manifest: Manifest,
    rows: list[dict[str, Any]],
    plan: SweepPlan,
    options: SweepOptions,
    name: str,
    status: Status,
    message: str,
    t0: float,
) -> SweepOutcome:
    """Write the sweep's files (none after one a full disk cut short) and finish sweep.json."""
    grid, vary = plan.grid, plan.vary
    rows.sort(key=lambda r: r["run"])
    summary = stats.summarize(rows, grid, vary)
    counts = {s: sum(1 for r in rows if r["status"] == s) for s in stats.STATUSES}
    code = EXIT_CODES[status]
    if status is Status.OK:
        status, code, message = _judge(counts, len(rows))
    writers: list[tuple[str, Callable[[Path], None]]] = [
        ("runs.csv", lambda p: files.write_csv(p, rows, grid, vary)),
        ("runs.parquet", lambda p: files.write_parquet(p, rows, grid, vary)),
        ("summary.json", lambda p: write_new(p, files.dumps(summary) + "\n")),
    ]
    if options.plot and rows:
        title = f"{name} x {plan.controller}: final |error|, {len(rows)} runs"
        writers.append(("hist.png", lambda p: files.plot(p, rows, title)))
    written = []
    for file_name, write in writers:
        try:
            write(out_dir / file_name)
            written.append(file_name)
        except OSError as exc:
            if not disk_full(exc):
                raise
            with contextlib.suppress(OSError):  # a file cut short: not one to read
                (out_dir / file_name).unlink()
            if status is not Status.ERROR:
                status, code = Status.ERROR, EXIT_CODES[Status.ERROR]
                message = no_space(exc, out_dir / file_name)
            break  # the disk is full: the files after it cannot be written either
    wall = time.perf_counter() - t0
    written.append("sweep.json")  # written last, below
    manifest.finish(
        status=status.value,
        message=message,
        exit_code=code,
        runs_done=len(rows),
        counts=counts,
        finished_utc=utc_iso(),
        wall_time_s=round(wall, 4),
        files=list(written),
    )
    return SweepOutcome(out_dir, rows, summary, manifest.data, status, wall, len(plan.runs), written)


def _judge(counts: dict[str, int], n: int) -> tuple[Status, int, str]:
    """A sweep that ran every run: ``ok`` when one at least succeeded (the failures counted),
    else ``failed``, exit 3 when every run diverged, 1 otherwise."""
    failures = {s: k for s, k in counts.items() if s != Status.OK.value and k}
    said = ", ".join(f"{k} {s}" for s, k in failures.items())
    if counts.get(Status.OK.value, 0) == 0 and n:
        all_diverged = counts.get(Status.DIVERGED.value, 0) == n
        return Status.FAILED, 3 if all_diverged else 1, f"no run succeeded ({said})"
    if failures:
        return Status.OK, 0, f"{n - sum(failures.values())} of {n} runs ok; {said}"
    return Status.OK, 0, ""


__all__ = ["SWEEP_FILES", "SweepOptions", "SweepOutcome", "SweepPlan", "execute_runs", "plan_sweep", "run_sweep"]

"""One run, from a scenario to a run directory: plan, simulate, log, measure, record.

:func:`execute` checks everything that can be checked before writing anything (the scenario,
the gains, the controller's preconditions, the law's compilation, the run's memory and disk
against the budget): bad input is a :class:`~auvctl.scenario.ScenarioError` (exit 2) and no
directory is made. Then it claims a run directory of its own, writes ``run.json`` with status
``running``, streams the run block by block into the sinks, and ends with the manifest's
final write, whatever happened:

==============  ==========  =====================================================================
status          exit code   when
==============  ==========  =====================================================================
``ok``          0           the run reached its horizon and every file was written
``diverged``    3           the state or the command left the limits, at any sample (t = 0 too)
``interrupted`` 130         SIGINT or SIGTERM (acted on between blocks: the files hold every sample
                            computed)
``error``       1           anything else (a law that raised, a full disk, a failing sink, a
                            failing metric, MemoryError...): ``traceback.txt``, or the traceback in
                            the manifest when no file can be written
==============  ==========  =====================================================================

The manifest's first write reserves room for the last one, so even on a full disk the final
status is recorded (in place, when the atomic rename has no room).

Why the failure handling stays in this module: it is the one place where a run's failure modes
meet (budget, claimed directory, sinks, signals, metrics, the manifest's two writes); each ``try``
here guards the next step's files, and reading them in one file is what shows that every path
ends in a truthful manifest. The helpers they call live beside it: what a run holds in memory and
how it ended (:mod:`auvctl.app.run_kept`), its metrics (:mod:`auvctl.app.run_metrics`), and what
its directory records, from ``run.json``'s first write to its last (:mod:`auvctl.app.run_manifest`).
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvctl.app import budget
from auvctl.app.files import (
    NoSpace,
    OutputError,
    disk_full,
    is_disk_full,
    no_space,
    output_dir,
    release,
)
from auvctl.app.libraries import describe
from auvctl.app.manifest import Manifest, utc_iso, utc_stamp
from auvctl.app.plan import Plan, build, resolve_controller
from auvctl.app.run_kept import Kept, Outcome, kept_diagnostics
from auvctl.app.run_manifest import (
    RUN_FILES,
    discard,
    disk_estimate,
    finish,
    initial_manifest,
    model_facts,
    run_estimate,
    sink_meta,
)
from auvctl.app.run_metrics import RunMetrics, compute_metrics
from auvctl.app.run_options import Keep, RunOptions
from auvctl.app.signals import Interrupted, Signals
from auvctl.scenario import Loaded, ScenarioError
from auvctl.sim.trajectory import Trajectory
from auvctl.sinks.options import SinkOptions, make_sinks, prestart
from auvctl.vocab import EXIT_CODES, Engine, Status


@dataclass
class RunResult:
    """A finished run: its directory (None in memory), ``run.json``'s content as last written, its
    samples, its status and the lines for the user (the engine's notice, the files' ``warning:``s).
    With :attr:`Keep.METRICS` the trajectory has ``t`` and the diagnostics the controller's
    metrics read, no other column (the metrics were fed block by block); None when nothing was kept."""

    run_dir: Path | None
    manifest: dict[str, Any]
    trajectory: Trajectory | None
    status: Status
    notices: list[str] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """The process exit code for this run (see the module docstring)."""
        return EXIT_CODES[self.status]


def make_simulation(engine: Engine | str, plan: Plan) -> Any:
    """The simulation of ``plan`` on ``engine`` (``auto``, ``compiled``, ``python``), nothing computed
    yet; an unknown engine or a law that cannot run on it is a ScenarioError (``--engine``, exit 2)."""
    from auvctl.sim import Simulation
    from auvctl.sim.compiled import LawError

    try:
        engine = Engine(engine)
    except ValueError:
        allowed = ", ".join(e.value for e in Engine)
        raise ScenarioError(f"unknown engine {engine!r}; allowed: {allowed}", field="--engine") from None
    try:
        return Simulation(plan.spec, engine)
    except LawError as exc:
        raise ScenarioError(str(exc), field="--engine") from None


def prepare(loaded: Loaded, controller_name: str, options: RunOptions) -> tuple[Plan, Any]:
    """Everything that can fail before a run writes, as a ScenarioError: the plan (scenario, gains,
    the controller's preconditions), the law on ``options.engine``, the memory and disk budget
    (``limits.max_memory_mb``/``max_disk_mb``, the log files of ``options.sinks`` included)."""
    plan = build(loaded.scenario, controller_name, loaded.file, loaded.text)
    sim = make_simulation(options.engine, plan)
    lim = loaded.scenario.limits
    problems = budget.check(run_estimate(plan, sim, options), lim.max_memory_mb, lim.max_disk_mb)
    if problems:
        raise ScenarioError("; ".join(problems), file=loaded.file, field="limits")
    return plan, sim


def execute(loaded: Loaded, controller_name: str | None = None, options: RunOptions | None = None) -> RunResult:
    """Run one scenario with one controller (default: the scenario's) into a run directory (see the
    module docstring): a RunResult whatever its status; bad input or an unusable output directory
    raise ScenarioError or OutputError (exit 2) before anything is written."""
    options = options or RunOptions()
    t0 = time.perf_counter()
    worker = prestart(options.sinks)  # the Rerun worker imports rerun while numba starts here
    try:
        controller_name = resolve_controller(loaded.scenario, controller_name, loaded.file, loaded.text)
        plan, sim = prepare(loaded, controller_name, options)
        sc = plan.scenario
        where = options.out if options.out is not None else (options.root or Path.cwd() / "logs")
        need, by_file = disk_estimate(plan, sim, options)
        NoSpace.check(where, need, f"the run's files ({by_file}, run.json)")
        run_dir = output_dir(options.out, f"{sc.name}-{controller_name}-{utc_stamp()}", options.root,
                             options.force, "run", RUN_FILES)  # fmt: skip
    except BaseException:
        if worker is not None:
            worker.close("invalid", "the run did not start")
        raise
    manifest = Manifest(run_dir / "run.json", initial_manifest(loaded, plan, sim, run_dir.name))
    try:  # nothing written yet can hold a status: a disk already full is an error of the command
        manifest.write()
        manifest.reserve()
    except BaseException:
        if worker is not None:
            worker.close("invalid", "the run did not start")
        discard(manifest.path)
        release(run_dir)
        raise
    out = Outcome(kept=_kept(plan, options))
    notices = [sim.notice] if sim.notice else []
    try:
        with Signals() as signals:
            sinks: list[Any] = []
            try:
                sinks = make_sinks(run_dir, options.sinks, worker)
                meta = sink_meta(manifest.data, plan, sim)
                for s in sinks:
                    s.open(meta)
                signals.check()
                for blk in sim.blocks(reuse=options.keep is not Keep.ALL):  # sinks and kept arrays copy
                    for s in sinks:
                        s.write(blk)
                    out.kept.add(blk)
                    signals.check()
                out.status, out.message = sim.status, sim.message
            except Interrupted as exc:
                out.status = Status.INTERRUPTED
                out.message = f"interrupted by {exc.args[0]} at t = {sim.t_end:.6g} s"
            except KeyboardInterrupt:
                out.status, out.message = Status.INTERRUPTED, f"interrupted by SIGINT at t = {sim.t_end:.6g} s"
            except BaseException as exc:
                out.status = Status.ERROR
                if disk_full(exc):  # not a bug: no traceback, the files' last time is said by finish()
                    out.message = no_space(exc, run_dir)  # type: ignore[arg-type]
                    out.disk_full = True
                else:
                    out.message = f"{describe(exc)} (at t = {sim.t_now:.6g} s)"  # one paragraph, its library named
                    out.traceback = traceback.format_exc()
            finally:
                _close_sinks(sinks, sim, out)
                out.cap_to_files()
                traj, metrics = _measure(out, plan, sim, options.band, out.kept.t_last)
                finish(manifest, run_dir, out, metrics, time.perf_counter() - t0)
    finally:
        release(run_dir)
    notices += [f"warning: {w}" for w in out.sink_warnings]
    return RunResult(run_dir, manifest.data, traj, out.status, notices)


def simulate(loaded: Loaded, controller_name: str | None = None, options: RunOptions | None = None) -> RunResult:
    """One run in memory, without a run directory or log files (the Python API's ``out=None``).

    The same checks as :func:`execute` (:func:`prepare`, ScenarioError before anything runs), the
    same manifest (never written: ``run_dir`` None, ``files`` empty) and metrics; a law that raises
    gives status ``error`` with the traceback in the manifest, SIGINT or SIGTERM ``interrupted``
    (acted on between blocks), both with every sample computed. Of ``options``, only ``band``,
    ``engine`` and ``keep`` are used."""
    options = options or RunOptions()
    options = RunOptions(band=options.band, engine=options.engine, keep=options.keep, sinks=SinkOptions(False, False))
    t0 = time.perf_counter()
    controller_name = resolve_controller(loaded.scenario, controller_name, loaded.file, loaded.text)
    plan, sim = prepare(loaded, controller_name, options)
    manifest = initial_manifest(loaded, plan, sim, f"{plan.scenario.name}-{controller_name}-{utc_stamp()}")
    out = Outcome(kept=_kept(plan, options))
    with Signals() as signals:
        try:
            for blk in sim.blocks():
                out.kept.add(blk)
                signals.check()
            out.status, out.message = sim.status, sim.message
        except KeyboardInterrupt as exc:  # Interrupted (SIGINT, SIGTERM) is one
            name = exc.args[0] if isinstance(exc, Interrupted) else "SIGINT"
            out.status, out.message = Status.INTERRUPTED, f"interrupted by {name} at t = {sim.t_end:.6g} s"
        except Exception as exc:
            out.status, out.message = Status.ERROR, f"{describe(exc)} (at t = {sim.t_now:.6g} s)"
            out.traceback = traceback.format_exc()
    _close_sinks([], sim, out)  # the samples of an unfinished block
    traj, metrics = _measure(out, plan, sim, options.band, sim.t_end)
    if out.traceback:
        manifest["traceback"] = out.traceback[-4000:]
    manifest.update(
        status=out.status.value,
        message=out.message,
        exit_code=EXIT_CODES[out.status],
        samples=0 if traj is None else len(traj.t),
        t_end=0.0 if traj is None else float(traj.t[-1]),
        metrics=metrics,
        finished_utc=utc_iso(),
        wall_time_s=round(time.perf_counter() - t0, 4),
    )
    return RunResult(None, manifest, traj, out.status, [sim.notice] if sim.notice else [])


def _kept(plan: Plan, options: RunOptions) -> Kept:
    """What the run holds as it goes: its metrics, fed block by block, and what ``options.keep`` keeps."""
    return Kept(plan.spec.samples, options.keep, kept_diagnostics(plan), RunMetrics(plan, options.band))


def _measure(
    out: Outcome, plan: Plan, sim: Any, band: float, t_end: float
) -> tuple[Trajectory | None, dict[str, Any] | None]:
    """The samples kept as one trajectory, and its metrics: a metric that fails makes the run an ``error``."""
    kept = out.kept
    if not len(kept):
        return None, None
    traj = kept.trajectory(
        status=out.status, t_end=t_end, message=out.message, info_labels=sim.info_labels, parts=sim.spec.part_list
    )
    if kept.stream is None and kept.keep is Keep.METRICS:  # cut to what a full disk let the files hold
        out.message += "; no metrics: the run computed samples its files do not hold"
        return traj, None
    try:
        if kept.stream_error is not None:
            raise kept.stream_error
        return traj, compute_metrics(traj, plan, band, kept.stream)
    except Exception as exc:  # the run's samples stand, its status says the metrics failed
        out.status, out.message = Status.ERROR, f"computing the metrics failed: {describe(exc)}"
        out.traceback += traceback.format_exc()
        return traj, None


def _close_sinks(sinks: list[Any], sim: Any, out: Outcome) -> None:
    """Hand the sinks the samples of an unfinished block, then close each (always, each once)."""
    if sim.partial is not None and len(sim.partial) and out.status is not Status.OK:
        try:
            for s in sinks:
                s.write(sim.partial)
            out.kept.add(sim.partial)
        except Exception as exc:
            out.sink_errors.append(f"while writing the last samples: {exc!r}")
    for s in sinks:
        try:
            s.close(out.status, out.message)
        except Exception as exc:
            out.sink_errors.append(f"{type(s).__name__}: {exc}")
            out.disk_full = out.disk_full or is_disk_full(exc)
        out.sink_warnings.extend(w for w in getattr(s, "warnings", ()) if w not in out.sink_warnings)
        if hasattr(s, "t_on_disk"):  # the MCAP file: what it surely holds, after its close
            out.t_on_disk, out.capped = s.t_on_disk, True
    if out.sink_errors and out.status is Status.OK:
        out.status = Status.ERROR
        out.message = "a log file could not be finalised: " + "; ".join(out.sink_errors)
        if out.disk_full:
            out.message = f"no space left on device: a log file could not be finalised ({'; '.join(out.sink_errors)})"


__all__ = [
    "RUN_FILES",
    "Keep",
    "OutputError",
    "RunOptions",
    "RunResult",
    "SinkOptions",
    "compute_metrics",
    "execute",
    "kept_diagnostics",
    "make_simulation",
    "model_facts",
    "prepare",
    "simulate",
]

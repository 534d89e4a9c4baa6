"""One run, wired: scenario -> model + controller -> simulation -> sinks, metrics, manifest.

:func:`build` makes the model and the controller (and fails before anything is written if the
scenario or the controller's preconditions are wrong). :func:`execute` runs it into a run
directory and always leaves a truthful ``run.json`` and valid log files, whatever happens:
normal end, divergence, an exception, SIGINT or SIGTERM.
"""

from __future__ import annotations

import contextlib
import signal
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvctl.app.plan import Plan, build
from auvctl.manifest import EXIT_CODES, make_run_dir, software, utc_iso, utc_stamp, write_json_atomic
from auvctl.scenario import Loaded, ScenarioError
from auvctl.sim import Simulation, Trajectory
from auvctl.sim.compiled import LawError
from auvctl.vocab import Engine


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM during a run."""


def model_facts(plan: Plan) -> dict[str, Any]:
    """What the manifest records of the model: M as used, and whether it is symmetric."""
    M = plan.vehicle.M
    asym = plan.vehicle.asymmetry
    facts: dict[str, Any] = {
        "M": M.tolist(),
        "M_symmetric": asym == 0.0,
        "M_asymmetry": asym,
        "M_condition_number": float(np.linalg.cond(M)),
    }
    if asym:
        facts["note"] = (
            f"M of Eq. (3) as printed is not symmetric (max |M - M^T| = {asym:.3g}); it is used as "
            "printed, not symmetrised (reading note, section 3)"
        )
    return facts


@dataclass
class SinkOptions:
    rerun: bool = True
    mcap: bool = True
    log_every: int = 1
    live: bool = False


@dataclass
class RunResult:
    run_dir: Path
    manifest: dict[str, Any]
    trajectory: Trajectory | None
    exit_code: int
    sink_errors: list[str] = field(default_factory=list)


class _Signals:
    """SIGINT and SIGTERM are recorded, never raised where they land: :meth:`check`, called
    between blocks (after their samples are written), raises :class:`Interrupted`. So no log
    file is ever cut mid-record and no law is interrupted inside compiled code."""

    def __init__(self):
        self.pending: str | None = None
        self._old = {}

    def _handler(self, signum, frame):
        self.pending = self.pending or signal.Signals(signum).name

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(ValueError):  # not the main thread: leave the handlers alone
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, h in self._old.items():
            signal.signal(sig, h)
        return False

    def check(self) -> None:
        """Raise :class:`Interrupted` if a signal came."""
        if self.pending:
            raise Interrupted(self.pending)


def _make_sinks(run_dir: Path, opts: SinkOptions) -> list[Any]:
    sinks = []
    if opts.rerun:
        from auvctl.sinks.rerun_sink import RerunSink

        sinks.append(RerunSink(run_dir / "run.rrd", log_every=opts.log_every, live=opts.live))
    if opts.mcap:
        from auvctl.sinks.mcap_sink import McapSink

        sinks.append(McapSink(run_dir / "run.mcap", log_every=opts.log_every))
    return sinks


def make_simulation(engine: Engine | str, plan: Plan) -> Simulation:
    """The simulation of ``plan`` with its law where ``engine`` says (compiled, or loaded from
    numba's cache, before anything is written); a law that cannot run so is bad input (exit 2)."""
    try:
        engine = Engine(engine)
    except ValueError:
        allowed = ", ".join(e.value for e in Engine)
        raise ScenarioError(f"unknown engine {engine!r}; allowed: {allowed}", field="--engine") from None
    try:
        return Simulation(plan.spec, engine)
    except LawError as exc:
        raise ScenarioError(str(exc), field="--engine") from None


def execute(
    loaded: Loaded,
    controller_name: str,
    out: Path | None = None,
    force: bool = False,
    sinks: SinkOptions | None = None,
    metrics_band: float = 0.02,
    engine: Engine | str = Engine.AUTO,
) -> RunResult:
    """Run one scenario with one controller into a run directory (see module docstring)."""
    sc = loaded.scenario
    plan = build(sc, controller_name, loaded.file, loaded.text)
    sim = make_simulation(engine, plan)
    if sim.notice:
        import sys

        print(sim.notice, file=sys.stderr)
    opts = sinks or SinkOptions()
    run_id = f"{sc.name}-{controller_name}-{utc_stamp()}"
    run_dir = make_run_dir(out, run_id, force=force)
    run_id = run_dir.name
    manifest: dict[str, Any] = {
        "run_id": run_id,
        "status": "running",
        "message": "",
        "exit_code": None,
        "scenario_file": str(loaded.file) if loaded.file else None,
        "overrides": list(loaded.overrides),
        "scenario": {**sc.model_dump(mode="json"), "controllers": plan.gains},
        "controller": {"name": controller_name, "params": plan.controller.params.model_dump(mode="json")},
        "split": {"actuated": list(plan.split.actuated), "unactuated": list(plan.split.unactuated)},
        "model": model_facts(plan),
        "engine": sim.engine.value,
        "steps_planned": sc.steps,
        "samples": 0,
        "t_end": 0.0,
        "metrics": {},
        "files": {},
        "software": software(),
        "started_utc": utc_iso(),
        "finished_utc": None,
        "wall_time_s": None,
    }
    manifest_path = run_dir / "run.json"
    write_json_atomic(manifest_path, manifest)

    sink_list: list[Any] = []
    sink_errors: list[str] = []
    blocks = []
    status, message = "error", ""
    t0 = time.perf_counter()
    signals = _Signals()

    def deliver(blk):
        """Hand one block to every sink (a signal is acted on once it is written)."""
        for s in sink_list:
            s.write(blk)
        blocks.append(blk)

    with signals:
        try:
            sink_list = _make_sinks(run_dir, opts)
            if sink_list:
                from auvctl.sinks.base import RunMeta

                meta = RunMeta(
                    run_id=run_id,
                    scenario_name=sc.name,
                    controller=controller_name,
                    dt=sc.dt,
                    actuated=tuple(plan.split.actuated),
                    scenario=manifest["scenario"],
                    software=manifest["software"],
                    info_labels=sim.info_labels,
                )
                for s in sink_list:
                    s.open(meta)
            signals.check()
            for blk in sim.blocks():
                deliver(blk)
                signals.check()
            status, message = sim.status, sim.message
        except Interrupted as exc:
            status, message = (
                "interrupted",
                f"interrupted by {exc.args[0] if exc.args else 'SIGINT'} at t = {sim.t_end:.6g} s",
            )
        except KeyboardInterrupt:
            status, message = "interrupted", f"interrupted by SIGINT at t = {sim.t_end:.6g} s"
        except Exception as exc:
            status = "error"
            message = f"{type(exc).__name__}: {exc} (at t = {sim.t_now:.6g} s; traceback in traceback.txt)"
            (run_dir / "traceback.txt").write_text(traceback.format_exc(), encoding="utf-8")
        finally:
            # Finalising: a signal now is recorded and dropped (the run has ended; its status is known).
            if sim.partial is not None and len(sim.partial) and status != "ok":
                try:  # the samples simulated before the interruption or the error
                    deliver(sim.partial)
                except Exception as exc:
                    sink_errors.append(f"while writing the last samples: {exc!r}")
            for s in sink_list:
                try:
                    s.close(status, message)
                except Exception as exc:
                    sink_errors.append(f"{type(s).__name__}: {exc}")
            if sink_errors and status == "ok":
                status, message = "error", "a log file could not be finalised: " + "; ".join(sink_errors)
            traj, status = _finalise(
                manifest,
                manifest_path,
                run_dir,
                blocks,
                plan,
                sim,
                status,
                message,
                time.perf_counter() - t0,
                metrics_band,
                sink_errors,
            )
    return RunResult(run_dir, manifest, traj, EXIT_CODES[status], sink_errors)


def _finalise(manifest, manifest_path, run_dir, blocks, plan, sim, status, message, wall, band, sink_errors):
    """Metrics over the recorded samples, the files, the end status: the manifest's last write."""
    samples = sum(len(b) for b in blocks)  # what the log files hold
    t_last = float(blocks[-1].t[-1]) if blocks else 0.0
    traj = None
    if blocks:
        traj = Trajectory.concat(blocks, status=status, t_end=t_last, message=message, info_labels=sim.info_labels)
        try:
            manifest["metrics"] = compute_metrics(traj, plan, band)
        except Exception as exc:
            status, message = (
                "error",
                f"computing the metrics failed: {type(exc).__name__}: {exc} (traceback in traceback.txt)",
            )
            with open(run_dir / "traceback.txt", "a", encoding="utf-8") as fh:
                fh.write(traceback.format_exc())
    files = {}
    for name in ("run.rrd", "run.mcap", "traceback.txt"):
        p = run_dir / name
        if p.exists():
            files[name] = {"path": name, "bytes": p.stat().st_size}
    manifest.update(
        status=status,
        message=message,
        exit_code=EXIT_CODES[status],
        samples=samples,
        t_end=t_last,
        files=files,
        finished_utc=utc_iso(),
        wall_time_s=round(wall, 4),
    )
    if sink_errors:
        manifest["sink_errors"] = sink_errors
    write_json_atomic(manifest_path, manifest)
    return traj, status


def compute_metrics(traj: Trajectory, plan: Plan, band: float) -> dict[str, Any]:
    """run.json's ``metrics``: the tracking metrics of docs/metrics.md over the samples recorded."""
    from auvctl.metrics import tracking_metrics

    return tracking_metrics(traj, band=band, actuated=plan.split.actuated)

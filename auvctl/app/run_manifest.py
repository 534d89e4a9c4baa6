"""A run directory's record of its run: the files it may hold and the room they take, ``run.json``'s
first content (the scenario, the plan's facts, the software), what the log files record before the
first sample, and ``run.json``'s last write (metrics, files, end status: :func:`finish`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from auvctl.app import budget
from auvctl.app.manifest import RESERVE, Manifest, software, utc_iso
from auvctl.app.plan import Plan
from auvctl.app.run_kept import Outcome, kept_diagnostics
from auvctl.app.run_options import Keep, RunOptions
from auvctl.app.vehicles import vehicle_facts
from auvctl.scenario import Loaded
from auvctl.sim.trajectory import COLUMNS
from auvctl.vocab import EXIT_CODES, Status

# Every name a run directory may hold (what --force removes: no file of an earlier run survives).
RUN_FILES = ("run.json", "run.rrd", "run.mcap", "traceback.txt")


def run_estimate(plan: Plan, sim: Any, options: RunOptions) -> budget.Estimate:
    """What the run will hold in memory and write (:func:`~auvctl.app.budget.estimate`), from its
    samples, its diagnostics' and guidance's rows, its block size, its log files and what it keeps."""
    from auvctl.guidance import record_rows

    width = sim.spec.controller.info_width() + record_rows(plan.spec.mission)  # the law's and the guidance's rows
    if options.keep is Keep.ALL:  # every array, every diagnostic, the parts' two
        kept = sum(len(cols) for cols in COLUMNS.values())
        kept += sum(len(v) for v in sim.info_labels.values()) + 2 * len(sim.spec.part_list)
    else:  # the diagnostics the controller's own figures read
        kept = sum(len(sim.info_labels[name]) for name in kept_diagnostics(plan) if name in sim.info_labels)
    return budget.estimate(plan.spec.samples, width, sim.block_size, options.sinks.files(), kept)


def disk_estimate(plan: Plan, sim: Any, options: RunOptions) -> tuple[int, str]:
    """Bytes a run's directory will take: its log files (:func:`~auvctl.app.budget.estimate`) and
    its manifest with the room it reserves; and the files' shares, ``run.mcap 1.2 MB, run.rrd 3.4 MB``."""
    est = run_estimate(plan, sim, options)
    by_file = ", ".join(f"run.{name} {n / 2**20:,.1f} MB" for name, n in est.disk_by_file.items())
    return est.disk + 2 * RESERVE, by_file


def model_facts(plan: Plan) -> dict[str, Any]:
    """What the manifest records of the model: ``M`` (the 4 x 4 inertia matrix of Eq. (3), rigid body
    and added mass), ``M_symmetric``, ``M_asymmetry`` (max |M - M^T|), ``M_condition_number``
    (2-norm) and, when M is not symmetric, a ``note`` saying it is used as printed."""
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
            "printed, not symmetrised (docs/reading.md)"
        )
    return facts


def controller_facts(plan: Plan) -> dict[str, Any]:
    """The manifest's ``controller``: its name, parameters and, when the law records one, its design."""
    facts: dict[str, Any] = {"name": plan.controller_name, "params": plan.controller.params.model_dump(mode="json")}
    design = plan.controller.design()
    if design is not None:
        facts["design"] = design  # e.g. the LQR's A, B, Q, R and K, so anyone can recompute K
    return facts


def initial_manifest(loaded: Loaded, plan: Plan, sim: Any, run_id: str) -> dict[str, Any]:
    """``run.json``'s first content (status ``running``): the scenario, the plan's facts, the software."""
    sc = plan.scenario
    return {
        "run_id": run_id,
        "status": Status.RUNNING.value,
        "message": "",
        "exit_code": None,
        "scenario_file": str(loaded.file) if loaded.file else None,
        "overrides": list(loaded.overrides),
        "scenario": {**sc.model_dump(mode="json"), "controllers": plan.gains},
        "controller": controller_facts(plan),
        "split": {"actuated": list(plan.split.actuated), "unactuated": list(plan.split.unactuated)},
        "model": model_facts(plan),
        "vehicle": vehicle_facts(plan.vehicle, plan.spec.parts, sc.vehicle.name, sc.vehicle.reference),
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


def frame_points(plan: Plan, samples: int = 200) -> tuple[tuple[float, float, float], ...]:
    """The reference path (``samples`` points over the horizon) and the initial position: what
    the log files' 3D views are framed on before the first sample."""
    sc = plan.scenario
    t = np.linspace(0.0, sc.duration, samples)
    ref = np.column_stack([np.broadcast_to(sc.reference_signal(a).evaluate(t), t.shape) for a in ("x", "y", "z")])
    pts = np.vstack([ref, [[sc.initial.x, sc.initial.y, sc.initial.z]]])
    return tuple((float(p[0]), float(p[1]), float(p[2])) for p in pts)


def sink_meta(manifest: dict[str, Any], plan: Plan, sim: Any) -> Any:
    """What the log files record of the run before its first sample (:class:`~auvctl.sinks.base.RunMeta`)."""
    from auvctl.sinks.base import RunMeta

    return RunMeta(
        run_id=manifest["run_id"],
        scenario_name=plan.scenario.name,
        controller=plan.controller_name,
        dt=plan.scenario.dt,
        actuated=tuple(plan.split.actuated),
        scenario=manifest["scenario"],
        software=manifest["software"],
        info_labels=sim.info_labels,
        frame_points=frame_points(plan),
    )


def discard(path: Path) -> None:
    """Remove a manifest cut short by a full disk (a partial file would read as no manifest at all)."""
    import contextlib

    with contextlib.suppress(OSError):
        path.unlink()


def finish(manifest: Manifest, run_dir: Path, out: Outcome, metrics: dict[str, Any] | None, wall: float) -> None:
    """The metrics, the traceback, the files, the end status: the manifest's last write."""
    samples = len(out.kept)  # what the log files hold
    t_last = out.kept.t_last
    fields: dict[str, Any] = {}
    if out.disk_full:
        out.message += f"; the files hold {samples} samples, up to t = {t_last:.6g} s"
    if out.traceback:
        try:
            with open(run_dir / "traceback.txt", "a", encoding="utf-8") as fh:
                fh.write(out.traceback)
            out.message += " (traceback in traceback.txt)"
        except OSError as exc:
            discard(run_dir / "traceback.txt")  # a file cut short (a full disk) says nothing
            fields["traceback"] = out.traceback[-4000:]
            out.message += f" (traceback.txt could not be written: {exc.strerror or exc}; it is in this manifest)"
            (run_dir / "traceback.txt").unlink(missing_ok=True)  # no cut or empty file left to mislead
    files = {}
    lost = []
    for name in RUN_FILES[1:]:
        p = run_dir / name
        if out.disk_full and p.exists() and p.stat().st_size == 0:  # nothing of it reached the disk
            p.unlink()
            lost.append(name)
        if p.exists():
            files[name] = {"path": name, "bytes": p.stat().st_size}
            if out.disk_full and name != "traceback.txt":
                files[name]["complete"] = False  # the disk filled while it was written
    if lost:
        out.message += f"; {' and '.join(lost)} could not be written (removed)"
    fields.update(
        status=out.status.value,
        message=out.message,
        exit_code=EXIT_CODES[out.status],
        samples=samples,
        t_end=t_last,
        metrics=metrics,
        files=files,
        finished_utc=utc_iso(),
        wall_time_s=round(wall, 4),
    )
    if out.sink_errors:
        fields["sink_errors"] = out.sink_errors
    if out.sink_warnings:
        fields["sink_warnings"] = out.sink_warnings
    manifest.finish(**fields)


__all__ = [
    "RUN_FILES",
    "controller_facts",
    "discard",
    "disk_estimate",
    "finish",
    "frame_points",
    "initial_manifest",
    "model_facts",
    "run_estimate",
    "sink_meta",
]

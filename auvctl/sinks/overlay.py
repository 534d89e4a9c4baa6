"""One ``.rrd`` holding several finished runs, overlaid for comparison (the paper's Figs. 5-7).

Each run ``name`` gets the entities of :mod:`auvctl.sinks.rerun_sink` under ``/runs/<name>/``
(``/runs/<name>/state/x``, ``/runs/<name>/reference/x``, ``/runs/<name>/error/x``,
``/runs/<name>/control/applied/surge``, ...), and in 3D ``/world/runs/<name>/path`` (its whole
travelled path, static) and ``/world/runs/<name>/vehicle`` (its pose per sample, with a hull).
``/world/reference_path`` is the first run's reference path (static).

The blueprint has, for each of x, y, z, psi, one plot with every run and the reference (one
reference line when all runs share it), one error plot per axis with every run, and a 3D view
of all paths.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from auvctl.dofs import DOFS, POSITIONS
from auvctl.sinks.base import HULL_SIZE, decimation, info_columns, yaw_quaternion
from auvctl.sinks.rerun_sink import (
    APPLICATION_ID,
    CONTROL_KINDS,
    REF_COLOR,
    eye_for,
    send_series,
    time_columns,
    whole_axis,
    whole_run,
)

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Trajectory

PALETTE = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
]


def run_entity(name: str) -> str:
    """The entity path part of a run name (escaped)."""
    return rr.escape_entity_path_part(str(name))


def overlay_blueprint(
    names: list[str], shared_reference: bool, eye: rrb.EyeControls3D | None = None, duration: float | None = None
) -> rrb.Blueprint:
    parts = [run_entity(n) for n in names]
    refs = parts[:1] if shared_reference else parts
    position = [
        rrb.TimeSeriesView(
            name=f"{a}: runs vs reference",
            origin="/",
            contents=[f"/runs/{p}/state/{a}" for p in parts] + [f"/runs/{p}/reference/{a}" for p in refs],
            time_ranges=whole_run(),
            axis_x=whole_axis(duration),
        )
        for a in POSITIONS
    ]
    errors = [
        rrb.TimeSeriesView(
            name=f"error {a}",
            origin="/",
            contents=[f"/runs/{p}/error/{a}" for p in parts],
            time_ranges=whole_run(),
            axis_x=whole_axis(duration),
        )
        for a in POSITIONS
    ]
    controls = [
        rrb.TimeSeriesView(
            name=f"applied {d}",
            origin="/",
            contents=[f"/runs/{p}/control/applied/{d}" for p in parts],
            time_ranges=whole_run(),
            axis_x=whole_axis(duration),
        )
        for d in DOFS
    ]
    view3d = rrb.Spatial3DView(name="3D paths", origin="/world", eye_controls=eye)
    return rrb.Blueprint(
        rrb.Horizontal(
            view3d,
            rrb.Vertical(
                rrb.Grid(*position, grid_columns=2),
                rrb.Tabs(
                    rrb.Grid(*errors, grid_columns=2, name="errors"),
                    rrb.Grid(*controls, grid_columns=2, name="controls"),
                ),
                row_shares=[3, 2],
            ),
            column_shares=[2, 3],
        ),
        rrb.TimePanel(timeline="sim_time", play_state="paused", state="collapsed"),
        collapse_panels=True,
    )


def write_overlay(
    path: Path, runs: list[tuple[str, Trajectory]], *, log_every: int = 1, recording_id: str | None = None
) -> None:
    """Write ``runs`` (name, trajectory) into one ``.rrd`` with an overlaying blueprint."""
    if not runs:
        raise ValueError("no runs to overlay")
    names = [str(n) for n, _ in runs]
    if len(set(names)) != len(names):
        raise ValueError(f"run names must be unique: {names}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ref0 = runs[0][1].ref
    shared = all(tr.ref.shape == ref0.shape and np.array_equal(tr.ref, ref0) for _, tr in runs)
    rec = rr.RecordingStream(
        APPLICATION_ID, recording_id=recording_id or "overlay-" + "-".join(names), make_default=False
    )
    points = np.vstack([np.vstack([tr.eta[:, :3], tr.ref[:, :3]]) for _, tr in runs])
    rec.set_sinks(
        rr.FileSink(str(path)),
        default_blueprint=overlay_blueprint(
            names, shared, eye_for(points), duration=max(float(tr.t[-1]) for _, tr in runs)
        ),
    )
    try:
        rec.send_recording_name("overlay: " + ", ".join(names))
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("/world/reference_path", rr.LineStrips3D([ref0[::log_every, :3]], colors=[REF_COLOR]), static=True)
        half = [0.5 * float(s) for s in HULL_SIZE]
        for j, (name, tr) in enumerate(runs):
            p = run_entity(name)
            color = PALETTE[j % len(PALETTE)]
            pre = f"/runs/{p}"
            for a in POSITIONS:
                rec.log(f"{pre}/state/{a}", rr.SeriesLines(names=f"{a} {name}", colors=[color]), static=True)
                rec.log(
                    f"{pre}/reference/{a}",
                    rr.SeriesLines(names=f"{a}_ref" if shared else f"{a}_ref {name}", colors=[REF_COLOR]),
                    static=True,
                )
                rec.log(f"{pre}/error/{a}", rr.SeriesLines(names=f"e_{a} {name}", colors=[color]), static=True)
            for kind in CONTROL_KINDS:
                for d in DOFS:
                    rec.log(
                        f"{pre}/control/{kind}/{d}",
                        rr.SeriesLines(names=f"{d} {kind} {name}", colors=[color]),
                        static=True,
                    )
            s = decimation(tr.start, len(tr), log_every)
            step = np.arange(tr.start + s.start, tr.start + len(tr), log_every, dtype=np.int64)
            if step.size == 0:
                continue
            arrays = {k: getattr(tr, k)[s] for k in ("eta", "nu", "ref", "error", "tau_cmd", "tau_dist", "tau")}
            info = {k: np.asarray(v)[s] for k, v in tr.info.items()}
            labels = info_columns(getattr(tr, "info_labels", {}) or {}, tr.info)
            index = time_columns(tr.t[s], step)
            send_series(rec, pre, arrays, info, labels, index)
            eta = arrays["eta"]
            rec.log(f"/world/runs/{p}/path", rr.LineStrips3D([eta[:, :3]], colors=[color]), static=True)
            rec.send_columns(
                f"/world/runs/{p}/vehicle",
                indexes=index,
                columns=rr.Transform3D.columns(translation=eta[:, :3], quaternion=yaw_quaternion(eta[:, 3])),
            )
            rec.log(
                f"/world/runs/{p}/vehicle/hull",
                rr.Boxes3D(half_sizes=[half], colors=[color], labels=[name]),
                static=True,
            )
    finally:
        rec.flush()
        rec.disconnect()

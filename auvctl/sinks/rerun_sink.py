"""Rerun log of a run (``.rrd``), streamed block by block with ``send_columns``.

Time lines: ``sim_time`` (a duration, ``round(t * 1e9)`` ns) and ``step`` (the sample index k).

Entities (each scalar its own entity, so every plot can pick any of them):

- ``/state/{x,y,z,psi,u,v,w,r}``                          true state eta, nu
- ``/reference/{x,y,z,psi}``                              eta_d
- ``/error/{x,y,z,psi}``                                  eta - eta_d
- ``/control/{commanded,disturbance,applied}/{surge,sway,heave,yaw}``
- ``/info/<name>/<label>``                                controller diagnostics
- ``/world``                    static ``ViewCoordinates.RIGHT_HAND_Z_UP`` (the paper's axes: z up,
                                z = -10 is 10 m deep, psi about +z)
- ``/world/vehicle``            ``Transform3D`` per sample (translation x, y, z; quaternion of psi)
- ``/world/vehicle/hull``       static ``Boxes3D`` (``HULL_SIZE``) moving with the vehicle
- ``/world/travelled_path``     ``LineStrips3D`` per sample: the segment from the previous logged
                                sample; the blueprint shows it from the start up to the time cursor
- ``/world/reference_path``     same for eta_d; the blueprint shows all of it at any time
- ``/run/scenario``, ``/run/status``   static ``TextDocument`` (resolved scenario; status at close)

Recording properties ``run`` (run_id, scenario, controller, dt, actuated, versions) and, at
close, ``status``. The default blueprint (3D view; x, y, z, psi against the reference; errors;
controls; controller info) is stored in the file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from auvctl.dofs import DOFS, POSITIONS, VELOCITIES
from auvctl.sinks.base import HULL_SIZE, RunMeta, check_block, decimation, info_columns, time_ns, yaw_quaternion

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Block

APPLICATION_ID = "auvctl"
CONTROL_KINDS = ("commanded", "disturbance", "applied")
CONTROL_ARRAYS = {"commanded": "tau_cmd", "disturbance": "tau_dist", "applied": "tau"}
AXIS_COLORS = {"x": (230, 60, 60), "y": (60, 170, 60), "z": (60, 110, 230), "psi": (200, 140, 20)}
REF_COLOR = (150, 150, 150)
DOF_COLORS = {"surge": (230, 60, 60), "sway": (60, 170, 60), "heave": (60, 110, 230), "yaw": (200, 140, 20)}


def _esc(part: str) -> str:
    return rr.escape_entity_path_part(str(part))


def time_columns(t: np.ndarray, step: np.ndarray) -> list[rr.TimeColumn]:
    """The two index columns of a batch: ``step`` and ``sim_time`` (ns, rounded)."""
    return [
        rr.TimeColumn("step", sequence=np.asarray(step, dtype=np.int64)),
        rr.TimeColumn("sim_time", duration=time_ns(t).astype("timedelta64[ns]")),
    ]


def send_series(
    rec: rr.RecordingStream,
    prefix: str,
    arrays: dict[str, np.ndarray],
    info: dict[str, np.ndarray],
    info_labels: dict[str, tuple[str, ...]],
    index: list[rr.TimeColumn],
) -> None:
    """Send the scalar entities of one batch of samples under ``prefix``."""
    groups = (
        ("state", arrays["eta"], POSITIONS),
        ("state", arrays["nu"], VELOCITIES),
        ("reference", arrays["ref"], POSITIONS),
        ("error", arrays["error"], POSITIONS),
    )
    for group, arr, names in groups:
        for i, name in enumerate(names):
            rec.send_columns(f"{prefix}/{group}/{name}", indexes=index, columns=rr.Scalars.columns(scalars=arr[:, i]))
    for kind in CONTROL_KINDS:
        arr = arrays[CONTROL_ARRAYS[kind]]
        for i, name in enumerate(DOFS):
            rec.send_columns(
                f"{prefix}/control/{kind}/{name}", indexes=index, columns=rr.Scalars.columns(scalars=arr[:, i])
            )
    for name, arr in info.items():
        arr = np.asarray(arr, dtype=np.float64).reshape(arr.shape[0], -1)
        labels = info_labels.get(name) or tuple(str(j) for j in range(arr.shape[1]))
        for j, label in enumerate(labels[: arr.shape[1]]):
            rec.send_columns(
                f"{prefix}/info/{_esc(name)}/{_esc(label)}",
                indexes=index,
                columns=rr.Scalars.columns(scalars=arr[:, j]),
            )


def segments(points: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """Line segments (n, 2, 3) from each point's predecessor (or itself, for the first)."""
    first = points[:1] if previous is None else previous.reshape(1, 3)
    return np.stack([np.concatenate([first, points[:-1]]), points], axis=1)


def log_series_styles(
    rec: rr.RecordingStream, prefix: str, info_labels: dict[str, tuple[str, ...]], label: str = ""
) -> None:
    """Static names and colours of the series (one call each; done once per run)."""
    tag = f" [{label}]" if label else ""
    for name in POSITIONS:
        rec.log(f"{prefix}/state/{name}", rr.SeriesLines(names=name + tag, colors=[AXIS_COLORS[name]]), static=True)
        rec.log(f"{prefix}/reference/{name}", rr.SeriesLines(names=f"{name}_ref{tag}", colors=[REF_COLOR]), static=True)
        rec.log(
            f"{prefix}/error/{name}", rr.SeriesLines(names=f"e_{name}{tag}", colors=[AXIS_COLORS[name]]), static=True
        )
    for name in VELOCITIES:
        rec.log(f"{prefix}/state/{name}", rr.SeriesLines(names=name + tag), static=True)
    for kind in CONTROL_KINDS:
        for name in DOFS:
            rec.log(
                f"{prefix}/control/{kind}/{name}",
                rr.SeriesLines(names=f"{name} {kind}{tag}", colors=[DOF_COLORS[name]]),
                static=True,
            )


def log_world(rec: rr.RecordingStream) -> None:
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    half = [0.5 * float(s) for s in HULL_SIZE]
    rec.log(
        "/world/vehicle/hull", rr.Boxes3D(half_sizes=[half], colors=[(255, 190, 30)], fill_mode="solid"), static=True
    )


def whole_run() -> rrb.VisibleTimeRanges:
    """The whole recording on ``sim_time`` (a time series otherwise shows a window around the cursor)."""
    return rrb.VisibleTimeRanges(
        timeline="sim_time", start=rr.TimeRangeBoundary.infinite(), end=rr.TimeRangeBoundary.infinite()
    )


def whole_axis(duration: float | None) -> rrb.TimeAxis | None:
    """A time axis showing 0 .. duration (else the viewer shows a window around the cursor)."""
    if not duration or not np.isfinite(duration):
        return None
    return rrb.TimeAxis(
        view_range=rr.TimeRange(
            start=rr.TimeRangeBoundary.absolute(seconds=0.0), end=rr.TimeRangeBoundary.absolute(seconds=float(duration))
        )
    )


def eye_for(points: np.ndarray) -> rrb.EyeControls3D:
    """A camera that frames ``points`` (n, 3): looking at their centre from above and aside."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    size = max(float(np.max(hi - lo)), 4.0)  # at least a few hull lengths
    position = centre + size * np.array([0.9, -1.3, 0.8])
    return rrb.EyeControls3D(position=position.tolist(), look_target=centre.tolist(), eye_up=(0.0, 0.0, 1.0))


def scenario_points(scenario: dict, samples: int = 200) -> np.ndarray:
    """The reference path and the initial position of a resolved scenario, for framing the view."""
    try:
        from auvctl.scenario.models import Scenario

        sc = Scenario.model_validate(scenario)
    except Exception:
        return np.zeros((1, 3))
    t = np.linspace(0.0, sc.duration, samples)
    ref = np.column_stack([sc.reference_signal(a).evaluate(t) for a in POSITIONS[:3]])
    start = np.array([[sc.initial.x, sc.initial.y, sc.initial.z]])
    return np.vstack([ref, start])


def spatial_view(
    name: str = "3D",
    travelled: list[str] | None = None,
    reference: list[str] | None = None,
    eye: rrb.EyeControls3D | None = None,
) -> rrb.Spatial3DView:
    """3D view of ``/world``: the travelled and the reference paths whole, the hull at the cursor."""
    everything = whole_run()
    overrides: dict[str, Any] = {}
    for p in travelled or ["/world/travelled_path"]:
        overrides[p] = everything  # the whole path on opening (the file opens paused at t = 0)
    for p in reference or ["/world/reference_path"]:
        overrides[p] = everything
    return rrb.Spatial3DView(name=name, origin="/world", overrides=overrides, eye_controls=eye)


def default_blueprint(
    info_labels: dict[str, tuple[str, ...]], eye: rrb.EyeControls3D | None = None, duration: float | None = None
) -> rrb.Blueprint:
    """3D view; x, y, z, psi each against the reference; errors; controls; controller info."""
    axes = [
        rrb.TimeSeriesView(
            name=f"{a} vs reference",
            origin="/",
            contents=[f"/state/{a}", f"/reference/{a}"],
            time_ranges=whole_run(),
            axis_x=whole_axis(duration),
        )
        for a in POSITIONS
    ]
    controls = [
        rrb.TimeSeriesView(
            name=f"control: {k}", origin=f"/control/{k}", time_ranges=whole_run(), axis_x=whole_axis(duration)
        )
        for k in CONTROL_KINDS
    ]
    bottom = [
        rrb.TimeSeriesView(name="errors", origin="/error", time_ranges=whole_run(), axis_x=whole_axis(duration)),
        *controls,
    ]
    if info_labels:
        bottom.append(
            rrb.TimeSeriesView(
                name="controller info", origin="/info", time_ranges=whole_run(), axis_x=whole_axis(duration)
            )
        )
    bottom.append(
        rrb.TimeSeriesView(
            name="velocities",
            origin="/",
            contents=[f"/state/{v}" for v in VELOCITIES],
            time_ranges=whole_run(),
            axis_x=whole_axis(duration),
        )
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            spatial_view(eye=eye),
            rrb.Vertical(rrb.Grid(*axes, grid_columns=2), rrb.Tabs(*bottom), row_shares=[3, 2]),
            column_shares=[2, 3],
        ),
        # open on the simulated-time line, paused: the plots show the whole run; press play to
        # watch the vehicle move along its path
        rrb.TimePanel(timeline="sim_time", play_state="paused", state="collapsed"),
        collapse_panels=True,
    )


class RerunSink:
    """Streams a run into an ``.rrd`` file (and, with ``live``, to a Rerun viewer)."""

    def __init__(
        self, path: Path, log_every: int = 1, live: bool = False, *, live_url: str | None = None, spawn_port: int = 9876
    ):
        if log_every < 1:
            raise ValueError(f"log_every must be >= 1, got {log_every}")
        self.path = Path(path)
        self.log_every = int(log_every)
        self.live = bool(live) or live_url is not None
        self.live_url = live_url
        self.spawn_port = spawn_port
        self.meta: RunMeta | None = None
        self.rec: rr.RecordingStream | None = None
        self.steps_logged = 0
        self._closed = False
        self._labels: dict[str, tuple[str, ...]] = {}
        self._prev_eta: np.ndarray | None = None
        self._prev_ref: np.ndarray | None = None

    def open(self, meta: RunMeta) -> None:
        if self.rec is not None:
            raise RuntimeError("RerunSink.open called twice")
        self.meta = meta
        self._labels = {k: tuple(v) for k, v in meta.info_labels.items()}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        rec = rr.RecordingStream(
            APPLICATION_ID, recording_id=meta.run_id, make_default=False, make_thread_default=False
        )
        sinks: list[Any] = [rr.FileSink(str(self.path))]
        if self.live:
            url = self.live_url
            if url is None:
                rec.spawn(port=self.spawn_port, connect=False)
                url = f"rerun+http://127.0.0.1:{self.spawn_port}/proxy"
            sinks.append(rr.GrpcSink(url))
        eye = eye_for(scenario_points(meta.scenario))
        duration = meta.scenario.get("duration") if isinstance(meta.scenario, dict) else None
        rec.set_sinks(*sinks, default_blueprint=default_blueprint(self._labels, eye, duration))
        self.rec = rec
        rec.send_recording_name(meta.run_id)
        rec.send_property(
            "run",
            rr.AnyValues(
                run_id=meta.run_id,
                scenario_name=meta.scenario_name,
                controller=meta.controller,
                dt=float(meta.dt),
                actuated=",".join(meta.actuated),
                log_every=self.log_every,
                software=json.dumps(meta.software, sort_keys=True),
            ),
        )
        rec.log(
            "/run/scenario",
            rr.TextDocument(
                "```json\n" + json.dumps(meta.scenario, indent=2, sort_keys=True, default=str) + "\n```",
                media_type="text/markdown",
            ),
            static=True,
        )
        log_world(rec)
        log_series_styles(rec, "", self._labels)

    def write(self, block: Block) -> None:
        if self.rec is None or self.meta is None:
            raise RuntimeError("RerunSink.write before open")
        if self._closed:
            raise RuntimeError("RerunSink.write after close")
        check_block(block)
        n = len(block)
        if n == 0:
            return
        s = decimation(block.start, n, self.log_every)
        t = block.t[s]
        if t.size == 0:
            return
        step = np.arange(block.start + s.start, block.start + n, self.log_every, dtype=np.int64)
        if block.info:
            for name, lab in info_columns(self._labels, block.info).items():
                self._labels.setdefault(name, lab)
        arrays = {name: getattr(block, name)[s] for name in ("eta", "nu", "ref", "error", "tau_cmd", "tau_dist", "tau")}
        info = {k: np.asarray(v)[s] for k, v in block.info.items()}
        rec = self.rec
        index = time_columns(t, step)
        send_series(rec, "", arrays, info, self._labels, index)
        eta = arrays["eta"]
        rec.send_columns(
            "/world/vehicle",
            indexes=index,
            columns=rr.Transform3D.columns(translation=eta[:, :3], quaternion=yaw_quaternion(eta[:, 3])),
        )
        rec.send_columns(
            "/world/travelled_path",
            indexes=index,
            columns=rr.LineStrips3D.columns(strips=segments(eta[:, :3], self._prev_eta)),
        )
        ref = arrays["ref"]
        rec.send_columns(
            "/world/reference_path",
            indexes=index,
            columns=rr.LineStrips3D.columns(strips=segments(ref[:, :3], self._prev_ref)),
        )
        self._prev_eta = eta[-1, :3].copy()
        self._prev_ref = ref[-1, :3].copy()
        self.steps_logged += t.size

    def close(self, status: str, message: str = "") -> None:
        """Log the status, flush and finalize the file. Idempotent."""
        if self._closed:
            return
        self._closed = True
        rec = self.rec
        if rec is None:
            return
        try:
            rec.send_property(
                "status", rr.AnyValues(status=str(status), message=str(message), steps_logged=int(self.steps_logged))
            )
            text = f"**status:** {status}\n\n**steps logged:** {self.steps_logged}\n\n{message}".rstrip() + "\n"
            rec.log("/run/status", rr.TextDocument(text, media_type="text/markdown"), static=True)
        finally:
            try:
                rec.flush()
            finally:
                rec.disconnect()  # closes the file sink: writes the footer
                self.rec = None

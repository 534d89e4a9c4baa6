"""What a run holds in memory as it goes: its metrics, fed block by block, and the samples it
keeps (:class:`Kept`), the diagnostics among them (:func:`kept_diagnostics`), and how it ended
(:class:`Outcome`), filled in by :func:`auvctl.app.run.execute` and :func:`~auvctl.app.run.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvctl.app.plan import Plan
from auvctl.app.run_options import Keep
from auvctl.sim.trajectory import COLUMNS, Block, Trajectory
from auvctl.vocab import Status


def kept_diagnostics(plan: Plan) -> tuple[str, ...]:
    """The diagnostics a run keeps for every sample: those the controller's own figures read."""
    return tuple(plan.controller.run_metric_diagnostics)


class Kept:
    """What a run holds on to once the sinks have a block: its metrics, fed every block
    (:class:`~auvctl.app.run_metrics.RunMetrics`: one block's memory, whatever the duration), and
    every block (``Keep.ALL``), or ``t`` and the diagnostics ``info`` names
    (:func:`kept_diagnostics`), allocated for the whole run at the first block (untouched pages
    cost nothing until written) and filled block by block: no join at the end. A metric that
    fails is kept (``stream_error``) for the run's end to report."""

    def __init__(self, samples: int, keep: Keep, info: tuple[str, ...] = (), stream: Any = None):
        self.samples, self.keep, self.info = samples, keep, info  # info: diagnostics the controller's metrics read
        self.stream = stream  # the run's RunMetrics (None: no metrics fed as it goes)
        self.stream_error: Exception | None = None
        self.blocks: list[Block] = []
        self.t: np.ndarray | None = None  # every sample's time (without Keep.ALL)
        self.info_arrays: dict[str, np.ndarray] = {}
        self.n = 0

    def add(self, blk: Block) -> None:
        """Feed a block to the metrics and keep its samples (the block itself with ``Keep.ALL``)."""
        m = len(blk)
        if self.stream is not None and self.stream_error is None:
            try:
                self.stream.add(blk)
            except Exception as exc:  # the run goes on; its end says the metrics failed
                self.stream_error = exc
        if self.keep is Keep.ALL:
            self.blocks.append(blk)
        else:
            if self.t is None:
                self.t = np.empty(self.samples)
                for name in self.info:
                    self.info_arrays[name] = np.empty((self.samples, blk.info[name].shape[1]))
            self.t[self.n : self.n + m] = blk.t
            for name, a in self.info_arrays.items():
                a[self.n : self.n + m] = blk.info[name]
        self.n += m

    def __len__(self) -> int:
        return self.n

    def truncate(self, t_max: float | None) -> None:
        """Forget the samples after ``t_max`` (all of them for None): what a cut file does not hold.
        The metrics fed them are dropped too (a run that keeps every block measures what is left)."""
        n = self.n
        if self.keep is Keep.ALL:
            blocks, self.blocks, self.n = self.blocks, [], 0
            for blk in blocks:
                m = 0 if t_max is None else int(np.searchsorted(blk.t, t_max, side="right"))
                if m:
                    self.blocks.append(blk if m == len(blk) else blk.head(m))
                    self.n += m
                if m < len(blk):
                    break
        elif self.t is not None:
            self.n = 0 if t_max is None else int(np.searchsorted(self.t[: self.n], t_max, side="right"))
        if self.n < n:
            self.stream = None

    @property
    def t_last(self) -> float:
        """The time of the last sample kept (0 when none is)."""
        if not self.n:
            return 0.0
        if self.keep is Keep.ALL:
            return float(self.blocks[-1].t[-1])
        assert self.t is not None  # a sample was kept
        return float(self.t[self.n - 1])

    def trajectory(
        self,
        *,
        status: Status,
        t_end: float,
        message: str,
        info_labels: dict[str, tuple[str, ...]],
        parts: tuple[Any, ...] = (),
    ) -> Trajectory:
        """The samples kept as one trajectory, ending as ``status`` says (see :class:`Trajectory`)."""
        if self.keep is Keep.ALL:
            return Trajectory.concat(
                self.blocks, status=status, t_end=t_end, message=message, info_labels=info_labels, parts=parts
            )
        assert self.t is not None  # a sample was kept
        empty = np.zeros((self.n, 0))  # the channels: fed to the metrics block by block, none kept
        info = {name: a[: self.n] for name, a in self.info_arrays.items()}
        return Trajectory(start=0, t=self.t[: self.n], info=info, status=status, t_end=t_end, message=message,
                          info_labels=info_labels, parts=parts, **dict.fromkeys(COLUMNS, empty))  # fmt: skip


@dataclass
class Outcome:
    """How a run ended, as it is found out: status and message, what it kept, the log files' errors."""

    status: Status = Status.ERROR
    message: str = ""
    kept: Kept = field(default_factory=lambda: Kept(0, Keep.ALL))
    sink_errors: list[str] = field(default_factory=list)
    sink_warnings: list[str] = field(default_factory=list)
    traceback: str = ""
    disk_full: bool = False  # a file could not be written for want of space
    t_on_disk: float | None = None  # with disk_full: the last time the MCAP file surely holds (None: none)
    capped: bool = False  # with disk_full: whether a file holds the samples to t_on_disk at most

    def cap_to_files(self) -> None:
        """After a full disk, forget the samples ``run.mcap`` does not hold, and say what it holds."""
        if self.disk_full and self.capped:  # claim no sample the files do not hold
            self.kept.truncate(self.t_on_disk)
            held = "no sample" if not len(self.kept) else f"the samples up to t = {self.kept.t_last:.6g} s"
            self.message += f"; run.mcap holds {held}"


__all__ = ["Kept", "Outcome", "kept_diagnostics"]

"""The travelled and reference paths for the 3D views, kept so that the files grow linearly.

Points are taken every ``stride`` samples (``SCENE_PATH_SPACING`` of sim time) from every
sample, logged or not. :meth:`PathTrace.segment` hands out the points added since the last
segment (each segment starts at the previous segment's last point, so the strips join), so a
file that writes one segment per chunk holds each point once. :meth:`PathTrace.whole` is the
whole path so far with at most ``max_points`` points: past that the kept spacing doubles
(every other point is dropped), so its memory and its message stay bounded however long the
run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from auvctl.sinks.base import SCENE_PATH_SPACING, WHOLE_PATH_POINTS, decimation

if TYPE_CHECKING:
    from auvctl.sim.trajectory import Block


class PathTrace:
    """Path points of a run: new segments, and a bounded copy of the whole path.

    Parameters
    ----------
    dt : float
        The run's step [s].
    spacing : float
        Sim time between path points [s].
    max_points : int
        At most this many points in :meth:`whole`.
    """

    def __init__(self, dt: float, spacing: float = SCENE_PATH_SPACING, max_points: int = WHOLE_PATH_POINTS):
        self.stride = max(1, round(spacing / dt)) if dt > 0 else 1
        self.max_points = max(2, int(max_points))
        self._pending: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (index, eta xyz, ref xyz)
        self._last: tuple[np.ndarray, np.ndarray] | None = None
        self._whole_stride = self.stride
        self._whole: list[np.ndarray] = [np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3))]
        self._whole_tail: tuple[int, np.ndarray, np.ndarray] | None = None

    def add(self, block: Block) -> None:
        """Take the path points of ``block`` (every ``stride``-th sample index).

        Parameters
        ----------
        block : Block
            The next block of the run, every sample (not only the logged ones); its last sample
            is also remembered as the end of :meth:`whole`.
        """
        n = len(block)
        s = decimation(block.start, n, self.stride)
        idx = np.arange(block.start + s.start, block.start + n, self.stride, dtype=np.int64)
        if n:  # the block's last sample, for whole(): the path reaches the last sample computed
            self._whole_tail = (block.start + n - 1, block.eta[-1, :3].copy(), block.ref[-1, :3].copy())
        if not idx.size:
            return
        eta, ref = np.array(block.eta[s, :3]), np.array(block.ref[s, :3])
        self._pending.append((idx, eta, ref))
        self._add_whole(idx, eta, ref)

    def segment(self, upto: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The travelled and reference points (n, 3) with sample index ``<= upto`` not handed out
        yet, after the previous segment's last point; None when there is no new point.

        Parameters
        ----------
        upto : int
            Global sample index: points of later samples stay pending for the next segment.

        Returns
        -------
        tuple of numpy.ndarray, or None
            ``(travelled, reference)`` world ``x, y, z`` [m], each of shape ``(n, 3)``; from the
            second segment on, row 0 repeats the previous segment's last point.
        """
        if not self._pending:
            return None
        idx = np.concatenate([p[0] for p in self._pending])
        eta = np.concatenate([p[1] for p in self._pending])
        ref = np.concatenate([p[2] for p in self._pending])
        k = int(np.searchsorted(idx, upto, side="right"))
        if k == 0:
            return None
        self._pending = [(idx[k:], eta[k:], ref[k:])] if k < idx.size else []
        seg_eta, seg_ref = eta[:k], ref[:k]
        if self._last is not None:
            seg_eta = np.vstack([self._last[0], seg_eta])
            seg_ref = np.vstack([self._last[1], seg_ref])
        self._last = (seg_eta[-1:].copy(), seg_ref[-1:].copy())
        return seg_eta, seg_ref

    def _add_whole(self, idx: np.ndarray, eta: np.ndarray, ref: np.ndarray) -> None:
        keep = idx % self._whole_stride == 0
        w = self._whole
        self._whole = [np.concatenate([w[0], idx[keep]]), np.vstack([w[1], eta[keep]]), np.vstack([w[2], ref[keep]])]
        while self._whole[0].size > self.max_points:
            self._whole_stride *= 2
            keep = self._whole[0] % self._whole_stride == 0
            self._whole = [a[keep] for a in self._whole]

    def whole(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole travelled and reference paths so far (n, 3), at most ``max_points + 1`` points:
        every ``whole_stride``-th sample and the last sample taken.

        Returns
        -------
        tuple of numpy.ndarray
            ``(travelled, reference)`` world ``x, y, z`` [m], each of shape ``(n, 3)``.
        """
        idx, eta, ref = self._whole
        if self._whole_tail is not None and (not idx.size or self._whole_tail[0] > idx[-1]):
            eta = np.vstack([eta, self._whole_tail[1]])
            ref = np.vstack([ref, self._whole_tail[2]])
        return eta, ref

    @property
    def whole_stride(self) -> int:
        """Samples between the points of :meth:`whole`."""
        return self._whole_stride

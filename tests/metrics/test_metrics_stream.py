"""The tracking metrics fed block by block equal the plain formulas over the whole run.

A run hands :class:`auvctl.metrics.stream.TrackingStream` its samples one block at a time and
never holds them all (docs/metrics.md, "Long runs"). The figures must not depend on where the
blocks are cut: each trajectory below is cut at random places (blocks of 1 to 400 samples, a
one-sample first block included), and the result is held to the plain-Python oracle of
``test_metrics_fast.py`` (docs/metrics.md's formulas, one sample at a time), which shares no
code with the stream. Sample times must match exactly, integrals to round-off, a diverged run's
``None`` figures in the same places.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from auvctl.dofs import DOFS
from auvctl.metrics.stream import TrackingStream
from tests.metrics.test_metrics_fast import CASES, assert_same, diverge, oracle_tracking, random_traj

ARRAYS = ("t", "eta", "ref", "error", "tau_cmd", "tau_act", "tau", "nu")


def blocks(traj, seed: int, first: int | None = None):
    """The trajectory cut into consecutive blocks of random sizes (1 to 400 samples)."""
    rng = np.random.default_rng(seed)
    n, start = len(traj.t), 0
    sizes = [first] if first else []
    while start < n:
        m = sizes.pop() if sizes else int(rng.choice([1, 2, 3, int(rng.integers(1, 400))]))
        stop = min(n, start + m)
        yield SimpleNamespace(**{name: getattr(traj, name)[start:stop] for name in ARRAYS})
        start = stop


def streamed(traj, seed: int, first: int | None = None, **kwargs):
    """The stream's figures over the blocks of :func:`blocks`."""
    stream = TrackingStream(**kwargs)
    for blk in blocks(traj, seed, first):
        stream.add(blk)
    return stream.result()


@pytest.mark.parametrize("seed, kind", CASES)
def test_figures_do_not_depend_on_where_the_blocks_are_cut(seed, kind):
    traj, _ = random_traj(seed, kind=kind)
    actuated = ["surge", "yaw"] if seed % 2 else ["surge", "sway"]
    assert_same(streamed(traj, seed, actuated=actuated), oracle_tracking(traj, 0.02, actuated))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("first", [1, 2])
def test_actuator_figures_over_blocks_equal_the_plain_formulas(seed, first):
    """Held figures: the sample before a block is held into it, a run's last sample never acts."""
    traj, maxes = random_traj(seed)
    limits = {"surge": maxes["surge"], "sway": None, "yaw": maxes["yaw"]}
    actuated = ("surge", "sway", "yaw")
    ours = streamed(traj, seed + 10, first, actuated=actuated, limits=limits)
    assert_same(ours, oracle_tracking(traj, 0.02, actuated, limits))
    assert ours["control"]["surge"]["actuator"]["saturated_fraction"] > 0.1  # the data really saturate


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("at", [1, 2, 137, 599])
def test_a_diverged_run_over_blocks_has_the_plain_formulas_none(seed, at):
    traj, maxes = random_traj(seed, kind="constant" if seed % 2 else "mixed")
    diverge(traj, at)
    assert_same(streamed(traj, seed, actuated=DOFS, limits=maxes), oracle_tracking(traj, 0.02, DOFS, maxes))


def test_a_settling_exit_on_a_block_boundary_is_resolved_by_the_next_block():
    """The last sample outside the band ends a block: the settling time is the next block's first
    sample; and a run whose last sample is outside has not settled (None)."""
    traj, _ = random_traj(1, kind="constant")
    n = len(traj.t)
    ref = oracle_tracking(traj, 0.02, ["surge"])
    for dof in ("x", "y", "z", "psi"):
        t_s = ref["dofs"][dof]["settling_time"]
        if t_s is None or t_s == traj.t[0]:
            continue
        k = int(np.searchsorted(traj.t, t_s))  # the block ends on the last sample outside, k - 1
        stream = TrackingStream(actuated=["surge"])
        for a, b in ((0, k), (k, n)):
            stream.add(SimpleNamespace(**{name: getattr(traj, name)[a:b] for name in ARRAYS}))
        assert stream.result()["dofs"][dof]["settling_time"] == t_s
    traj.error[-1, 0] = 1e3  # outside at the very end
    assert streamed(traj, 5, actuated=["surge"])["dofs"]["x"]["settling_time"] is None


def test_times_that_go_back_across_blocks_are_refused():
    traj, _ = random_traj(2)
    stream = TrackingStream()
    stream.add(SimpleNamespace(**{name: getattr(traj, name)[100:200] for name in ARRAYS}))
    with pytest.raises(ValueError, match="strictly increasing"):
        stream.add(SimpleNamespace(**{name: getattr(traj, name)[:100] for name in ARRAYS}))
    with pytest.raises(ValueError, match="at least two samples"):
        TrackingStream().result()

"""The sinks' shared fixtures: a synthetic run cut into blocks, and the trajectory they make.

A module that needs other blocks (more samples, other block sizes) defines its own ``blocks``;
``traj`` then follows them.
"""

from __future__ import annotations

import pytest

from auvctl.sim.trajectory import Trajectory
from tests.synthetic import make_blocks


@pytest.fixture(scope="module")
def blocks():
    return make_blocks()


@pytest.fixture(scope="module")
def traj(blocks):
    return Trajectory.concat(blocks)

"""Simulation: one compiled closed loop (RK4, control held over each step) over a plain run spec.

- :mod:`auvctl.sim.spec`: the run specification (:class:`RunSpec`);
- :mod:`auvctl.sim.loop`: the compiled loop;
- :mod:`auvctl.sim.compiled`: a control law compiled (or on the Python path) with its loop;
- :mod:`auvctl.sim.inputs`: references, forces, noise and current, block by block;
- :mod:`auvctl.sim.engine`: :class:`Simulation`, one run streamed in blocks;
- :mod:`auvctl.sim.batch`: many runs on threads;
- :mod:`auvctl.sim.trajectory`: the labelled arrays it produces.
"""

from auvctl.sim.engine import Simulation
from auvctl.sim.spec import RunSpec
from auvctl.sim.trajectory import CHANNELS, COLUMNS, Block, Trajectory

__all__ = ["CHANNELS", "COLUMNS", "Block", "RunSpec", "Simulation", "Trajectory"]

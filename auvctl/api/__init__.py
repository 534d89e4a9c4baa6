"""The Python API: runs, recorded runs and sweeps for notebooks and scripts (docs/api.md).

Three functions, re-exported by the package (``import auvctl``), in :mod:`auvctl.api.runs`
and :mod:`auvctl.api.sweeps` (:mod:`auvctl.api.inputs` turns Python values into scenario input):

- :func:`run`: one scenario with one controller, in memory (``out=None``, nothing written) or
  into a run directory (``out=PATH``: ``run.json``, ``run.rrd``, ``run.mcap``, as
  ``auvctl run --out PATH``);
- :func:`load_run`: a run directory written earlier, read back from its ``run.mcap``;
- :func:`sweep`: many runs with drawn parameters and gain grids, one row each, as a
  ``pandas.DataFrame`` (files only with ``out=PATH``, as ``auvctl sweep --out PATH``).

:func:`run` and :func:`load_run` return a :class:`Run`: its ``status``, ``metrics``
(docs/metrics.md), ``manifest`` (what ``run.json`` holds), ``trajectory`` (the arrays of
:class:`~auvctl.sim.trajectory.Trajectory`) and :meth:`Run.to_pandas`, the tidy table of
:mod:`auvctl.app.export` (one row per sample, columns ``t``, ``eta.x`` ... ``current.y``, units
in ``attrs["units"]``). Bad input raises :class:`~auvctl.scenario.ScenarioError` (an unknown
scenario, a bad override, gains a controller refuses) before anything runs or is written; an
unusable run directory raises :class:`~auvctl.app.recorded.CompareError`, an output that
exists :class:`~auvctl.app.files.OutputError`.

There is no ``Run.to_xarray()``: the table's columns already carry the labels and units, the
channels have different label sets (positions, velocities, DOFs, the current's x and y) that
would make a Dataset of several dimensions for no gain in what can be computed, and
``Run.to_pandas().set_index("t").to_xarray()`` gives one to whoever has xarray installed.
"""

from auvctl.api.runs import Run, load_run, run
from auvctl.api.sweeps import sweep

__all__ = ["Run", "load_run", "run", "sweep"]

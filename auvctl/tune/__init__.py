"""``auvctl tune``: a controller's gains found by optimisation (Optuna), robust over drawn parameters.

- :mod:`~auvctl.tune.ranges`, :mod:`~auvctl.tune.space`: the search space, from the controller's
  parameter model, a table of ranges and ``--space``;
- :mod:`~auvctl.tune.objective`: the terms of a run, objectives, the robust aggregate, the axes;
- :mod:`~auvctl.tune.evaluate`, :mod:`~auvctl.tune.parallel`: candidates x draws scored in one
  batch, locally or on Dask;
- :mod:`~auvctl.tune.study`: the Optuna study, its samplers, storage and batches (ask/tell);
- :mod:`~auvctl.tune.tuner`: settings in, a study out (:func:`prepare`, :func:`run`);
- :mod:`~auvctl.tune.outputs`, :mod:`~auvctl.tune.best_toml`: tune.json, trials.csv, best.toml, figures.

See docs/tune.md.
"""

from auvctl.tune.tuner import TuneResult, TuneSettings, prepare, run

__all__ = ["TuneResult", "TuneSettings", "prepare", "run"]

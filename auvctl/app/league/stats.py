"""Bootstrap statistics of a league (docs/league.md, "Ranking").

Per scenario, each controller's figure is its mean over the evaluation seeds; the 95 % confidence
interval is the percentile bootstrap (Efron & Tibshirani 1993, ch. 13): ``B`` resamples of the seeds
with replacement, the same resampled seeds for every controller (the draws are paired), the 2.5th and
97.5th percentiles of the resampled means. A run that did not finish scores +inf (it ranks last; a
mean over it is inf). Ranks (1 = best, ties share the lower mean rank) are recomputed in each resample,
which gives the ranks' intervals. Two controllers cannot be told apart when the paired bootstrap
interval of the mean difference of their objectives contains 0. Overall, a controller's figure is its
mean rank over the scenarios (a cell it cannot enter counts as the last rank there), with the seeds
resampled jointly across scenarios.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

B_DEFAULT = 2000  # bootstrap resamples: the percentile interval's Monte Carlo error is then about 1 % of its width


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks along the last axis, 1 = lowest, ties sharing their mean rank (``scipy.stats.rankdata``)."""
    from scipy.stats import rankdata

    return np.asarray(rankdata(x, method="average", axis=-1), dtype=float)


def _ci(samples: np.ndarray) -> list[float | None]:
    """The 2.5th and 97.5th percentiles of ``samples`` (None where not finite)."""
    lo, hi = np.percentile(samples, [2.5, 97.5], axis=0, method="linear")
    return [float(lo) if math.isfinite(lo) else None, float(hi) if math.isfinite(hi) else None]


def _f(x: float) -> float | None:
    """A float for JSON: None when not finite."""
    return float(x) if math.isfinite(x) else None


def scenario_table(
    values: Mapping[str, Mapping[str, np.ndarray]], figures: Sequence[str], idx: np.ndarray
) -> dict[str, Any]:
    """One scenario's standings from controller -> figure -> per-seed values (NaN: not finished).

    ``idx`` (B, n_seeds) are the bootstrap resamples of the seed indices (shared by every scenario);
    the first figure ranks. Returns ``controllers`` (each with ``figures`` {name: {mean, ci}},
    ``rank``, ``rank_ci``, ``failed``), ``order`` (best first), ``pairs`` (each pair's mean
    difference, its CI, ``distinguishable``) and the resampled ranks ``_ranks`` (B, n) for the
    overall table.
    """
    names = list(values)
    out: dict[str, Any] = {"controllers": {}, "order": [], "pairs": []}
    if not names:
        out["_ranks"] = np.zeros((idx.shape[0], 0))
        return out
    score = np.array([np.where(np.isnan(values[c][figures[0]]), np.inf, values[c][figures[0]]) for c in names]).T
    boot = score[idx].mean(axis=1)  # (B, n)
    ranks_b = _ranks(boot)
    point = _ranks(score.mean(axis=0, keepdims=True))[0]
    for j, c in enumerate(names):
        figs = {}
        for f in figures:
            v = np.where(np.isnan(values[c][f]), np.inf, values[c][f])
            figs[f] = {"mean": _f(float(v.mean())), "ci": _ci(v[idx].mean(axis=1))}
        out["controllers"][c] = {
            "figures": figs,
            "rank": float(point[j]),
            "rank_ci": _ci(ranks_b[:, j]),
            "failed": int(np.isnan(values[c][figures[0]]).sum()),
        }
    out["order"] = [names[j] for j in np.argsort(point, kind="stable")]
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            d = score[:, a] - score[:, b]
            ci: list[float | None]
            if not np.all(np.isfinite(d)):  # a failed run: the difference is not a number
                mean, ci, apart = (
                    math.nan,
                    [None, None],
                    bool(np.isfinite(score[:, a]).all() != np.isfinite(score[:, b]).all()),
                )
            else:
                db = d[idx].mean(axis=1)
                mean, ci = float(d.mean()), _ci(db)
                apart = not (ci[0] is not None and ci[1] is not None and ci[0] <= 0.0 <= ci[1])
            out["pairs"].append(
                {"a": names[a], "b": names[b], "mean_difference": _f(mean), "ci": ci, "distinguishable": apart}
            )
    out["_ranks"] = ranks_b
    return out


def standings(
    per_scenario: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
    controllers: Sequence[str],
    figures: Sequence[str],
    n_seeds: int,
    seed: int,
    b: int = B_DEFAULT,
) -> dict[str, Any]:
    """Every scenario's table and the overall one (see the module docstring).

    The bootstrap's generator is ``numpy.random.default_rng([seed, 22])``, ``b`` resamples. Returns
    ``scenarios`` (name -> table), ``overall`` (controller -> mean rank, its CI, scenarios entered;
    ``order`` best first) and ``bootstrap`` (resamples, seed, level).
    """
    rng = np.random.default_rng([int(seed), 22])
    idx = rng.integers(0, n_seeds, size=(b, n_seeds))
    tables = {s: scenario_table(v, figures, idx) for s, v in per_scenario.items()}
    n = len(controllers)
    total = np.zeros((b, n))
    point = np.zeros(n)
    entered = np.zeros(n, dtype=int)
    for t in tables.values():
        names = list(t["controllers"])
        for j, c in enumerate(controllers):
            if c in t["controllers"]:
                total[:, j] += t["_ranks"][:, names.index(c)]
                point[j] += t["controllers"][c]["rank"]
                entered[j] += 1
            else:  # cannot enter: the last rank of that scenario
                total[:, j] += n
                point[j] += n
    k = max(1, len(tables))
    overall = {
        c: {"mean_rank": float(point[j] / k), "ci": _ci(total[:, j] / k), "scenarios_entered": int(entered[j])}
        for j, c in enumerate(controllers)
    }
    for t in tables.values():
        t.pop("_ranks")
    order = [controllers[j] for j in np.argsort(point, kind="stable")]
    return {
        "scenarios": tables,
        "overall": {"controllers": overall, "order": order},
        "bootstrap": {"resamples": b, "seed": [int(seed), 22], "level": 0.95, "method": "percentile, paired"},
    }


__all__ = ["B_DEFAULT", "scenario_table", "standings"]

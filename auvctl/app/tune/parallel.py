"""Scoring a batch on Dask: ``--workers N`` (a local cluster of N processes) or ``--dask ADDRESS``.

The batch's candidates are cut into one contiguous chunk per worker; each chunk is one task
running :func:`auvctl.app.tune.evaluate.evaluate` (the same function as a local batch, one thread per
worker), and the results are gathered in the batch's order. Since the study asks and tells in
that order whatever the executor, a parallel study gives the trials a local one gives, as long as
every worker computes the same floating-point numbers as this process (same auvctl, numba and
numpy versions on the same kind of CPU: numba compiles for the CPU it runs on).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from auvctl.app.tune.evaluate import Outcome, Problem, evaluate
from auvctl.scenario.errors import ScenarioError


class DaskPool:
    """Callable ``pool(candidates) -> outcomes`` on a Dask cluster; :meth:`close` ends what it started.

    Calling the pool cuts the candidates into one contiguous chunk per worker, submits each as a
    task of :func:`~auvctl.app.tune.evaluate.evaluate` (one thread) and returns the outcomes in
    the candidates' order.

    Parameters
    ----------
    problem : Problem
        What to score on; scattered to every worker once.
    address : str, optional
        ``--dask``: the address of a running scheduler (e.g. ``tcp://host:8786``); connected to
        with a 10 s timeout.
    workers : int, optional
        ``--workers``: without ``address``, the number of processes of the local cluster started
        (one thread each; None: Dask's default).

    Raises
    ------
    ScenarioError
        dask.distributed is not installed, or the scheduler cannot be reached (exit 2).
    """

    def __init__(self, problem: Problem, address: str | None = None, workers: int | None = None):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise ScenarioError(
                "--workers/--dask need the optional dependency dask.distributed: pip install 'auvctl[distributed]'",
                field="--dask" if address else "--workers",
            ) from None
        self.cluster = None
        try:
            if address:
                self.client = Client(address, timeout="10s")
            else:
                self.cluster = LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self.client = Client(self.cluster)
        except OSError as exc:
            self.close()
            raise ScenarioError(f"cannot reach the Dask scheduler {address!r}: {exc}", field="--dask") from None
        self.problem = self.client.scatter(problem, broadcast=True)
        self.n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        self.info: dict[str, Any] = {
            "executor": "dask",
            "scheduler": getattr(self.client.scheduler, "address", address),
            "workers": self.n_workers,
        }

    def __call__(self, candidates: Sequence[dict[str, Any]]) -> list[Outcome]:
        n = len(candidates)
        k = min(self.n_workers, n) or 1
        bounds = [round(i * n / k) for i in range(k + 1)]
        chunks = [list(candidates[bounds[i] : bounds[i + 1]]) for i in range(k)]
        futures = [self.client.submit(evaluate, self.problem, ch, 1, pure=False) for ch in chunks if ch]
        out: list[Outcome] = []
        for part in self.client.gather(futures):
            out.extend(part)
        return out

    def close(self) -> None:
        """Close the client, and the local cluster if this pool started one."""
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
        if self.cluster is not None:
            self.cluster.close()


__all__ = ["DaskPool"]

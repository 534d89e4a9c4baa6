"""Where batches of runs execute: in this process (threads), or on a Dask cluster.

``sweep`` and ``tune`` cut their runs into chunks and hand each chunk to one function that
gets everything it needs in its arguments (plain data), so the results are the same wherever a
chunk runs. :func:`executor` gives the place:

- ``local`` (default): chunk after chunk in this process, each chunk a batch on the threads of
  the compiled loop (:func:`auvctl.sim.batch.simulate_batch`);
- ``--workers N``: a local Dask cluster of N worker processes (one thread each). Each worker
  pays its own start-up (Python, numba, the cached loop: about 1-2 s), so on one machine a
  cluster is never faster than the local path, which already uses every core; it exists to test
  a cluster setup, and chunks are sized so that it is not much slower (see :func:`chunk_size`);
- ``--dask ADDRESS``: an existing scheduler, for runs spread over several machines; it pays when
  a sweep's simulation time is large beside the workers' start-up. An unreachable scheduler is a
  clear error within ``timeout`` seconds.

Results come back as chunks complete; :meth:`Executor.results` checks for SIGINT/SIGTERM
between chunks (:mod:`auvctl.app.signals`), so an interrupted command keeps every finished chunk.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from auvctl.scenario.errors import ScenarioError

CONNECT_TIMEOUT_S = 5.0


class ExecutorError(ScenarioError):
    """A cluster that cannot be used (unreachable scheduler, Dask not installed): exit 2.

    Constructed as :class:`~auvctl.scenario.ScenarioError` (``message``, ``file``, ``field``,
    ``line``); ``field`` names the option at fault (``--dask`` or ``--workers``).
    """


def chunk_size(runs: int, workers: int, requested: int | None = None) -> int:
    """Runs per chunk: ``requested`` (``--chunk-size``, at least 1), or ``ceil(runs / (4 workers))``
    clipped to ``[1, 500]``: each worker gets about four chunks (start-up and transfer amortised
    over many runs).
    """
    if requested:
        return max(1, requested)
    return max(1, min(500, math.ceil(runs / (4 * max(1, workers)))))


@dataclass
class Executor:
    """A place to run chunks (see the module docstring).

    ``workers``: 1 locally; on Dask, the scheduler's workers when connected (else the number asked
    for). ``cluster`` is the local cluster started for ``--workers`` (closed with the executor);
    ``info`` is what the manifest records as ``executor``.
    """

    kind: str
    workers: int
    client: Any = None
    cluster: Any = None
    info: dict[str, Any] = field(default_factory=dict)

    def results(
        self,
        fn: Callable[..., list[dict[str, Any]]],
        chunks: Sequence[Any],
        shared: tuple = (),
        check: Callable[[], None] | None = None,
    ) -> Iterator[tuple[int, list[dict[str, Any]]]]:
        """``(chunk index, fn(*shared, chunk))`` for every chunk, as they complete.

        ``fn`` must be picklable for Dask (a module-level function or a ``functools.partial`` of one);
        ``shared`` is scattered to every worker once. ``check`` (e.g.
        :meth:`auvctl.app.signals.Signals.check`) is called before each local chunk, and on Dask after
        each wait (at least every 0.5 s); when it raises, the chunks not yet done are cancelled and the
        exception propagates. Chunks come in order locally, in the order of completion on Dask.
        """
        if self.client is None:
            for i, chunk in enumerate(chunks):
                if check:
                    check()
                yield i, fn(*shared, chunk)
            return
        from dask.distributed import wait

        scattered = [self.client.scatter(s, broadcast=True) for s in shared]
        futures = {self.client.submit(fn, *scattered, chunk, pure=False): i for i, chunk in enumerate(chunks)}
        pending = set(futures)
        try:
            while pending:
                try:  # wake up every 0.5 s to check for signals (dask's wait raises when nothing finished)
                    done, pending = wait(pending, timeout=0.5, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for fut in done:
                    yield futures[fut], fut.result()
                if check:
                    check()
        finally:
            for fut in pending:
                fut.cancel()

    def close(self) -> None:
        """Close the client and a cluster of our own."""
        if self.client is not None:
            with contextlib.suppress(Exception):
                self.client.close()
        if self.cluster is not None:
            with contextlib.suppress(Exception):
                self.cluster.close()


@contextlib.contextmanager
def executor(
    workers: int | None = None, address: str | None = None, timeout: float = CONNECT_TIMEOUT_S
) -> Iterator[Executor]:
    """The executor of the module docstring, closed on exit: local without ``workers`` and ``address``.

    Raises ExecutorError for both ``workers`` and ``address`` given, Dask not installed, or a
    scheduler not reachable within ``timeout`` seconds.
    """
    if workers and address:
        raise ExecutorError("give --dask ADDRESS or --workers N, not both", field="--dask")
    if not workers and not address:
        ex = Executor("local", 1, info={"executor": "local"})
        yield ex
        return
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ExecutorError(
            "--dask/--workers need the optional dependency dask.distributed: pip install 'auvctl[distributed]'",
            field="--dask" if address else "--workers",
        ) from None
    cluster = None
    try:
        if address:
            try:
                client = Client(address, timeout=timeout)
            except (OSError, TimeoutError) as exc:
                raise ExecutorError(
                    f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({type(exc).__name__}: {exc})",
                    field="--dask",
                ) from None
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
        n = len(client.scheduler_info().get("workers", {})) or (workers or 1)
        info = {"executor": "dask", "scheduler": client.scheduler.address, "workers": n}
        ex = Executor("dask", n, client, cluster, info)
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise
    try:
        yield ex
    finally:
        ex.close()


__all__ = ["CONNECT_TIMEOUT_S", "Executor", "ExecutorError", "chunk_size", "executor"]

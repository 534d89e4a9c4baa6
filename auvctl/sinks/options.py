"""Which log files a run writes, and the factory that makes their sinks.

The app layer builds a :class:`SinkOptions` from the command line (``--no-rerun``,
``--no-mcap``, ``--log-every``, ``--live``, ``--live-timeout``, ``--mcap-profile``) and calls
:func:`make_sinks`; with :func:`prestart` called first thing (before the scenario is checked
and numba starts), the Rerun worker's ``import rerun`` runs beside numba's start-up.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from auvctl.sinks.base import Sink
from auvctl.vocab import McapProfile

if TYPE_CHECKING:
    from auvctl.sinks.rerun.worker import RerunWorker

RRD_NAME, MCAP_NAME = "run.rrd", "run.mcap"


@dataclass(frozen=True)
class SinkOptions:
    """Which log files a run writes, and how.

    Parameters
    ----------
    rerun, mcap : bool
        Write ``run.rrd`` / ``run.mcap``.
    log_every : int
        Keep sample 0 and every N-th sample in both files.
    live : bool
        Also stream the Rerun recording to a viewer (``live_url``, or a spawned one).
    live_timeout_s : float
        At most this long [s] for connecting to the viewer and for each block's flush to it.
    mcap_profile : McapProfile
        ``json`` (Foxglove) or ``ros2`` (CDR for ROS 2 tools).
    live_url : str, optional
        The viewer's gRPC address (``rerun+http://127.0.0.1:9876/proxy``).
    rerun_worker : bool
        Write the ``.rrd`` in a worker process (see :mod:`auvctl.sinks.rerun.worker`).
    """

    rerun: bool = True
    mcap: bool = True
    log_every: int = 1
    live: bool = False
    live_timeout_s: float = 2.0
    mcap_profile: McapProfile = McapProfile.JSON
    live_url: str | None = None
    rerun_worker: bool = True

    def files(self) -> dict[str, int]:
        """Log file kind (``rrd``, ``mcap``) -> log_every, for the files written.

        Returns
        -------
        dict of str to int
            One entry per file the options write (none when both are off).
        """
        return {k: self.log_every for k, on in (("rrd", self.rerun), ("mcap", self.mcap)) if on}


def prestart(options: SinkOptions) -> RerunWorker | None:
    """Start the Rerun worker now (it imports rerun while the caller goes on), or None when the
    options write no ``.rrd`` in a worker. Hand it to :func:`make_sinks`; a worker never used
    must be ended with ``worker.close("invalid", "")`` (it also exits when this process does).

    Parameters
    ----------
    options : SinkOptions
        The run's log options: a worker is started only when ``rerun`` and ``rerun_worker`` are
        both on.

    Returns
    -------
    RerunWorker or None
        The started worker (its ``import rerun`` still under way), or None.
    """
    if not (options.rerun and options.rerun_worker):
        return None
    from auvctl.sinks.rerun.worker import RerunWorker

    return RerunWorker()


def make_sinks(run_dir: Path, options: SinkOptions, worker: RerunWorker | None = None) -> list[Sink]:
    """The sinks of ``options`` writing into ``run_dir`` (``run.rrd``, ``run.mcap``).

    Parameters
    ----------
    run_dir : Path
        The run's directory.
    options : SinkOptions
        Which files to write and how (decimation, live viewer, MCAP profile).
    worker : RerunWorker, optional
        A worker from :func:`prestart` (else the Rerun sink starts its own at ``open``).

    Returns
    -------
    list of Sink
        Not opened yet.
    """
    sinks: list[Sink] = []
    run_dir = Path(run_dir)
    if options.rerun:
        from auvctl.sinks.rerun.sink import RerunSink

        sinks.append(
            RerunSink(
                run_dir / RRD_NAME,
                log_every=options.log_every,
                live=options.live,
                live_url=options.live_url,
                live_timeout_s=options.live_timeout_s,
                worker=worker if worker is not None else options.rerun_worker,
            )
        )
    if options.mcap:
        from auvctl.sinks.mcap.sink import McapSink

        sinks.append(McapSink(run_dir / MCAP_NAME, log_every=options.log_every, profile=options.mcap_profile))
    return sinks

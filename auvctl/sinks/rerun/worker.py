"""The ``.rrd`` written in a worker process, so that ``import rerun`` (~0.5 s) and the encoding run
beside the simulation instead of in front of it.

The run's process starts the worker (``python -m auvctl.sinks.rerun.worker``) and sends it
frames (:mod:`auvctl.sinks.rerun.wire`: JSON and raw arrays) on its standard input:
``("open", opening)``, ``("write", batch)``, ``("close", status, message)``, ``("sync",)``; the
worker answers on its standard output:
``("warning", text)``, ``("error", text)``, ``("synced",)``, ``("closed", steps_logged)``.

Robustness (each point is tested in tests/sinks/test_sinks_rerun_worker.py):

- the worker runs in its own session, so a Ctrl-C at the terminal reaches the run only (which
  then closes the file properly); it also ignores SIGINT;
- when its standard input ends without a ``close`` (the run's process was killed, even with
  SIGKILL), it finalises the file with status ``interrupted`` and exits: no orphan, no file
  without its footer;
- the run never waits on a dead or stuck worker: every wait polls the process and has a
  timeout, and a worker that died or stopped answering is a sink error naming its exit code and
  the end of its standard error (kept in a temporary file, never a pipe that could fill);
- at most ``QUEUE_BLOCKS`` blocks wait to be sent, so memory stays bounded when the worker is
  slower than the simulation.
"""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from typing import IO, Any

from auvctl.sinks.rerun import wire

QUEUE_BLOCKS = 4
STALL_TIMEOUT_S = 60.0  # the worker took no block for this long: it is stuck
CLOSE_TIMEOUT_S = 120.0  # closing: the worker has at most QUEUE_BLOCKS blocks left to write


def serve(inp: IO[bytes], out: IO[bytes]) -> int:
    """The worker's loop (see the module docstring); returns the exit code.

    After an error (sent as ``("error", traceback)``) every message but ``close`` is ignored.

    Parameters
    ----------
    inp : binary file
        Where the run's frames arrive (the worker's standard input).
    out : binary file
        Where the answers go (the worker's standard output).

    Returns
    -------
    int
        0: the loop ends on ``close`` or at the end of ``inp`` (then the file is finalised with
        status ``interrupted``).
    """
    rec = None
    failed = False
    said = 0

    def tell_warnings() -> None:
        nonlocal said
        if rec is not None:
            for w in rec.warnings[said:]:
                wire.send(out, ("warning", w))
            said = len(rec.warnings)

    while True:
        msg = wire.receive(inp)
        if msg is None:  # the run's process is gone: finalise what we have
            if rec is not None and not failed:
                rec.close("interrupted", "the run's process ended without closing the log (killed?)")
            return 0
        try:
            if failed and msg[0] != "close":
                continue
            if msg[0] == "open":
                from auvctl.sinks.rerun.recorder import RrdRecorder

                rec = RrdRecorder(msg[1])
            elif msg[0] == "write":
                assert rec is not None
                rec.write(msg[1])
            elif msg[0] == "sync":
                wire.send(out, ("synced",))
            elif msg[0] == "close":
                if rec is not None and not failed:
                    rec.close(msg[1], msg[2])
                tell_warnings()
                wire.send(out, ("closed", rec.steps_logged if rec is not None else 0))
                return 0
            tell_warnings()
        except Exception:
            failed = True
            wire.send(out, ("error", traceback.format_exc()))


def main() -> int:
    """Entry point of the worker process: rerun is imported at once, before the first message
    (the run's process is starting numba meanwhile)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import auvctl.sinks.rerun.recorder  # noqa: F401 - imports rerun, the blueprint and the entities

    code = serve(sys.stdin.buffer, sys.stdout.buffer)
    # The file is final (flushed, footer written, closed by the recorder's disconnect) and the
    # answer sent: leave at once, without the interpreter's teardown (~0.1 s with rerun loaded)
    # nor rerun's wait for a live viewer that went away.
    sys.stdout.flush()
    os._exit(code)


class WorkerError(RuntimeError):
    """The worker died, stopped answering, or failed to write the file."""


class RerunWorker:
    """The run's side of a worker process: started at once, fed blocks, closed once.

    Parameters
    ----------
    stall_timeout_s : float
        The worker is stuck, and killed, when it takes no block for this long [s] while the
        queue is full.
    close_timeout_s : float
        At most this long [s] for the worker to finalise the file at :meth:`close`.
    """

    def __init__(self, stall_timeout_s: float = STALL_TIMEOUT_S, close_timeout_s: float = CLOSE_TIMEOUT_S):
        self.stall_timeout_s = stall_timeout_s
        self.close_timeout_s = close_timeout_s
        self._stderr = tempfile.TemporaryFile()  # noqa: SIM115 - read when the worker fails, closed in _reap
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "auvctl.sinks.rerun.worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            start_new_session=True,
            env=dict(os.environ),
        )
        self.warnings: list[str] = []
        self._failure: str | None = None
        self._queue: queue.Queue = queue.Queue(maxsize=QUEUE_BLOCKS)
        self._replies: queue.Queue = queue.Queue()
        self._sender = threading.Thread(target=self._send_loop, name="rerun-worker-send", daemon=True)
        self._reader = threading.Thread(target=self._read_loop, name="rerun-worker-read", daemon=True)
        self._sender.start()
        self._reader.start()
        self.closed = False

    @property
    def pid(self) -> int:
        """The worker's process id."""
        return self.proc.pid

    def _send_loop(self) -> None:
        assert self.proc.stdin is not None
        while True:
            item = self._queue.get()
            if item is None:
                break
            try:
                self.proc.stdin.write(item)
                self.proc.stdin.flush()
            except (BrokenPipeError, OSError, ValueError):
                self._failure = self._failure or self._death("while taking a block")
                break
        with contextlib.suppress(OSError, ValueError):
            self.proc.stdin.close()

    def _read_loop(self) -> None:
        assert self.proc.stdout is not None
        while True:
            msg = wire.receive(self.proc.stdout)
            if msg is None:
                self._replies.put(("eof",))
                return
            if msg[0] == "warning":
                self.warnings.append(msg[1])
            elif msg[0] == "error":
                self._failure = self._failure or f"the Rerun worker failed: {msg[1].strip().splitlines()[-1]}"
            else:
                self._replies.put(msg)

    def _death(self, doing: str) -> str:
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.proc.wait(timeout=2.0)
        code = self.proc.poll()
        self._stderr.seek(0)
        tail = self._stderr.read()[-600:].decode(errors="replace").strip()
        state = f"exit code {code}" if code is not None else "still running"
        return f"the Rerun worker ({state}) went away {doing}" + (f": {tail}" if tail else "")

    def send(self, *msg: Any) -> None:
        """Queue one message for the worker; raises :class:`WorkerError` if it failed or is stuck.

        Blocks while ``QUEUE_BLOCKS`` frames wait, at most ``stall_timeout_s``.

        Parameters
        ----------
        *msg
            The message: its kind (``"open"``, ``"write"``, ``"sync"``, ``"close"``) and its
            data, encoded with :func:`~auvctl.sinks.rerun.wire.encode`.

        Raises
        ------
        WorkerError
            The worker failed, died, or took no frame for ``stall_timeout_s`` (it is killed).
        """
        if self._failure:
            raise WorkerError(self._failure)
        frame = wire.encode(list(msg))
        t0 = time.monotonic()
        while True:
            if self._failure:
                raise WorkerError(self._failure)
            try:
                self._queue.put(frame, timeout=0.2)
                return
            except queue.Full:
                if self.proc.poll() is not None:
                    self._failure = self._death("while the run was sending")
                elif time.monotonic() - t0 > self.stall_timeout_s:
                    self.kill()
                    self._failure = f"the Rerun worker took no block for {self.stall_timeout_s:g} s: stopped"

    def sync(self, timeout_s: float = CLOSE_TIMEOUT_S) -> None:
        """Wait until the worker has handled everything sent so far.

        Parameters
        ----------
        timeout_s : float
            At most this long [s] for the worker's answer.

        Raises
        ------
        WorkerError
            The worker failed, died, or did not answer within ``timeout_s``.
        """
        self.send("sync")
        deadline = time.monotonic() + timeout_s
        while not self._failure:
            try:
                reply = self._replies.get(timeout=0.2)
            except queue.Empty:
                if time.monotonic() > deadline:
                    self._failure = f"the Rerun worker did not answer within {timeout_s:g} s"
                continue
            if reply[0] == "synced":
                return
            if reply[0] == "eof":
                self._failure = self._death("while the run waited for it")
        raise WorkerError(self._failure)

    def close(self, status: str, message: str) -> None:
        """Have the worker finalise the file, wait for it (bounded) and reap it. Idempotent.

        Parameters
        ----------
        status : str
            How the run ended (``ok``, ``diverged``, ``interrupted``, ``error``, ``invalid``):
            recorded in the file.
        message : str
            The reason to go with ``status`` (empty when there is none).

        Raises
        ------
        WorkerError
            The worker failed, died or did not finish in time (it is then killed).
        """
        if self.closed:
            return
        self.closed = True
        try:
            if not self._failure:
                self.send("close", str(status), str(message))
            with contextlib.suppress(queue.Full):
                self._queue.put(None, timeout=1.0)
            deadline = time.monotonic() + self.close_timeout_s
            while not self._failure:
                try:
                    reply = self._replies.get(timeout=0.2)
                except queue.Empty:
                    if time.monotonic() > deadline:
                        self._failure = f"the Rerun worker did not finish within {self.close_timeout_s:g} s"
                    continue
                if reply[0] == "closed":
                    break
                if reply[0] == "eof":
                    self._failure = self._failure or self._death("before finalising the file")
            if self._failure:
                self.kill()
                raise WorkerError(self._failure)
        finally:
            self._reap()

    def kill(self) -> None:
        """End the worker now (by its process id)."""
        with contextlib.suppress(ProcessLookupError):
            self.proc.kill()

    def _reap(self) -> None:
        # After "closed" the file is final; a worker still alive a moment later is only letting
        # go of a live viewer connection (rerun waits up to 5 s for one that cannot connect).
        try:
            self.proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            self.kill()
            self.proc.wait(timeout=10)
        for s in (self.proc.stdout, self.proc.stdin):
            with contextlib.suppress(OSError, ValueError):
                if s is not None:
                    s.close()
        self._stderr.close()


if __name__ == "__main__":
    sys.exit(main())

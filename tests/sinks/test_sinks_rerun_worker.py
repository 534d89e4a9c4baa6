"""The Rerun sink never stops a run: no viewer, a viewer that goes away, a worker that dies, a run
process killed with SIGKILL. Every process a test starts is ended by its id."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from auvctl.sinks import RerunSink, read_rrd
from auvctl.sinks.rerun.worker import WorkerError
from tests.readers import free_port, start_server, verify, wait_for_port
from tests.synthetic import make_blocks, make_meta

GUARD_S = 120  # a hang fails the test instead of the suite (not a timing assertion)


def finish_within(fn, seconds: float = GUARD_S):
    """Run ``fn`` in a thread; fail if it has not returned after ``seconds`` (it would hang)."""
    out: dict = {}

    def target():
        try:
            out["value"] = fn()
        except BaseException as exc:
            out["error"] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), f"still running after {seconds} s: it would block the run"
    if "error" in out:
        raise out["error"]
    return out.get("value")


def run_sink(path: Path, blocks, **kw) -> RerunSink:
    sink = RerunSink(path, **kw)
    sink.open(make_meta())
    for b in blocks:
        sink.write(b)
    sink.close("ok")
    return sink


@pytest.mark.parametrize("worker", [True, False])
def test_no_viewer_at_the_address_is_one_warning_and_the_file_is_written(tmp_path, worker):
    blocks = make_blocks(n=1500, size=500)
    url = f"rerun+http://127.0.0.1:{free_port()}/proxy"  # nothing listens there
    path = tmp_path / "run.rrd"
    sink = finish_within(lambda: run_sink(path, blocks, live_url=url, live_timeout_s=0.5, worker=worker))
    assert len(sink.warnings) == 1 and "no live viewer" in sink.warnings[0] and url in sink.warnings[0]
    verify(path)
    assert read_rrd(path)["step"].tolist() == list(range(1500))


def test_a_viewer_that_goes_away_is_one_warning_and_the_file_goes_on(tmp_path):
    """In this process (worker=False), so the viewer surely goes away after the first blocks were
    sent to it; the worker runs the same recorder."""
    blocks = make_blocks(n=3000, size=500)
    port = free_port()
    server = start_server(port)
    try:
        wait_for_port(port, server)
        path = tmp_path / "run.rrd"
        sink = RerunSink(path, live_url=f"rerun+http://127.0.0.1:{port}/proxy", live_timeout_s=0.5, worker=False)
        sink.open(make_meta())
        for b in blocks[:2]:
            sink.write(b)
        server.kill()  # the viewer goes away mid-run
        server.wait(timeout=30)

        def rest():
            for b in blocks[2:]:
                sink.write(b)
            sink.close("ok")

        finish_within(rest)
        assert len(sink.warnings) == 1 and "went away" in sink.warnings[0], sink.warnings
        verify(path)
        assert read_rrd(path)["step"].size == 3000
    finally:
        if server.poll() is None:
            server.kill()
            server.wait(timeout=30)


def test_a_dead_worker_is_a_sink_error_not_a_hang(tmp_path):
    blocks = make_blocks(n=3000, size=300)
    sink = RerunSink(tmp_path / "run.rrd")
    sink.open(make_meta())
    sink.write(blocks[0])
    assert sink.worker is not None
    sink.worker.kill()  # by its pid
    sink.worker.proc.wait(timeout=30)

    def rest():
        with pytest.raises(WorkerError, match="went away"):
            for b in blocks[1:]:
                sink.write(b)
            sink.close("ok")
        with contextlib.suppress(WorkerError):  # when a write raised, close reports it too
            sink.close("error", "the worker died")
        sink.close("error", "again")  # closed once: nothing more

    finish_within(rest)
    assert sink.worker.proc.returncode is not None  # reaped


def test_a_failing_worker_says_why(tmp_path):
    """A file the worker cannot create: the error names it, at the next call. (The sink itself
    refuses anything already at its path before the worker sees it: nothing is written through.)"""
    from auvctl.sinks.rerun.sink import opening
    from auvctl.sinks.rerun.worker import RerunWorker

    target = tmp_path / "a-directory.rrd"
    target.mkdir()
    with pytest.raises(FileExistsError):
        run_sink(target, make_blocks(n=600, size=300))

    def run():
        worker = RerunWorker()
        try:
            with pytest.raises(WorkerError, match=r"a-directory\.rrd"):
                worker.send("open", opening(RerunSink(target), make_meta()))
                worker.sync()
        finally:
            worker.kill()

    finish_within(run)


SCRIPT = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from tests.synthetic import make_blocks, make_meta
    from auvctl.sinks import RerunSink
    sink = RerunSink(Path(sys.argv[1]))
    sink.open(make_meta())
    for b in make_blocks(n=2000, size=500):
        sink.write(b)
    sink.worker.sync()  # the worker holds every block: now kill this process
    print(sink.worker.pid, flush=True)
    time.sleep(600)  # killed by the test long before
    """
)


def _gone(pid: int) -> bool:
    """The process has exited (a zombie left to a parent that does not reap counts as exited)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")


def test_a_run_killed_with_sigkill_still_leaves_a_finalised_rrd(tmp_path):
    """The worker sees its input end, finalises the file with status interrupted, and exits."""
    path = tmp_path / "run.rrd"
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(path)], stdout=subprocess.PIPE, cwd=root, env=dict(os.environ, CI="1")
    )
    worker_pid = None
    try:
        assert proc.stdout is not None
        worker_pid = int(proc.stdout.readline())
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + GUARD_S
        while not _gone(worker_pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _gone(worker_pid), "the worker did not exit after its run was killed"
        verify(path)
        d = read_rrd(path)
        assert d["step"].tolist() == list(range(2000)) and "/run/status" in d["entities"]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
        if worker_pid is not None and not _gone(worker_pid):
            os.kill(worker_pid, signal.SIGKILL)


def test_make_sinks_with_a_prestarted_worker(tmp_path):
    """prestart starts the worker before anything is known of the run; make_sinks hands it to
    the Rerun sink; an unused prestarted worker closes and exits."""
    from auvctl.sinks import McapSink, SinkOptions, make_sinks, prestart

    options = SinkOptions(log_every=2)
    worker = prestart(options)
    assert worker is not None
    rerun_sink, mcap_sink = make_sinks(tmp_path, options, worker)
    assert isinstance(rerun_sink, RerunSink) and isinstance(mcap_sink, McapSink)
    blocks = make_blocks(n=1000, size=500)
    for s in (rerun_sink, mcap_sink):
        s.open(make_meta())
        for b in blocks:
            s.write(b)
    finish_within(lambda: [s.close("ok") for s in (rerun_sink, mcap_sink)])
    assert rerun_sink.worker is worker and worker.proc.returncode == 0
    verify(tmp_path / "run.rrd")
    assert read_rrd(tmp_path / "run.rrd")["step"].tolist() == list(range(0, 1000, 2))
    assert prestart(SinkOptions(rerun=False)) is None and prestart(SinkOptions(rerun_worker=False)) is None
    unused = prestart(options)
    assert unused is not None
    finish_within(lambda: unused.close("invalid", "the scenario was refused"))
    assert unused.proc.returncode == 0

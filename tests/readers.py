"""The files' own readers and Rerun's viewer server, as the tests use them (shared by tests/sinks
and tests/app): ``rerun mcap check``, ``rerun rrd verify``, and a headless gRPC server."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

RERUN = shutil.which("rerun") or str(Path(__file__).resolve().parents[1] / ".venv" / "bin" / "rerun")


def mcap_check(path: Path) -> str:
    env = dict(os.environ, CI="1")  # rerun's analytics are off when CI is set
    out = subprocess.run([RERUN, "mcap", "check", str(path)], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def verify(path: Path) -> None:
    env = dict(os.environ, CI="1")
    out = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, env=env, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "1 file verified without error." in text, text  # rerun 0.41 prints this on stderr


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, proc: subprocess.Popen, deadline_s: float = 60.0) -> None:
    """Until something accepts connections on ``port`` (the server ``proc`` started)."""
    import socket
    import time

    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        assert proc.poll() is None, "the viewer server exited"
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"nothing listens on port {port} after {deadline_s} s")


def start_server(port: int) -> subprocess.Popen:
    """A headless Rerun gRPC server: rerun's binary itself, not the ``rerun`` entry point (a Python
    wrapper whose child would outlive a kill of the wrapper)."""
    import rerun_cli

    binary = Path(rerun_cli.__file__).resolve().parent / "rerun"
    env = dict(os.environ, CI="1")
    return subprocess.Popen(
        [str(binary), "--serve-grpc", "--port", str(port), "--headless"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

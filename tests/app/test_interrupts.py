"""Every command acts on SIGINT and SIGTERM within about a second, whatever its law costs a sample.

Each test starts the real CLI in a process of its own, signals it by pid once it has written its
manifest, and waits for it: exit 130 within the time promised, an ``interrupted`` manifest, and
every sample computed before the signal in the files. The laws cover the classes of cost: a
law on the Python path taking 2 s a sample (only a run abandoned inside a sample stops in time),
and a cheap law on the Python path over a 2000 s horizon (the check between samples).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvctl.sinks.mcap.reader import read_mcap

ROOT = Path(__file__).resolve().parents[2]
# the CLI, with the tests' slow controller registered (tests.synthetic:Slow, 2 s a sample)
CLI = [sys.executable, "-c", "from auvctl import controllers; controllers._BUILTIN['slow'] = 'tests.synthetic:Slow'; "
       "from auvctl.cli import main; main()"]  # fmt: skip
STOP_WITHIN_S = 3.0  # the bound for a Python-path run (about a second, with a loaded machine's margin)


def _env() -> dict[str, str]:
    return {**os.environ, "CI": "1", "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def _delivered(pid: int, sig: int, timeout: float = 5.0) -> None:
    """Wait until the kernel has handed ``sig`` to process ``pid`` (it leaves the pending sets of
    /proc/PID/status), so that a later signal cannot overtake it. Two signals pending at once are
    run in the order of their numbers by CPython (SIGINT before SIGTERM), not in the order sent:
    on a loaded machine a process not scheduled for 0.05 s would see them swapped."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            lines = Path(f"/proc/{pid}/status").read_text().splitlines()
        except OSError:
            return  # the process has ended
        masks = [int(ln.split()[1], 16) for ln in lines if ln.startswith(("SigPnd:", "ShdPnd:"))]
        if not any(m >> (sig - 1) & 1 for m in masks):
            return
        time.sleep(0.005)


def _signal_when_started(args: list[str], manifest: Path, signals: list[int], after: float = 1.0):
    """Start the CLI, wait for ``manifest`` (the command has begun), then ``after`` seconds, send
    ``signals`` 0.05 s apart, each once the one before was delivered (:func:`_delivered`); return
    (exit code, seconds from the first signal to exit, stderr)."""
    proc = subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env(), cwd=ROOT)
    try:
        deadline = time.monotonic() + 300  # numba's first compile of a loop on a busy machine
        while time.monotonic() < deadline and not manifest.exists() and proc.poll() is None:
            time.sleep(0.05)
        assert manifest.exists(), proc.communicate(timeout=60)[1].decode()
        time.sleep(after)
        t0 = time.monotonic()
        for i, sig in enumerate(signals):
            if i:
                _delivered(proc.pid, signals[i - 1])
                time.sleep(0.05)
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        return proc.returncode, time.monotonic() - t0, err.decode()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize(
    ("law", "sigs"),
    [
        (["-c", "slow", "--set", "duration=20"], [signal.SIGINT]),  # 2 s a sample: abandoned mid-sample
        (["-c", "slow", "--set", "duration=20"], [signal.SIGTERM]),
        (["-c", "hsmc", "--engine", "python", "--set", "duration=2000"], [signal.SIGINT]),  # between samples
        (["-c", "hsmc", "--engine", "python", "--set", "duration=2000"], [signal.SIGTERM, signal.SIGINT]),  # twice
    ],
    ids=["slow-SIGINT", "slow-SIGTERM", "python-2000s-SIGINT", "python-2000s-twice"],
)
def test_a_python_path_run_stops_within_seconds_of_a_signal(tmp_path, law, sigs):
    out = tmp_path / "r"
    code, took, err = _signal_when_started(["run", "case1", *law, "--no-rerun", "--out", str(out)], out / "run.json",
                                           sigs, after=3.0)  # fmt: skip
    assert code == 130, err
    assert took < STOP_WITHIN_S, took
    m = json.loads((out / "run.json").read_text())
    assert m["status"] == "interrupted" and m["exit_code"] == 130
    assert signal.Signals(sigs[0]).name in m["message"]
    assert m["engine"] == "python"
    t = read_mcap(out / "run.mcap")["t"]  # every sample computed is in the file, and the manifest says so
    assert len(t) == m["samples"] >= 1 and t[-1] == pytest.approx(m["t_end"])
    assert not (out / ".auvctl.lock").exists()


def test_an_interrupted_comparison_stops_and_writes_what_it_has(tmp_path):
    out = tmp_path / "c"
    code, took, err = _signal_when_started(
        ["compare", "case1", "--controllers", "slow,hsmc", "--set", "duration=20", "--no-rerun", "--out", str(out)],
        out / "slow" / "run.json",
        [signal.SIGINT],
    )
    assert code == 130, err
    assert took < STOP_WITHIN_S, took
    comp = json.loads((out / "compare.json").read_text())
    assert comp["exit_code"] == 130 and "SIGINT" in comp["interrupted"]
    assert [r["status"] for r in comp["runs"]] == ["interrupted"]  # hsmc never started
    assert any("not run: hsmc" in w for w in comp["warnings"])
    assert not (out / "hsmc").exists()
    assert json.loads((out / "slow" / "run.json").read_text())["status"] == "interrupted"


def test_an_interrupted_sweep_of_a_slow_law_stops_within_seconds(tmp_path):
    out = tmp_path / "s"
    code, took, err = _signal_when_started(
        [
            "sweep",
            "case1",
            "-c",
            "slow",
            "--runs",
            "4",
            "--vary",
            "vehicle.m=5%",
            "--set",
            "duration=20",
            "--no-plot",
            "--out",
            str(out),
        ],
        out / "sweep.json",
        [signal.SIGTERM],
        after=3.0,
    )
    assert code == 130, err
    assert took < STOP_WITHIN_S, took
    m = json.loads((out / "sweep.json").read_text())
    assert m["status"] == "interrupted" and "SIGTERM" in m["message"]
    assert not (out / ".auvctl.lock").exists()

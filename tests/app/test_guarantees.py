"""What a run promises about its directory, its files and its manifest, under concurrency and faults.

Each test names the promise of the README's "Guarantees" section it backs.
"""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from auvctl.app import files
from auvctl.app.files import OutputError, output_dir
from auvctl.cli import app

runner = CliRunner()
CLI = [sys.executable, "-c", "from auvctl.cli import main; main()"]


def _env():
    return dict(os.environ, CI="1")


# -- a directory of its own ------------------------------------------------------------------------


def test_simultaneous_runs_each_get_their_own_valid_directory(tmp_path):
    """Guarantee: two runs never share a directory. Eight runs started at the same moment, three
    times over, with the same default name: every one exits 0 into a directory of its own."""
    for round_ in range(3):
        root = tmp_path / f"round{round_}"
        root.mkdir()
        procs = [
            subprocess.Popen(
                [*CLI, "run", "case1", "-c", "hsmc", "--set", "duration=2", "--json", "--no-rerun"],
                cwd=root,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                env=_env(),
            )
            for _ in range(8)
        ]
        outs = []
        try:
            for p in procs:
                out, err = p.communicate(timeout=180)
                assert p.returncode == 0, err.decode()
                outs.append(json.loads(out))
        finally:
            for p in procs:
                if p.poll() is None:
                    p.kill()
                    p.wait()
        dirs = {m["run_id"] for m in outs}
        assert len(dirs) == 8, dirs
        for name in dirs:
            d = root / "logs" / name
            manifest = json.loads((d / "run.json").read_text())
            assert manifest["status"] == "ok" and manifest["samples"] == 201
            assert not (d / files.LOCK).exists()
            from mcap.reader import make_reader

            with open(d / "run.mcap", "rb") as fh:
                assert sum(1 for _ in make_reader(fh, validate_crcs=True).iter_messages(topics=["/auv/state"])) == 201


def test_output_dir_never_hands_one_name_to_two_claimants(tmp_path):
    """The same default name requested by 16 threads at once: 16 distinct directories."""
    got: list[Path] = []
    lock = threading.Lock()

    def claim():
        d = output_dir(None, "same-name", root=tmp_path, what="run")
        with lock:
            got.append(d)

    threads = [threading.Thread(target=claim) for _ in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len({d.name for d in got}) == 16


def test_a_directory_in_use_is_refused_and_a_stale_lock_is_taken_over(tmp_path):
    out = tmp_path / "x"
    d = output_dir(out, "x")
    with pytest.raises(OutputError, match="another auvctl command is writing there"):
        output_dir(out, "x", force=True)
    files.release(d)
    # a lock left by a process that no longer exists (killed) does not block the next command
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / files.LOCK).write_text(f"{dead.pid}\n")
    assert output_dir(out, "x", force=True) == out


# -- --force replaces exactly a run's files --------------------------------------------------------


def test_force_never_writes_through_a_link_and_leaves_no_earlier_file(tmp_path):
    """Guarantee: --force replaces exactly the files of a run, never follows a link, and leaves no
    file of an earlier run that a later command could take for its own."""
    out = tmp_path / "X"
    assert runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "duration=1", "--out", str(out)]).exit_code == 0
    assert (out / "run.rrd").exists() and (out / "run.mcap").exists()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / "run.rrd").unlink()
    (out / "run.rrd").symlink_to(victim)
    (out / "notes.txt").write_text("the user's own file")
    r = runner.invoke(app, ["run", "case2", "-c", "backstepping", "--set", "duration=1", "--out", str(out),
                            "--force", "--no-rerun", "--no-mcap"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert victim.read_text() == "precious"  # the link's target is untouched
    assert not (out / "run.rrd").exists() and not (out / "run.rrd").is_symlink()  # the link is gone
    assert not (out / "run.mcap").exists()  # case 1's file does not survive to be mistaken for case 2's
    assert (out / "notes.txt").read_text() == "the user's own file"  # nothing else is touched
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["scenario"]["name"] == "case2" and manifest["files"] == {}
    # and a report of that directory cannot be built from case 1's data
    assert runner.invoke(app, ["report", str(out)]).exit_code == 2


def test_out_that_is_a_link_is_refused(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "duration=1", "--out", str(link)])
    assert r.exit_code == 2 and "symbolic link" in r.output
    assert list(real.iterdir()) == []


def test_create_new_refuses_a_planted_link(tmp_path):
    (tmp_path / "f").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(FileExistsError):
        files.create_new(tmp_path / "f")
    assert not (tmp_path / "elsewhere").exists()


def _writers():
    """Every writer of a claimed directory's files that is not a sink: (name, write(path))."""
    from matplotlib.figure import Figure

    from auvctl.app.sweep import files as sweep_files
    from auvctl.safeio import save_figure, write_new

    rows = [{"run": 0, "grid_point": 0, "draw": 0, "seed": 1, "samples": 3, "status": "ok", "x_final": 0.5}]
    return [
        ("write_new (report.md, summary.json, best.toml, schema)", lambda p: write_new(p, "text\n")),
        ("save_figure (report figures, hist.png, tune plots)", lambda p: save_figure(Figure(), p)),
        ("runs.csv", lambda p: sweep_files.write_csv(p, rows, (), ())),
        ("runs.parquet", lambda p: sweep_files.write_parquet(p, rows, (), ())),
    ]


@pytest.mark.parametrize("index", range(4))
def test_no_writer_follows_a_planted_link_or_replaces_a_file(tmp_path, index):
    name, write = _writers()[index]
    link, target = tmp_path / "out", tmp_path / "elsewhere"
    link.symlink_to(target)  # dangling: a plain open(..., "w") would create `target` through it
    with pytest.raises(FileExistsError):
        write(link)
    assert not target.exists(), name
    existing = tmp_path / "existing"
    existing.write_text("the user's")
    with pytest.raises(FileExistsError):
        write(existing)
    assert existing.read_text() == "the user's", name
    fresh = tmp_path / "fresh"
    write(fresh)  # and a new path is written
    assert fresh.stat().st_size > 0, name


# -- a truthful final status ----------------------------------------------------------------------


def test_a_run_that_diverges_at_its_first_sample_is_diverged(tmp_path):
    """Guarantee: a divergence at any sample, the first included, is status diverged, exit 3."""
    out = tmp_path / "r"
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "initial.u=5000", "--out", str(out)])
    assert r.exit_code == 3, r.output
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "diverged" and manifest["samples"] == 1 and manifest["metrics"] is None
    assert "max_velocity" in manifest["message"]


def test_memory_error_mid_run_is_a_truthful_error(tmp_path, monkeypatch):
    """Guarantee: every path out of a run ends its manifest; MemoryError included."""
    from auvctl.sim import engine

    real_blocks = engine.Simulation.blocks

    def blocks(self, *args, **kw):
        it = real_blocks(self, *args, **kw)
        yield next(it)
        raise MemoryError("simulated")

    monkeypatch.setattr(engine.Simulation, "blocks", blocks)
    out = tmp_path / "r"
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "duration=150", "--out", str(out)])
    assert r.exit_code == 1
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "error" and "MemoryError" in manifest["message"]
    assert manifest["samples"] == 10_000 and "MemoryError" in (out / "traceback.txt").read_text()


def test_a_full_disk_still_records_the_final_status(tmp_path, monkeypatch):
    """The final manifest is written in the room its first version reserved when the atomic
    rename cannot get space, and the traceback goes into the manifest when traceback.txt cannot
    be written."""
    from auvctl.app import run as run_mod
    from auvctl.sinks import McapSink

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(McapSink, "write", full)
    real_write = run_mod.Manifest.write
    calls = {"n": 0}

    def write(self):
        calls["n"] += 1
        if calls["n"] > 1:  # the start succeeds, then the disk is full
            full()
        real_write(self)

    monkeypatch.setattr(run_mod.Manifest, "write", write)
    real_open = open

    def open_(path, *a, **k):
        if str(path).endswith("traceback.txt"):
            full()
        return real_open(path, *a, **k)

    monkeypatch.setattr("builtins.open", open_)
    out = tmp_path / "r"
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "duration=1", "--out", str(out), "--no-rerun"])
    monkeypatch.undo()
    assert r.exit_code == 1
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "error" and manifest["message"].startswith("no space left on device: ")
    # a full disk is not a bug: no traceback; the message says what the files hold (the MCAP sink
    # failed on its first block: nothing)
    assert "traceback" not in manifest and "the files hold 0 samples" in manifest["message"]
    assert not (out / "traceback.txt").exists()


def test_a_read_only_home_still_runs(tmp_path):
    """numba's cache falls back to a private temporary directory when the home cannot be written."""
    home = tmp_path / "home"
    home.mkdir()
    home.chmod(0o500)
    env = {k: v for k, v in _env().items() if k not in ("XDG_CACHE_HOME", "NUMBA_CACHE_DIR")}
    env["HOME"] = str(home)
    out = tmp_path / "r"
    try:
        cmd = [
            *CLI,
            "run",
            "case1",
            "-c",
            "openloop",
            "--set",
            "duration=1",
            "--out",
            str(out),
            "--no-rerun",
            "--no-mcap",
        ]
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    finally:
        home.chmod(0o700)
    if os.geteuid() == 0:  # root writes through a read-only mode: the fallback is not reached, the run must pass
        assert p.returncode == 0, p.stderr
    else:
        assert p.returncode == 0 and "numba's cache" in p.stderr, p.stderr
    assert json.loads((out / "run.json").read_text())["status"] == "ok"


# -- bounded memory and disk ------------------------------------------------------------------------


def test_a_run_beyond_the_budget_is_refused_before_it_starts(tmp_path):
    """Guarantee: a run whose memory or files would exceed limits.max_memory_mb / max_disk_mb is
    refused with exit 2 and the numbers, and writes nothing."""
    out = tmp_path / "r"
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "duration=100000", "--out", str(out)])
    assert r.exit_code == 2
    text = " ".join(r.output.split())
    assert "limits.max_disk_mb = 4096" in text and "--log-every" in text and "MB" in text
    assert not out.exists()
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "limits.max_steps=200000000", "--set",
                            "duration=1000000", "--set", "limits.max_memory_mb=1000", "--no-rerun", "--no-mcap",
                            "--out", str(out)])  # fmt: skip
    assert r.exit_code == 2
    text = " ".join(r.output.split())
    assert "limits.max_memory_mb = 1000" in text and "100,000,001 samples" in text
    assert not out.exists()
    # the same run fits when the files are thinned and the budget raised
    r = runner.invoke(app, ["run", "case1", "-c", "hsmc", "--set", "duration=20000", "--set", "dt=0.05",
                            "--out", str(out), "--no-rerun", "--log-every", "100"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert json.loads((out / "run.json").read_text())["samples"] == 400_001


@pytest.mark.parametrize("controller", ["openloop", "hsmc", "pid"])
def test_the_memory_estimate_bounds_what_a_run_really_takes(tmp_path, controller):
    """The budget's memory per sample bounds a run's measured peak: the peak RSS of a 2,000,001-sample
    run less that of a 1,000,001-sample one (the interpreter, modules and blocks cancel) is at most
    the estimates' difference. A first short run fills numba's cache, so no compilation inflates
    either peak. Only the bound is asserted (the kernel does not always keep cold pages resident:
    this machine runs DAMON's proactive reclaim). The metrics take one block at a time, so what
    grows is the time axis the run keeps (8 B a sample); before they did, 433 B a sample."""
    from auvctl.app import budget
    from auvctl.app.plan import build
    from auvctl.app.run import make_simulation
    from auvctl.app.run_kept import kept_diagnostics
    from auvctl.scenario import load

    # the run's own high-water mark (VmHWM, KiB), not ru_maxrss: Linux carries the parent's RSS at fork
    # into a child's ru_maxrss across exec, and this test process is larger than the runs measured
    code = ("from auvctl.cli import main\ntry:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            "print(next(ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')))")  # fmt: skip

    def peak_kb(duration: int) -> int:
        args = ["run", "case1", "-c", controller, "--set", f"duration={duration}", "--no-rerun", "--no-mcap", "-q",
                "--out", str(tmp_path / f"r{duration}")]  # fmt: skip
        p = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300,
                           env={**os.environ, "CI": "1"})  # fmt: skip
        assert p.returncode == 0, p.stderr
        return int(p.stdout.split()[-1])

    plan = build(load("case1").scenario, controller)
    sim = make_simulation("auto", plan)
    assert kept_diagnostics(plan) == ()  # so the run keeps no diagnostic per sample: kept_columns = 0

    def est(samples: int) -> int:
        return budget.estimate(samples, sim.spec.controller.info_width(), sim.block_size, {}, kept_columns=0).memory

    peak_kb(1)  # compiles the law and the loop into the cache if they are not there yet
    small, large = peak_kb(10_000), peak_kb(20_000)
    assert small > 100_000, small  # a real peak (the interpreter, numpy, numba: over 100 MB), not a floor
    grown = (large - small) * 1024
    allowed = est(2_000_001) - est(1_000_001)
    assert grown <= allowed, (grown, allowed)


def test_the_estimate_bounds_what_a_run_really_writes(tmp_path):
    from auvctl.app import budget

    out = tmp_path / "r"
    assert runner.invoke(app, ["run", "case1", "-c", "hsmc", "--out", str(out)]).exit_code == 0
    for kind, name in (("mcap", "run.mcap"), ("rrd", "run.rrd")):
        size = (out / name).stat().st_size
        estimated = budget.estimate(10_001, 11, 10_000, {kind: 1}).disk
        assert size <= estimated, (name, size, estimated)


# -- sweeps keep their work -------------------------------------------------------------------------


def test_an_unreachable_scheduler_is_a_clear_error_within_seconds(tmp_path):
    t0 = time.monotonic()
    r = runner.invoke(app, ["sweep", "case1", "-c", "hsmc", "--runs", "2", "--dask", "tcp://127.0.0.1:1",
                            "--out", str(tmp_path / "s")])  # fmt: skip
    assert r.exit_code == 2 and "cannot reach the Dask scheduler" in " ".join(r.output.split())
    assert time.monotonic() - t0 < 30
    assert not (tmp_path / "s").exists()


def test_an_interrupted_sweep_keeps_its_finished_runs(tmp_path):
    out = tmp_path / "s"
    cmd = [*CLI, "sweep", "case1", "-c", "hsmc", "--runs", "4000", "--chunk-size", "10", "--vary", "vehicle.m=5%",
           "--set", "duration=20", "--out", str(out), "--no-plot"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (out / "sweep.json").exists():
            time.sleep(0.05)
        time.sleep(2.0)
        proc.send_signal(2)  # SIGINT
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["status"] == "interrupted" and 0 < manifest["runs_done"] < 4000
    import csv

    with (out / "runs.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == manifest["runs_done"] and all(r["status"] == "ok" for r in rows)


# -- bad data is a clear error ----------------------------------------------------------------------


def test_report_on_a_manifest_that_is_not_ours_is_exit_2(tmp_path):
    d = tmp_path / "r"
    d.mkdir()
    (d / "run.json").write_text("[1, 2]")
    r = runner.invoke(app, ["report", str(d)])
    assert r.exit_code == 2 and "not a manifest auvctl wrote" in " ".join(r.output.split())

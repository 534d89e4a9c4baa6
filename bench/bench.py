"""auvctl's benchmark: the compiled engine against a plain-numpy baseline, and the CLI all in.

    python bench/bench.py [--json] [--batch-runs 1000] [--skip-cli] [--repeat 7] [--only gym]
                          [--league | --league-only]

Everything runs on case 1 (scenarios/case1.toml: 10,001 samples) unless said otherwise, and every
figure is the best of several repetitions (the machine is shared; the minimum is the figure least
disturbed by others). Measured in this process:

- baseline: a plain per-step numpy implementation of the HSMC closed loop, written the way one
  would write it from the paper (matrices rebuilt and solved each step, RK4), us per step. It is
  the only other implementation of the equations in the repository; the package never imports it;
- the compiled loop alone (``run_block`` on one block of the whole run), single run, hsmc,
  backstepping and the baselines pid and lqr (on case 1's actuated surge and sway: see
  ``BASELINES``), us per step, and ``Simulation.run()`` end to end (inputs, loop, blocks);
- batch: ``simulate_batch`` over N runs with drawn masses on every CPU, us per run-step, loop
  only (no metrics) and with the sweep's per-run metrics;
- logging: the Rerun and MCAP sinks on case 1's real HSMC trajectory;
- gym (``--only gym`` runs this section alone): the vector environment of ``auvctl/case1-v0``
  through ``gymnasium.make_vec(..., num_envs=1024, vectorization_mode="vector_entry_point")``,
  env-steps per second (wall clock) with a random policy whose actions are drawn beforehand (the
  policy's own time excluded), and whether every reward was finite; the single environment's
  step, us;
- cold start: compiling the HSMC law and its loop into an empty cache, in a fresh process;
  warm: loading them from the cache;
- subprocesses, all in through the CLI: ``auvctl --help``; ``auvctl run case1 -c hsmc`` warm, both
  files; a 1,000,000-step run without log files, differenced against a 10,000-step one (us per
  step); a 1000-run ``auvctl sweep``, differenced against 100 runs (us per run-step); the first
  ``auvctl run case1 -c hsmc`` with an empty numba cache; ``load_run`` of a 300,001-sample run
  (``--set duration=3000``) in each MCAP profile, in a fresh process: seconds all in and peak RSS.

With ``--league`` (or ``--league-only``): ``auvctl league standard --seed 0`` all in, in a fresh
process with a warm numba cache, once (it takes minutes; issue 22's target: <= 15 min on this machine).

Targets (issue "One source of truth"): single run <= 0.4 us/step (issue 20: pid and lqr <= 0.5);
batch of 1000 <= 0.1 us per run-step on 2 threads; warm `auvctl run case1 -c hsmc` with both files
<= 1.0 s; CLI long run <= 0.6 us/step; CLI sweep <= 0.2 us/run-step; cold first run <= 5 s.
Targets (issue "One source of truth"): single run <= 0.4 us/step; batch of 1000 <= 0.1 us per
run-step on 2 threads; warm `auvctl run case1 -c hsmc` with both files <= 1.0 s; CLI long run
<= 0.6 us/step; CLI sweep <= 0.2 us/run-step; cold first run <= 5 s. Issue 25: the vector
environment >= 1,000,000 env-steps/s with 1,024 environments. Issue 24: ``load_run`` of the
300,001-sample run <= 5 s and <= 1 GB in both profiles.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# The baseline's 4x4 solves must not start OpenBLAS's thread pool: its threads spin for a while
# after each call and, on 2 cores, steal the CPU from the figures measured after it (0.44 instead
# of 0.25 us/step for the compiled loop). Set before numpy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
AUVCTL = [sys.executable, "-c", "from auvctl.cli import main; main()"]


# -- the baseline: how anyone would write the HSMC loop in numpy -----------------------------------


def baseline_hsmc(p: dict, gains: dict, ref, ref_dot, dist, x0, dt, steps):
    """Case 1 (surge, sway actuated), HSMC of Eqs. (21)-(28), RK4, per-step numpy."""
    m, xg, yg = p["m"], p["x_g"], p["y_g"]
    A = {k: -v for k, v in p.items() if k.endswith("dot")}  # the file's SNAME signs: M_A = -[X_udot ...]
    M = np.array(  # Eq. (3) as printed: M_RB + M_A, not symmetric
        [
            [m + A["X_udot"], 0.0, A["X_wdot"], -m * yg],
            [0.0, m + A["Y_vdot"], 0.0, A["Y_rdot"] + m * xg],
            [A["Z_udot"], 0.0, m + A["Z_wdot"], 0.0],
            [-m * yg, m * xg + A["N_vdot"], 0.0, p["I_z"] + A["N_rdot"]],
        ]
    )
    dl = np.abs([p["X_u"], p["Y_v"], p["Z_w"], p["N_r"]])
    dq = np.abs([p["X_uu"], p["Y_vv"], p["Z_ww"], p["N_rr"]])
    a, b = [0, 1], [2, 3]

    def C(nu):
        u, v, _, r = nu
        a1, a2 = M[0, 0] * u, M[1, 1] * v
        return np.array(
            [
                [0, -m * r, 0, -m * xg * r - a2],
                [m * r, 0, 0, -m * yg * r + a1],
                [0, 0, 0, 0],
                [m * xg * r + a2, m * yg * r - a1, 0, 0],
            ]
        )

    def D(nu):
        Dm = np.diag(dl + dq * np.abs(nu))
        Dm[1, 3] = -p["Y_r"]
        return Dm

    def J(psi):
        c, s = np.cos(psi), np.sin(psi)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])

    def f(x, tau):
        nu = x[4:]
        return np.concatenate([J(x[3]) @ nu, np.linalg.solve(M, tau - (C(nu) + D(nu)) @ nu)])

    def control(x, r, rd):
        nu = x[4:]
        M11, M12, M21, M22 = M[np.ix_(a, a)], M[np.ix_(a, b)], M[np.ix_(b, a)], M[np.ix_(b, b)]
        M22i = np.linalg.inv(M22)
        Mbar = M11 - M12 @ M22i @ M21
        g1 = np.linalg.inv(Mbar)
        g2 = -M22i @ M21 @ g1
        CD = C(nu) + D(nu)
        Cb1 = CD[np.ix_(a, a)] - M12 @ M22i @ CD[np.ix_(b, a)]
        Cb2 = CD[np.ix_(a, b)] - M12 @ M22i @ CD[np.ix_(b, b)]
        f1 = g1 @ (-Cb1 @ nu[a] - Cb2 @ nu[b])
        f2 = -M22i @ (M21 @ f1 + CD[np.ix_(b, a)] @ nu[a] + CD[np.ix_(b, b)] @ nu[b])
        eta_dot = J(x[3]) @ nu
        S1 = gains["k1"] * (x[a] - r[a]) + nu[a]
        S2 = gains["k2"] * (x[b] - r[b]) + nu[b]
        S = gains["lam"] * S1 + gains["beta"] * S2
        h1 = gains["k1"] * (eta_dot[a] - rd[a]) + f1
        h2 = gains["k2"] * (eta_dot[b] - rd[b]) + f2
        G = gains["lam"] * g1 + gains["beta"] * g2
        return -np.linalg.solve(
            G, gains["lam"] * h1 + gains["beta"] * h2 + gains["k"] * S + gains["delta"] * np.sign(S)
        )

    x = np.array(x0, dtype=float)
    out = np.empty((steps + 1, 8))
    for k in range(steps + 1):
        out[k] = x
        tau = np.zeros(4)
        tau[a] = control(x, ref[k], ref_dot[k])
        tau = tau + dist[k]
        if k == steps:
            break
        k1 = f(x, tau)
        k2 = f(x + dt / 2 * k1, tau)
        k3 = f(x + dt / 2 * k2, tau)
        k4 = f(x + dt * k3, tau)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return out


# -- helpers ----------------------------------------------------------------------------------------


# The baselines of issue 20 on case 1: they control (pid) or regulate (lqr) only the actuated DOFs there,
# since heave and yaw have no input (both refuse case 1 as it stands).
BASELINES = {
    "pid": ['controllers.pid.dofs=["surge", "sway"]'],
    "lqr": ['controllers.lqr.dofs=["surge", "sway"]'],
}


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def subprocess_time(
    cmd: list[str], repeat: int = 1, env: dict | None = None, cwd: Path | None = None
) -> tuple[float, int, str]:
    best, rc, err = float("inf"), 0, ""
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd or ROOT)
        best = min(best, time.perf_counter() - t0)
        rc, err = proc.returncode, proc.stderr[-400:]
    return best, rc, err


def loop_only(spec, repeat: int) -> float:
    """us per step of the compiled loop on the whole run as one block (inputs made beforehand)."""
    from auvctl.sim import Simulation
    from auvctl.sim.inputs import InputStream

    sim = Simulation(spec, block_size=spec.samples)
    p = sim.prepared
    U = InputStream(spec).block(0, spec.samples)
    R = np.empty((sim._rows, spec.samples))  # the channels, the parts' and the law's Info rows
    done = np.zeros(1, dtype=np.int64)

    def once():
        p.entry(p.law, spec.controller.gains, spec.plant, spec.model, spec.actuators, spec.parts, spec.mission,
                spec.limits, spec.dt, 0, spec.steps, sim._initial_carry(), U, R, done)  # fmt: skip

    return best_of(once, repeat) / spec.samples * 1e6


def parts_cost(runs: int, repeat: int, log) -> dict:
    """The BlueROV2 Heavy helix (eight thrusters, allocation every sample, HSMC): single and batch."""
    from auvctl.app.plan import build
    from auvctl.scenario import from_document, load
    from auvctl.sim.batch import cpu_count, simulate_batch

    sc = load("bluerov2-heavy-helix").scenario
    spec = build(sc, "hsmc").spec
    us_loop = loop_only(spec, repeat)
    rng = np.random.default_rng(0)
    doc = sc.model_dump(mode="json")
    short = [f"duration={sc.duration / 10!r}"]  # 1001 samples a run: the batch stays a few seconds
    specs = [build(from_document(doc, overrides=[*short, f"vehicle.m={m!r}"]), "hsmc").spec
             for m in (13.5 * (1 + 0.1 * rng.uniform(-1, 1, runs))).tolist()]  # fmt: skip
    simulate_batch(specs[:4])
    t_batch = best_of(lambda: simulate_batch(specs), max(2, repeat // 2))
    per = runs * specs[0].samples
    out = {"loop_us_per_step": us_loop, "batch_runs": runs, "batch_us_per_run_step": t_batch / per * 1e6}
    batch = out["batch_us_per_run_step"]
    log(f"bluerov2-heavy-helix (8 thrusters): loop {us_loop:.3f} us/step; batch {runs} runs x "
        f"{specs[0].samples} samples on {cpu_count()} threads {batch:.3f} us/run-step")  # fmt: skip
    return out


def log_cost(spec, repeat: int, log) -> dict:
    """Time the Rerun and MCAP sinks on case 1's real trajectory, log_every 1 and 10."""
    from auvctl.app.manifest import software
    from auvctl.sim import Simulation
    from auvctl.sinks import McapSink, RerunSink
    from auvctl.sinks.base import RunMeta

    sim = Simulation(spec)
    blocks = list(sim.blocks())
    meta = RunMeta(run_id="bench-case1-hsmc", scenario_name=spec.name, controller="hsmc", dt=spec.dt,
                   actuated=tuple(spec.controller.split.actuated), scenario={"name": spec.name},
                   software=software(), info_labels=sim.info_labels)  # fmt: skip

    def once(sink) -> float:
        t0 = time.perf_counter()
        sink.open(meta)
        for b in blocks:
            sink.write(b)
        sink.close("ok")
        return time.perf_counter() - t0

    from auvctl.sinks.rerun.worker import RerunWorker

    def worker_sink(path, log_every):  # as a run does: the worker started (and rerun imported) beforehand
        worker = RerunWorker()
        worker.sync()
        return RerunSink(path, log_every=log_every, worker=worker)

    makers = (
        ("rerun_in_process", lambda p, e: RerunSink(p, log_every=e, worker=False), "r.rrd"),
        ("rerun_worker", worker_sink, "w.rrd"),
        ("mcap", lambda p, e: McapSink(p, log_every=e), "r.mcap"),
    )
    out: dict = {}
    with tempfile.TemporaryDirectory() as d:
        for every in (1, 10):
            row = {}
            for name, make, fname in makers:
                best = float("inf")
                for k in range(max(2, repeat // 2)):
                    path = Path(d) / f"{every}-{k}-{fname}"
                    best = min(best, once(make(path, every)))
                row[name] = {"ms": best * 1e3, "MB": path.stat().st_size / 1e6}
            row["total_ms"] = row["rerun_worker"]["ms"] + row["mcap"]["ms"]
            out[f"log_every_{every}"] = row
            log(f"logging case 1 (log_every {every}): rerun in-process {row['rerun_in_process']['ms']:.0f} ms, "
                f"in the run's process with the worker {row['rerun_worker']['ms']:.0f} ms, "
                f"{row['rerun_worker']['MB']:.2f} MB; "
                f"mcap {row['mcap']['ms']:.0f} ms, {row['mcap']['MB']:.2f} MB")  # fmt: skip
    return out


def metrics_cost(spec, repeat: int, log) -> dict:
    """Time the run's metrics and the tuner's objective on case 1's real HSMC trajectory."""
    from auvctl.metrics import objective_terms, tracking_metrics
    from auvctl.sim import Simulation

    traj = Simulation(spec).run()
    act = spec.controller.split.actuated
    n = 20
    t_track = best_of(lambda: [tracking_metrics(traj, actuated=act) for _ in range(n)], repeat) / n
    t_obj = best_of(lambda: [objective_terms(traj, ("x", "y", "psi"), act) for _ in range(n)], repeat) / n
    out = {"tracking_metrics_ms": t_track * 1e3, "objective_terms_ms": t_obj * 1e3}
    log(f"metrics of case 1 (10,001 samples): tracking_metrics {out['tracking_metrics_ms']:.2f} ms, "
        f"objective_terms {out['objective_terms_ms']:.2f} ms")  # fmt: skip
    return out


def cold_start(log) -> dict:
    """Compile the HSMC law and its loop into an empty cache (fresh process), then load them."""
    code = ("import time; t=time.perf_counter(); from auvctl.scenario import load; from auvctl.app.plan import build; "
            "from auvctl.sim import Simulation; p=build(load('case1').scenario, 'hsmc'); t1=time.perf_counter(); "
            "Simulation(p.spec); print(time.perf_counter()-t1, t1-t)")  # fmt: skip
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "XDG_CACHE_HOME": cache}
        env.pop("NUMBA_CACHE_DIR", None)
        cold = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env).stdout.split()
        warm = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env).stdout.split()
    out = {"compile_s": float(cold[0]), "load_s": float(warm[0]), "imports_s": float(warm[1])}
    log(f"hsmc law + loop: compile {out['compile_s']:.2f} s into an empty cache, load {out['load_s']:.3f} s "
        f"(imports before that {out['imports_s']:.2f} s)")  # fmt: skip
    return out


def cli(log, repeat: int) -> dict:
    out: dict = {}
    env = {**os.environ, "CI": "1"}
    with tempfile.TemporaryDirectory() as d:
        t_help, _, _ = subprocess_time([*AUVCTL, "--help"], repeat, env)
        subprocess_time([*AUVCTL, "run", "case1", "-c", "hsmc", "--out", f"{d}/warmup"], 1, env)
        runs = [
            subprocess_time([*AUVCTL, "run", "case1", "-c", "hsmc", "--out", f"{d}/r{k}"], 1, env)
            for k in range(repeat)
        ]
        t_run = min(r[0] for r in runs)
        out["help_s"], out["run_case1_hsmc_s"], out["run_rc"] = t_help, t_run, runs[0][1]
        log(f"auvctl --help: {t_help:.3f} s; auvctl run case1 -c hsmc (warm, both files): {t_run:.2f} s")
        # a long single run without log files, differenced: us per step all in
        t_short = min(subprocess_time([*AUVCTL, "run", "case1", "-c", "hsmc", "--no-rerun", "--no-mcap",
                                       "--out", f"{d}/s{k}"], 1, env)[0] for k in range(repeat))  # fmt: skip
        t_long = min(subprocess_time([*AUVCTL, "run", "case1", "-c", "hsmc", "--no-rerun", "--no-mcap",
                                      "--set", "duration=10000", "--out", f"{d}/l{k}"], 1, env)[0]
                     for k in range(max(2, repeat // 3)))  # fmt: skip
        out["long_run_us_per_step"] = (t_long - t_short) / (1_000_000 - 10_000) * 1e6
        log(f"long run (1,000,000 steps, no files) vs 10,000 steps: {out['long_run_us_per_step']:.3f} us/step all in")

        # a sweep, differenced: us per run-step all in
        def sweep(n, k):
            return subprocess_time([*AUVCTL, "sweep", "case1", "-c", "hsmc", "--runs", str(n), "--vary",
                                    "vehicle.m=10%", "--no-plot", "--out", f"{d}/sw{n}-{k}"], 1, env)[0]  # fmt: skip

        t100 = min(sweep(100, k) for k in range(2))
        t1000 = min(sweep(1000, k) for k in range(2))
        out["sweep_us_per_run_step"] = (t1000 - t100) / (900 * 10_001) * 1e6
        out["sweep_1000_s"] = t1000
        log(f"sweep 1000 runs: {t1000:.1f} s; vs 100 runs: {out['sweep_us_per_run_step']:.3f} us/run-step all in")
        # the first run on a fresh machine: an empty numba cache
        with tempfile.TemporaryDirectory() as cache:
            env_cold = {**env, "XDG_CACHE_HOME": cache}
            env_cold.pop("NUMBA_CACHE_DIR", None)
            t_cold, rc, _ = subprocess_time([*AUVCTL, "run", "case1", "-c", "hsmc", "--out", f"{d}/cold"], 1, env_cold)
        out["cold_first_run_s"] = t_cold
        log(f"first auvctl run case1 -c hsmc, empty numba cache: {t_cold:.1f} s (exit {rc})")
    return out


# A process's own peak RSS [KiB]: its memory's high-water mark since exec (VmHWM). Not ru_maxrss:
# Linux carries a parent's RSS at fork into the child's ru_maxrss across exec, so a child of this
# (large) bench process would report at least the bench's own size.
PEAK_KIB = "int(next(ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')))"


def load_run_cost(log, repeat: int) -> dict:
    """``load_run`` of a 300,001-sample run (case 1, 3000 s) in each MCAP profile, in a fresh process."""
    code = ("import sys, time; t = time.perf_counter(); from pathlib import Path; from auvctl.app.recorded "
            f"import load_run; load_run(Path(sys.argv[1])); print(time.perf_counter() - t, {PEAK_KIB})")  # fmt: skip
    out: dict = {}
    with tempfile.TemporaryDirectory() as d:
        for profile in ("json", "ros2"):
            run = f"{d}/{profile}"
            subprocess_time([*AUVCTL, "run", "case1", "-c", "hsmc", "--set", "duration=3000", "--no-rerun",
                             "--mcap-profile", profile, "-q", "--out", run])  # fmt: skip
            t, rc, _ = subprocess_time([sys.executable, "-c", code, run], repeat)
            peak = subprocess.run([sys.executable, "-c", code, run], capture_output=True, text=True).stdout.split()
            mb = float(peak[1]) / 1024 if peak else float("nan")  # VmHWM: KiB
            out[profile] = {"s": t, "rc": rc, "peak_mb": mb}
            log(f"load_run of 300,001 samples ({profile} profile): {t:.2f} s all in, peak {mb:.0f} MB")
    return out


def long_run_memory(log) -> dict:
    """Peak memory of a 10,000,001-sample run (case 1, 100,000 s) writing both files every 10th
    sample: the process's peak RSS (:data:`PEAK_KIB`) and its Rerun worker's (``ru_maxrss`` of its
    children: an upper bound, it counts the run's RSS when the worker started), in a fresh process."""
    code = ("import resource, sys, time; from auvctl.cli import main\nt = time.perf_counter()\ntry:\n    main()\n"
            f"except SystemExit as e:\n    rc = e.code\nprint(time.perf_counter() - t, rc, {PEAK_KIB}, "
            "resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")  # fmt: skip
    with tempfile.TemporaryDirectory() as d:
        args = ["run", "case1", "-c", "hsmc", "--set", "duration=100000", "--log-every", "10", "-q", "--out", f"{d}/r"]
        env = {**os.environ, "CI": "1"}
        p = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env)
    s, rc, own, worker = p.stdout.split()[-4:]
    out = {"s": float(s), "rc": int(rc or 0), "peak_mb": int(own) / 1024, "worker_peak_mb": int(worker) / 1024}
    log(f"run of 10,000,001 samples, both files every 10th: {out['s']:.1f} s, peak {out['peak_mb']:.0f} MB "
        f"(Rerun worker {out['worker_peak_mb']:.0f} MB), exit {out['rc']}")  # fmt: skip
    return out


def league_cost(log) -> dict:
    """``auvctl league standard --seed 0`` in a fresh process, wall time [s] (once: minutes)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "league"
        t, rc, err = subprocess_time([*AUVCTL, "league", "standard", "--seed", "0", "--out", str(out)])
        doc = json.loads((out / "league.json").read_text()) if (out / "league.json").exists() else {}
    cells = [c for c in doc.get("cells", []) if c.get("status") == "ok"]
    log(f"league standard: {t:.1f} s wall, {len(cells)} cells finished, exit {rc}" + (f": {err}" if rc else ""))
    return {"standard_s": t, "cells": len(cells), "rc": rc}


def gym_bench(log, repeat: int, num_envs: int = 1024, steps: int = 1000) -> dict:
    """Env-steps per second of the vector environment, and us per step of the single one (module docstring).

    Timed in 2 x ``repeat`` stretches of ``steps`` steps (1024 x 1000 env-steps, a few tenths of a second
    each): on a shared machine the best of many short stretches is the figure least disturbed.
    """
    import gymnasium

    import auvctl.gym  # noqa: F401  (registers the ids)

    envs = gymnasium.make_vec("auvctl/case1-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (64, num_envs, envs.single_action_space.shape[0]))  # the policy, drawn beforehand
    for j in range(8):  # compile (or load from the cache) and warm up
        envs.step(actions[j])
    finite = True
    resets = 0

    def run():
        nonlocal finite, resets
        for j in range(steps):
            _, rew, term, trunc, _ = envs.step(actions[j % 64])
            finite = finite and bool(np.isfinite(rew).all())
            resets += int(term.sum() + trunc.sum())

    best, cpu = float("inf"), float("inf")
    for _ in range(2 * repeat):  # best_of, with the process's CPU time of the same repetition
        t0, c0 = time.perf_counter(), time.process_time()
        run()
        best, cpu = min(best, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    envs.close()
    rate = num_envs * steps / best
    cpu_us = cpu / (num_envs * steps) * 1e6  # CPU time per env-step, all threads: what a busy machine inflates least
    env = gymnasium.make("auvctl/case1-v0").unwrapped
    a = np.zeros(env.action_space.shape)

    def episode_start():  # 2,000 steps after a reset (an episode of case 1 has 10,000)
        env.reset(seed=0)
        for _ in range(2000):
            env.step(a)

    single = best_of(episode_start, repeat) / 2000 * 1e6
    env.close()
    out = {
        "num_envs": num_envs,
        "steps_timed": steps,
        "env_steps_per_s": rate,
        "finite_rewards": finite,
        "episodes_ended": resets,
        "cpu_us_per_env_step": cpu_us,
        "env_steps_per_s_on_free_cpus": len(os.sched_getaffinity(0)) / cpu_us * 1e6,
        "single_env_us_per_step": single,
        "load_average_1min": os.getloadavg()[0],
    }
    log(
        f"gym: {num_envs} vector envs (case1): {rate:,.0f} env-steps/s (best of {2 * repeat} x {steps} steps), "
        f"rewards finite: {finite}; {cpu_us:.3f} CPU-us per env-step (so "
        f"{out['env_steps_per_s_on_free_cpus']:,.0f}/s on {len(os.sched_getaffinity(0))} free CPUs); "
        f"single env {single:.1f} us/step; load average {out['load_average_1min']:.1f}"
    )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--batch-runs", type=int, default=1000)
    ap.add_argument("--baseline-steps", type=int, default=2000, help="steps of the baseline loop timed")
    ap.add_argument("--repeat", type=int, default=7, help="repetitions of each timing (the best is kept)")
    ap.add_argument("--skip-cli", action="store_true")
    ap.add_argument("--league", action="store_true", help="also time `auvctl league standard` (minutes)")
    ap.add_argument("--league-only", action="store_true", help="time only `auvctl league standard`")
    ap.add_argument("--only", choices=["gym"], help="run this section alone")
    args = ap.parse_args()
    res: dict = {"machine": {"cpus": len(os.sched_getaffinity(0)), "python": sys.version.split()[0]}}
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    if args.league_only:
        res["league"] = league_cost(log)
        res["targets"] = {"league_standard_le_900s": res["league"]["standard_s"] <= 900 and res["league"]["rc"] == 0}
        log("targets: " + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in res["targets"].items()))
        if args.json:
            print(json.dumps(res, indent=2))
        return
    R = args.repeat
    if args.only == "gym":
        res["gym"] = gym_bench(log, R)
        res["targets"] = {"gym_ge_1M_env_steps_per_s": res["gym"]["env_steps_per_s"] >= 1e6}
        if args.json:
            print(json.dumps(res, indent=2))
        return

    from auvctl.app.plan import build
    from auvctl.scenario import from_document, load
    from auvctl.sim import Simulation
    from auvctl.sim.batch import cpu_count, simulate_batch
    from auvctl.sim.inputs import InputStream

    res["cold"] = cold_start(log)
    sc = load("case1").scenario
    spec = build(sc, "hsmc").spec

    # the baseline, on the same inputs
    U = InputStream(spec).block(0, spec.samples)
    ref, ref_dot, dist = U[0:4].T, U[4:8].T, U[16:20].T  # U is channels x samples
    g = build(sc, "hsmc").controller.params
    gains = {"k1": g.k1, "k2": g.k2, "lam": g.lam, "beta": g.beta, "k": g.k, "delta": g.delta}
    nb = args.baseline_steps
    t_base = best_of(lambda: baseline_hsmc(sc.vehicle.coefficients(), gains, ref, ref_dot, dist, sc.initial.vector(),
                                           sc.dt, nb), 2)  # fmt: skip
    traj_b = baseline_hsmc(sc.vehicle.coefficients(), gains, ref, ref_dot, dist, sc.initial.vector(), sc.dt, nb)
    us_base = t_base / (nb + 1) * 1e6
    res["baseline_numpy_hsmc_us_per_step"] = us_base
    log(f"baseline (plain numpy, hsmc): {us_base:.1f} us/step ({nb} steps)")

    res["single"] = {}
    for name in ("hsmc", "backstepping", *BASELINES):
        sp = build(load("case1", BASELINES[name]).scenario if name in BASELINES else sc, name).spec
        us_loop = loop_only(sp, R)
        t_run = best_of(lambda sp=sp: Simulation(sp).run(), R)
        us_run = t_run / sp.samples * 1e6
        entry = {"loop_us_per_step": us_loop, "run_us_per_step": us_run, "speedup_vs_baseline": us_base / us_loop}
        if name == "hsmc":
            traj = Simulation(sp).run()
            entry["max_rel_dev_baseline"] = float(np.max(np.abs(traj_b[:, :4] - traj.eta[: nb + 1]) /
                                                         (1 + np.abs(traj.eta[: nb + 1]))))  # fmt: skip
        res["single"][name] = entry
        log(f"{name}: loop {us_loop:.3f} us/step ({us_base / us_loop:.0f}x the baseline), Simulation.run() "
            f"{us_run:.3f} us/step" + (f"; vs the baseline max rel. dev. {entry['max_rel_dev_baseline']:.1e}"
                                        if name == "hsmc" else ""))  # fmt: skip

    res["logging"] = log_cost(spec, R, log)
    res["metrics"] = metrics_cost(spec, R, log)

    # batch: N runs with drawn masses, on every CPU
    N = args.batch_runs
    rng = np.random.default_rng(0)
    doc = sc.model_dump(mode="json")
    t0 = time.perf_counter()
    specs = [build(from_document(doc, overrides=[f"vehicle.m={m!r}"]), "hsmc").spec
             for m in (18.5 * (1 + 0.1 * rng.uniform(-1, 1, N))).tolist()]  # fmt: skip
    t_build = time.perf_counter() - t0
    simulate_batch(specs[:4])
    t_batch = best_of(lambda: simulate_batch(specs), max(2, R // 2))
    from auvctl.app.sweep.execute import _metric_row

    def measured():
        return simulate_batch(specs, reduce=lambda tr: _metric_row(tr, ("surge", "sway"), 0.02))

    t_measured = best_of(measured, 2)
    per = N * spec.samples
    b = res["batch"] = {
        "runs": N,
        "threads": cpu_count(),
        "us_per_run_step": t_batch / per * 1e6,
        "with_metrics_us_per_run_step": t_measured / per * 1e6,
        "build_ms_per_run": t_build / N * 1e3,
    }
    log(
        f"batch: {N} runs x {spec.samples} samples on {cpu_count()} threads: {t_batch:.2f} s, "
        f"{b['us_per_run_step']:.3f} us/run-step; with the sweep's metrics {b['with_metrics_us_per_run_step']:.3f}; "
        f"building a run {b['build_ms_per_run']:.2f} ms"
    )

    res["parts"] = parts_cost(args.batch_runs, R, log)

    res["gym"] = gym_bench(log, R)
    if not args.skip_cli:
        res["cli"] = cli(log, max(3, R // 2))
        res["load_run"] = load_run_cost(log, 3)
        res["long_run_memory"] = long_run_memory(log)

    targets = {
        "single_le_0.4us": res["single"]["hsmc"]["loop_us_per_step"] <= 0.4,
        "pid_lqr_single_le_0.5us": max(res["single"][n]["loop_us_per_step"] for n in BASELINES) <= 0.5,
        "batch_le_0.1us_per_run_step": res["batch"]["us_per_run_step"] <= 0.1,
        "thrusters8_single_le_0.5us": res["parts"]["loop_us_per_step"] <= 0.5,
        "thrusters8_batch_le_0.25us_per_run_step": res["parts"]["batch_us_per_run_step"] <= 0.25,
        "gym_ge_1M_env_steps_per_s": res["gym"]["env_steps_per_s"] >= 1e6,
    }
    if "cli" in res:
        c = res["cli"]
        targets |= {
            "warm_run_le_1.0s": c["run_case1_hsmc_s"] <= 1.0,
            "cli_long_run_le_0.6us": c["long_run_us_per_step"] <= 0.6,
            "cli_sweep_le_0.2us_per_run_step": c["sweep_us_per_run_step"] <= 0.2,
            "cold_first_run_le_5s": c["cold_first_run_s"] <= 5.0,
            "load_run_300k_le_5s_1GB": all(r["s"] <= 5 and r["peak_mb"] <= 1024 for r in res["load_run"].values()),
            "run_10M_samples_le_1.5GB": max(res["long_run_memory"][k] for k in ("peak_mb", "worker_peak_mb")) <= 1536,
        }
    if args.league:
        res["league"] = league_cost(log)
        targets["league_standard_le_900s"] = res["league"]["standard_s"] <= 900 and res["league"]["rc"] == 0
    res["targets"] = targets
    log("targets: " + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in targets.items()))
    if args.json:
        print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()

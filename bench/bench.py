"""auvctl's benchmark: baseline numpy loop vs auvctl's engines, logging cost, batch throughput, CLI times.

    python bench/bench.py [--json] [--batch-runs 1000] [--skip-cli]

Everything runs on case 1 (scenarios/case1.toml, 10,001 samples). Measured in this process:

- baseline: a plain per-step numpy implementation of the HSMC closed loop, written the way one
  would write it from the paper (matrices rebuilt and inverted each step, RK4), us per step;
- reference engine (auvctl.sim.engine.Simulation) and fast engine (auvctl.sim.fast.FastSimulation),
  single run, for hsmc and backstepping, us per step (run() end to end: inputs, loop, trajectory);
- logging: the Rerun and MCAP sinks on case 1's real HSMC trajectory in blocks of 1000 (every
  step, and every 10th), ms and file sizes, beside the simulation's own time;
- batch: auvctl.sim.fast.simulate_plans over N runs with drawn masses, us per run-step;
- numba compile time (cold, empty cache dir, in a subprocess) and cached load time (subprocess);
- subprocesses: ``auvctl run case1 --controller hsmc`` (both log files), ``auvctl --help``.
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


# -- the baseline: how anyone would write the HSMC loop in numpy -----------------------------------


def baseline_hsmc(p: dict, gains: dict, ref, ref_dot, dist, x0, dt, steps):
    """Case 1 (surge, sway actuated), HSMC of Eqs. (21)-(28), RK4, per-step numpy."""
    m, xg, yg = p["m"], p["x_g"], p["y_g"]
    M = np.array(
        [
            [m + p["X_udot"], 0.0, p["X_wdot"], -m * yg],
            [0.0, m + p["Y_vdot"], 0.0, p["Y_rdot"] + m * xg],
            [p["Z_udot"], 0.0, m + p["Z_wdot"], 0.0],
            [-m * yg, m * xg + p["N_vdot"], 0.0, p["I_z"] + p["N_rdot"]],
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


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def subprocess_time(cmd: list[str], repeat: int = 1, env: dict | None = None) -> tuple[float, int, str]:
    best, rc, err = float("inf"), 0, ""
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
        rc, err = proc.returncode, proc.stderr[-400:]
    return best, rc, err


def log_cost(sc, plan, single: dict, steps: int, log) -> dict:
    """Time the Rerun and MCAP sinks on case 1's real trajectory (best of 3), log_every 1 and 10."""
    from auvctl.manifest import software
    from auvctl.sim import fast
    from auvctl.sim.trajectory import COLUMNS, Block
    from auvctl.sinks.base import RunMeta
    from auvctl.sinks.mcap_sink import McapSink
    from auvctl.sinks.rerun_sink import RerunSink

    sim = fast.FastSimulation(sc, plan.split, plan.controller)
    blocks: list[Block] = list(sim.blocks(1000))
    assert sum(len(b) for b in blocks) == steps + 1 and all(set(COLUMNS) <= set(vars(b)) for b in blocks)
    meta = RunMeta(
        run_id="bench-case1-hsmc",
        scenario_name=sc.name,
        controller="hsmc",
        dt=sc.dt,
        actuated=tuple(plan.split.actuated),
        scenario=sc.model_dump(mode="json"),
        software=software(),
        info_labels=sim.info_labels,
    )

    def once(sink) -> float:
        t0 = time.perf_counter()
        sink.open(meta)
        for b in blocks:
            sink.write(b)
        sink.close("ok")
        return time.perf_counter() - t0

    out: dict = {}
    with tempfile.TemporaryDirectory() as d:
        for every in (1, 10):
            row = {}
            for name, make, fname in (("rerun", RerunSink, "r.rrd"), ("mcap", McapSink, "r.mcap")):
                path = Path(d) / f"{every}-{fname}"
                best = min(once(make(path, log_every=every)) for _ in range(3))
                row[name] = {"ms": best * 1e3, "MB": path.stat().st_size / 1e6}
            row["total_ms"] = row["rerun"]["ms"] + row["mcap"]["ms"]
            out[f"log_every_{every}"] = row
            log(
                f"logging case 1 (log_every {every}): rerun {row['rerun']['ms']:.0f} ms, {row['rerun']['MB']:.2f} MB; "
                f"mcap {row['mcap']['ms']:.0f} ms, {row['mcap']['MB']:.2f} MB; both {row['total_ms']:.0f} ms"
            )
    sim_ref_ms = single["reference_us_per_step"] * (steps + 1) / 1e3
    sim_fast_ms = single["fast_us_per_step"] * (steps + 1) / 1e3
    out["simulation_ms"] = {"reference": sim_ref_ms, "fast": sim_fast_ms}
    log(f"  the simulation itself: reference engine {sim_ref_ms:.0f} ms, fast engine {sim_fast_ms:.0f} ms")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--batch-runs", type=int, default=1000)
    ap.add_argument("--baseline-steps", type=int, default=2000, help="steps of the baseline loop timed")
    ap.add_argument("--skip-cli", action="store_true")
    args = ap.parse_args()
    res: dict = {"machine": {"cpus": len(os.sched_getaffinity(0)), "python": sys.version.split()[0]}}
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print

    # compile times, in fresh processes
    code = "import time; t=time.perf_counter(); from auvctl.sim import fast; w=fast.warmup(); print(w)"
    with tempfile.TemporaryDirectory() as cache:
        _t_cold, _rc, err = subprocess_time([sys.executable, "-c", code], env={**os.environ, "NUMBA_CACHE_DIR": cache})
        cold = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            env={**os.environ, "NUMBA_CACHE_DIR": tempfile.mkdtemp(dir=cache)},
        ).stdout.strip()
    subprocess.run([sys.executable, "-c", code], capture_output=True)  # make sure the default cache is filled
    warm = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip()
    res["compile"] = {"cold_compile_s": float(cold), "cached_load_s": float(warm)}
    log(f"numba kernel: cold compile {float(cold):.2f} s, load from cache {float(warm):.3f} s")

    from auvctl.runner import build
    from auvctl.scenario import from_document, load
    from auvctl.sim import Simulation, fast, prepare_inputs

    fast.warmup()
    loaded = load("case1")
    sc = loaded.scenario
    steps = sc.steps

    # baseline
    plan = build(sc, "hsmc")
    inp = prepare_inputs(sc, plan.split)
    g = plan.controller.params
    gains = {"k1": g.k1, "k2": g.k2, "lam": g.lam, "beta": g.beta, "k": g.k, "delta": g.delta}
    nb = args.baseline_steps
    t_base = best_of(
        lambda: baseline_hsmc(
            sc.vehicle.coefficients(), gains, inp.ref, inp.ref_dot, inp.dist, sc.initial.vector(), sc.dt, nb
        ),
        2,
    )
    traj_b = baseline_hsmc(
        sc.vehicle.coefficients(), gains, inp.ref, inp.ref_dot, inp.dist, sc.initial.vector(), sc.dt, nb
    )
    us_base = t_base / (nb + 1) * 1e6
    res["baseline_numpy_hsmc_us_per_step"] = us_base
    log(f"baseline (plain numpy, hsmc): {us_base:.1f} us/step ({nb} steps)")

    res["single"] = {}
    for name in ("hsmc", "backstepping"):
        plan = build(sc, name)
        t_ref = best_of(lambda: Simulation(sc, plan.split, plan.controller).run(), 1)
        tr_ref = Simulation(sc, plan.split, plan.controller).run()
        t_fast = best_of(lambda: fast.FastSimulation(sc, plan.split, plan.controller).run(), 5)
        tr_fast = fast.FastSimulation(sc, plan.split, plan.controller).run()
        dev = float(np.max(np.abs(tr_ref.eta - tr_fast.eta) / (1 + np.abs(tr_ref.eta))))
        us_ref, us_fast = t_ref / (steps + 1) * 1e6, t_fast / (steps + 1) * 1e6
        entry = {
            "reference_us_per_step": us_ref,
            "fast_us_per_step": us_fast,
            "speedup_vs_baseline": us_base / us_fast,
            "max_rel_dev_fast_vs_reference": dev,
        }
        if name == "hsmc":
            entry["max_rel_dev_baseline_vs_reference"] = float(
                np.max(np.abs(traj_b[:, :4] - tr_ref.eta[: nb + 1]) / (1 + np.abs(tr_ref.eta[: nb + 1])))
            )
        res["single"][name] = entry
        log(
            f"{name}: reference {us_ref:.1f} us/step, fast {us_fast:.2f} us/step "
            f"({us_base / us_fast:.0f}x the baseline), fast vs reference max rel. dev. {dev:.1e}"
        )

    # logging: both sinks on the real case-1 HSMC trajectory, in the runner's blocks of 1000
    res["logging"] = log_cost(sc, build(sc, "hsmc"), res["single"]["hsmc"], steps, log)

    # batch
    N = args.batch_runs
    rng = np.random.default_rng(0)
    doc = sc.model_dump(mode="json")
    t0 = time.perf_counter()
    plans = []
    for m in (18.5 * (1 + 0.1 * rng.uniform(-1, 1, N))).tolist():
        p = build(from_document(doc, overrides=[f"vehicle.m={m!r}"]), "hsmc")
        plans.append((p.scenario, p.split, p.controller))
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    br = fast.simulate_plans(plans, keep="metrics")
    t_batch = time.perf_counter() - t0
    us_rs = t_batch / (N * (steps + 1)) * 1e6
    res["batch"] = {
        "runs": N,
        "threads": br.info["threads"],
        "wall_s": t_batch,
        "us_per_run_step": us_rs,
        "build_scenarios_s": t_build,
        "statuses": {s: br.status.count(s) for s in set(br.status)},
    }
    log(
        f"batch: {N} runs x {steps + 1} samples in {t_batch:.2f} s on {br.info['threads']} threads: "
        f"{us_rs:.3f} us per run-step (building the {N} validated scenarios: {t_build:.2f} s, not included)"
    )

    if not args.skip_cli:
        auvctl = str(BIN / "auvctl")
        t_help, rc_h, _ = subprocess_time([auvctl, "--help"], repeat=3)
        with tempfile.TemporaryDirectory() as d:
            t_run, rc_r, err = subprocess_time(
                [auvctl, "run", "case1", "--controller", "hsmc", "--out", str(Path(d) / "r")]
            )
            files = sorted(os.listdir(Path(d) / "r")) if (Path(d) / "r").exists() else []
        res["cli"] = {"help_s": t_help, "help_rc": rc_h, "run_case1_hsmc_s": t_run, "run_rc": rc_r, "run_files": files}
        log(
            f"auvctl --help: {t_help:.3f} s; auvctl run case1 --controller hsmc: {t_run:.2f} s (exit {rc_r}, files {files})"
        )
        if rc_r not in (0, 3):
            log(err)

    targets = {
        "single_20x_baseline": min(e["speedup_vs_baseline"] for e in res["single"].values()) >= 20,
        "batch_le_1us_per_run_step": us_rs <= 1.0,
    }
    if "cli" in res:
        targets["help_lt_0.5s"] = res["cli"]["help_s"] < 0.5
        targets["run_lt_3s"] = res["cli"]["run_case1_hsmc_s"] < 3.0
    targets["logging_lt_reference_simulation"] = (
        res["logging"]["log_every_1"]["total_ms"] < res["logging"]["simulation_ms"]["reference"]
    )
    res["targets_met"] = targets
    log("targets: " + ", ".join(f"{k} {'met' if v else 'MISSED'}" for k, v in targets.items()))
    if args.json:
        print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()

"""Synthetic test material: smooth trajectories cut into blocks, for testing the sinks without a
simulation, and ``Boom``, a controller that fails mid-run.

The actuator output differs from the command (the command clipped to +-8 N, as a saturating
actuator would) and the current is not zero, so that every force channel and the current are
told apart when read back.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from auvctl.controllers.base import NoInfo
from auvctl.controllers.openloop import OpenLoop
from auvctl.jit import law
from auvctl.sim.trajectory import Block
from auvctl.sinks.base import RunMeta

# The console script with a second SIGINT sent to itself while its exit status unwinds (in the
# ``with`` around the command in auvctl.cli.main): the window in which a late Ctrl-C could turn exit
# 130 into a death by SIGINT, reached without depending on timing.
LATE_SIGINT_CLI = [
    sys.executable,
    "-c",
    "import os, signal, time, auvctl.app.libraries as L\nleave = L.FloatingPointWarnings.__exit__\n"
    "def late(self, *exc):\n    if exc[0] is SystemExit:\n        os.kill(os.getpid(), signal.SIGINT)\n"
    "        time.sleep(0.3)\n    return leave(self, *exc)\n"
    "L.FloatingPointWarnings.__exit__ = late\nfrom auvctl.cli import main\nmain()",
]

# The console script, printing the SIGINT and SIGTERM handlers it exits with.
EXIT_HANDLERS_CLI = [
    sys.executable,
    "-c",
    "import signal, sys\nfrom auvctl.cli import main\ntry:\n    main()\nexcept SystemExit as exc:\n"
    "    print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN, signal.getsignal(signal.SIGTERM) is signal.SIG_IGN)\n"
    "    raise",
]


def make_blocks(
    n: int = 3000, dt: float = 0.01, size: int = 700, info: bool = True, current: bool = True
) -> list[Block]:
    """``n`` samples at ``dt`` in blocks of ``size``; with ``info``, a diagnostic ``S`` (2 columns)."""
    t = np.arange(n) * dt
    eta = np.stack(
        [5 * np.sin(0.05 * t), 5 * np.cos(0.05 * t) - 5, -10 + 0.5 * np.sin(0.1 * t), 0.3 * np.sin(0.2 * t)], 1
    )
    nu = np.stack([np.cos(t), np.sin(t), 0.1 * np.cos(t), 0.05 + 0 * t], 1)
    ref = eta + 0.01 * np.cos(t)[:, None]
    cmd = np.stack([10 * np.sin(t), 5 * np.cos(t), 0 * t, 0 * t], 1)
    act = np.clip(cmd, -8.0, 8.0)
    dist = np.stack([0.3 * np.sin(3 * t), 0 * t, 0 * t, 0 * t], 1)
    cur = np.stack([0.2 + 0.05 * np.sin(0.01 * t), 0.1 + 0 * t], 1) if current else np.zeros((n, 2))
    blocks = []
    for s in range(0, n, size):
        sl = slice(s, min(n, s + size))
        inf = {"S": np.stack([np.sin(t[sl]), np.cos(t[sl])], 1)} if info else {}
        blocks.append(
            Block(
                start=s,
                t=t[sl],
                eta=eta[sl],
                nu=nu[sl],
                ref=ref[sl],
                ref_dot=0 * ref[sl],
                ref_ddot=0 * ref[sl],
                error=eta[sl] - ref[sl],
                tau_cmd=cmd[sl],
                tau_act=act[sl],
                tau_dist=dist[sl],
                tau=act[sl] + dist[sl],
                current=cur[sl],
                info=inf,
            )
        )
    return blocks


def make_meta(info: bool = True) -> RunMeta:
    """The identity of a synthetic run (dt 0.01 s; diagnostics ``S``: s1, s2 with ``info``)."""
    return RunMeta(
        run_id="case1-hsmc-20261213T010203Z",
        scenario_name="case1",
        controller="hsmc",
        dt=0.01,
        actuated=("surge", "sway"),
        scenario={"name": "case1", "t_end": 30.0, "x0": [0, 0, -10, 0]},
        software={"auvctl": "0.1.0", "numpy": np.__version__},
        info_labels={"S": ("s1", "s2")} if info else {},
    )


@law
def boom_law(t, eta, nu, ref, model, gains):
    """The open loop, but it raises at t >= 0.5 s, as a buggy user controller would."""
    if t >= 0.5:
        raise RuntimeError("controller bug")
    return ref.tau_ff, NoInfo()


class Boom(OpenLoop):
    """A controller that fails mid-run (registered as ``boom`` by the tests that need it:
    ``tests.synthetic:Boom``)."""

    name = "boom"
    law = staticmethod(boom_law)


SLOW_S = 2.0  # [s] a sample of the slow law: longer than the second within which a signal must act


def slow_law(t, eta, nu, ref, model, gains):
    """The open loop, taking SLOW_S seconds a sample (a costly user law numba cannot compile:
    it calls ``time.sleep``), so that only a run abandoned inside a sample stops in time."""
    import time

    time.sleep(SLOW_S)
    return ref.tau_ff, NoInfo()


class Slow(OpenLoop):
    """A controller whose law takes seconds a sample and runs on the Python path (registered as
    ``slow`` by the tests that need it: ``tests.synthetic:Slow``)."""

    name = "slow"
    law = staticmethod(slow_law)


@law
def costly_law(t, eta, nu, ref, model, gains):
    """The open loop, compiled, after a loop of COSTLY_ITERATIONS floating-point steps a sample
    (a costly compiled law: a solver's iterations, say); the result does not depend on the loop."""
    acc = 0.0
    for i in range(COSTLY_ITERATIONS):
        acc += math.sin(acc + i)
    return ref.tau_ff + 0.0 * min(acc, 0.0) * 0.0, NoInfo()


COSTLY_ITERATIONS = 20_000  # about 0.2-0.5 ms a sample


class Costly(OpenLoop):
    """A compiled controller whose law costs a fraction of a millisecond a sample (registered as
    ``costly`` by the tests that need it: ``tests.synthetic:Costly``)."""

    name = "costly"
    law = staticmethod(costly_law)

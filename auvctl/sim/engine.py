"""One run of a :class:`~auvctl.sim.spec.RunSpec`, block by block, through the compiled loop.

:class:`Simulation` evaluates each block's inputs (:mod:`auvctl.sim.inputs`), advances the run
with :func:`~auvctl.sim.loop.run_block` and hands out :class:`~auvctl.sim.trajectory.Block`
objects: iterate :meth:`Simulation.blocks` to stream (the sinks do), or call
:meth:`Simulation.run` for the whole :class:`~auvctl.sim.trajectory.Trajectory`. Memory is one
block of inputs and records at a time, plus what the caller keeps.

After iteration, ``status`` is ``ok`` or ``diverged``, ``t_end`` the time of the last sample
recorded and ``message`` says why a run stopped early. If the iteration is interrupted (a
signal, an exception in a law on the Python path), ``partial`` holds the samples of the
unfinished block that were computed, so no computed sample is lost.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np

from auvctl import controllers
from auvctl.guidance import initial_guidance, record_rows
from auvctl.jit import python_function
from auvctl.model.vec import ZERO
from auvctl.sim import channels, compiled, divergence
from auvctl.sim.divergence import Stop
from auvctl.sim.inputs import InputStream, times
from auvctl.sim.loop import Carry
from auvctl.sim.spec import RunSpec
from auvctl.sim.trajectory import Block, Trajectory
from auvctl.vocab import Engine, Status

BLOCK_SIZE = 10_000  # samples per block: about 3 MB of records, a few milliseconds of compiled loop
PYTHON_BLOCK_SIZE = 100  # on the Python path: about 30 ms a block
# A block that takes longer than this [s] (a costly law, a vehicle with many parts, a loaded machine)
# makes the next ones smaller, so that what runs between blocks (the sinks, a signal's check) runs
# at least about this often: a command acts on SIGINT within about a second whatever the law costs.
BLOCK_SECONDS = 0.5
# Simulation.run() computes a run of up to this many samples as one block (about 0.3 kB a sample),
# so the whole trajectory is the block's arrays, never a join of blocks; longer runs stream.
WHOLE_RUN_SAMPLES = 20 * BLOCK_SIZE


def stop_message(stop: int, value: float, t: float, spec: RunSpec) -> str:
    """Why a run stopped at time ``t`` (:class:`~auvctl.sim.divergence.Stop`), in words.

    Parameters
    ----------
    stop : int
        A :class:`~auvctl.sim.divergence.Stop` code.
    value : float
        The number the stop is about: the position [m] or velocity reached (NaN when not
        finite).
    t : float
        Time of the last sample recorded [s].
    spec : RunSpec
        The run (its ``limits`` are quoted).

    Returns
    -------
    str
        One sentence; "" for ``Stop.NONE``.
    """
    lim = spec.limits
    if stop == Stop.STATE_NOT_FINITE:
        return f"the state is not finite at t = {t:.6g} s"
    if stop == Stop.POSITION:
        return f"a position reached {value:.3g} m, beyond limits.max_position = {lim.max_position:g} m at t = {t:.6g} s"
    if stop == Stop.VELOCITY:
        return f"a velocity reached {value:.3g}, beyond limits.max_velocity = {lim.max_velocity:g} at t = {t:.6g} s"
    if stop == Stop.FORCE_NOT_FINITE:
        return f"the controller's force is not finite at t = {t:.6g} s"
    if stop == Stop.STEP_NOT_FINITE:
        return f"the state is not finite after the step from t = {t:.6g} s"
    return ""


def _as_slice(idx: np.ndarray, info_at: int) -> slice | np.ndarray:
    """Rows of R holding one diagnostic: a slice (a view) when they are contiguous."""
    cols = info_at + np.asarray(idx, dtype=np.int64)
    if len(cols) and np.all(np.diff(cols) == 1):
        return slice(int(cols[0]), int(cols[-1]) + 1)
    return cols


def _cols(a: np.ndarray, at: int, width: int = 4) -> np.ndarray:
    """Channels at .. at + width - 1 as an (n, width) array (a view, Fortran-ordered: each
    channel's series contiguous)."""
    return a[at : at + width].T


class Simulation:
    """One run of ``spec``; see the module docstring.

    Building one prepares the law (compiles it, or loads it from numba's cache: see
    :func:`auvctl.sim.compiled.prepare`); nothing is simulated until :meth:`blocks` or
    :meth:`run` is called.

    Parameters
    ----------
    spec : RunSpec
        The run to simulate.
    engine : Engine
        Where the law runs (:mod:`auvctl.sim.compiled`); the loop is always compiled.
    block_size : int, optional
        Samples per block. Default: :data:`BLOCK_SIZE` on the compiled engine,
        :data:`PYTHON_BLOCK_SIZE` on the Python path.

    Attributes
    ----------
    engine : Engine
        Where the law actually runs (``COMPILED`` or ``PYTHON``; ``AUTO`` resolved).
    notice : str
        A line for the user ("" when there is nothing to say).
    info_labels : dict of str to tuple of str
        Column labels of each diagnostic the law logs.
    status : Status
        ``running`` until an iteration of :meth:`blocks` ends, then ``ok`` or ``diverged``
        (it stays ``running`` when an exception ends it).
    t_end : float
        Time of the last sample recorded [s].
    samples : int
        Samples recorded so far.
    message : str
        Why the run stopped early ("" when it did not).
    partial : Block or None
        The samples computed of the block an exception interrupted.

    Raises
    ------
    LawError
        ``engine`` is ``COMPILED`` and numba cannot compile the law.
    """

    def __init__(self, spec: RunSpec, engine: Engine = Engine.AUTO, block_size: int | None = None):
        self.spec = spec
        ctrl = spec.controller
        self.info_columns = ctrl.info_columns(ctrl.split)
        self.info_labels = {name: labels for name, (labels, _) in self.info_columns.items()}
        self._n_parts = len(spec.part_list)
        info_at = channels.RECORD_CHANNELS + 2 * self._n_parts
        self._info_at = {name: _as_slice(idx, info_at) for name, (_, idx) in self.info_columns.items()}
        self._guide_at = info_at + ctrl.info_width()  # a mission's guidance (loop module): its log, then its reference
        self._mission = record_rows(spec.mission) > 0
        if self._mission:
            from auvctl.guidance.los import LOG_LABELS

            self.info_labels = {**self.info_labels, "mission": LOG_LABELS}
            self._info_at = {**self._info_at, "mission": slice(self._guide_at, self._guide_at + len(LOG_LABELS))}
        self._rows = self._guide_at + record_rows(spec.mission)  # rows of R
        self.prepared = compiled.prepare(ctrl, self._loop_values(), engine)
        self.engine = self.prepared.engine
        if block_size is None:  # the Python path takes ~0.3 ms a sample: small blocks keep it responsive
            block_size = BLOCK_SIZE if self.engine is Engine.COMPILED else PYTHON_BLOCK_SIZE
        self.block_size = max(1, int(block_size))
        self.notice = self.prepared.notice
        self.status = Status.RUNNING
        self.t_end = 0.0  # time of the last sample recorded
        self.t_now = 0.0  # time of the block being computed (where an exception would come from)
        self.message = ""
        self.samples = 0
        self.partial: Block | None = None  # the unfinished block when an exception ended the run

    def _loop_values(self) -> tuple:
        sp = self.spec
        return (sp.plant, sp.model, sp.actuators, sp.parts, sp.mission, sp.limits, self._initial_carry())

    def _initial_carry(self) -> Carry:
        sp = self.spec
        pending, value = python_function(divergence.out_of_bounds)(sp.eta0, sp.nu0, sp.limits)
        s = np.zeros(self._n_parts)  # the parts start at rest (no thrust, fins amidships, shaft still)
        cstate = sp.controller.initial_state(sp.eta0, sp.nu0)
        gstate = initial_guidance(sp.mission, sp.eta0)
        return Carry(sp.eta0, sp.nu0, ZERO, ZERO, s, cstate, gstate, int(pending), float(value))

    def _block(self, k0: int, U: np.ndarray, R: np.ndarray, rows: int) -> Block:
        U, R = U[:, :rows], R[:, :rows]
        t = times(k0, rows, self.spec.dt)
        eta, ref, ref_dot = _cols(R, channels.ETA), _cols(U, channels.ETA_D), _cols(U, channels.ETA_D_DOT)
        if self._mission:  # the reference the guidance gave the law, not the scenario's signals
            from auvctl.guidance.los import LOG_LABELS

            at = self._guide_at + len(LOG_LABELS)
            ref, ref_dot = _cols(R, at), _cols(R, at + 4)
        tau_act, tau_dist = _cols(R, channels.TAU_ACT), _cols(U, channels.TAU_DIST)
        info = {name: R[at].T for name, at in self._info_at.items()}
        n = self._n_parts
        return Block(
            start=k0,
            t=t,
            eta=eta,
            nu=_cols(R, channels.NU),
            ref=ref,
            ref_dot=ref_dot,
            ref_ddot=_cols(U, channels.ETA_D_DDOT),
            error=eta - ref,  # Eq. (12)/(21): e1, e3
            tau_cmd=_cols(R, channels.TAU_CMD),
            tau_act=tau_act,
            tau_dist=tau_dist,
            tau=tau_act + tau_dist,
            current=_cols(U, channels.CURRENT, 2),
            info=info,
            actuator=_cols(R, channels.PARTS, n),
            thrust=_cols(R, channels.PARTS + n, n),
        )

    def blocks(self, block_size: int | None = None, reuse: bool = False) -> Iterator[Block]:
        """The run's samples, block by block, as they are computed (``block_size`` samples each,
        default the simulation's).

        With ``reuse``, every block's records are written into the same buffer, so a block's
        arrays are valid only until the next block is asked for: for consumers that copy what
        they keep (the sinks, a run's kept arrays). It saves a fresh 3 MB a block and its page
        faults, about a tenth of a long run's time.

        Each call runs the simulation again from the initial state.

        Parameters
        ----------
        block_size : int, optional
            Samples per block (the last one may be shorter). Default: the simulation's, made
            smaller after a block that took (with what its consumer did with it) longer than
            :data:`BLOCK_SECONDS`, so the consumer runs about that often whatever the law costs.
        reuse : bool
            Write every block's records into one buffer (see above).

        Yields
        ------
        Block
            Consecutive blocks; after a divergence, the block holding the offending sample is
            the last.
        """
        sp, p = self.spec, self.prepared
        n_total, k_last = sp.samples, sp.steps
        adapt = not block_size  # the simulation's own size: smaller when a block is slow (BLOCK_SECONDS)
        size = max(1, int(block_size)) if block_size else self.block_size
        buffer = np.empty((self._rows, min(size, n_total))) if reuse else None
        stream = InputStream(sp)
        carry = self._initial_carry()
        self.status, self.partial = Status.RUNNING, None
        k0 = 0
        while k0 < n_total:
            n = min(size, n_total - k0)
            self.t_now = k0 * sp.dt
            U = stream.block(k0, n)
            # the loop writes every row of a column; a reused buffer's columns past n are not looked at
            if buffer is not None and n == buffer.shape[1]:
                R = buffer
            else:  # (a shorter last block gets its own: the loop takes C-contiguous arrays only)
                R = np.empty((self._rows, n))
            done = np.zeros(1, dtype=np.int64)
            started = time.perf_counter()
            try:
                stop, rows, carry = p.entry(
                    p.law, sp.controller.gains, sp.plant, sp.model, sp.actuators, sp.parts, sp.mission,
                    sp.limits, sp.dt, k0, k_last, carry, U, R, done,
                )  # fmt: skip
            except BaseException as exc:
                # failed inside the block (a law that raised): keep the samples it computed
                self.t_now = (k0 + int(done[0])) * sp.dt  # the sample that failed
                if done[0]:
                    self.partial = self._block(k0, U, R, int(done[0]))
                    self.t_end, self.samples = float(self.partial.t[-1]), k0 + int(done[0])
                name = controllers.registered_name(type(sp.controller))
                if isinstance(exc, Exception) and controllers.is_plugin(name):  # a plugin's law: say whose
                    raise controllers.fault(name, f"its law raised {type(exc).__name__}: {str(exc)[:300]}") from exc
                raise
            blk = self._block(k0, U, R, rows)
            self.t_end, self.samples = float(blk.t[-1]), k0 + rows
            if stop != Stop.NONE:
                self.status = Status.DIVERGED
                self.message = stop_message(stop, carry.pending_value, self.t_end, sp)
                yield blk
                return
            yield blk
            k0 += n
            took = time.perf_counter() - started
            if adapt and took > BLOCK_SECONDS and size > 1:  # a slow block: the next ones take BLOCK_SECONDS / 2
                size = max(1, int(size * BLOCK_SECONDS / (2 * took)))
                buffer = np.empty((self._rows, min(size, n_total))) if reuse else None
        self.status = Status.OK

    def run(self) -> Trajectory:
        """The whole run as one trajectory (one block when it has at most :data:`WHOLE_RUN_SAMPLES`
        samples on the compiled engine).

        Returns
        -------
        Trajectory
            Every sample recorded, with ``status`` ``ok`` or ``diverged``, ``t_end`` and
            ``message``.
        """
        whole = self.engine is Engine.COMPILED and self.spec.samples <= WHOLE_RUN_SAMPLES
        blocks = list(self.blocks(self.spec.samples if whole else None))
        return Trajectory.concat(
            blocks,
            status=self.status,
            t_end=self.t_end,
            message=self.message,
            info_labels=self.info_labels,
            parts=self.spec.part_list,
        )


__all__ = ["BLOCK_SECONDS", "BLOCK_SIZE", "PYTHON_BLOCK_SIZE", "WHOLE_RUN_SAMPLES", "Simulation", "stop_message"]

"""What every controller is: gains (a Pydantic model), preconditions, and a compiled control law.

The interface (after OpenSMC's ``[u, info] = compute(t, x, xref, plant)``)::

    controller = Cls(params, split)          # params: Cls.Params; split: the model's decomposition
    tau, info = Cls.law(t, eta, nu, ref, model, controller.gains)

``law`` is a numba-compilable function of 4-vectors (:class:`~auvctl.model.vec.Vec4`, in DOF
order: surge, sway, heave, yaw). ``eta``, ``nu`` are the measured state, ``ref`` the
:class:`Reference` at ``t``, ``model`` the :class:`~auvctl.model.plant.Plant` the controller
believes in, ``gains`` the constants :meth:`Controller.make_gains` computed once from the
parameters and the split. It returns the force on every DOF (zero on the unactuated ones; the
simulation applies none there) and ``info``, an instance of ``Cls.Info``: a named tuple of floats
and Vec4s (diagnostics such as the HSMC's S) that go to the logs under the names and labels of
:meth:`Controller.diagnostics`. A law never integrates the plant.

A law that keeps a state (an integrator, a filter, an observer, a solver's warm start) takes it
as a seventh argument and returns its next value third::

    tau, info, state = Cls.law(t, eta, nu, ref, model, gains, state)

``state`` is an instance of ``Cls.State`` (a named tuple of floats and Vec4s; the first one is
:meth:`Controller.initial_state`); the loop hands each sample's returned state to the next
sample, and carries it between blocks. A law with six arguments keeps none (``NoState``) and
runs as it always did, bit for bit (:func:`call_law` adapts it, in compiled code at compile time).

The simulation compiles ``law`` (numba) and calls it from its compiled loop, in single runs,
batches and sweeps alike. A law numba cannot compile runs on the Python path instead, with a
one-line notice (:mod:`auvctl.sim.compiled`). :meth:`Controller.compute` calls the same law from
Python, numpy in and out, for analyses and tests. docs/controllers.md shows how to write one.

This module is the plugin interface: a controller imports what it needs from here. The gains and
the preconditions' tools are defined in :mod:`auvctl.controllers.gains`, the law's calling
convention (:class:`Reference`, :class:`NoState`, :func:`call_law`) in
:mod:`auvctl.controllers.law`; this module defines :class:`Controller` and its diagnostics.
"""

from __future__ import annotations

import typing
from collections.abc import Mapping
from functools import lru_cache
from typing import Any, ClassVar, NamedTuple

import numpy as np

from auvctl.controllers.gains import (
    SINGULAR_TOL,
    Gains,
    NonNegative,
    NonNegativePerAxis,
    PerAxis,
    PositiveFloat,
    PreconditionError,
    axis_vector,
    matrix_rank,
)
from auvctl.controllers.law import NoInfo, NoState, Reference, call_law, law_arity
from auvctl.controllers.tuning import GainRange
from auvctl.model import Split
from auvctl.model.plant import Plant
from auvctl.model.vec import ZERO, Vec4, as_array, store_all, vec4, width


class Diagnostic(NamedTuple):
    """One logged diagnostic: its column labels and, per column, the Info field and DOF it reads.

    Attributes
    ----------
    labels : tuple of str
        One label per logged column (e.g. ``("x", "y")`` for e1 in reading A).
    columns : tuple of (str, int or None)
        Per column, the field of the law's Info it reads and, for a Vec4 field, the DOF index
        (0..3) within it; None for a float field.
    """

    labels: tuple[str, ...]
    columns: tuple[tuple[str, int | None], ...]  # (field of Info, DOF index for a Vec4 field or None)


def per_dof(field: str, dofs: tuple[int, ...], labels: tuple[str, ...]) -> Diagnostic:
    """A diagnostic made of a Vec4 field read at the DOFs ``dofs`` (e.g. S1 = sigma at a).

    Parameters
    ----------
    field : str
        Name of a Vec4 field of the law's Info.
    dofs : tuple of int
        DOF indices (0..3: surge, sway, heave, yaw) to read, one column each, in this order.
    labels : tuple of str
        Column labels, one per entry of ``dofs``.

    Returns
    -------
    Diagnostic
    """
    return Diagnostic(tuple(labels), tuple((field, i) for i in dofs))


def scalars(*fields: str) -> Diagnostic:
    """A diagnostic made of float fields, one column each, labelled by the field names.

    Parameters
    ----------
    *fields : str
        Names of float fields of the law's Info (e.g. ``"V1", "V2"``).

    Returns
    -------
    Diagnostic
    """
    return Diagnostic(tuple(fields), tuple((f, None) for f in fields))


@lru_cache(maxsize=256)
def _info_width(info: type) -> int:
    return sum(width(ann) for ann in typing.get_type_hints(info).values())


# (controller class, actuated DOFs, unactuated DOFs) -> Controller.info_columns
_INFO_COLUMNS: dict[tuple, dict[str, tuple[tuple[str, ...], np.ndarray]]] = {}


class Controller:
    """Base class; a subclass sets ``name``, ``summary``, ``Params``, ``Info`` and ``law`` and
    implements :meth:`make_gains` (and :meth:`check`, :meth:`diagnostics` where it has any).

    Building one runs :meth:`check` (which raises :class:`PreconditionError` when the law is
    undefined for the split), then :meth:`make_gains`, once.

    Parameters
    ----------
    params : Gains
        The validated parameters, an instance of the subclass's ``Params``.
    split : Split
        The vehicle the controller is designed on, split into actuated and unactuated DOFs
        (Eqs. 6-11).

    Attributes
    ----------
    params : Gains
        As given.
    split : Split
        As given; ``split.vehicle.plant`` is the default model of :meth:`compute`.
    gains : tuple
        What :meth:`make_gains` returned: the constants handed to ``law`` at every sample.
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    Params: ClassVar[type[Gains]] = Gains
    Info: ClassVar[type[tuple]] = NoInfo
    State: ClassVar[type[tuple]] = NoState
    law: ClassVar[Any] = (
        None  # (t, eta, nu, ref, model, gains[, state]) -> (tau, info[, state]); see the module docstring
    )
    missions: ClassVar[bool] = False  # whether it flies a [mission] (speed, depth, heading references)
    run_metric_diagnostics: ClassVar[tuple[str, ...]] = ()  # the diagnostics run_metrics reads (kept for it)
    python_path: ClassVar[str] = ""  # why the law is plain Python by design (a solver's call); "": numba compiles it
    tuning: ClassVar[Mapping[str, GainRange]] = {}  # gain -> its default search range and reason (auvctl tune)

    def __init__(self, params: Gains, split: Split):
        self.check(params, split)
        self.params = params
        self.split = split
        self.gains = self.make_gains(params, split)

    @classmethod
    def check(cls, params: Gains, split: Split) -> None:
        """Raise :class:`PreconditionError` if the law is undefined for ``split``.

        The base class accepts every split; a subclass checks the ranks and shapes its
        equations need, before any run.

        Parameters
        ----------
        params : Gains
            The controller's parameters (per-axis gains must match the split's axes).
        split : Split
            The decomposition the law would be built on.

        Raises
        ------
        PreconditionError
            The message names the matrix and the equation that fail.
        """

    def make_gains(self, params: Gains, split: Split) -> tuple:
        """The law's constants (a named tuple of floats, ints, Vec4 and Mat4), computed once.

        Parameters
        ----------
        params : Gains
            The controller's parameters, already checked by :meth:`check`.
        split : Split
            The decomposition: its constant matrices (g1, g2, Mbar, masks) go into the gains.

        Returns
        -------
        tuple
            A named tuple that numba can type; it is the ``gains`` argument of ``law``.
        """
        raise NotImplementedError

    @classmethod
    def diagnostics(cls, split: Split) -> dict[str, Diagnostic]:
        """Name -> :class:`Diagnostic` for every diagnostic logged (default: each Info field,
        Vec4 fields labelled by the DOFs).

        Parameters
        ----------
        split : Split
            The decomposition: which DOFs each diagnostic is read at and how it is labelled.

        Returns
        -------
        dict of str to Diagnostic
            In logging order.
        """
        from auvctl.dofs import DOFS

        out = {}
        for name, ann in typing.get_type_hints(cls.Info).items():
            out[name] = per_dof(name, tuple(range(4)), DOFS) if width(ann) == 4 else scalars(name)
        return out

    def initial_state(self, eta0: Vec4, nu0: Vec4) -> tuple:
        """The law's state at the first sample (default: every field of ``State`` zero).

        Parameters
        ----------
        eta0, nu0 : Vec4
            The vehicle's initial position and velocity (a filter may start there).

        Returns
        -------
        tuple
            An instance of ``State`` (:class:`NoState` for a stateless law).
        """
        hints = typing.get_type_hints(self.State)
        values: list[Any] = [ZERO if width(ann) == 4 else 0.0 for ann in hints.values()]
        return self.State(*values)

    def design(self) -> dict[str, Any] | None:
        """What a run's manifest records of how the law was designed (``controller.design``), or None."""
        return None

    def run_metrics(self, info: Mapping[str, np.ndarray]) -> dict[str, Any]:
        """Figures the controller adds to a run's metrics (a solver's failures, say); none by default.

        Parameters
        ----------
        info : mapping of str to numpy.ndarray
            The run's diagnostics named in ``run_metric_diagnostics`` (diagnostic name -> its
            columns, shape (n, k)), which a run keeps for this even when it keeps no other.

        Returns
        -------
        dict of str to object
            Metric name -> a JSON value, merged into the run's metrics.
        """
        return {}

    def feedforward(self) -> dict[int, Any]:
        """DOF index -> signal of a feed-forward force (``ref.tau_ff``); none by default."""
        return {}

    # -- derived ---------------------------------------------------------------------------------------
    @classmethod
    def info_width(cls) -> int:
        """Floats in one row of the law's Info."""
        return _info_width(cls.Info)

    @classmethod
    def info_columns(cls, split: Split) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
        """Name -> (labels, indices into a row of Info) for every diagnostic (computed once per
        controller class and split; the result is shared: do not modify it).

        Parameters
        ----------
        split : Split
            The decomposition, keyed by its actuated and unactuated DOFs.

        Returns
        -------
        dict of str to (tuple of str, numpy.ndarray)
            Per diagnostic of :meth:`diagnostics`, its column labels and the int64 indices of
            its columns among the :meth:`info_width` numbers of one Info, flattened in field
            order.
        """
        key = (cls, split.a, split.b)
        found = _INFO_COLUMNS.get(key)
        if found is None:
            found = _INFO_COLUMNS[key] = cls._info_columns(split)
        return found

    @classmethod
    def _info_columns(cls, split: Split) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
        offsets, at = {}, 0
        for name, ann in typing.get_type_hints(cls.Info).items():
            offsets[name] = at
            at += width(ann)
        out = {}
        for name, diag in cls.diagnostics(split).items():
            idx = [offsets[f] + (i or 0) for f, i in diag.columns]
            out[name] = (diag.labels, np.array(idx, dtype=np.int64))
        return out

    @classmethod
    def info_labels(cls, split: Split) -> dict[str, tuple[str, ...]]:
        """Names and column labels of the diagnostics logged.

        Parameters
        ----------
        split : Split
            The decomposition the diagnostics are labelled for.

        Returns
        -------
        dict of str to tuple of str
            Diagnostic name -> its column labels (as :meth:`info_columns`, without the indices).
        """
        return {name: labels for name, (labels, _) in cls.info_columns(split).items()}

    def compute(
        self, t: float, x: np.ndarray, ref: Reference | None = None, model: Plant | None = None
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The law at one state, from Python: tau1 (actuated DOFs, input order) and the diagnostics.

        Parameters
        ----------
        t : float
            Time [s].
        x : array_like, shape (8,)
            Measured state [eta, nu] = [x, y, z, psi, u, v, w, r] [m, rad, m/s, rad/s].
        ref : Reference, optional
            Default: eta_d = 0 with zero derivatives and no feed-forward.
        model : Plant, optional
            The vehicle the law believes in. Default: the split's vehicle.

        Returns
        -------
        tau1 : numpy.ndarray
            The force on the actuated DOFs, shape ``(len(split.a),)``, in input order [N, N m].
        info : dict of str to numpy.ndarray
            Every diagnostic of :meth:`info_labels`.
        """
        x = np.asarray(x, dtype=float)
        ref = ref if ref is not None else Reference(ZERO, ZERO, ZERO, ZERO)
        model = model if model is not None else self.split.vehicle.plant
        state = self.initial_state(vec4(x[:4]), vec4(x[4:]))
        tau, info, _ = call_law(type(self).law, float(t), vec4(x[:4]), vec4(x[4:]), ref, model, self.gains, state)
        sample = np.zeros((self.info_width(), 1))  # one sample, a row per number (as the loop records)
        store_all(sample, 0, 0, tuple(info))
        cols = self.info_columns(self.split)
        return as_array(tau)[list(self.split.a)], {name: sample[idx, 0] for name, (_, idx) in cols.items()}


__all__ = [
    "SINGULAR_TOL",
    "Controller",
    "Diagnostic",
    "Gains",
    "NoInfo",
    "NoState",
    "NonNegative",
    "NonNegativePerAxis",
    "PerAxis",
    "PositiveFloat",
    "PreconditionError",
    "Reference",
    "axis_vector",
    "call_law",
    "law_arity",
    "matrix_rank",
    "per_dof",
    "scalars",
]

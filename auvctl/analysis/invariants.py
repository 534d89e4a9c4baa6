"""What an unactuated DOF cannot do: conserved quantities (Eq. 1 integrated) and held-heading translations.

- :func:`heave_like_invariants`: for each unactuated DOF whose row of C(nu) is identically zero,
  whose damping acts on its own velocity only and whose position rate is its velocity
  (eta_i_dot = nu_i, rows z and psi of Eq. 2), the conserved quantity I = M_i. nu + d_i eta_i
  (row i of Eq. 1 integrated, d_i the linear damping) and what it implies for a constant reference;
- :func:`held_heading`: for each unactuated horizontal translation (surge or sway) whose row of
  Eq. (1) decouples from the other DOFs when the heading is held (r = 0), the world position
  component it alone could move, which therefore stays put, against the reference.

Everything is derived from the scenario's numbers; nothing is specific to the paper's cases.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from auvctl.analysis import text
from auvctl.analysis.common import PROBE_SEED, ZERO_TOL, frozen_map, json_number, probe_velocities, reference_at_start
from auvctl.dofs import DOFS, POSITIONS, VELOCITIES
from auvctl.model import Split, rotation
from auvctl.scenario.models import Scenario


@dataclass(frozen=True)
class ConstantReference:
    """What a conserved quantity implies for a constant reference of its DOF.

    With I = sum_j M_ij nu_j + d_i eta_i conserved, holding eta_i = c at rest (nu = 0) needs
    I = d_i c; otherwise the other velocities coupled into row i must make up the difference
    for ever: sum_{j != i} M_ij nu_j = I(0) - d_i c.

    Attributes
    ----------
    position : str
        The position symbol (``z``).
    reference : float
        The constant c [m or rad].
    required_coupling : float
        I(0) - d_i c, what the coupled velocities must supply [in I's unit, N s].
    at_rest_possible : bool
        The difference is zero: the reference can be held at rest.
    steady_velocity_needed : mapping of str to float
        The smallest steady velocities (least squares over the coupled ones) that would make it
        up [m/s or rad/s]; empty when held at rest or when nothing couples in.
    force_to_sustain : mapping of str to float
        With one coupled velocity: the force its own damping costs at that speed, per DOF [N];
        the steady input such a hold would need.
    """

    position: str
    reference: float
    required_coupling: float
    at_rest_possible: bool
    steady_velocity_needed: Mapping[str, float]
    force_to_sustain: Mapping[str, float]


@dataclass(frozen=True)
class Invariant:
    """A conserved quantity of an unactuated DOF (row i of Eq. 1 integrated), or why there is none.

    It exists when row i of C(nu) is identically zero, the damping of row i acts on nu_i only
    and eta_i_dot = nu_i (rows z and psi of Eq. 2): then d/dt(M_i. nu) = -d_i(nu_i) nu_i, so
    I = M_i. nu + d_i eta_i is conserved (exactly when the quadratic damping is zero).

    Attributes
    ----------
    dof : str
        The unactuated DOF (``heave``).
    holds : bool
        The three conditions hold and I is conserved.
    why_not : tuple of str
        The conditions that fail (empty when ``holds``).
    inertia_terms : mapping of str to float
        M_ij for each velocity symbol j with M_ij != 0 (``{"u": M31, "w": M33}``).
    d_lin, d_quad : float
        The linear [kg/s] and quadratic [kg/m] damping of the DOF (Eq. 5).
    initial_value : float
        I at the scenario's initial state.
    constant_reference : ConstantReference or None
        When the DOF's reference is constant: whether it can be held.
    """

    dof: str
    holds: bool
    why_not: tuple[str, ...] = ()
    inertia_terms: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    d_lin: float = 0.0
    d_quad: float = 0.0
    initial_value: float = 0.0
    constant_reference: ConstantReference | None = None

    @property
    def index(self) -> int:
        """The DOF's index (Table 1 order)."""
        return DOFS.index(self.dof)

    @property
    def position(self) -> str:
        """Its position symbol (``z`` for heave)."""
        return POSITIONS[self.index]

    @property
    def velocity(self) -> str:
        """Its velocity symbol (``w`` for heave)."""
        return VELOCITIES[self.index]

    @property
    def exact(self) -> bool:
        """I is conserved exactly (no quadratic damping), not only up to it."""
        return self.d_quad == 0

    @property
    def forbids_reference(self) -> bool:
        """The DOF's constant reference cannot be held at rest."""
        return self.holds and self.constant_reference is not None and not self.constant_reference.at_rest_possible

    def to_json(self) -> dict[str, Any]:
        """The JSON form (an entry of ``invariants``), sentences from :mod:`auvctl.analysis.text`."""
        if not self.holds:
            return {"dof": self.dof, "invariant": False, "why_not": "; ".join(self.why_not)}
        out: dict[str, Any] = {
            "dof": self.dof,
            "invariant": True,
            "equation": text.invariant_equation(self),
            "quantity": text.invariant_quantity(self),
            "coefficients": {**self.inertia_terms, self.position: self.d_lin},
            "d_lin": self.d_lin,
            "d_quad": self.d_quad,
            "conserved": text.conserved(self),
            "initial_value": self.initial_value,
        }
        c = self.constant_reference
        if c is not None:
            imp: dict[str, Any] = {
                "reference": c.reference,
                "required_coupling": c.required_coupling,
                "at_rest_possible": c.at_rest_possible,
            }
            if c.steady_velocity_needed:
                imp["steady_velocity_needed"] = dict(c.steady_velocity_needed)
            if c.force_to_sustain:
                imp["force_to_sustain"] = dict(c.force_to_sustain)
            imp["text"] = text.constant_reference(self)
            out["implication"] = imp
        return out


@dataclass(frozen=True)
class HeldHeading:
    """An unactuated surge or sway that cannot move while the heading is held at psi_d (r = 0).

    With r = 0 its row of Eq. (1) couples to no other DOF: M_jj nu_j_dot = -d_j(nu_j) nu_j, so
    nu_j decays and the world-frame position along the body axis j, n . (x, y) with n the
    column j of J(psi_d) (Eq. 2), stays within ``max_drift`` of its start for ever.

    Attributes
    ----------
    dof : str
        ``surge`` or ``sway``.
    psi_d : float
        The held heading [rad] (the constant psi reference).
    direction : tuple of float
        n, the body axis in the world frame (x, y components).
    initial_component : float
        n . (x0, y0) [m].
    max_drift_from_initial_velocity : float
        M_jj nu_j(0) / d_j: how far the initial velocity can carry it [m] (inf without damping).
    reference_gap_max, reference_gap_final : float
        max and final |n . p_ref(t) - n . p0| over the scenario's horizon [m].
    t_end : float
        The horizon [s].
    """

    dof: str
    psi_d: float
    direction: tuple[float, float]
    initial_component: float
    max_drift_from_initial_velocity: float
    reference_gap_max: float
    reference_gap_final: float
    t_end: float

    @property
    def index(self) -> int:
        """The DOF's index (Table 1 order)."""
        return DOFS.index(self.dof)

    @property
    def axes(self) -> tuple[str, ...]:
        """The world position axes n involves (``("y",)`` at psi_d = 0 for sway)."""
        return tuple(a for a, c in zip(("x", "y"), self.direction) if abs(c) > 1e-12)

    @property
    def world_component(self) -> str:
        """n . (x, y) written out: ``y``, ``-x``, or ``+0.707 x +0.707 y``."""
        nx, ny = self.direction
        if abs(nx) < 1e-12:
            return "y" if ny > 0 else "-y"
        if abs(ny) < 1e-12:
            return "x" if nx > 0 else "-x"
        return f"{nx:+.3g} x {ny:+.3g} y"

    @property
    def blocks_reference(self) -> bool:
        """The reference moves that component away from where it stays (by more than round-off)."""
        return self.reference_gap_max > 1e-9 * (1.0 + abs(self.initial_component))

    def to_json(self) -> dict[str, Any]:
        """The JSON form (an entry of ``held_heading``)."""
        return {
            "dof": self.dof,
            "psi_d": self.psi_d,
            "world_component": self.world_component,
            "direction": list(self.direction),
            "initial_component": self.initial_component,
            "max_drift_from_initial_velocity": json_number(self.max_drift_from_initial_velocity),
            "reference_gap_max": self.reference_gap_max,
            "reference_gap_final": self.reference_gap_final,
            "text": text.held_heading(self),
        }


# -- computing them --------------------------------------------------------------------------------
def _constant_reference(scenario: Scenario, split: Split, i: int, I0: float) -> ConstantReference | None:
    """What I = I0 implies for DOF i's reference, when that reference is constant."""
    V = split.vehicle
    ref = scenario.reference_signal(POSITIONS[i])
    if not ref.is_constant():
        return None
    c = float(reference_at_start(scenario)[i])
    d_lin = float(V.d_lin[i])
    need = I0 - d_lin * c  # at eta_i = c with nu_i = 0: sum_{j != i} M_ij nu_j = I0 - d_i c
    possible = abs(need) <= 1e-12 * max(1.0, abs(I0))
    scale = np.abs(V.M).max()
    others = [j for j in range(4) if j != i and abs(V.M[i, j]) > ZERO_TOL * scale]
    steady: dict[str, float] = {}
    force: dict[str, float] = {}
    if not possible and others:
        m = V.M[i, others]
        v = need * m / (m @ m)  # the smallest steady velocities that could make up the difference
        steady = {VELOCITIES[j]: float(vj) for j, vj in zip(others, v)}
        if len(others) == 1:
            # the force that velocity costs against its own damping (Eq. 5, docs/reading.md section 3)
            j, vj = others[0], float(v[0])
            force = {DOFS[j]: float(V.d_lin[j] * abs(vj) + V.d_quad[j] * vj * vj)}
    return ConstantReference(POSITIONS[i], c, float(need), bool(possible), frozen_map(steady), frozen_map(force))


def heave_like_invariants(scenario: Scenario, split: Split) -> tuple[Invariant, ...]:
    """Conserved quantities of the unactuated DOFs (see the module docstring), one record per DOF.

    Parameters
    ----------
    scenario : Scenario
        Gives the initial state (I(0)) and the references.
    split : Split
        The vehicle and which DOFs are unactuated.

    Returns
    -------
    tuple of Invariant
        In DOF order; ``holds`` False, with the failing conditions, where there is no invariant.
    """
    V = split.vehicle
    probes = probe_velocities(np.random.default_rng(PROBE_SEED))
    x0 = np.array(scenario.initial.vector(), dtype=float)
    scale = np.abs(V.M).max()
    out = []
    for i in split.b:
        c_row_zero = all(np.abs(V.C(nu)[i]).max() <= ZERO_TOL * scale * (1 + np.abs(nu).max()) for nu in probes)
        d_off = [np.delete(V.D(nu)[i], i) for nu in probes]
        d_diag_only = all(np.abs(d).max(initial=0.0) <= ZERO_TOL * scale for d in d_off)
        j_identity = all(np.allclose(rotation(p)[i], np.eye(4)[i], atol=0) for p in np.linspace(-np.pi, np.pi, 13))
        if not (c_row_zero and d_diag_only and j_identity):
            why = []
            if not c_row_zero:
                why.append("its row of C(nu) (Eq. 4) is not zero")
            if not d_diag_only:
                why.append("its damping row couples other velocities")
            if not j_identity:
                why.append(f"{POSITIONS[i]}_dot is not {VELOCITIES[i]} (Eq. 2 rotates it)")
            out.append(Invariant(DOFS[i], False, tuple(why)))
            continue
        Mi = V.M[i]
        terms: dict[str, float] = {VELOCITIES[j]: float(Mi[j]) for j in range(4) if abs(Mi[j]) > ZERO_TOL * scale}
        d_lin = float(V.d_lin[i])
        I0 = float(Mi @ x0[4:] + d_lin * x0[i])
        out.append(
            Invariant(
                dof=DOFS[i],
                holds=True,
                inertia_terms=frozen_map(terms),
                d_lin=d_lin,
                d_quad=float(V.d_quad[i]),
                initial_value=I0,
                constant_reference=_constant_reference(scenario, split, i, I0),
            )
        )
    return tuple(out)


def _decouples(split: Split, j: int, probes: np.ndarray) -> bool:
    """Row j of Eq. (1) involves nu_j only when r = 0: no inertia, Coriolis or damping coupling."""
    V = split.vehicle
    yaw = DOFS.index("yaw")
    scale = np.abs(V.M).max()
    if any(k not in (j, yaw) and abs(V.M[j, k]) > ZERO_TOL * scale for k in range(4)):
        return False
    for nu in probes:
        only = np.zeros(4)
        only[j] = nu[j]
        full_row = (V.C(nu) + V.D(nu))[j] @ nu
        own_row = (V.C(only) + V.D(only))[j] @ only
        if abs(full_row - own_row) > 1e-9 * (1 + abs(full_row)):
            return False
    return True


def held_heading(scenario: Scenario, split: Split) -> tuple[HeldHeading, ...]:
    """Unactuated surge/sway that cannot move when the heading is held at a constant psi_d.

    Parameters
    ----------
    scenario : Scenario
        Gives psi_d (must be constant, else there is nothing to say), the initial state and the
        x, y references over the horizon.
    split : Split
        The vehicle and which DOFs are unactuated.

    Returns
    -------
    tuple of HeldHeading
        One per such DOF (empty when psi_d is not constant).
    """
    V = split.vehicle
    yaw = DOFS.index("yaw")
    if not scenario.reference_signal("psi").is_constant():
        return ()
    psi_d = float(reference_at_start(scenario)[yaw])
    probes = probe_velocities(np.random.default_rng(PROBE_SEED + 1))
    probes[:, yaw] = 0.0  # r = 0 while psi is held
    x0 = np.array(scenario.initial.vector(), dtype=float)
    t_grid = np.arange(scenario.steps + 1) * scenario.dt
    p_ref = np.stack([scenario.reference_signal(q).evaluate(t_grid) for q in ("x", "y")], axis=1)
    out = []
    for j in split.b:
        if DOFS[j] not in ("surge", "sway") or not _decouples(split, j, probes):
            continue
        n = rotation(psi_d)[:2, j]  # body axis j at heading psi_d, in the world frame (Eq. 2)
        p0 = float(n @ x0[:2])
        drift = float(V.M[j, j] * x0[4 + j] / V.d_lin[j]) if V.d_lin[j] > 0 else float("inf")
        gap = np.abs(p_ref @ n - p0)
        out.append(
            HeldHeading(
                dof=DOFS[j],
                psi_d=psi_d,
                direction=(float(n[0]), float(n[1])),
                initial_component=p0,
                max_drift_from_initial_velocity=drift,
                reference_gap_max=float(gap.max()),
                reference_gap_final=float(gap[-1]),
                t_end=float(t_grid[-1]),
            )
        )
    return tuple(out)


__all__ = ["ConstantReference", "HeldHeading", "Invariant", "heave_like_invariants", "held_heading"]

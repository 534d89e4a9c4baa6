"""The English sentences of the analysis, rendered from its records (never parsed back).

``auvctl analyze`` prints them, ``--json`` carries them beside the numbers (``equation``,
``quantity``, ``text``...), and the report quotes them where a claim cannot hold.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from auvctl.analysis.common import UNITS
from auvctl.dofs import VELOCITIES

if TYPE_CHECKING:
    from auvctl.analysis.invariants import HeldHeading, Invariant
    from auvctl.analysis.scenario import Analysis


def invariant_terms(inv: Invariant) -> str:
    """The inertia terms of I: ``M31 u + M33 w``.

    Parameters
    ----------
    inv : Invariant
        A conserved quantity (``holds`` True); its nonzero ``inertia_terms`` are written out.

    Returns
    -------
    str
        ``M_ij v_j`` for each coupled velocity, joined by ``+`` (indices 1-based, Table 1 order).
    """
    i = inv.index + 1
    return " + ".join(f"M{i}{VELOCITIES.index(v) + 1} {v}" for v in inv.inertia_terms)


def invariant_quantity(inv: Invariant) -> str:
    """I written out: ``M31 u + M33 w + d_w z``.

    Parameters
    ----------
    inv : Invariant
        A conserved quantity (``holds`` True).

    Returns
    -------
    str
        The inertia terms (:func:`invariant_terms`) plus the linear-damping term ``d_<velocity> <position>``.
    """
    return f"{invariant_terms(inv)} + d_{inv.velocity} {inv.position}"


def invariant_equation(inv: Invariant) -> str:
    """The row of Eq. (1) that makes I conserved, with why it reduces so.

    Parameters
    ----------
    inv : Invariant
        A conserved quantity (``holds`` True).

    Returns
    -------
    str
        ``d/dt(M31 u + M33 w) = -d_w(w) w`` and, in parentheses, the three conditions that reduce
        row i to it.
    """
    i, vel = inv.index + 1, inv.velocity
    return (
        f"d/dt({invariant_terms(inv)}) = -d_{vel}({vel}) {vel}   (row {i} of Eq. 1: no input, "
        f"no restoring force, row {i} of C(nu) identically zero)"
    )


def conserved(inv: Invariant) -> str:
    """``exactly``, or how the quadratic damping makes I drift.

    Parameters
    ----------
    inv : Invariant
        A conserved quantity (``holds`` True); ``d_quad`` decides which sentence.

    Returns
    -------
    str
        ``exactly`` when the quadratic damping is zero, else ``up to the quadratic damping: d/dt I = ...``.
    """
    if inv.exact:
        return "exactly"
    return f"up to the quadratic damping: d/dt I = -{inv.d_quad:.3g} |{inv.velocity}| {inv.velocity}"


def constant_reference(inv: Invariant) -> str:
    """What I implies for the DOF's constant reference (empty when the reference is not constant).

    Parameters
    ----------
    inv : Invariant
        A conserved quantity; its ``constant_reference`` (a :class:`ConstantReference` or None) is read.

    Returns
    -------
    str
        Whether the reference can be held at rest and, if not, the steady velocity [m/s or rad/s] that
        would make up the difference and the force its damping costs [N]; ``""`` when the
        DOF's reference is not constant.
    """
    c = inv.constant_reference
    if c is None:
        return ""
    pos, I0 = inv.position, inv.initial_value
    if c.at_rest_possible:
        return f"{pos} = {c.reference:g} at rest is compatible with I = {I0:.4g}"
    out = (
        f"{pos} = {c.reference:g} at rest needs I = {inv.d_lin * c.reference:.4g}, but I = {I0:.4g} from the "
        f"initial state: holding {pos} = {c.reference:g} at rest is impossible"
    )
    if not c.steady_velocity_needed:
        return out + "; no other velocity couples into it"
    out += "; holding it needs a steady " + ", ".join(
        f"{k} = {val:.4g} {UNITS[k]}" for k, val in c.steady_velocity_needed.items()
    )
    if len(c.steady_velocity_needed) == 1:
        (v,) = c.steady_velocity_needed
        out += f" (= {c.required_coupling:.4g} / M{inv.index + 1}{VELOCITIES.index(v) + 1})"
        for dof, force in c.force_to_sustain.items():
            out += f", whose damping alone costs {force:.4g} N of {dof} force"
    return out


def held_heading(hh: HeldHeading) -> str:
    """Why the translation stays put with the heading held, and how far the reference moves away.

    Parameters
    ----------
    hh : HeldHeading
        The unactuated surge or sway with the heading held at psi_d.

    Returns
    -------
    str
        The reduced row of Eq. (1), where the world component stays [m], and the largest and
        final gap [m] the reference opens over the horizon.
    """
    j, vel, comp = hh.index + 1, VELOCITIES[hh.index], hh.world_component
    drift = hh.max_drift_from_initial_velocity
    return (
        f"{hh.dof} is unactuated and, with psi held at psi_d = {hh.psi_d:g} (r = 0), row {j} of Eq. (1) "
        f"reduces to M{j}{j} {vel}_dot = -d_{vel}({vel}) {vel}: {vel} decays, and {comp} = "
        f"{hh.initial_component:g}{'' if drift == 0 else f' + at most {drift:.3g}'} for ever; the reference's "
        f"{comp} moves up to {hh.reference_gap_max:.3g} m away from it ({hh.reference_gap_final:.3g} m at "
        f"t = {hh.t_end:g} s)"
    )


def conserved_forbids(inv: Invariant) -> str:
    """One sentence: the conserved quantity that keeps an axis off its constant reference.

    Parameters
    ----------
    inv : Invariant
        A conserved quantity whose constant reference cannot be held at rest (``forbids_reference``).

    Returns
    -------
    str
        :func:`invariant_quantity`, ``is conserved;``, then :func:`constant_reference`'s sentence.
    """
    return f"{invariant_quantity(inv)} is conserved; {constant_reference(inv)}"


def findings(a: Analysis) -> list[str]:
    """The analysis in a few sentences, most important first.

    Parameters
    ----------
    a : Analysis
        The whole analysis of one scenario (:func:`auvctl.analysis.scenario.analyze`).

    Returns
    -------
    list of str
        In this order: the loss of controllability of the linearisation at rest (if any), each
        conserved quantity with its implication, each held-heading translation, each
        controller's preconditions (hold or refuse), and an asymmetric M (Eq. 3) if so.
    """
    out = []
    ctrb = a.linearisation.controllability
    if not ctrb.controllable:
        out.append(
            f"the linearisation at rest has controllability rank {ctrb.kalman_rank} of {ctrb.n}: "
            f"{ctrb.n - ctrb.kalman_rank} direction(s) of the state cannot be steered near rest"
        )
    for inv in a.invariants:
        if inv.holds:
            line = f"{inv.dof}: {invariant_quantity(inv)} is conserved ({conserved(inv)})"
            if inv.constant_reference is not None:
                line += "; " + constant_reference(inv)
            out.append(line)
    out.extend(held_heading(hh) for hh in a.held_heading)
    out.extend(f"{c.name}: " + ("preconditions hold" if c.ok else "refuses: " + c.message) for c in a.controllers)
    ine = a.inertia
    if not ine.symmetric:
        out.append(
            f"M (Eq. 3) as printed is not symmetric (max |M - M^T| = {ine.asymmetry_max_abs:.3g}); "
            f"its symmetric part is {'' if ine.symmetric_part_positive_definite else 'not '}positive definite"
        )
    return out


__all__ = [
    "conserved",
    "conserved_forbids",
    "constant_reference",
    "findings",
    "held_heading",
    "invariant_equation",
    "invariant_quantity",
    "invariant_terms",
]

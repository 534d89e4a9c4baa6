"""Structural analysis of a scenario: what the model and the split allow, before any simulation.

:func:`analyze` returns a plain dict (JSON-ready) with

- ``inertia``: is M of Eq. (3) symmetric, is its symmetric part positive definite, cond(M);
- ``split``: the actuated/unactuated DOFs and the blocks of Eqs. (6)-(11) with their ranks;
- ``controllers``: whether each controller's preconditions hold (rank of g2 for Eq. 17, of
  G = lambda g1 + beta g2 for Eq. 28, and the beta/lambda at which G turns singular);
- ``linearisation``: x_dot = f(x, B tau1) linearised at rest (analytic, checked against a
  central-difference Jacobian) and its Kalman controllability rank;
- ``invariants``: for each unactuated DOF whose row of C(nu) is identically zero, whose damping
  acts on its own velocity only and whose position rate is its velocity (eta_i_dot = nu_i, rows
  z and psi of Eq. 2), the conserved quantity I = M_i. nu + d_i eta_i (row i of Eq. 1 integrated,
  d_i the linear damping) and what it implies for a constant reference of that DOF;
- ``held_heading``: for each unactuated horizontal translation (surge or sway) whose row of Eq. (1)
  decouples from the other DOFs when the heading is held (r = 0), the position component it
  alone could move, which therefore stays put, against the reference.

Everything is derived from the scenario's numbers; nothing is specific to the paper's cases.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from auvctl import controllers
from auvctl.controllers import PreconditionError
from auvctl.dofs import DOFS, POSITIONS, STATE, VELOCITIES
from auvctl.model import Split, Vehicle, rotation
from auvctl.scenario.models import Scenario

UNITS = {"u": "m/s", "v": "m/s", "w": "m/s", "r": "rad/s"}
RANK_TOL = 1e-10  # relative singular-value threshold for the (scaled) Kalman matrix
ZERO_TOL = 1e-12  # an entry this small (relative) counts as structurally zero
_rng_seed = 20240331  # fixed: the random probes of C(nu), D(nu) are reproducible


def _reference_at_start(scenario: Scenario) -> np.ndarray:
    """eta_d(0) for x, y, z, psi."""
    return np.array([float(scenario.reference_signal(p).evaluate(np.zeros(1))[0]) for p in POSITIONS])


def _m(A: np.ndarray) -> list:
    return np.asarray(A, dtype=float).tolist()


def _rank(A: np.ndarray, tol: float = 1e-9) -> int:
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > tol * s[0])) if s[0] > 0 else 0


# -- inertia and split -----------------------------------------------------------------------------
def inertia_report(vehicle: Vehicle) -> dict[str, Any]:
    """Properties of M (Eq. 3) the paper asserts (M = M^T > 0) and what the numbers give."""
    M = vehicle.M
    sym = 0.5 * (M + M.T)
    eig = np.linalg.eigvalsh(sym)
    return {
        "M": _m(M),
        "symmetric": bool(vehicle.asymmetry <= ZERO_TOL * np.abs(M).max()),
        "asymmetry_max_abs": vehicle.asymmetry,
        "symmetric_part_positive_definite": bool(eig.min() > 0),
        "symmetric_part_eigenvalues": eig.tolist(),
        "condition_number": float(np.linalg.cond(M)),
    }


def split_report(split: Split) -> dict[str, Any]:
    """The blocks of Eqs. (6)-(11) for the scenario's split, with their ranks."""
    J11, J12, J21, J22 = split.J_blocks(0.0)
    psis = np.linspace(-np.pi, np.pi, 73)
    j_off = max(max(np.abs(b).max(initial=0.0) for b in split.J_blocks(p)[1:3]) for p in psis)
    out = {
        "actuated": list(split.actuated),
        "unactuated": list(split.unactuated),
        "labels": {k: list(v) for k, v in split.labels().items()},
        "M11": _m(split.M11),
        "M12": _m(split.M12),
        "M21": _m(split.M21),
        "M22": _m(split.M22),
        "Mbar": _m(split.Mbar),
        "g1": _m(split.g1),
        "g2": _m(split.g2),
        "rank": {"M21": _rank(split.M21), "M22": _rank(split.M22), "g1": _rank(split.g1), "g2": _rank(split.g2)},
        "J12_J21_zero_for_every_psi": bool(j_off < ZERO_TOL),  # Eq. (10) drops them
        "J_blocks_at_psi0": {"J11": _m(J11), "J12": _m(J12), "J21": _m(J21), "J22": _m(J22)},
    }
    return out


# -- controllers -----------------------------------------------------------------------------------
def _beta_singular_ratio(split: Split) -> list[float]:
    """Scalar ratios beta/lambda > 0 at which det(g1 + (beta/lambda) g2) = 0 (G of Eq. 28 singular)."""
    if not split.b or split.g2.shape[0] != split.g2.shape[1]:
        return []
    # det(g1 + s g2) = 0  <=>  -1/s is an eigenvalue of g1^-1 g2
    ev = np.linalg.eigvals(np.linalg.solve(split.g1, split.g2))
    out = []
    for e in ev:
        if abs(e.imag) < 1e-9 * max(1.0, abs(e)) and e.real < -1e-14:
            out.append(float(-1.0 / e.real))
    return sorted(out)


def controllers_report(scenario: Scenario, split: Split) -> dict[str, Any]:
    """Whether each built-in controller's preconditions hold, with the scenario's gains."""
    out: dict[str, Any] = {}
    for name in ("backstepping", "hsmc"):
        cls = controllers.get(name)
        gains = scenario.controllers.get(name, {})
        entry: dict[str, Any] = {"gains_from": "scenario" if name in scenario.controllers else "defaults"}
        try:
            params = cls.Params.model_validate(gains)
            cls.check(params, split)
            entry.update(ok=True, message="preconditions hold")
        except PreconditionError as exc:
            entry.update(ok=False, message=str(exc))
            params = cls.Params.model_validate(gains)
        if name == "backstepping":
            entry["rank_g1"] = _rank(split.g1)
            entry["rank_g2"] = _rank(split.g2) if split.b else None
        else:
            from auvctl.controllers.hsmc import G_matrix

            try:
                G = G_matrix(params, split)
                entry["rank_G"] = _rank(G)
                entry["cond_G"] = float(np.linalg.cond(G))
            except PreconditionError:
                entry["rank_G"] = None
            entry["G_singular_at_beta_over_lam"] = _beta_singular_ratio(split)
        out[name] = entry
    return out


# -- linearisation ---------------------------------------------------------------------------------
def linearisation(split: Split) -> tuple[np.ndarray, np.ndarray]:
    """A, B of x_dot = f(x, B tau1) (Eq. 1) at x = 0, tau1 = 0, analytically.

    At rest C(0) = 0 and C(nu) nu is quadratic; D(nu) nu = D0 nu + O(|nu|^2); J(psi) nu has zero
    derivative in psi at nu = 0. So A = [[0, J(0)], [0, -M^-1 D0]], B = [[0], [M^-1 B]].
    """
    V = split.vehicle
    D0 = V.D(np.zeros(4))
    A = np.zeros((8, 8))
    A[:4, 4:] = rotation(0.0)
    A[4:, 4:] = -V.M_inv @ D0
    B = np.zeros((8, len(split.a)))
    B[4:] = V.M_inv @ split.B
    return A, B


def numerical_jacobian(split: Split, h: float = 1e-7) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of vehicle.dynamics at rest (a check of :func:`linearisation`)."""
    f = split.vehicle.dynamics
    na = len(split.a)
    A = np.zeros((8, 8))
    B = np.zeros((8, na))
    x0, u0 = np.zeros(8), np.zeros(na)
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = h
        A[:, j] = (f(0.0, x0 + dx, split.B @ u0) - f(0.0, x0 - dx, split.B @ u0)) / (2 * h)
    for j in range(na):
        du = np.zeros(na)
        du[j] = h
        B[:, j] = (f(0.0, x0, split.B @ (u0 + du)) - f(0.0, x0, split.B @ (u0 - du))) / (2 * h)
    return A, B


def controllability(A: np.ndarray, B: np.ndarray) -> dict[str, Any]:
    """Kalman rank of [B, AB, ..., A^(n-1) B], with A, B scaled to unit norm first.

    Scaling A by a constant does not change the Krylov subspace, but keeps A^7 from spreading the
    singular values over 20 decades (cond(A) is about 1e7 here: surge damping is 6.8e-6 kg/s).
    """
    n = A.shape[0]
    if B.shape[1] == 0:
        return {"n": n, "kalman_rank": 0, "singular_values": [], "uncontrollable_directions": []}
    As, Bs = A / max(np.linalg.norm(A, 2), 1e-300), B / np.linalg.norm(B, 2)
    K = np.hstack([np.linalg.matrix_power(As, k) @ Bs for k in range(n)])
    U, s, _ = np.linalg.svd(K)
    rank = int(np.sum(s > RANK_TOL * s[0]))
    left = U[:, rank:].T  # w^T A^k B = 0 for all k: w^T x is invariant for the linearisation
    if len(left):
        # a readable basis of the left null space: the identity on pivot columns (QR with pivoting)
        _, _, piv = scipy.linalg.qr(left, pivoting=True)
        left = np.linalg.solve(left[:, piv[: len(left)]], left)
    dirs = []
    for w in left:
        w = w / w[np.argmax(np.abs(w))]
        dirs.append({STATE[i]: float(w[i]) for i in range(n) if abs(w[i]) > 1e-9})
    return {"n": n, "kalman_rank": rank, "singular_values": s.tolist(), "uncontrollable_directions": dirs}


# -- invariants of unactuated DOFs -----------------------------------------------------------------
def _probe_nu(rng: np.random.Generator, k: int = 16) -> np.ndarray:
    return rng.normal(scale=2.0, size=(k, 4))


def heave_like_invariants(scenario: Scenario, split: Split) -> list[dict[str, Any]]:
    """Conserved quantities of unactuated DOFs with a zero Coriolis row (see module docstring)."""
    V = split.vehicle
    rng = np.random.default_rng(_rng_seed)
    probes = _probe_nu(rng)
    ref0 = _reference_at_start(scenario)
    x0 = np.array(scenario.initial.vector(), dtype=float)
    out = []
    for i in split.b:
        dof, pos, vel = DOFS[i], POSITIONS[i], VELOCITIES[i]
        scale = np.abs(V.M).max()
        c_row_zero = all(np.abs(V.C(nu)[i]).max() <= ZERO_TOL * scale * (1 + np.abs(nu).max()) for nu in probes)
        D_off = [np.delete(V.D(nu)[i], i) for nu in probes]
        d_diag_only = all(np.abs(d).max(initial=0.0) <= ZERO_TOL * scale for d in D_off)
        J_identity = all(np.allclose(rotation(p)[i], np.eye(4)[i], atol=0) for p in np.linspace(-np.pi, np.pi, 13))
        if not (c_row_zero and d_diag_only and J_identity):
            reasons = []
            if not c_row_zero:
                reasons.append("its row of C(nu) (Eq. 4) is not zero")
            if not d_diag_only:
                reasons.append("its damping row couples other velocities")
            if not J_identity:
                reasons.append(f"{pos}_dot is not {vel} (Eq. 2 rotates it)")
            out.append({"dof": dof, "invariant": False, "why_not": "; ".join(reasons)})
            continue
        Mi = V.M[i]
        d_lin, d_quad = float(V.d_lin[i]), float(V.d_quad[i])
        terms = " + ".join(f"M{i + 1}{j + 1} {VELOCITIES[j]}" for j in range(4) if abs(Mi[j]) > ZERO_TOL * scale)
        quantity = f"{terms} + d_{vel} {pos}"
        I0 = float(Mi @ x0[4:] + d_lin * x0[i])
        entry: dict[str, Any] = {
            "dof": dof,
            "invariant": True,
            "equation": f"d/dt({terms}) = -d_{vel}({vel}) {vel}   (row {i + 1} of Eq. 1: no input, "
            f"no restoring force, row {i + 1} of C(nu) identically zero)",
            "quantity": quantity,
            "coefficients": {
                **{VELOCITIES[j]: float(Mi[j]) for j in range(4) if abs(Mi[j]) > ZERO_TOL * scale},
                pos: d_lin,
            },
            "d_lin": d_lin,
            "d_quad": d_quad,
            "conserved": "exactly"
            if d_quad == 0
            else f"up to the quadratic damping: d/dt I = -{d_quad:.3g} |{vel}| {vel}",
            "initial_value": I0,
        }
        ref = scenario.reference_signal(pos)
        if ref.is_constant():
            c = float(ref0[i])
            need = I0 - d_lin * c  # at eta_i = c with nu_i = 0: sum_{j != i} M_ij nu_j = I0 - d_i c
            others = [j for j in range(4) if j != i and abs(Mi[j]) > ZERO_TOL * scale]
            imp: dict[str, Any] = {"reference": c, "required_coupling": need}
            if abs(need) <= 1e-12 * max(1.0, abs(I0)):
                imp["at_rest_possible"] = True
                imp["text"] = f"{pos} = {c:g} at rest is compatible with I = {I0:.4g}"
            else:
                imp["at_rest_possible"] = False
                text = (
                    f"{pos} = {c:g} at rest needs I = {d_lin * c:.4g}, but I = {I0:.4g} from the initial state: "
                    f"holding {pos} = {c:g} at rest is impossible"
                )
                if others:
                    m = Mi[others]
                    v = need * m / (m @ m)  # the smallest steady velocities that could make up the difference
                    steady = {VELOCITIES[j]: float(vj) for j, vj in zip(others, v)}
                    imp["steady_velocity_needed"] = steady
                    text += "; holding it needs a steady " + ", ".join(
                        f"{k} = {val:.4g} {UNITS[k]}" for k, val in steady.items()
                    )
                    if len(others) == 1:
                        j = others[0]
                        text += f" (= {need:.4g} / M{i + 1}{j + 1})"
                        # the force that velocity costs against its own damping (Eq. 5, note section 3)
                        vj = float(v[0])
                        drag = float(V.d_lin[j] * abs(vj) + V.d_quad[j] * vj * vj)
                        imp["force_to_sustain"] = {DOFS[j]: drag}
                        text += f", whose damping alone costs {drag:.4g} N of {DOFS[j]} force"
                else:
                    text += "; no other velocity couples into it"
                imp["text"] = text
            entry["implication"] = imp
        out.append(entry)
    return out


def held_heading(scenario: Scenario, split: Split) -> list[dict[str, Any]]:
    """Unactuated surge/sway that cannot move when the heading is held at a constant psi_d."""
    V = split.vehicle
    yaw = DOFS.index("yaw")
    psi_ref = scenario.reference_signal("psi")
    if not psi_ref.is_constant():
        return []
    ref0 = _reference_at_start(scenario)
    psi_d = float(ref0[yaw])
    rng = np.random.default_rng(_rng_seed + 1)
    probes = _probe_nu(rng)
    probes[:, yaw] = 0.0  # r = 0 while psi is held
    scale = np.abs(V.M).max()
    out = []
    for j in split.b:
        if DOFS[j] not in ("surge", "sway"):
            continue
        m_coupled = [k for k in range(4) if k not in (j, yaw) and abs(V.M[j, k]) > ZERO_TOL * scale]
        decoupled = not m_coupled
        for nu in probes:
            only = np.zeros(4)
            only[j] = nu[j]
            full_row = (V.C(nu) + V.D(nu))[j] @ nu
            own_row = (V.C(only) + V.D(only))[j] @ only
            if abs(full_row - own_row) > 1e-9 * (1 + abs(full_row)):
                decoupled = False
        if not decoupled:
            continue
        # body axis j at heading psi_d, in the world frame (columns of J(psi_d), Eq. 2)
        n = rotation(psi_d)[:2, j]
        x0 = np.array(scenario.initial.vector(), dtype=float)
        p0 = float(n @ x0[:2])
        drift = float(V.M[j, j] * x0[4 + j] / V.d_lin[j]) if V.d_lin[j] > 0 else float("inf")
        t_grid = np.arange(scenario.steps + 1) * scenario.dt
        p_ref = np.stack([scenario.reference_signal(q).evaluate(t_grid) for q in ("x", "y")], axis=1) @ n
        gap = np.abs(p_ref - p0)
        comp = f"{n[0]:+.3g} x {n[1]:+.3g} y" if abs(n[0]) > 1e-12 else ("y" if n[1] > 0 else "-y")
        if abs(n[1]) < 1e-12:
            comp = "x" if n[0] > 0 else "-x"
        vel = VELOCITIES[j]
        out.append(
            {
                "dof": DOFS[j],
                "psi_d": psi_d,
                "world_component": comp,
                "direction": n.tolist(),
                "initial_component": p0,
                "max_drift_from_initial_velocity": drift,
                "reference_gap_max": float(gap.max()),
                "reference_gap_final": float(gap[-1]),
                "text": (
                    f"{DOFS[j]} is unactuated and, with psi held at psi_d = {psi_d:g} (r = 0), row {j + 1} of Eq. (1) "
                    f"reduces to M{j + 1}{j + 1} {vel}_dot = -d_{vel}({vel}) {vel}: {vel} decays, and {comp} = "
                    f"{p0:g}{'' if drift == 0 else f' + at most {drift:.3g}'} for ever; the reference's {comp} moves "
                    f"up to {gap.max():.3g} m away from it ({gap[-1]:.3g} m at t = {t_grid[-1]:g} s)"
                ),
            }
        )
    return out


# -- everything ------------------------------------------------------------------------------------
def analyze(scenario: Scenario) -> dict[str, Any]:
    """The structural report of ``scenario`` (see the module docstring); a JSON-ready dict."""
    vehicle = Vehicle.from_params(scenario.vehicle.coefficients())
    split = Split.of(vehicle, scenario.actuated)
    A, B = linearisation(split)
    An, Bn = numerical_jacobian(split)
    ctrb = controllability(A, B)
    lin = {
        "A": _m(A),
        "B": _m(B),
        "max_abs_diff_numerical_jacobian": float(max(np.abs(A - An).max(), np.abs(B - Bn).max(initial=0.0))),
        **ctrb,
    }
    report = {
        "scenario": scenario.name,
        "inertia": inertia_report(vehicle),
        "split": split_report(split),
        "controllers": controllers_report(scenario, split),
        "linearisation": lin,
        "invariants": heave_like_invariants(scenario, split),
        "held_heading": held_heading(scenario, split),
    }
    report["findings"] = findings(report)
    return report


def findings(report: dict[str, Any]) -> list[str]:
    """The report in a few sentences, most important first."""
    out = []
    lin = report["linearisation"]
    if lin["kalman_rank"] < lin["n"]:
        out.append(
            f"the linearisation at rest has controllability rank {lin['kalman_rank']} of {lin['n']}: "
            f"{lin['n'] - lin['kalman_rank']} direction(s) of the state cannot be steered near rest"
        )
    for inv in report["invariants"]:
        if inv.get("invariant"):
            line = f"{inv['dof']}: {inv['quantity']} is conserved ({inv['conserved']})"
            if "implication" in inv:
                line += "; " + inv["implication"]["text"]
            out.append(line)
    for hh in report["held_heading"]:
        out.append(hh["text"])
    for name, c in report["controllers"].items():
        out.append(f"{name}: " + ("preconditions hold" if c["ok"] else "refuses: " + c["message"]))
    ine = report["inertia"]
    if not ine["symmetric"]:
        out.append(
            f"M (Eq. 3) as printed is not symmetric (max |M - M^T| = {ine['asymmetry_max_abs']:.3g}); "
            f"its symmetric part is {'' if ine['symmetric_part_positive_definite'] else 'not '}positive definite"
        )
    return out

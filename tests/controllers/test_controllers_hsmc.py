"""HSMC, Eqs. (21)-(28): the reaching law holds along closed-loop runs, computed from the plant.

S and S_dot are recomputed here from the recorded state and the applied force with the plant's
own ``nu_dot`` (Eq. 1), not read from the controller, so the test checks the controller's algebra
(G, tau_eq, tau_sw of Eqs. 26-28) against the model, not against itself.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvctl.app.plan import build
from auvctl.controllers import PreconditionError
from auvctl.controllers.hsmc import HSMC, HSMCParams
from auvctl.model import Split, rotation
from auvctl.scenario import ScenarioError, load
from auvctl.sim import Simulation


def switch(S, kind, phi):
    """sw(S) of Eq. (26), written here with numpy (the test's own, not the controller's)."""
    return {"sign": np.sign(S), "sat": np.clip(S / phi, -1, 1), "tanh": np.tanh(S / phi)}[kind]


def closed_loop(name, *sets):
    sc = load(name, ["disturbance={}", *sets]).scenario  # no disturbance; the shipped cases have no noise
    assert sc.noise is None
    plan = build(sc, "hsmc")
    return plan, Simulation(plan.spec).run()


def surfaces_from_state(plan, traj):
    """S (Eq. 22) and S_dot along the run, from the state and the applied tau via Eq. (1)."""
    sp, p = plan.split, plan.controller.params
    ia, ib = np.array(sp.a), np.array(sp.b)
    n = len(sp.a)
    vec = lambda v, m: np.full(m, float(v)) if np.isscalar(v) else np.asarray(v, float)  # noqa: E731
    k1, lam = vec(p.k1, n), vec(p.lam, n)
    k2, beta = (vec(p.k2, len(ib)), vec(p.beta, n)) if len(ib) else (np.zeros(0), np.zeros(n))
    S = np.zeros((len(traj.t), n))
    S_dot = np.zeros_like(S)
    for j in range(len(traj.t)):
        eta, nu = traj.eta[j], traj.nu[j]
        nu_dot = sp.vehicle.nu_dot(nu, traj.tau[j])  # the plant at the applied force (Eq. 1)
        eta_dot = rotation(eta[3]) @ nu
        e = eta - traj.ref[j]
        e_dot = eta_dot - traj.ref_dot[j]
        S1, S1_dot = k1 * e[ia] + nu[ia], k1 * e_dot[ia] + nu_dot[ia]
        S[j], S_dot[j] = lam * S1, lam * S1_dot
        if len(ib):
            S[j] += beta * (k2 * e[ib] + nu[ib])
            S_dot[j] += beta * (k2 * e_dot[ib] + nu_dot[ib])
    return S, S_dot


@pytest.mark.parametrize("switching", ["sign", "sat", "tanh"])
def test_reaching_law_holds_along_case1(switching):
    plan, traj = closed_loop("case1", "duration=20", f'controllers.hsmc.switching="{switching}"')
    assert traj.status == "ok"
    p = plan.controller.params
    S, S_dot = surfaces_from_state(plan, traj)
    np.testing.assert_allclose(traj.info["S"], S, atol=1e-12)  # the controller's S is Eq. (22)
    target = -p.k * S - p.delta * switch(S, switching, p.boundary_layer)  # Eq. (27)
    np.testing.assert_allclose(S_dot, target, atol=1e-6, rtol=0)
    V_dot = np.einsum("ij,ij->i", S, S_dot)  # Eq. (24): V_dot = S^T S_dot
    assert np.all(V_dot <= 1e-9)


def test_sampled_V_never_increases_outside_the_zoh_band():
    # With sgn and the control held over dt, S_dot = -k S - delta sgn(S) is exact at the samples,
    # so V = 1/2 S^T S falls from sample to sample until |S_i| is of the size one step can move it,
    # |S_dot_i| dt = (k |S_i| + delta) dt; there it chatters, overshooting 0 by at most one such
    # step on either side: |S_i| <= 2 (k |S_i| + delta) dt. Inside that band |S_i| < 0.05 (the band
    # is 0.031 for k = 1, delta = 1.5, dt = 0.01), so 0.05 bounds the k |S_i| term.
    plan, traj = closed_loop("case1", "duration=20")
    p, dt = plan.controller.params, plan.scenario.dt
    S, _ = surfaces_from_state(plan, traj)
    V = 0.5 * np.sum(S**2, axis=1)
    band = 2 * (p.k * 0.05 + p.delta) * dt
    V_band = 0.5 * S.shape[1] * band**2
    outside = V[:-1] > V_band
    assert outside[0]  # starts away from the surface
    assert np.all(V[1:][outside] <= V[:-1][outside] * (1 + 1e-12))
    assert V[-1] <= V_band  # reached the surface and stayed near it
    assert np.all(V[np.argmax(~outside) :] <= V_band * 1.0001)


def test_reading_b_runs_because_only_G_is_inverted():
    plan, traj = closed_loop("case1-quv", "duration=10")
    assert np.linalg.matrix_rank(plan.split.g2) == 1  # Eq. (26) as printed (g2^-1) would be undefined
    S, S_dot = surfaces_from_state(plan, traj)
    p = plan.controller.params
    np.testing.assert_allclose(S_dot, -p.k * S - p.delta * np.sign(S), atol=1e-6)


def test_fully_actuated_degenerates_to_classical_smc():
    plan, traj = closed_loop("full")
    assert traj.status == "ok" and "S2" not in traj.info
    S, S_dot = surfaces_from_state(plan, traj)
    p = plan.controller.params
    np.testing.assert_allclose(S_dot, -p.k * S - p.delta * np.sign(S), atol=1e-6)
    assert np.abs(traj.error[-1]).max() < 1e-3  # on S1 = 0 the errors decay as exp(-k1 t)


def test_singular_G_is_refused_with_the_matrix_named(paper_vehicle):
    split = Split.of(paper_vehicle, ["surge", "sway"])
    # det(g1 + s g2) = 0 at s = -1/eig(g1^-1 g2) (about 0.507 for Table 2)
    ev = np.linalg.eigvals(np.linalg.solve(split.g1, split.g2))
    s = float(min(-1 / e.real for e in ev if e.real < 0))
    with pytest.raises(PreconditionError, match=r"G = lambda g1 \+ beta g2 .* rank 1 of 2"):
        HSMC(HSMCParams(lam=1.0, beta=s), split)


def test_gain_lengths_and_unknown_keys_are_checked(paper_vehicle):
    split = Split.of(paper_vehicle, ["surge", "sway"])
    with pytest.raises(PreconditionError, match="k1 has 3 value"):
        HSMC(HSMCParams(k1=[1.0, 1.0, 1.0]), split)
    with pytest.raises(ScenarioError, match="did you mean `delta`"):
        loaded = load("case1", ["controllers.hsmc.deltaa=1"])
        build(loaded.scenario, "hsmc", loaded.file, loaded.text)
    with pytest.raises(PreconditionError, match="two actuated inputs"):
        HSMC(HSMCParams(), Split.of(paper_vehicle, ["surge"]))
    HSMC(HSMCParams(k1=[0.5, 0.4], lam=[1.0, 2.0], beta=[0.01, 0.02]), split)  # per axis is accepted

"""Physics of Eqs. (1)-(11): energy, skew symmetry, orthogonality, the decomposition."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from auvctl.dofs import DOFS
from auvctl.model import ModelError, Split, rotation, rotation_dot
from tests.conftest import paper, table2

rng = np.random.default_rng(20240331)


def test_table2_inertia_as_printed(paper_vehicle):
    M = paper_vehicle.M
    # Eq. (3) entries from Table 2 (docs/reading.md, section 3)
    assert M[0, 0] == pytest.approx(18.5) and M[1, 1] == pytest.approx(18.5 - 0.85)
    assert M[2, 0] == pytest.approx(0.32) and M[0, 2] == pytest.approx(-1.13e-6)
    assert M[3, 1] == pytest.approx(18.5 * 0.15 + 0.32) and M[1, 3] == pytest.approx(18.5 * 0.15)
    # as printed it is not symmetric; the model reports it and does not fix it
    assert paper_vehicle.asymmetry == pytest.approx(0.32, rel=1e-5)
    assert np.all(np.linalg.eigvalsh(0.5 * (M + M.T)) > 0)


@pytest.mark.parametrize("trial", range(20))
def test_coriolis_is_skew_so_it_does_no_work(paper_vehicle, trial):
    nu = rng.normal(scale=3.0, size=4)
    C = paper_vehicle.C(nu)
    np.testing.assert_allclose(C, -C.T, atol=0)
    assert abs(nu @ C @ nu) < 1e-12 * (1 + nu @ nu) * np.abs(C).max()


@pytest.mark.parametrize("trial", range(20))
def test_damping_dissipates(paper_vehicle, trial):
    nu = rng.normal(scale=5.0, size=4)
    D = paper_vehicle.D(nu)
    assert np.all(np.linalg.eigvalsh(D + D.T) > 0)
    assert nu @ D @ nu > 0


@pytest.mark.parametrize("psi", np.linspace(-7, 7, 15))
def test_rotation_is_orthogonal(psi):
    J = rotation(psi)
    np.testing.assert_allclose(J.T @ J, np.eye(4), atol=1e-15)
    assert np.linalg.det(J) == pytest.approx(1.0)
    # rotation_dot is r dJ/dpsi: compare with a central difference
    h, r = 1e-6, 0.7
    fd = (rotation(psi + h * r) - rotation(psi - h * r)) / (2 * h)
    np.testing.assert_allclose(rotation_dot(psi, r), fd, atol=1e-8)


def test_energy_never_increases_without_force(symmetric_vehicle):
    v = symmetric_vehicle
    assert v.asymmetry == 0.0
    # instantaneous: dT/dt = nu^T M nu_dot = -nu^T D nu <= 0 (C does no work)
    for _ in range(50):
        nu = rng.normal(scale=2.0, size=4)
        dT = nu @ v.M @ v.nu_dot(nu, np.zeros(4))
        assert dT == pytest.approx(-(nu @ v.D(nu) @ nu), rel=1e-9)
        assert dT < 0
    # along the simulator's RK4 trajectory from a spinning, drifting start, no force
    T = _unforced_energy(v, [2.0, -1.0, 0.5, 1.5], steps=3000)
    assert np.all(np.diff(T) <= 1e-12)
    assert T[-1] < 0.5 * T[0]


def _unforced_energy(vehicle, nu0, steps, dt=0.01):
    """Kinetic energy along the simulator's own RK4 step (auvctl.sim.rk4.rk4_step), no force."""
    from auvctl.model.parts import NoParts
    from auvctl.model.vec import ZERO, vec4
    from auvctl.sim.rk4 import rk4_step
    from auvctl.sim.spec import no_limits

    act = no_limits(vec4([1, 1, 0, 0]))
    eta, nu, tau_act = ZERO, vec4(nu0), ZERO
    T = [vehicle.kinetic_energy(np.array(nu))]
    stage = np.zeros((3, 0))  # no parts: no part outputs
    for _ in range(steps):
        eta, nu, tau_act = rk4_step(vehicle.plant, act, NoParts(), stage, eta, nu, tau_act, ZERO, ZERO, ZERO, dt)
        T.append(vehicle.kinetic_energy(np.array(nu)))
    return np.array(T)


def _subsets():
    for n in range(1, 5):
        yield from itertools.combinations(DOFS, n)


@pytest.mark.parametrize("actuated", list(_subsets()), ids=lambda a: "+".join(a))
def test_decomposition_reproduces_equation_1(paper_vehicle, actuated):
    """f1 + g1 tau1 and f2 + g2 tau1 (Eq. 11) are M^-1 (B tau1 - (C + D) nu) in the split order."""
    split = Split.of(paper_vehicle, actuated)
    a, b = list(split.a), list(split.b)
    for _ in range(10):
        x = rng.normal(size=8) * [5, 5, 5, 3, 2, 2, 2, 1]
        tau1 = rng.normal(scale=10, size=len(a))
        d = split.decompose(x)
        nu_dot = np.zeros(4)
        nu_dot[a] = d.f1 + d.g1 @ tau1
        nu_dot[b] = d.f2 + d.g2 @ tau1
        nu = x[4:]
        lhs = paper_vehicle.M @ nu_dot
        rhs = split.B @ tau1 - (paper_vehicle.C(nu) + paper_vehicle.D(nu)) @ nu
        np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)
        # kinematic blocks (Eq. 6): eta_dot = J nu split the same way
        eta_dot = rotation(x[3]) @ nu
        np.testing.assert_allclose(d.J11 @ d.nu1 + d.J12 @ d.nu2, eta_dot[a], atol=1e-12)
        np.testing.assert_allclose(d.J21 @ d.nu1 + d.J22 @ d.nu2, eta_dot[b], atol=1e-12)


@pytest.mark.parametrize("actuated", list(_subsets()), ids=lambda a: "+".join(a))
def test_the_split_is_the_block_inverse_of_M(paper_vehicle, actuated):
    """Eqs. (8)-(11) by the paper's formulas (Schur complement Mbar, Cbar1, Cbar2) against f, g
    read off M^-1: the identity the compiled f(X) = M^-1 (-C nu - D nu) rests on."""
    split = Split.of(paper_vehicle, actuated)
    a, b = list(split.a), list(split.b)
    M_inv = np.linalg.inv(paper_vehicle.M)
    np.testing.assert_allclose(split.g1, M_inv[np.ix_(a, a)], rtol=1e-12, atol=1e-14)
    if b:
        np.testing.assert_allclose(split.g2, M_inv[np.ix_(b, a)], rtol=1e-12, atol=1e-14)
    for _ in range(5):
        nu = rng.normal(size=4) * 2
        CD = paper_vehicle.C(nu) + paper_vehicle.D(nu)
        if b:
            K = split.M12 @ split.M22_inv
            Cbar1 = CD[np.ix_(a, a)] - K @ CD[np.ix_(b, a)]  # Eq. (8)
            Cbar2 = CD[np.ix_(a, b)] - K @ CD[np.ix_(b, b)]  # Eq. (8)
            f1 = split.g1 @ (-Cbar1 @ nu[a] - Cbar2 @ nu[b])  # Eq. (9)
            f2 = -split.M22_inv @ (split.M21 @ f1 + CD[np.ix_(b, a)] @ nu[a] + CD[np.ix_(b, b)] @ nu[b])  # Eq. (10)
        else:
            f1, f2 = split.g1 @ (-CD @ nu), np.zeros(0)
        got1, got2 = split.f(nu)
        np.testing.assert_allclose(got1, f1, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(got2, f2, rtol=1e-10, atol=1e-12)


def test_reading_a_blocks(paper_vehicle):
    """Reading A (docs/reading.md, section 1): J12 = J21 = 0 and M21 = [[Z_udot, 0], [-m y_g, m x_g + N_vdot]]."""
    split = Split.of(paper_vehicle, ["surge", "sway"])
    _J11, J12, J21, _J22 = split.J_blocks(0.9)
    assert not J12.any() and not J21.any()
    np.testing.assert_allclose(split.M21, [[0.32, 0.0], [-2.775, 3.095]])
    assert np.linalg.det(split.M21) == pytest.approx(0.9904)


def test_reading_b_m21_is_rank_one(paper_vehicle):
    split = Split.of(paper_vehicle, ["surge", "heave"])
    assert np.linalg.matrix_rank(split.M21) == 1
    assert np.linalg.matrix_rank(split.g2) == 1


def test_singular_inertia_is_refused():
    p = table2()
    p["m"], p["Y_vdot"] = 18.5, 18.5  # m + Y_vdot = 0 with zero sway column otherwise
    p["x_g"], p["N_vdot"] = 0.0, 0.0
    with pytest.raises(ModelError, match="singular"):
        paper(p)


def test_indefinite_inertia_is_refused():
    p = table2()
    p["I_z"] = 0.1  # too small for the cross terms m x_g, m y_g
    with pytest.raises(ModelError, match="not positive definite"):
        paper(p)


def test_non_dissipative_damping_is_refused():
    p = table2()
    p["Y_r"] = 10.0  # Y_r^2 > 4 |Y_v| |N_r|
    with pytest.raises(ModelError, match="not dissipative"):
        paper(p)


def test_model_objects_are_frozen_so_runs_can_share_them(paper_vehicle):
    """A sweep builds each distinct vehicle and split once (auvctl.app.plan) and shares them
    between runs: nothing in them can be changed after construction."""
    from auvctl.app.plan import vehicle_and_split
    from auvctl.scenario import load

    split = Split.of(paper_vehicle, ("surge", "sway"))
    for a in (paper_vehicle.M, paper_vehicle.M_inv, split.g1, split.g2, split.Mbar, split.M22_inv, split.B):
        with pytest.raises(ValueError, match="read-only"):
            a[0, 0] = 1.0
    with pytest.raises(TypeError):
        paper_vehicle.params["m"] = 1.0  # type: ignore[index]
    sc = load("case1").scenario
    (v1, s1), (v2, s2) = vehicle_and_split(sc), vehicle_and_split(sc)
    assert v1 is v2 and s1 is s2  # built once
    v3, _ = vehicle_and_split(load("case1", ["vehicle.m=20"]).scenario)
    assert v3 is not v1 and v3.params["m"] == 20.0 and v1.params["m"] == 18.5

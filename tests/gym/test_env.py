"""The Gymnasium environments: Gymnasium's own checker, seeds, and the physics of a run of the scenario.

The oracle for the physics is the simulation loop itself (:func:`auvctl.sim.loop.run_block`
through :class:`~auvctl.sim.Simulation`): a run of the scenario with the ``openloop`` controller
applying a constant force is the episode of the same constant action, sample for sample. The
environment steps the plant with its own compiled kernel, so agreement checks that kernel
(actuators, allocation, current, RK4, observation, reward) against the loop every run uses.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import auvctl.gym  # registers the ids
from auvctl.app.plan import build
from auvctl.gym import AuvEnv, GymOptionError, env_id
from auvctl.scenario import available, load
from auvctl.sim import Simulation

NOISE = ["noise.std.x=0.05", "noise.std.y=0.05", "noise.std.psi=0.01", "noise.std.u=0.02"]


def run_of(scenario: str, overrides: list[str]):
    """The scenario run with the openloop controller (the loop every run goes through)."""
    loaded = load(scenario, overrides)
    return Simulation(build(loaded.scenario, "openloop", loaded.file, loaded.text).spec).run()


def wrapped(x):
    return (np.asarray(x) + math.pi) % (2 * math.pi) - math.pi


def test_import_auvctl_alone_does_not_import_gymnasium():
    code = "import sys, auvctl, auvctl.api, auvctl.cli; print('gymnasium' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_the_module_form_of_the_id_imports_and_registers_in_a_fresh_process():
    code = (
        "import sys, gymnasium; assert 'auvctl.gym' not in sys.modules; "
        "env = gymnasium.make('auvctl.gym:auvctl/case1-v0'); print(env.spec.id, env.unwrapped.task.spec.name)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["auvctl/case1-v0", "case1"]


def test_every_scenario_found_is_registered_with_a_vector_entry_point():
    for name in available():
        spec = gymnasium.spec(env_id(name))
        assert spec.kwargs["scenario"] == name
        assert spec.vector_entry_point == "auvctl.gym.vector:AuvVectorEnv"
    assert set(auvctl.gym.IDS) == {env_id(n) for n in available()}


@pytest.mark.parametrize(
    ("name", "kwargs"),
    [
        *((name, {}) for name in sorted(available())),
        ("case1", {"overrides": NOISE, "action_repeat": 5}),
        ("case1-thrusters", {"reference_velocity": False}),
        ("bluerov2-heavy-station", {"action": "parts"}),
    ],
)
def test_check_env_passes_without_a_warning(name, kwargs):
    env = gymnasium.make(env_id(name), **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def test_spaces_are_finite_documented_boxes():
    env = AuvEnv("case1")
    obs, act = env.observation_space, env.action_space
    assert np.all(np.isfinite(obs.low)) and np.all(np.isfinite(obs.high))
    assert obs.shape == (12,) and act.shape == (2,)  # case 1: surge and sway actuated
    assert obs.high[3] == pytest.approx(math.pi)
    lim = load("case1").scenario.limits
    assert obs.high[4:8] == pytest.approx([lim.max_velocity] * 4)
    assert obs.high[2] == pytest.approx(lim.max_position + 10.0)  # |z_d| = 10 m
    assert env.task.action_names == ("surge", "sway")
    assert list(act.low) == [-1, -1] and list(act.high) == [1, 1]
    assert len(env.task.obs_names) == len(env.task.obs_units) == 12


def test_a_seeded_reset_reproduces_the_episode_and_another_seed_changes_the_noise():
    env = AuvEnv("case1", overrides=NOISE)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (50, 2))

    def episode(seed):
        first, _ = env.reset(seed=seed)
        out = [first]
        for a in actions:
            out.append(env.step(a)[0])
        second, _ = env.reset()  # the unseeded reset after it is reproduced too
        return np.array(out), second

    a1, r1 = episode(7)
    a2, r2 = episode(7)
    b1, _ = episode(8)
    assert np.array_equal(a1, a2) and np.array_equal(r1, r2)
    assert not np.allclose(a1, b1)
    assert not np.array_equal(a1[0], r1)  # the next episode draws new noise


@pytest.mark.parametrize(
    ("name", "force", "action", "extra"),
    [
        ("case1", {"surge": 25.0, "sway": -12.5}, [0.5, -0.25], []),  # max_force defaults to 50 N
        ("case1-current", {"surge": 25.0, "sway": 10.0}, [0.5, 0.2], []),
        ("case1-thrusters", {"surge": 25.0, "sway": -12.5}, [0.5, -0.5], []),  # saturation 50 N / 25 N, rate, lag
        ("bluerov2-heavy-station", {"surge": 5.0, "yaw": 1.0}, [0.1, 0.0, 0.0, 0.1], []),  # allocation, current
    ],
)
def test_a_constant_action_is_a_run_of_the_same_constant_force(name, force, action, extra):
    overrides = [f"controllers.openloop.force.{dof}={{kind = 'constant', value = {v!r}}}" for dof, v in force.items()]
    overrides += ["duration=2.0", *extra]
    traj = run_of(name, overrides)
    env = AuvEnv(name, overrides=["duration=2.0"])
    obs, _ = env.reset(seed=0)
    rows, rewards = [obs], []
    while True:
        obs, r, term, trunc, _ = env.step(np.array(action))
        rows.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    got = np.array(rows)
    assert trunc and not term and len(got) == len(traj.t)
    e = traj.eta - traj.ref
    e[:, 3] = wrapped(e[:, 3])
    np.testing.assert_allclose(got[:, :4], e, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got[:, 4:8], traj.nu, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got[:, 8:12], traj.ref_dot, rtol=1e-12, atol=1e-12)
    # the documented reward: -(sum e^2 + 0.01 |a|^2) at the end of each period
    expected = -(np.sum(e[1:] ** 2, axis=1) + 0.01 * np.sum(np.square(action)))
    np.testing.assert_allclose(rewards, expected, rtol=1e-12)


def test_parts_at_rest_are_a_run_without_force():
    traj = run_of("bluerov2-heavy-station", ["duration=1.0"])  # openloop: no force, the allocation asks nothing
    env = AuvEnv("bluerov2-heavy-station", overrides=["duration=1.0"], action="parts")
    assert env.action_space.shape == (8,) and env.task.action_units == ("N",) * 8
    obs, _ = env.reset(seed=0)
    rows = [obs]
    for _ in range(len(traj.t) - 1):
        rows.append(env.step(np.zeros(8))[0])
    np.testing.assert_allclose(np.array(rows)[:, 4:8], traj.nu, rtol=1e-9, atol=1e-12)


def test_divergence_terminates_and_the_horizon_truncates():
    env = AuvEnv("case1", overrides=["limits.max_velocity=0.05"])
    env.reset(seed=0)
    for _ in range(1000):
        obs, r, term, trunc, _ = env.step(np.array([1.0, 1.0]))
        if term:
            break
    assert term and not trunc and math.isfinite(r)
    assert obs in env.observation_space
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(2))
    short = AuvEnv("case1", overrides=["duration=0.1"], action_repeat=3)  # 10 steps: 3 periods of 3 samples
    short.reset()
    flags = [short.step(np.zeros(2))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_bad_options_and_actions_are_refused_with_the_option_named():
    with pytest.raises(GymOptionError, match=r"`action`.*allowed: force, parts"):
        AuvEnv("case1", action="thrust")
    with pytest.raises(GymOptionError, match=r"`action`.*has none"):
        AuvEnv("case1", action="parts")
    with pytest.raises(GymOptionError, match=r"`max_force`.*surge, sway"):
        AuvEnv("case1", max_force=[1.0, 2.0, 3.0])
    with pytest.raises(GymOptionError, match="`action_repeat`"):
        AuvEnv("case1", action_repeat=0)
    with pytest.raises(GymOptionError, match="`error_weight`"):
        AuvEnv("case1", error_weight=[1.0, -1.0, 0.0, 0.0])
    env = AuvEnv("case1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_noise_and_current_over_many_windows_are_the_runs_with_the_episodes_seed():
    """600 samples cross the random inputs' 256-sample windows twice: the noise the agent sees and the
    Gauss-Markov current it is pushed by are a run's, drawn in one block, with the seed the reset drew."""
    from gymnasium.utils import seeding

    from auvctl.sim import channels
    from auvctl.sim.inputs import InputStream

    seed = int(seeding.np_random(5)[0].integers(0, 2**63 - 1))  # what reset(seed=5) draws (auvctl.gym.task)
    base = [*NOISE, "current.kind=gauss-markov", "current.sigma=0.05", "current.mu=0.1", "duration=6.0"]
    force = ["controllers.openloop.force.surge={kind = 'constant', value = 25.0}"]
    loaded = load("case1-current", [*base, *force, f"noise.seed={seed}"])
    spec = build(loaded.scenario, "openloop", loaded.file, loaded.text).spec
    traj = Simulation(spec).run()
    noise = InputStream(spec).block(0, spec.samples)[channels.NOISE : channels.NOISE + 8].T
    env = AuvEnv("case1-current", overrides=base)
    obs, _ = env.reset(seed=5)
    rows = [obs]
    for _ in range(len(traj.t) - 1):
        rows.append(env.step(np.array([0.5, 0.0]))[0])
    got = np.array(rows)
    e = traj.eta - traj.ref + noise[:, :4]
    e[:, 3] = wrapped(e[:, 3])
    np.testing.assert_allclose(got[:, :4], e, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got[:, 4:8], traj.nu + noise[:, 4:], rtol=1e-12, atol=1e-12)
    assert np.ptp(traj.current[:, 0]) > 0.01  # the current did vary

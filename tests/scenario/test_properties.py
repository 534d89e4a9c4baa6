"""Property-based tests: any document is a scenario or our own error; what validates can run:
its horizon is whole steps the logs can time, its signals are finite on the grid; valid
scenarios run cleanly."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvctl.app.plan import build
from auvctl.dofs import DOFS, POSITIONS, STATE
from auvctl.scenario import ScenarioError, from_document
from auvctl.sim import Simulation
from tests.conftest import scenario_doc

json_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.integers(),  # beyond what a float holds, too
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 1e-320, -0.0, 5e-324, 1e200]),
    st.text(max_size=8),
    st.sampled_from(["paper-table2", "\x00", "/dev/null", ".", "vehicles/", "a\nb"]),
)
json_value = st.recursive(
    json_leaf,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12,
)
FIELDS = [
    "name",
    "description",
    "vehicle",
    "actuated",
    "duration",
    "dt",
    "initial",
    "reference",
    "disturbance",
    "noise",
    "limits",
    "controllers",
]


@st.composite
def mutated_documents(draw):
    doc = scenario_doc()
    for _ in range(draw(st.integers(1, 4))):
        action = draw(st.sampled_from(["set", "delete", "nest"]))
        key = draw(st.sampled_from([*FIELDS, "bogus"]))
        if action == "delete":
            doc.pop(key, None)
        elif action == "set":
            doc[key] = draw(json_value)
        else:
            sub = draw(st.sampled_from(list(POSITIONS) + list(DOFS) + list(STATE) + ["m", "kind", "hsmc"]))
            doc[key] = {sub: draw(json_value)}
    return doc


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(mutated_documents(), st.dictionaries(st.text(max_size=10), json_value, max_size=6)))
def test_any_document_is_a_scenario_or_our_error(doc):
    try:
        sc = from_document(doc)
    except ScenarioError as exc:
        text = str(exc)
        assert text and "\n" not in text and "Traceback" not in text
    else:
        assert sc.dt > 0 and sc.duration >= sc.dt


finite = st.floats(-5, 5, allow_nan=False)
signals = st.one_of(
    finite,
    st.fixed_dictionaries({"kind": st.just("sine"), "amplitude": finite, "omega": st.floats(0, 3), "phase": finite}),
    st.fixed_dictionaries({"kind": st.just("cosine"), "amplitude": finite, "omega": st.floats(0, 3)}),
    st.fixed_dictionaries({"kind": st.just("step"), "time": st.floats(0, 1), "final": finite}),
    st.fixed_dictionaries({"kind": st.just("ramp"), "slope": finite, "start": st.floats(0, 1)}),
)


@st.composite
def valid_scenarios(draw):
    actuated = draw(st.permutations(DOFS).map(list))[: draw(st.integers(1, 4))]
    dt = draw(st.sampled_from([0.005, 0.01, 0.02, 0.05]))
    return scenario_doc(
        actuated=actuated,
        duration=draw(st.integers(1, 200)) * dt,  # a whole number of steps, as a scenario must be
        dt=dt,
        initial={
            name: draw(st.floats(-3, 3)) for name in draw(st.lists(st.sampled_from(STATE), unique=True, max_size=8))
        },
        reference={p: draw(signals) for p in draw(st.lists(st.sampled_from(POSITIONS), unique=True, max_size=4))},
        disturbance={d: draw(signals) for d in draw(st.lists(st.sampled_from(actuated), unique=True))},
        controllers={
            "openloop": {"force": {d: draw(signals) for d in draw(st.lists(st.sampled_from(actuated), unique=True))}}
        },
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_scenarios(), st.sampled_from(["openloop", "backstepping", "hsmc"]))
def test_valid_scenarios_run_or_fail_cleanly(doc, name):
    sc = from_document(doc)
    try:
        plan = build(sc, name)
    except ScenarioError as exc:  # a controller's precondition or split refusal: our own error
        assert "cannot run" in str(exc) or "controller" in str(exc)
        return
    traj = Simulation(plan.spec).run()
    assert traj.status in ("ok", "diverged")
    assert len(traj.t) >= 1 and math.isclose(traj.t[0], 0.0)
    for arr in (traj.eta, traj.nu, traj.ref):
        assert np.all(np.isfinite(arr))
    if traj.status == "ok":
        assert len(traj.t) == sc.steps + 1
    else:
        assert traj.message


any_float = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([1e308, -1e308, 1e200, 1e155, 1e-320, 5e-324, 0.0, -0.0, 1.0]),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(st.floats(1e-12, 1e12), any_float),
    st.one_of(st.floats(1e-12, 1e12), any_float),
    st.one_of(st.none(), st.integers(1, 10**9)),
)
def test_an_accepted_horizon_is_whole_steps_the_logs_can_time(duration, dt, max_steps):
    limits = {} if max_steps is None else {"limits": {"max_steps": max_steps}}
    try:
        sc = from_document(scenario_doc(duration=duration, dt=dt, reference={}, **limits))
    except ScenarioError as exc:
        assert "\n" not in str(exc)
        return
    steps = sc.steps
    # the oracle: exact arithmetic on the two floats (fractions), not the code's own division
    from fractions import Fraction

    exact = Fraction(sc.duration) / Fraction(sc.dt)
    assert abs(exact - steps) <= Fraction(1, 10**9) * exact
    assert 1 <= steps <= sc.limits.max_steps
    assert steps * sc.dt * 1e9 < 2.0**63 and sc.dt >= 1e-9  # int64 nanoseconds, 1 ns apart at least


signal_docs = st.one_of(
    any_float,
    st.fixed_dictionaries(
        {"kind": st.sampled_from(["sine", "cosine"]), "amplitude": any_float, "omega": any_float, "offset": any_float}
    ),
    st.fixed_dictionaries({"kind": st.just("ramp"), "slope": any_float, "start": any_float, "offset": any_float}),
    st.fixed_dictionaries({"kind": st.just("step"), "time": any_float, "initial": any_float, "final": any_float}),
)
signal_sums = st.one_of(
    signal_docs, st.fixed_dictionaries({"kind": st.just("sum"), "terms": st.lists(signal_docs, max_size=3)})
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(signal_sums, signal_sums, st.sampled_from([0.5, 10.0, 1e9]))
def test_an_accepted_signal_is_finite_at_every_sample(reference, force, duration):
    doc = scenario_doc(
        duration=duration,
        dt=duration / 50,
        reference={"x": reference},
        disturbance={"surge": force},
        controllers={"openloop": {"force": {"sway": force}}},
    )
    try:
        sc = from_document(doc)
    except ScenarioError as exc:
        assert "\n" not in str(exc)
        return
    # the oracle: every sample of the run's grid (t_k = k dt, as auvctl.sim.inputs.times), every order
    t = np.arange(sc.steps + 1, dtype=np.float64) * sc.dt
    from pydantic import TypeAdapter

    from auvctl.scenario.signals import Signal

    the_force = TypeAdapter(Signal).validate_python(force)
    with np.errstate(all="ignore"):
        for signal in (sc.reference["x"], sc.disturbance["surge"], the_force):
            for order in (0, 1, 2):
                assert np.all(np.isfinite(signal.evaluate(t, order))), (signal, order)

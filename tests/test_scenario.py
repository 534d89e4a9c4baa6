"""Scenario files: the shipped ones validate; overrides are validated like the file."""

from __future__ import annotations

import numpy as np
import pytest

from auvctl.scenario import ScenarioError, available, from_document, load
from auvctl.scenario.loading import apply_override
from tests.conftest import SCENARIOS, scenario_doc

SHIPPED = sorted(p.stem for p in SCENARIOS.glob("*.toml"))


def test_the_paper_scenarios_are_shipped():
    assert {"case1", "case2", "case1-quv", "case2-quv", "full"} <= set(SHIPPED)
    assert set(SHIPPED) <= set(available())


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_validates(name):
    sc = load(name).scenario
    assert sc.name == name
    assert sc.vehicle.source and sc.vehicle.source.endswith("paper-table2.toml")
    assert sc.steps == round(sc.duration / sc.dt)


def test_case1_matches_section_4():
    sc = load("case1").scenario
    t = np.array([0.0, 50.0, 100.0])
    np.testing.assert_allclose(sc.reference["x"].evaluate(t), 3 * np.sin(0.01 * t))
    np.testing.assert_allclose(sc.reference["y"].evaluate(t), 2 * np.cos(0.01 * t))
    np.testing.assert_allclose(sc.reference["z"].evaluate(t), -10.0)
    np.testing.assert_allclose(sc.disturbance["surge"].evaluate(t), 10 * np.sin(0.01 * t))
    np.testing.assert_allclose(sc.disturbance["sway"].evaluate(t), 5 * np.cos(0.01 * t))
    assert sc.actuated == ["surge", "sway"]
    assert load("case1-quv").scenario.actuated == ["surge", "heave"]


def test_set_overrides_any_field_and_is_validated():
    sc = load("case1", ["dt=0.005", "reference.z.value=-3", "vehicle.m=20", "initial.u=0.5"]).scenario
    assert sc.dt == 0.005 and sc.reference["z"].value == -3 and sc.vehicle.m == 20 and sc.initial.u == 0.5
    sc = load("case1", ['reference.x={kind = "ramp", slope = 0.1}']).scenario
    assert sc.reference["x"].kind == "ramp"
    with pytest.raises(ScenarioError, match="dt"):
        load("case1", ["dt=-1"])
    with pytest.raises(ScenarioError, match="did you mean `duration`"):
        load("case1", ["duratoin=5"])


def test_override_syntax_errors_are_clear():
    with pytest.raises(ScenarioError, match=r"dotted\.path=value"):
        apply_override({}, "novalue")


def test_unknown_key_names_the_nearest_valid_one():
    with pytest.raises(ScenarioError) as info:
        from_document(scenario_doc(initail={"x": 1.0}))
    assert "initail" in str(info.value) and "did you mean `initial`" in str(info.value)


def test_nan_is_refused():
    with pytest.raises(ScenarioError, match="finite"):
        from_document(scenario_doc(dt=float("nan")))


def test_disturbance_only_on_actuated_inputs():
    with pytest.raises(ScenarioError, match="not actuated"):
        from_document(scenario_doc(disturbance={"heave": 1.0}))


def test_vehicle_path_resolves_relative_to_the_scenario_file(tmp_path):
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "boat.toml").write_text((SCENARIOS / "vehicles" / "paper-table2.toml").read_text())
    f = tmp_path / "mine.toml"
    f.write_text('name = "mine"\nvehicle = "v/boat.toml"\nactuated = ["surge"]\nduration = 1.0\ndt = 0.1\n')
    sc = load(str(f)).scenario
    assert sc.vehicle.m == 18.5

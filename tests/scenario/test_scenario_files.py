"""Reading scenario files safely, and the scenarios shipped inside the package (a real wheel)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from auvctl.scenario import ScenarioError, from_document, load
from auvctl.scenario.files import MAX_BYTES, read_text
from auvctl.scenario.library import find, package_dir
from tests.conftest import ROOT, SCENARIOS, scenario_doc

# -- what is read, and what is not ---------------------------------------------------------------


@pytest.mark.parametrize(
    "make,kind",
    [
        (lambda p: p.mkdir(), "is a directory"),
        (lambda p: os.mkfifo(p), "is a named pipe (FIFO)"),
        (lambda p: p.symlink_to("/dev/zero"), "is a symlink to /dev/zero, which is a character device"),
        (lambda p: p.symlink_to(p.parent / "missing.toml"), "which does not exist"),
        (lambda p: p.write_bytes(b""), "is empty (0 bytes"),
        (lambda p: p.write_bytes(b"#" * (MAX_BYTES + 1)), f"more than the {MAX_BYTES} allowed"),
        (lambda p: p.write_bytes(b"name = '\xff'"), "is not UTF-8 text (byte 0xff at offset 8)"),
    ],
    ids=["directory", "fifo", "symlink-device", "dangling", "empty", "too-large", "latin1"],
)
def test_only_regular_utf8_files_of_bounded_size_are_read(tmp_path, make, kind):
    path = tmp_path / "it.toml"
    make(path)
    with pytest.raises(ScenarioError) as info:
        load(str(path))
    assert str(path) in str(info.value) and kind in str(info.value), str(info.value)


def test_a_vehicle_path_is_checked_the_same_way_and_named_by_the_scenario(tmp_path):
    os.mkfifo(tmp_path / "boat.toml")
    with pytest.raises(ScenarioError) as info:
        from_document(scenario_doc(vehicle="boat.toml"), file=tmp_path / "mine.toml")
    text = str(info.value)
    assert info.value.field == "vehicle" and "mine.toml" in text and "named pipe" in text, text


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc")
def test_a_proc_pseudo_file_is_refused_without_reading_it():
    # /proc files report size 0 whatever they hold; /proc/kmsg used to block the read forever
    assert os.stat("/proc/self/status").st_size == 0
    with pytest.raises(ScenarioError, match="pseudo-files under /proc"):
        read_text(Path("/proc/self/status"), "vehicle file")


def test_a_name_that_is_a_directory_here_is_read_as_a_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes").mkdir()
    with pytest.raises(ScenarioError, match="notes: the scenario file is a directory"):
        load("notes")
    assert load("case1").file == find("case1")  # a known name is still a name


# -- the scenarios inside the package ------------------------------------------------------------


def _packages_in_pyproject() -> list[str]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]


def test_pyproject_lists_every_package_of_the_source_tree():
    # the list is explicit (setuptools cannot discover a package mapped from another directory):
    # a subpackage added under auvctl/ and forgotten here would be missing from the wheel
    from setuptools import find_packages

    found = set(find_packages(str(ROOT), include=["auvctl", "auvctl.*"]))
    assert set(_packages_in_pyproject()) == found | {"auvctl.scenarios"}


def test_the_installed_package_carries_the_scenarios():
    from importlib.resources import files

    shipped = files("auvctl.scenarios")
    for path in [*SCENARIOS.glob("*.toml"), *SCENARIOS.glob("vehicles/*.toml")]:
        rel = path.relative_to(SCENARIOS)
        assert shipped.joinpath(*rel.parts).read_bytes() == path.read_bytes(), rel
    assert package_dir().resolve() == SCENARIOS.resolve()  # an editable install maps it to scenarios/


def _wheel(tmp: Path) -> Path:
    """A wheel built from a copy of the checkout (pip builds in the source tree: not in ours)."""
    import shutil

    src, out = tmp / "src", tmp / "dist"
    skip = shutil.ignore_patterns(".git", ".venv", "logs", "build", "dist", "*.egg-info", "__pycache__", ".hypothesis")
    shutil.copytree(ROOT, src, ignore=skip)
    result = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if result.returncode != 0:
        pytest.skip(f"cannot build a wheel here (pip needs setuptools and wheel for the build): {result.stderr[-300:]}")
    (wheel,) = out.glob("auvctl-*.whl")
    return wheel


def test_a_wheel_ships_the_scenarios_and_a_copied_scenario_runs_from_it(tmp_path):
    wheel = _wheel(tmp_path)
    names = set(zipfile.ZipFile(wheel).namelist())
    for path in [*SCENARIOS.glob("*.toml"), *SCENARIOS.glob("vehicles/*.toml")]:
        assert f"auvctl/scenarios/{path.relative_to(SCENARIOS).as_posix()}" in names
    site = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target", str(site), str(wheel)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    away = tmp_path / "away"  # no ./scenarios here: only the wheel's
    away.mkdir()
    (away / "mine.toml").write_text((SCENARIOS / "case1.toml").read_text())
    probe = (
        "import json, auvctl.scenario as s\n"
        "a = s.load('case1'); b = s.load('mine.toml')\n"
        "print(json.dumps({'module': s.__file__, 'case1': str(a.file), 'vehicle': b.scenario.vehicle.source,"
        " 'same': a.scenario.model_dump(exclude={'vehicle'}) == b.scenario.model_dump(exclude={'vehicle'}),"
        " 'm': b.scenario.vehicle.m, 'controller': b.scenario.controller}))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "AUVCTL_SCENARIOS"}
    env["PYTHONPATH"] = str(site)  # ahead of the editable install of this checkout
    result = subprocess.run(
        [sys.executable, "-c", probe], cwd=away, env=env, capture_output=True, text=True, timeout=600
    )
    assert result.returncode == 0, result.stderr
    got = json.loads(result.stdout)
    assert Path(got["module"]).is_relative_to(site)  # the wheel's code, not the checkout's
    assert Path(got["case1"]) == site / "auvctl" / "scenarios" / "case1.toml"
    assert Path(got["vehicle"]) == site / "auvctl" / "scenarios" / "vehicles" / "paper-table2.toml"
    assert got["same"] and got["m"] == 18.5 and got["controller"] == "hsmc"

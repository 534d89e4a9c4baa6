"""The bad-input table: each case, the command, and what its one-paragraph error must name.

Used by ``tests/test_bad_inputs.py`` (every case exits 2 with a clear message, writes nothing)
and by ``python -m tests.bad_inputs`` which prints the table of ``docs/errors.md`` with the
messages the tool really gives (a test checks that the doc is current).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = "vehicles/paper-table2.toml"


def _scenario(body: str = "", **fields) -> str:
    head = {
        "name": '"bad"',
        "vehicle": f'"{VEHICLE}"',
        "actuated": '["surge", "sway"]',
        "duration": "10.0",
        "dt": "0.01",
    }
    head.update(fields)
    lines = [f"{k} = {v}" for k, v in head.items() if v is not None]
    return "\n".join(lines) + "\n" + body


@dataclass
class Case:
    id: str
    what: str
    text: str | None  # scenario file content (written as bad.toml next to a copy of the vehicles), None: no file
    args: list[str] = field(default_factory=list)  # after `auvctl run <file>`
    must_name: tuple[str, ...] = ()  # substrings the message must contain
    scenario_arg: str = "bad.toml"
    setup: str = ""  # "out_exists" | "out_unwritable"


CASES = [
    Case("missing-file", "missing file", None, [], ("nothere.toml", "no such"), scenario_arg="nothere.toml"),
    Case(
        "toml-syntax", "TOML syntax error", _scenario(actuated='["surge", "sway"'), [], ("bad.toml", "line", "column")
    ),
    Case(
        "unknown-key",
        "unknown key",
        _scenario("[initial]\nphi = 0.1\n"),
        [],
        ("bad.toml", "initial.phi", "did you mean `psi`"),
    ),
    Case(
        "unknown-top-key",
        "unknown key at the top",
        _scenario(duratoin="5.0"),
        [],
        ("bad.toml", "duratoin", "did you mean `duration`"),
    ),
    Case("wrong-type", "wrong type", _scenario(dt='"fast"'), [], ("bad.toml", "`dt`", "valid number")),
    Case("nan", "NaN", _scenario(dt="nan"), [], ("bad.toml", "`dt`", "finite")),
    Case(
        "inf",
        "inf",
        _scenario('[reference.z]\nkind = "constant"\nvalue = inf\n'),
        [],
        ("bad.toml", "reference.z.value", "finite"),
    ),
    Case("dt-zero", "dt <= 0", _scenario(dt="0.0"), [], ("bad.toml", "`dt`", "greater than 0")),
    Case("dt-negative", "dt < 0", _scenario(dt="-0.01"), [], ("bad.toml", "`dt`", "greater than 0")),
    Case(
        "dt-over-horizon",
        "dt greater than the horizon",
        _scenario(dt="20.0"),
        [],
        ("bad.toml", "`dt`", "must not exceed duration"),
    ),
    Case(
        "too-many-steps",
        "more steps than the limit",
        _scenario(duration="1e6", dt="0.001"),
        [],
        ("bad.toml", "`duration`", "limits.max_steps"),
    ),
    Case(
        "unknown-dof",
        "unknown DOF name",
        _scenario(actuated='["surge", "swing"]'),
        [],
        ("bad.toml", "actuated[1]", "'surge', 'sway', 'heave' or 'yaw'"),
    ),
    Case(
        "reference-unknown-dof",
        "a reference for an unknown DOF",
        _scenario('[reference.phi]\nkind = "constant"\nvalue = 1.0\n'),
        [],
        ("bad.toml", "reference.phi", "'x', 'y', 'z' or 'psi'"),
    ),
    Case(
        "disturbance-unactuated",
        "a disturbance on an unactuated DOF",
        _scenario("[disturbance]\nheave = 1.0\n"),
        [],
        ("bad.toml", "disturbance.heave", "not actuated"),
    ),
    Case(
        "signal-kind",
        "unknown signal kind",
        _scenario('[reference.x]\nkind = "sinus"\n'),
        [],
        ("bad.toml", "reference.x", "sine"),
    ),
    Case(
        "split-size",
        "an actuated set of the wrong size for the controller",
        _scenario(actuated='["surge", "sway", "heave"]'),
        ["--controller", "hsmc"],
        ("bad.toml", "actuated", "two"),
    ),
    Case(
        "singular-m",
        "singular M",
        _scenario(vehicle="{m = 18.5, I_z = 1.57, Y_vdot = -18.5, X_u = 1.0, Y_v = 1.0, Z_w = 1.0, N_r = 1.0}"),
        [],
        ("bad.toml", "vehicle", "singular"),
    ),
    Case(
        "indefinite-m",
        "M whose symmetric part is not positive definite",
        _scenario(vehicle="{m = 18.5, I_z = 0.1, x_g = 0.15, y_g = 0.15, X_u = 1.0, Y_v = 1.0, Z_w = 1.0, N_r = 1.0}"),
        [],
        ("bad.toml", "vehicle", "not positive definite"),
    ),
    Case(
        "not-dissipative",
        "damping that is not dissipative",
        _scenario(vehicle="{m = 18.5, I_z = 1.57, X_u = 0.0, Y_v = 1.0, Z_w = 1.0, N_r = 1.0}"),
        [],
        ("bad.toml", "vehicle", "not dissipative"),
    ),
    Case(
        "missing-vehicle-file",
        "a vehicle file that does not exist",
        _scenario(vehicle='"vehicles/none.toml"'),
        [],
        ("bad.toml", "vehicle", "not found"),
    ),
    Case(
        "unknown-controller",
        "unknown controller",
        _scenario(),
        ["--controller", "hsmx"],
        ("--controller", "hsmx", "hsmc"),
    ),
    Case(
        "unknown-gain",
        "unknown gain",
        _scenario("[controllers.hsmc]\nlamda = 1.0\n"),
        [],
        ("bad.toml", "controllers.hsmc.lamda", "did you mean `lam`"),
    ),
    Case("set-syntax", "a bad --set (no value)", _scenario(), ["--set", "dt"], ("--set", "dotted.path=value")),
    Case(
        "set-path",
        "a bad --set path",
        _scenario(),
        ["--set", "initial.q=1"],
        ("bad.toml", "initial.q", "unknown key", "--set initial.q=1"),
    ),
    Case(
        "set-value",
        "a bad --set value",
        _scenario(),
        ["--set", "dt=-1"],
        ("bad.toml", "`dt`", "greater than 0", "--set dt=-1"),
    ),
    Case(
        "out-exists",
        "an output directory that exists",
        _scenario(),
        ["--out", "{out}"],
        ("--out", "exists", "--force"),
        setup="out_exists",
    ),
    Case(
        "out-unwritable",
        "an output directory that cannot be written",
        _scenario(),
        ["--out", "{out}"],
        ("--out", "cannot"),
        setup="out_unwritable",
    ),
]


def prepare(case: Case, tmp: Path) -> tuple[list[str], Path]:
    """Write the case's files under ``tmp``; return the argv for ``auvctl`` and the --out path."""
    (tmp / "vehicles").mkdir(parents=True, exist_ok=True)
    (tmp / VEHICLE).write_text((ROOT / "scenarios" / VEHICLE).read_text())
    if case.text is not None:
        (tmp / "bad.toml").write_text(case.text)
    out = tmp / "out"
    if case.setup == "out_exists":
        out.mkdir()
        (out / "notes.txt").write_text("my notes\n")
    elif case.setup == "out_unwritable":
        blocker = tmp / "blocker"
        blocker.write_text("a file, so nothing can be created below it\n")
        out = blocker / "run"
    args = [a.replace("{out}", str(out)) for a in case.args]
    if "--out" not in args:
        args += ["--out", str(out)]
    return ["run", str(tmp / case.scenario_arg), "--no-rerun", "--no-mcap", *args], out


def message(case: Case, tmp: Path) -> tuple[int, str]:
    from typer.testing import CliRunner

    from auvctl.cli import app

    argv, _ = prepare(case, tmp)
    result = CliRunner().invoke(app, argv)
    return result.exit_code, result.stderr.strip()


def table() -> str:
    import tempfile

    rows = ["| case | exit | message |", "|---|---|---|"]
    for case in CASES:
        with tempfile.TemporaryDirectory() as d:
            code, text = message(case, Path(d))
            text = text.replace(d, "<dir>").replace("|", "\\|")
        rows.append(f"| {case.what} | {code} | {text} |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.stdout.write(table() + "\n")

"""Every bad input: exit 2, one paragraph naming the file and field, no traceback, nothing written."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from auvctl.cli import app
from tests.bad_inputs import CASES, ROOT, prepare, table


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_gets_one_clear_paragraph(case, tmp_path):
    argv, out = prepare(case, tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    result = CliRunner().invoke(app, argv)
    err = result.stderr.strip()
    assert result.exit_code == 2, (result.exit_code, err, result.stdout)
    assert err.startswith("error: ") and "\n" not in err, err
    assert "Traceback" not in err + result.stdout
    for needle in case.must_name:
        assert needle in err, (needle, err)
    for needle in case.must_not_name:
        assert needle not in err, (needle, err)
    # nothing half-written: the tree is as it was (an existing --out keeps its contents)
    after = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    assert after == before
    if case.setup == "out_exists":
        assert (out / "notes.txt").read_text() == "my notes\n"


def test_the_documented_table_is_what_the_tool_says():
    doc = (ROOT / "docs" / "errors.md").read_text()
    for row in table().splitlines()[2:]:
        assert row in doc, f"docs/errors.md is out of date (regenerate with python -m tests.bad_inputs): {row}"

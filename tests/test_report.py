"""auvctl report: PNG figures named after the paper's, claims beside measurements, no overwrite."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from auvctl.app.files import OutputError
from auvctl.app.run import RunOptions, SinkOptions, execute
from auvctl.cli import app
from auvctl.report import figures as F
from auvctl.report import paper
from auvctl.report.build import build_report, check_claim
from auvctl.scenario import load
from tests.conftest import PAPER

runner = CliRunner()
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _controllers() -> list[str]:
    from auvctl import controllers

    names = []
    for n in ("backstepping", "hsmc"):
        try:
            controllers.get(n)
            names.append(n)
        except Exception:
            pass
    return names or ["openloop"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Short case1 runs, MCAP only, one per controller."""
    root = tmp_path_factory.mktemp("runs")
    dirs = []
    for n in _controllers():
        res = execute(
            load("case1", ["duration=4"]), n, RunOptions(out=root / n, sinks=SinkOptions(rerun=False, mcap=True))
        )
        assert res.manifest["status"] == "ok"
        dirs.append(root / n)
    return dirs


@pytest.fixture(scope="module")
def report(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    return build_report(runs, out=out)


def test_plan_names_the_paper_figures():
    case1 = [s.name for s in F.plan(1)]
    case2 = [s.name for s in F.plan(2)]
    common = [
        "fig09_3d.png",
        "fig14_error_x.png",
        "fig15_error_y.png",
        "fig16_error_z.png",
        "fig17_mean_error.png",
        "fig18_error_3d.png",
    ]
    assert case1[:4] == ["fig05_x.png", "fig06_y.png", "fig07_z.png", "fig08_xy.png"]
    assert case2[:4] == ["fig10_x.png", "fig11_y.png", "fig12_z.png", "fig13_xy.png"]
    for names in (case1, case2):
        assert set(common) <= set(names)
    assert [s.mirrors for s in F.plan(2)][:4] == ["Fig. 10", "Fig. 11", "Fig. 12", "Fig. 13"]
    assert F.plan(None) == F.plan(1)  # other scenarios: the case-1 numbering


def test_every_figure_is_a_real_png_of_the_set_size(report):
    import matplotlib.image as mpimg

    w, h = F.PIXELS
    assert (w, h) == (int(F.FIG_SIZE[0] * F.DPI), int(F.FIG_SIZE[1] * F.DPI))
    for spec in F.plan(1):
        path = report.out_dir / spec.name
        assert path.is_file(), spec.name
        assert path.read_bytes()[:8] == PNG_SIGNATURE, spec.name
        img = mpimg.imread(path)
        assert img.shape[:2] == (h, w), spec.name
        assert img.std() > 0.01, f"{spec.name} is blank"  # something is drawn
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(report.out_dir / "fig05_x.png") as im:
        im.verify()
    with Image.open(report.out_dir / "fig05_x.png") as im:
        assert im.size == (w, h) and im.format == "PNG"


def test_report_md_and_html_name_each_figure_and_its_paper_figure(report):
    md = (report.out_dir / "report.md").read_text()
    html = (report.out_dir / "report.html").read_text()
    for spec in F.plan(1):
        assert "![" in md and f"]({spec.name})" in md
        assert f'<img src="{spec.name}"' in html
        if spec.mirrors:
            assert f"{spec.name} mirrors the paper's {spec.mirrors}." in md
    assert "## Metrics" in md and "x settling time" in md
    assert html.startswith("<!DOCTYPE html>") and html.rstrip().endswith("</html>")


def test_report_reads_the_mcap_and_sets_the_case1_claims(report, runs):
    data = json.loads((report.out_dir / "report.json").read_text())
    assert data["case"] == 1 and data["band"] == paper.PAPER_BAND
    assert all(r["metrics_source"] == "run.mcap" for r in data["runs"])
    ids = {c["claim"] for c in data["claims"]}
    assert {"case1.x.settling", "case1.y.settling", "case1.z.settling"} <= ids
    md = (report.out_dir / "report.md").read_text()
    assert "The paper's claims for case 1" in md
    assert paper.CASE1_SENTENCE in md
    # 4 s runs are shorter than every claimed settling time: not checked, not "does not hold"
    if "backstepping" in _controllers():
        rows = [c for c in data["claims"] if c["claim"].endswith(".settling")]
        assert rows and all(c["verdict"].startswith("not checked") for c in rows)


def test_report_refuses_to_overwrite(runs, tmp_path):
    out = tmp_path / "r"
    build_report(runs[:1], out=out)
    (out / "mine.txt").write_text("keep")
    with pytest.raises(OutputError, match="never overwrites"):
        build_report(runs[:1], out=out)
    result = runner.invoke(app, ["report", str(runs[0]), "--out", str(out)])
    assert result.exit_code == 2 and "never overwrites" in result.output
    result = runner.invoke(app, ["report", str(runs[0]), "--out", str(out), "--force"])
    assert result.exit_code == 0, result.output
    assert (out / "mine.txt").read_text() == "keep"


def test_report_default_out_is_under_the_first_run(runs, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(runs[0], run)
    result = runner.invoke(app, ["report", str(run), "--no-html"])
    assert result.exit_code == 0, result.output
    assert (run / "report" / "report.md").is_file() and not (run / "report" / "report.html").exists()
    again = runner.invoke(app, ["report", str(run)])
    assert again.exit_code == 2


def test_report_bad_input_exits_2(tmp_path):
    assert runner.invoke(app, ["report", str(tmp_path)]).exit_code == 2  # not a run directory
    nomcap = tmp_path / "nomcap"
    execute(
        load("case1", ["duration=0.1"]), "openloop", RunOptions(out=nomcap, sinks=SinkOptions(rerun=False, mcap=False))
    )
    result = runner.invoke(app, ["report", str(nomcap)])
    assert result.exit_code == 2 and "run.mcap" in result.output
    assert not (nomcap / "report").exists()


def test_case2_report_uses_figs_10_to_13_and_its_claims(tmp_path):
    run = tmp_path / "c2"
    execute(load("case2", ["duration=2"]), "openloop", RunOptions(out=run, sinks=SinkOptions(rerun=False, mcap=True)))
    res = build_report([run], out=tmp_path / "rep", html_too=False)
    for name in ("fig10_x.png", "fig11_y.png", "fig12_z.png", "fig13_xy.png", "fig18_error_3d.png"):
        assert (tmp_path / "rep" / name).read_bytes()[:8] == PNG_SIGNATURE
    assert not (tmp_path / "rep" / "fig05_x.png").exists()
    ids = {c["claim"] for c in res.claims}
    assert {"case2.x.settling", "case2.y.settling", "case2.z.settling", "case2.x.overshoot", "case2.y.overshoot"} <= ids


def test_paper_claims_are_the_papers_numbers():
    by = {c.id: c for c in paper.CLAIMS}
    assert [by[f"case1.{a}.settling"].value for a in "xyz"] == [18.0, 25.0, 18.0]
    assert [by[f"case2.{a}.settling"].value for a in "xyz"] == [18.0, 30.0, 16.0]
    assert by["case2.x.overshoot"].value == 3.25 and by["case2.y.overshoot"].value == 3.67
    assert by["case1.avg_error_ratio"].value == 2.0 and by["case2.avg_error_ratio"].value == 2.0
    assert by["case1.x.settling"].controller == "backstepping" and by["case2.x.settling"].controller is None
    text = PAPER.read_text(encoding="utf-8") if PAPER.exists() else None
    for c in paper.CLAIMS:
        assert c.figure.startswith("Fig. ") and c.source
        if text is not None:
            assert c.source in text, c.id  # verbatim from the paper
    assert paper.case_of("case1-quv") == 1 and paper.case_of("case2") == 2 and paper.case_of("full") is None
    assert paper.claims_for("full") == []


def test_claim_verdicts_on_synthetic_runs():
    from auvctl.report.comparison import RunRecord

    def rec(ctrl, st, status="ok", t_end=100.0, avg=1.0, e0=0.0):
        m = {
            "band": 0.05,
            "abs_floor": {"x": 0.01},
            "dofs": {
                "x": {
                    "settling_time": st,
                    "initial_error": e0,
                    "band_abs": max(0.05 * abs(e0), 0.01),
                    "final_abs_error": 0.5,
                    "overshoot": None,
                }
            },
            "average_abs_error": {"mean": avg},
            "position_error_3d": {"mean": avg},
        }
        return RunRecord(
            ctrl, ctrl, "case1", status, "", None, None, m, "memory", ("surge", "sway"), 100.0, metrics_t_end=t_end
        )

    claim = {c.id: c for c in paper.CLAIMS}["case1.x.settling"]
    assert check_claim(claim, [rec("backstepping", 19.0)], None)[0]["verdict"].startswith("agrees")
    assert check_claim(claim, [rec("backstepping", 40.0)], None)[0]["verdict"] == "does not agree"
    row = check_claim(claim, [rec("backstepping", None)], {"findings": ["x cannot move: impossible for x = 3"]})[0]
    assert row["verdict"].startswith("does not hold") and "structural" in row["why"]
    assert "starts on its reference" in row["why"]
    row = check_claim(claim, [rec("backstepping", None, e0=-2.0)], None)[0]
    assert "floor" not in row["why"] and "band of 0.1 m" in row["why"]
    assert check_claim(claim, [rec("backstepping", None, t_end=10.0)], None)[0]["verdict"].startswith("not checked")
    assert check_claim(claim, [rec("backstepping", 18.0, status="diverged")], None)[0]["verdict"].startswith(
        "not comparable"
    )
    assert check_claim(claim, [rec("hsmc", 18.0)], None)[0]["verdict"].startswith("not checked: no backstepping")
    ratio = {c.id: c for c in paper.CLAIMS}["case1.avg_error_ratio"]
    row = check_claim(ratio, [rec("backstepping", 1.0, avg=2.1), rec("hsmc", 1.0, avg=1.0)], None)[0]
    assert row["measured"] == pytest.approx(2.1) and row["verdict"].startswith("agrees")

"""auvctl report: PNG figures named after the paper's, claims beside measurements, no overwrite."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from auvctl.app.files import OutputError
from auvctl.app.report import build_report
from auvctl.app.run import RunOptions, SinkOptions, execute
from auvctl.cli import app
from auvctl.report import figures as F
from auvctl.report import paper
from auvctl.report.bands import DEFAULT_BAND
from auvctl.report.claims import Verdict, check_claim, check_claims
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
    # one default band everywhere (2 %, as run/compare/sweep); the paper's 5 % is kept beside it
    assert data["case"] == 1 and data["band"] == DEFAULT_BAND == 0.02 and data["paper_band"] == paper.PAPER_BAND
    assert all(r["metrics_source"] == "run.mcap" for r in data["runs"])
    ids = {c["claim"] for c in data["claims"]}
    assert {"case1.x.settling", "case1.y.settling", "case1.z.settling"} <= ids
    md = (report.out_dir / "report.md").read_text()
    assert "The paper's claims for case 1" in md
    assert paper.CASE1_SENTENCE in md
    # 4 s runs are shorter than every claimed settling time: not checked, not "does not hold"
    if "backstepping" in _controllers():
        rows = [c for c in data["claims"] if c["claim"].endswith(".settling")]
        assert rows and all(c["verdict"] == Verdict.NOT_CHECKED for c in rows)
        assert all(c["verdict_text"].startswith("not checked") for c in rows)
        assert all(c["band"] == DEFAULT_BAND for c in rows)  # case 1's sentence states no band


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


def _report_dir(output: str):
    from pathlib import Path

    line = next(ln for ln in output.splitlines() if ln.startswith("report: "))
    return Path(line.removeprefix("report: ")).parent


def test_report_default_out_is_beside_the_runs_never_inside(runs, tmp_path):
    import shutil

    logs = tmp_path / "logs"
    run = logs / "case1-run"
    shutil.copytree(runs[0], run)
    before = sorted(p.name for p in run.iterdir())
    result = runner.invoke(app, ["report", str(run), "--no-html"])
    assert result.exit_code == 0, result.output
    first = _report_dir(result.output)
    # a directory of its own beside the run (the runs' common parent), named after the scenario
    assert first.parent == logs.resolve() and first.name.startswith("report-case1-")
    assert (first / "report.md").is_file() and not (first / "report.html").exists()
    assert sorted(p.name for p in run.iterdir()) == before  # nothing written inside the run directory
    md = (first / "report.md").read_text()
    again = runner.invoke(app, ["report", str(run)])
    assert again.exit_code == 0, again.output
    second = _report_dir(again.output)
    assert second != first and second.parent == first.parent  # never overwritten: a new directory
    assert (first / "report.md").read_text() == md and not (first / "report.html").exists()


def test_report_of_a_comparison_directory_reads_its_runs_only(tmp_path):
    logs = tmp_path / "logs"
    cmp1 = logs / "compare-case1-A"
    res = runner.invoke(app, ["compare", "case1", "--set", "duration=1", "--no-rerun", "--out", str(cmp1)])
    assert res.exit_code == 0, res.output
    # a comparison of case1-quv beside it: the old glob logs/compare-case1-*/*/ matched its runs too
    quv = logs / "compare-case1-quv-B"
    res = runner.invoke(app, ["compare", "case1-quv", "--set", "duration=1", "--no-rerun", "--out", str(quv)])
    assert res.exit_code == 0, res.output
    result = runner.invoke(app, ["report", str(cmp1), "--no-html"])
    assert result.exit_code == 0, result.output
    out = _report_dir(result.output)
    assert out.parent == cmp1 and out.name.startswith("report-case1-")
    data = json.loads((out / "report.json").read_text())
    listed = json.loads((cmp1 / "compare.json").read_text())["runs"]
    assert [r["run_dir"] for r in data["runs"]] == [str(cmp1 / r["label"]) for r in listed]
    assert {r["scenario"] for r in data["runs"]} == {"case1"} and not data["warnings"]
    # the report directory is not an input, and neither is a directory that is neither
    bad = runner.invoke(app, ["report", str(out)])
    assert bad.exit_code == 2 and "is a report directory" in bad.output
    bad = runner.invoke(app, ["report", str(logs)])
    assert bad.exit_code == 2 and "nor a comparison directory" in " ".join(bad.output.split())


def test_report_of_a_recorded_comparison_follows_its_run_dirs(runs, tmp_path):
    if len(runs) < 2:
        pytest.skip("needs two controllers")
    rec = tmp_path / "rec"
    res = runner.invoke(app, ["compare", str(runs[0]), str(runs[1]), "--no-rerun", "--out", str(rec)])
    assert res.exit_code == 0, res.output
    result = runner.invoke(app, ["report", str(rec), "--no-html"])
    assert result.exit_code == 0, result.output
    data = json.loads((_report_dir(result.output) / "report.json").read_text())
    assert [r["run_dir"] for r in data["runs"]] == [str(runs[0]), str(runs[1])]


def test_report_bad_input_exits_2(tmp_path):
    assert runner.invoke(app, ["report", str(tmp_path)]).exit_code == 2  # not a run directory
    nomcap = tmp_path / "nomcap"
    execute(
        load("case1", ["duration=0.1"]), "openloop", RunOptions(out=nomcap, sinks=SinkOptions(rerun=False, mcap=False))
    )
    result = runner.invoke(app, ["report", str(nomcap)])
    assert result.exit_code == 2 and "run.mcap" in result.output
    assert not (nomcap / "report").exists()
    assert not list(tmp_path.glob("report-*"))  # bad input: no report directory made


def test_case2_report_uses_figs_10_to_13_and_its_claims(tmp_path):
    run = tmp_path / "c2"
    execute(load("case2", ["duration=2"]), "openloop", RunOptions(out=run, sinks=SinkOptions(rerun=False, mcap=True)))
    res = build_report([run], out=tmp_path / "rep", html_too=False)
    for name in ("fig10_x.png", "fig11_y.png", "fig12_z.png", "fig13_xy.png", "fig18_error_3d.png"):
        assert (tmp_path / "rep" / name).read_bytes()[:8] == PNG_SIGNATURE
    assert not (tmp_path / "rep" / "fig05_x.png").exists()
    ids = {c.claim.id for c in res.checks}
    assert {"case2.x.settling", "case2.y.settling", "case2.z.settling", "case2.x.overshoot", "case2.y.overshoot"} <= ids
    # case 2's settling claims are checked at the band its paragraph states, the table at the report's
    assert {c.band for c in res.checks if c.claim.id.endswith(".settling")} == {paper.PAPER_BAND}
    assert res.comparison.band == DEFAULT_BAND
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "(5 % band)" in md and "x settling time (2 % band)" in md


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
    # the band: stated once, in case 2's paragraph; case 1's settling claims state none
    settling = [c for c in paper.CLAIMS if c.kind is paper.ClaimKind.SETTLING_TIME]
    assert {c.band for c in settling if c.case == 2} == {paper.PAPER_BAND} == {0.05}
    assert {c.band for c in settling if c.case == 1} == {None}
    if text is not None:
        paragraphs = text.split("\n\n")
        assert paper.BAND_SENTENCE in next(p for p in paragraphs if paper.CASE2_SETTLING_SENTENCE in p)
        assert "5%" not in next(p for p in paragraphs if paper.CASE1_SENTENCE in p)
    assert paper.claims_for("full") == []


def _rec(ctrl, st, status="ok", t_end=100.0, avg=1.0, e0=0.0, dof="x"):
    """A run record with hand-made metrics (no trajectory): only what the claim checks read."""
    from auvctl.report.comparison import RunRecord

    m = {
        "band": 0.05,
        "abs_floor": {dof: 0.01},
        "dofs": {
            dof: {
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


def test_claim_verdicts_on_synthetic_runs():
    from auvctl.analysis import Because, analyze

    claim = {c.id: c for c in paper.CLAIMS}["case1.x.settling"]
    rec = _rec
    assert check_claim(claim, [rec("backstepping", 19.0)])[0].verdict_text().startswith("agrees")
    assert check_claim(claim, [rec("backstepping", 40.0)])[0].verdict is Verdict.DOES_NOT_AGREE
    row = check_claim(claim, [rec("backstepping", None)])[0]
    assert row.verdict is Verdict.DOES_NOT_HOLD and row.verdict_text().startswith("does not hold")
    assert "starts on its reference" in row.why() and row.reason is None
    row = check_claim(claim, [rec("backstepping", None, e0=-2.0)])[0]
    assert "floor" not in row.why() and "band of 0.1 m" in row.why()
    assert check_claim(claim, [rec("backstepping", None, t_end=10.0)])[0].verdict is Verdict.NOT_CHECKED
    diverged = check_claim(claim, [rec("backstepping", 18.0, status="diverged")])[0]
    assert diverged.verdict is Verdict.NOT_COMPARABLE and diverged.verdict_text().startswith("not comparable")
    assert check_claim(claim, [rec("hsmc", 18.0)])[0].verdict_text().startswith("not checked: no backstepping")
    ratio = {c.id: c for c in paper.CLAIMS}["case1.avg_error_ratio"]
    row = check_claim(ratio, [rec("backstepping", 1.0, avg=2.1), rec("hsmc", 1.0, avg=1.0)])[0]
    assert row.measured == pytest.approx(2.1) and row.verdict is Verdict.AGREES

    # the structural reason is the analysis's record for that axis, not a sentence searched for words
    analysis = analyze(load("case1").scenario)
    z_claim = {c.id: c for c in paper.CLAIMS}["case1.z.settling"]
    row = check_claim(z_claim, [rec("backstepping", None, dof="z")], analysis)[0]
    assert row.verdict is Verdict.DOES_NOT_HOLD and row.reason is not None
    assert row.reason.axis == "z" and row.reason.because is Because.INVARIANT and row.reason.reason.dof == "heave"
    assert "structural: M31 u + M33 w + d_w z is conserved" in row.why() and "starts on its reference" in row.why()
    assert row.to_json()["structural"]["because"] == "invariant"
    # x is reachable in case 1: a failed x claim gets no structural reason; a claim that agrees needs none
    assert check_claim(claim, [rec("backstepping", None)], analysis)[0].reason is None
    assert check_claim(z_claim, [rec("backstepping", 19.0, dof="z")], analysis)[0].reason is None


def _decaying(tau: float, e0: float = -2.0, t_end: float = 60.0, dt: float = 0.01):
    """A run whose x error decays as e0 exp(-t / tau), the other axes on their reference."""
    from types import SimpleNamespace

    import numpy as np

    t = np.arange(0.0, t_end + dt / 2, dt)
    ref = np.zeros((t.size, 4))
    eta = ref.copy()
    eta[:, 0] = e0 * np.exp(-t / tau)
    return SimpleNamespace(
        t=t, eta=eta, ref=ref, error=eta - ref, tau_cmd=np.zeros((t.size, 4)), status="ok", message=""
    )


def test_settling_claims_are_checked_at_the_band_their_sentence_states():
    """x error e0 exp(-t/tau): it enters a band b of |e0| at tau ln(1/b) (closed form)."""
    import math

    from auvctl.report.comparison import comparison_from_trajectories

    tau = 18.0 / math.log(20.0)  # settles into 5 % at 18 s (the paper's case-2 figure), into 2 % at 23.5 s
    dt = 0.01
    for scen, ctrl in (("case2", "hsmc"), ("case1", "backstepping")):
        comp = comparison_from_trajectories([(ctrl, _decaying(tau))], band=DEFAULT_BAND, scenario_name=scen)
        # the reported time is the first sample strictly inside the band: in [t*, t* + dt]
        t2 = comp.runs[0].metrics["dofs"]["x"]["settling_time"]
        assert tau * math.log(50.0) <= t2 <= tau * math.log(50.0) + dt * (1 + 1e-9)
        checks = check_claims(paper.claims_for(scen), comp.runs, None, comp.band)
        (x,) = [c for c in checks if c.claim.dof == "x" and c.claim.kind is paper.ClaimKind.SETTLING_TIME]
        if scen == "case2":  # "within 18s" at "a deviation of less than 5%": checked at 5 %
            assert (
                x.band == paper.PAPER_BAND and x.measured is not None and 18.0 <= x.measured <= 18.0 + dt * (1 + 1e-9)
            )
            assert x.verdict is Verdict.AGREES
        else:  # case 1 states no band: the report's 2 %, where 23.5 s is not "about 18 s"
            assert x.band == DEFAULT_BAND and x.measured == t2
            assert x.verdict is Verdict.DOES_NOT_AGREE
        assert comp.runs[0].metrics["band"] == DEFAULT_BAND  # the records given are not changed


# -- the Markdown is valid CommonMark -----------------------------------------------------------------


def _commonmark(text: str) -> str:
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark").enable("table").render(text)


def test_report_markdown_renders_bold_better_values_and_tables(report):
    import re

    from auvctl.report.table import format_row

    data = json.loads((report.out_dir / "report.json").read_text())
    html = _commonmark((report.out_dir / "report.md").read_text())
    tables = re.findall(r"<table>.*?</table>", html, flags=re.S)
    assert len(tables) == 3  # runs, metrics, the paper's claims
    assert "**" not in html  # no literal emphasis marks left over
    metrics = next(t for t in tables if "settling time (2 % band)" in t)
    marked = [format_row(row["values"], row["best"])[i] for row in data["table"]["rows"] for i in row["best"]]
    assert marked, "the two controllers differ somewhere"
    assert sorted(re.findall(r"<strong>(.*?)</strong>", metrics)) == sorted(marked)
    assert html.count("<img ") == len(F.plan(1))
    # the HTML renderer marks the same cells
    own = (report.out_dir / "report.html").read_text()
    own_metrics = next(t for t in re.findall(r"<table>.*?</table>", own, flags=re.S) if "settling time (2 % band)" in t)
    assert sorted(re.findall(r"<strong>(.*?)</strong>", own_metrics)) == sorted(marked)


def test_markdown_text_reads_as_written():
    """Text with CommonMark's special characters comes out as the same text, not as markup."""
    import html as htmllib
    import re

    from auvctl.report import document as D
    from auvctl.report.render_md import render_markdown

    tricky = [
        "a*b*c and **not bold** and _x_ but psi_d and d_w z stay",
        "# not a heading",
        "- not a list",
        "1. not a list either",
        "> not a quote",
        "<b>not html</b> [not](a link) `not code` ~~not struck~~ back\\slash",
        "|ex| + |ey| (Fig. 17)",
    ]
    doc = D.Document(
        "t",
        (
            *(D.para(t) for t in tricky),
            D.Table(("h|1", "h2"), ((D.Cell("a|b", better=True), D.Cell("*c*")),)),
            D.para("run ", D.Code("auvctl report `x`"), " now"),
        ),
    )
    out = _commonmark(render_markdown(doc))
    paras = [htmllib.unescape(p) for p in re.findall(r"<p>(.*?)</p>", out, flags=re.S)]
    assert paras[: len(tricky)] == tricky
    assert paras[-1] == "run <code>auvctl report `x`</code> now"
    assert "<th>h|1</th>" in out and "<td><strong>a|b</strong></td>" in out and "<td>*c*</td>" in out

"""``auvctl report``: a Markdown (and HTML) report of recorded runs, from their MCAP files.

:func:`build_report` reads each run directory's ``run.json`` (status, message, scenario) and
``run.mcap`` (every array; the metrics are recomputed from it, never taken from memory or from
run.json), then writes into the report directory:

- ``report.md`` and ``report.html`` (the same content; the HTML is plain, with ``<img>`` tags);
- one PNG per figure of :func:`auvctl.report.figures.plan`, named after the paper's figure it
  mirrors (``fig05_x.png`` ... ``fig18_error_3d.png``);
- ``report.json``: the data behind the tables (runs, metrics table, paper claims and verdicts).

For the paper's cases (``case1``, ``case2`` and their ``-quv`` variants) the report sets the
paper's claims (:mod:`auvctl.report.paper`) beside the measured figures, with a verdict and,
where a claim cannot hold, the structural reason from :mod:`auvctl.analysis` when that module
is present.

The report directory defaults to ``<first run dir>/report/``; an existing one is refused unless
``force`` (then the files listed above are replaced, nothing else is touched).
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvctl.app.files import output_dir, release, write_json_atomic
from auvctl.app.manifest import software, utc_iso
from auvctl.app.recorded import load_recorded
from auvctl.report import figures as F
from auvctl.report.comparison import Comparison, RunRecord
from auvctl.report.paper import BAND_SENTENCE, PAPER_BAND, UNQUANTIFIABLE, Claim, case_of, claims_for
from auvctl.report.table import format_row, lookup, table_data

# A measured figure "agrees" with an approximate claim when within this fraction of the claimed value.
AGREE_TOL = 0.20

REPORT_FILES = ("report.md", "report.html", "report.json")
# every figure a report may draw (what --force removes with the report's files)
_FIGURE_NAMES = tuple(sorted({spec.name for case in (None, 1, 2) for spec in F.plan(case)}))


@dataclass
class ReportResult:
    out_dir: Path
    files: list[str]
    figures: dict[str, Path]
    comparison: Comparison
    claims: list[dict[str, Any]] = field(default_factory=list)
    facts: dict[str, Any] | None = None


# ---------------------------------------------------------------------------------------------
# the output directory


def prepare_out(out: Path | None, first_run: Path, force: bool = False) -> Path:
    """The report directory (see module docstring); raises OutputError (exit 2)."""
    out = Path(out) if out is not None else Path(first_run) / "report"
    return output_dir(out, out.name, force=force, what="report", owned=(*REPORT_FILES, *_FIGURE_NAMES))


# ---------------------------------------------------------------------------------------------
# structural facts (auvctl.analysis, optional)


def structural_facts(scenario_json: dict[str, Any] | None) -> tuple[dict[str, Any] | None, str]:
    """``auvctl.analysis``'s facts for a run's resolved scenario, or (None, why not)."""
    if not scenario_json:
        return None, "the run has no resolved scenario"
    try:
        from auvctl import analysis
    except ImportError as exc:
        return None, f"auvctl.analysis is not available ({exc})"
    fn = None
    for name in ("analyze", "analyse", "structural_facts", "facts"):
        fn = getattr(analysis, name, None)
        if callable(fn):
            break
    if fn is None:
        return None, "auvctl.analysis has no analyze() function"
    try:
        from auvctl.scenario import Scenario

        sc = Scenario.model_validate(scenario_json)
        facts = fn(sc)
    except Exception as exc:
        return None, f"auvctl.analysis failed: {type(exc).__name__}: {exc}"
    if not isinstance(facts, dict):
        try:
            facts = dict(facts)
        except (TypeError, ValueError):
            return None, "auvctl.analysis returned no dict"
    return facts, ""


_CANNOT = ("impossible", "unreachable", "cannot", "for ever")


def reason_for(facts: dict[str, Any] | None, dof: str | None) -> str:
    """A structural fact of ``auvctl.analysis`` that explains why position ``dof`` cannot follow its reference.

    Looks at ``invariants`` (an unactuated DOF with a conserved quantity that forbids holding the
    constant reference: ``implication.at_rest_possible`` false) and ``held_heading`` (an
    unactuated translation that cannot move while the heading is held), then falls back to any
    ``findings`` sentence naming the axis with "impossible"/"cannot".
    """
    if not facts or not dof:
        return ""
    from auvctl.dofs import DOFS, POSITIONS

    for inv in facts.get("invariants") or ():
        if not isinstance(inv, dict) or not inv.get("invariant"):
            continue
        name = inv.get("dof")
        pos = POSITIONS[DOFS.index(name)] if name in DOFS else None
        imp = inv.get("implication") or {}
        if pos == dof and imp.get("at_rest_possible") is False and imp.get("text"):
            return f"{inv.get('quantity', '')} is conserved; {imp['text']}".lstrip("; ")
    for hh in facts.get("held_heading") or ():
        if isinstance(hh, dict) and hh.get("world_component") in (dof, f"-{dof}") and hh.get("text"):
            return hh["text"]
    for line in facts.get("findings") or ():
        low = str(line).lower()
        if any(w in low for w in _CANNOT) and (f" {dof} " in f" {low} " or f"{dof} =" in low):
            return str(line)
    return ""


# ---------------------------------------------------------------------------------------------
# claims


def _fmt(v: float | None, unit: str = "") -> str:
    if v is None:
        return "-"
    s = f"{v:.4g}"
    return f"{s} {unit}".strip() if unit else s


def _agrees(measured: float, claimed: float) -> bool:
    return abs(measured - claimed) <= AGREE_TOL * abs(claimed)


def r_band(r: RunRecord) -> float:
    return float((r.metrics or {}).get("band") or 0.0)


def check_claim(claim: Claim, runs: Sequence[RunRecord], facts: dict[str, Any] | None) -> list[dict[str, Any]]:
    """One row per run the claim is about (or one row for a ratio claim), with a verdict."""
    rows = []
    if claim.kind == "ratio":
        bs = [r for r in runs if r.controller == "backstepping"]
        hs = [r for r in runs if r.controller == "hsmc"]
        row = {"claim": claim.id, "about": "backstepping / hsmc", "run": None, "paper": claim.value, "unit": claim.unit}
        if not bs or not hs:
            row.update(measured=None, verdict="not checked: needs a backstepping and an hsmc run", why="")
        elif not (bs[0].completed and hs[0].completed):
            row.update(
                measured=None,
                verdict=f"not comparable: a run did not complete (backstepping {bs[0].status}, hsmc {hs[0].status})",
                why="",
            )
        else:
            a, b = lookup(bs[0].metrics, claim.metric), lookup(hs[0].metrics, claim.metric)
            if a is None or b is None or b == 0:
                row.update(
                    measured=None,
                    verdict="not measurable",
                    why=f"{claim.metric}: backstepping {_fmt(a)}, hsmc {_fmt(b)}",
                )
            else:
                m = a / b
                row.update(
                    measured=m,
                    verdict="agrees (within 20 %)" if _agrees(m, claim.value) else "does not agree",
                    why=f"{claim.metric}: backstepping {_fmt(a, 'm')}, hsmc {_fmt(b, 'm')}",
                )
        rows.append(row)
        return rows

    targets = [r for r in runs if claim.controller is None or r.controller == claim.controller]
    if not targets:
        return [
            {
                "claim": claim.id,
                "about": claim.controller,
                "run": None,
                "paper": claim.value,
                "unit": claim.unit,
                "measured": None,
                "verdict": f"not checked: no {claim.controller} run",
                "why": "",
            }
        ]
    for r in targets:
        row = {
            "claim": claim.id,
            "about": claim.controller or "the system",
            "run": r.label,
            "paper": claim.value,
            "unit": claim.unit,
        }
        dm = (r.metrics or {}).get("dofs", {}).get(claim.dof, {}) if r.metrics else {}
        key = "settling_time" if claim.kind == "settling_time" else "overshoot"
        m = dm.get(key) if isinstance(dm, dict) else None
        why = ""
        if not r.completed:
            verdict = f"not comparable: the run {r.status}" + (
                f" at t = {r.metrics_t_end:.4g} s" if r.metrics_t_end else ""
            )
            why = r.message
        elif claim.kind == "settling_time":
            if m is None and (r.metrics_t_end or 0.0) < claim.value * (1 + AGREE_TOL):
                verdict = f"not checked: the run's horizon ({r.metrics_t_end:.4g} s) is shorter than the claim"
            elif m is None:
                verdict = f"does not hold: {claim.dof} never settles within the {r.metrics_t_end:.4g} s horizon"
                fin, band = dm.get("final_abs_error"), dm.get("band_abs")
                why = f"final |e{claim.dof}| = {_fmt(fin, 'm')} against a band of {_fmt(band, 'm')}"
                e0 = dm.get("initial_error")
                floor = ((r.metrics or {}).get("abs_floor") or {}).get(claim.dof)
                if e0 is not None and floor is not None and abs(e0) * r_band(r) < floor:
                    start = f"{claim.dof} starts on its reference, so " if abs(e0) <= floor else ""
                    why += f" ({start}the band is the absolute floor of {_fmt(floor, 'm')})"
            elif _agrees(m, claim.value):
                verdict = "agrees (within 20 %)"
            else:
                verdict = "does not agree"
        else:  # overshoot
            if m is None:
                e0 = dm.get("initial_error")
                verdict = "not measurable"
                why = (
                    f"{claim.dof} starts on its reference (e{claim.dof}(0) = {_fmt(e0, 'm')}), so an overshoot "
                    "relative to the initial error is undefined (docs/metrics.md)"
                )
            elif _agrees(m, claim.value):
                verdict = "agrees (within 20 %)"
            else:
                verdict = "does not agree"
        if verdict.startswith(("does not", "not measurable")):
            structural = reason_for(facts, claim.dof)
            if structural:
                why = (why + "; " if why else "") + f"structural: {structural}"
        row.update(measured=m, verdict=verdict, why=why)
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# documents: a small block model rendered to Markdown and to HTML


class Bold(str):
    """A table cell to emphasise (the better value)."""


def _md_cell(c: Any) -> str:
    s = str(c).replace("|", "\\|").replace("\n", " ")
    return f"**{s}**" if isinstance(c, Bold) else s


def _html_cell(c: Any) -> str:
    s = html.escape(str(c))
    return f"<b>{s}</b>" if isinstance(c, Bold) else s


def render_md(blocks: list[tuple]) -> str:
    out: list[str] = []
    for b in blocks:
        kind = b[0]
        if kind == "h":
            out.append("#" * b[1] + " " + b[2])
        elif kind == "p":
            out.append(b[1])
        elif kind == "quote":
            out.append("> " + b[1])
        elif kind == "list":
            out.append("\n".join(f"- {item}" for item in b[1]))
        elif kind == "table":
            head, rows = b[1], b[2]
            out.append("| " + " | ".join(_md_cell(h) for h in head) + " |")
            out.append("|" + "|".join("---" for _ in head) + "|")
            out.extend("| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows)
        elif kind == "img":
            out.append(f"![{b[2]}]({b[1]})")
        elif kind == "code":
            out.append("```\n" + b[1] + "\n```")
        out.append("")
    return "\n".join(out)


def render_html(blocks: list[tuple], title: str) -> str:
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px}"
        "td{text-align:right}td:first-child{text-align:left}blockquote{color:#555;border-left:3px solid #ccc;"
        "margin-left:0;padding-left:1em}img{max-width:100%}</style>",
        "</head><body>",
    ]
    for b in blocks:
        kind = b[0]
        if kind == "h":
            out.append(f"<h{b[1]}>{html.escape(b[2])}</h{b[1]}>")
        elif kind == "p":
            out.append(f"<p>{html.escape(b[1])}</p>")
        elif kind == "quote":
            out.append(f"<blockquote>{html.escape(b[1])}</blockquote>")
        elif kind == "list":
            out.append("<ul>" + "".join(f"<li>{html.escape(str(i))}</li>" for i in b[1]) + "</ul>")
        elif kind == "table":
            out.append(
                "<table><thead><tr>" + "".join(f"<th>{_html_cell(h)}</th>" for h in b[1]) + "</tr></thead><tbody>"
            )
            out.extend("<tr>" + "".join(f"<td>{_html_cell(c)}</td>" for c in row) + "</tr>" for row in b[2])
            out.append("</tbody></table>")
        elif kind == "img":
            out.append(
                f'<figure><img src="{html.escape(b[1])}" alt="{html.escape(b[2])}" '
                f'width="{F.PIXELS[0]}" height="{F.PIXELS[1]}"></figure>'
            )
        elif kind == "code":
            out.append(f"<pre>{html.escape(b[1])}</pre>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------------------------
# the report


def _runs_table(comp: Comparison) -> tuple:
    head = ["run", "controller", "scenario", "status", "samples", "metrics up to t [s]", "run directory", "message"]
    rows = [
        [
            r.label,
            r.controller,
            r.scenario_name,
            r.status,
            r.samples,
            _fmt(r.metrics_t_end),
            str(r.run_dir),
            r.message or "",
        ]
        for r in comp.runs
    ]
    return ("table", head, rows)


def _metrics_table(comp: Comparison) -> tuple:
    data = table_data(comp)
    head = ["metric", "unit", *data["columns"]]
    rows = []
    for row in data["rows"]:
        cells = []
        texts = format_row(row["values"], row["best"])
        for i, _v in enumerate(row["values"]):
            s = texts[i]
            cells.append(Bold(f"{s} *") if i in row["best"] else s)
        rows.append([row["label"], row["unit"], *cells])
    return ("table", head, rows)


def _facts_blocks(facts: dict[str, Any] | None, why_not: str) -> list[tuple]:
    blocks: list[tuple] = [("h", 2, "Structural facts (auvctl analyze)")]
    if facts is None:
        blocks.append(("p", f"Not included: {why_not}."))
        return blocks
    findings = [str(f) for f in facts.get("findings") or ()]
    if findings:
        blocks.append(
            (
                "p",
                f"What the model and the split of `{facts.get('scenario', '?')}` allow, before any "
                "simulation (auvctl.analysis; the whole analysis is in report.json):",
            )
        )
        blocks.append(("list", findings))
    else:
        blocks.append(("p", "auvctl.analysis reports no findings; the whole analysis is in report.json."))
    return blocks


def build_report(
    run_dirs: Sequence[Path],
    out: Path | None = None,
    force: bool = False,
    band: float = PAPER_BAND,
    html_too: bool = True,
) -> ReportResult:
    """Write the report of ``run_dirs`` (see module docstring)."""
    if not run_dirs:
        raise ValueError("no run directories given")
    run_dirs = [Path(d) for d in run_dirs]
    comp = load_recorded(run_dirs, band=band)  # reads run.mcap; raises CompareError on bad input
    out_dir = prepare_out(out, run_dirs[0], force=force)
    try:
        return _write_report(comp, out_dir, band, html_too)
    finally:
        release(out_dir)


def _write_report(comp: Comparison, out_dir: Path, band: float, html_too: bool) -> ReportResult:

    scen = comp.scenario_name
    case = case_of(scen)
    specs = F.plan(case)
    series = [F.Series(r.label, r.controller, r.status, r.trajectory, r.actuated) for r in comp.runs]
    title = f"{scen}: " + ", ".join(f"{r.label} ({r.status})" for r in comp.runs)
    figs = F.draw_all(series, out_dir, specs, title=title)

    facts, why_not = structural_facts(comp.runs[0].scenario)
    claim_rows: list[dict[str, Any]] = []
    same = [r for r in comp.runs if r.scenario_name == scen]  # claims of the first run's scenario, for its runs only
    for c in claims_for(scen):
        claim_rows.extend(check_claim(c, same, facts))

    controllers = ", ".join(r.label for r in comp.runs)
    doc_title = f"auvctl report: {scen} ({controllers})"
    blocks: list[tuple] = [
        ("h", 1, doc_title),
        (
            "p",
            f"Generated {utc_iso()} by auvctl {software().get('auvctl', '?')}. Every figure and number below is "
            "computed from the runs' run.mcap files (not from run.json, not from memory). Settling band: "
            f"{100 * band:g} % of the initial error, with an absolute floor per axis (docs/metrics.md).",
        ),
        ("h", 2, "Runs"),
        _runs_table(comp),
    ]
    if comp.warnings:
        blocks += [("h", 3, "Warnings"), ("list", comp.warnings)]
    blocks += [
        ("h", 2, "Metrics"),
        (
            "p",
            "Better value per row in bold with '*' (lower is better for errors, times, overshoot and effort; "
            "'-' means not settled or undefined and counts as worse than any number; a run that did not "
            "complete is never marked: its figures cover a shorter horizon). Definitions: docs/metrics.md.",
        ),
        _metrics_table(comp),
    ]
    if case is not None:
        blocks += [
            ("h", 2, f"The paper's claims for case {case}"),
            (
                "p",
                f"Scenario `{scen}` carries the claims of the paper's case {case} (Section 4). A measured figure "
                f"'agrees' when it is within {100 * AGREE_TOL:g} % of the claimed one. The paper quotes its settling "
                "band once:",
            ),
            ("quote", BAND_SENTENCE),
        ]
        by_id = {c.id: c for c in claims_for(scen)}
        head = ["claim", "paper", "source", "about", "run", "measured", "verdict", "why"]
        rows = []
        for cr in claim_rows:
            c = by_id[cr["claim"]]
            rows.append(
                [
                    c.describe(),
                    _fmt(cr["paper"], cr["unit"]),
                    c.figure,
                    cr["about"] or "",
                    cr["run"] or "",
                    _fmt(cr["measured"], cr["unit"]),
                    cr["verdict"],
                    cr["why"],
                ]
            )
        blocks.append(("table", head, rows))
        blocks.append(("h", 3, "Source sentences"))
        seen = set()
        for c in claims_for(scen):
            if c.source not in seen:
                seen.add(c.source)
                blocks.append(("quote", c.source))
            if c.note and c.note not in seen:
                seen.add(c.note)
                blocks.append(("p", f"{c.figure}: {c.note}"))
        blocks.append(
            ("p", "Not checked (no number to check): " + "; ".join(f"{f}: {t}" for f, t in UNQUANTIFIABLE) + ".")
        )
        blocks += _facts_blocks(facts, why_not)
    blocks.append(("h", 2, "Figures"))
    for spec in specs:
        what = f"mirrors the paper's {spec.mirrors}" if spec.mirrors else "not in the paper"
        blocks.append(("h", 3, f"{spec.name}: {spec.caption}"))
        blocks.append(("p", f"{spec.name} {what}."))
        blocks.append(("img", spec.name, f"{spec.mirrors or 'extra'}: {spec.caption}"))

    (out_dir / "report.md").write_text(render_md(blocks), encoding="utf-8")
    files = ["report.md"]
    if html_too:
        (out_dir / "report.html").write_text(render_html(blocks, doc_title), encoding="utf-8")
        files.append("report.html")
    data = {
        "kind": "auvctl.report",
        "created_utc": utc_iso(),
        "scenario": scen,
        "case": case,
        "band": band,
        "runs": [{k: v for k, v in r.summary().items() if k != "metrics"} for r in comp.runs],
        "table": table_data(comp),
        "claims": claim_rows,
        "structural_facts": facts,
        "structural_facts_missing": why_not or None,
        "figures": {s.name: {"mirrors": s.mirrors, "caption": s.caption} for s in specs},
        "warnings": comp.warnings,
        "software": software(),
    }
    write_json_atomic(out_dir / "report.json", data)
    files.append("report.json")
    return ReportResult(out_dir, files + list(figs), figs, comp, claim_rows, facts)

"""``auvctl report``: a Markdown (and HTML) report of recorded runs, from their MCAP files.

:func:`build_report` finds the runs (:func:`resolve_inputs`: run directories, or a comparison
directory whose runs it reads), reads each with :func:`~auvctl.app.recorded.load_recorded`
(``run.json`` for status, message and scenario; ``run.mcap`` for every array: the metrics are
recomputed from it, never taken from memory or from run.json), analyses the first run's scenario
(:func:`auvctl.analysis.analyze`), checks the paper's claims (:mod:`auvctl.report.claims`), and
writes into the report directory:

- ``report.md`` and ``report.html``: the same :class:`~auvctl.report.document.Document`
  (:mod:`auvctl.report.contents`) through two renderers;
- one PNG per figure of :func:`auvctl.report.figures.plan`, named after the paper's figure it
  mirrors (``fig05_x.png`` ... ``fig18_error_3d.png``);
- ``report.json``: the data behind the tables (runs, metrics table, claim checks, the analysis).

The report directory, without ``--out``, is a new one of its own beside the inputs:
``<where>/report-<scenario>-<UTC>/`` with ``<where>`` the comparison directory when one is given,
else the common parent of the run directories (never a run directory itself). It is created by
:func:`~auvctl.app.files.output_dir` (one exclusive ``mkdir``; ``-2``, ``-3``... when taken), so
nothing is ever overwritten. With ``--out``, an existing non-empty directory is refused unless
``force`` (then only the files listed above are replaced).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvctl.analysis import Analysis
from auvctl.app.files import output_dir, release, write_json_atomic
from auvctl.app.manifest import ManifestError, read_manifest, software, utc_iso, utc_stamp
from auvctl.app.recorded import CompareError, is_run_dir, load_recorded
from auvctl.report import figures as F
from auvctl.report.bands import DEFAULT_BAND
from auvctl.report.claims import ClaimCheck, check_claims
from auvctl.report.comparison import Comparison
from auvctl.report.contents import report_document
from auvctl.report.paper import PAPER_BAND, case_of, claims_for
from auvctl.report.render_html import render_html
from auvctl.report.render_md import render_markdown
from auvctl.report.table import table_data
from auvctl.safeio import write_new

REPORT_FILES = ("report.md", "report.html", "report.json")
# every figure a report may draw (what --force removes with the report's files)
FIGURE_NAMES = tuple(sorted({spec.name for case in (None, 1, 2) for spec in F.plan(case)}))


@dataclass
class ReportResult:
    """What :func:`build_report` wrote: the directory, its files (report.md first), the PNGs by name,
    the runs as read back (metrics at the report's band), the paper's claims checked (empty for
    other scenarios) and the analysis of the first run's scenario.
    """

    out_dir: Path
    files: list[str]
    figures: dict[str, Path]
    comparison: Comparison
    checks: list[ClaimCheck] = field(default_factory=list)
    analysis: Analysis | None = None


# ---------------------------------------------------------------------------------------------
# the inputs and the output directory


def _comparison_runs(directory: Path) -> list[Path]:
    """The run directories a comparison directory's ``compare.json`` lists, in its order."""
    try:
        data = read_manifest(directory, "compare.json")
    except ManifestError as exc:
        raise CompareError(str(exc)) from None
    runs = data.get("runs") if data.get("kind") == "auvctl.compare" else None
    if not isinstance(runs, list) or not runs:
        raise CompareError(f"{directory / 'compare.json'}: not a comparison auvctl wrote (no runs listed)")
    out = []
    for r in runs:
        recorded = Path(str((r or {}).get("run_dir") or ""))
        # a scenario comparison holds its runs (DIR/<controller>/); a recorded one points elsewhere
        for candidate in (directory / recorded.name, recorded):
            if recorded.name and is_run_dir(candidate):
                out.append(candidate)
                break
        else:
            raise CompareError(
                f"{directory / 'compare.json'}: lists the run {recorded}, which is neither in {directory} nor "
                "a run directory any more; pass the run directories themselves"
            )
    return out


def resolve_inputs(paths: Sequence[Path]) -> tuple[list[Path], Path | None]:
    """The run directories to report on, and the comparison directory when exactly one was given.

    A comparison directory (with compare.json) gives the runs it lists, which for ``auvctl compare
    SCENARIO`` are its own subdirectories. Raises CompareError (exit 2) for nothing given, a path
    that is neither, or a report directory given as input.
    """
    if not paths:
        raise CompareError("no run directories given (give run directories, or a comparison directory)")
    paths = [Path(p) for p in paths]
    runs: list[Path] = []
    comparisons = []
    for p in paths:
        if is_run_dir(p) or not p.is_dir():
            runs.append(p)  # load_recorded says what is wrong with a path that is not a directory
        elif (p / "compare.json").is_file():
            comparisons.append(p)
            runs.extend(_comparison_runs(p))
        elif (p / "report.json").is_file():
            raise CompareError(f"{p}: is a report directory, not a run or a comparison directory")
        else:
            raise CompareError(
                f"{p}: not a run directory (no run.json) nor a comparison directory (no compare.json); "
                "give run directories, e.g. logs/case1-hsmc-<UTC>/, or a comparison directory, e.g. "
                "logs/compare-case1-<UTC>/"
            )
    return runs, (comparisons[0] if len(paths) == 1 and comparisons else None)


def default_root(runs: Sequence[Path], comparison: Path | None) -> Path:
    """Where a report goes without ``--out``: the comparison directory, else the runs' common parent.

    Never a run directory: if the common parent is one (runs nested in a run), its parent is taken.
    """
    if comparison is not None:
        return comparison
    parents = [str(Path(r).resolve().parent) for r in runs]
    root = Path(os.path.commonpath(parents))
    while is_run_dir(root) and root.parent != root:
        root = root.parent
    return root


def prepare_out(
    out: Path | None, comp: Comparison, runs: Sequence[Path], comparison: Path | None, force: bool = False
) -> Path:
    """The report directory, created and claimed (call :func:`~auvctl.app.files.release` after).

    Without ``out``: a new ``report-<scenario>-<UTC>/`` (``mixed`` for runs of several scenarios)
    under :func:`default_root`. ``force`` removes the report's files (:data:`REPORT_FILES`,
    :data:`FIGURE_NAMES`) from an existing non-empty ``out`` instead of refusing it. Raises
    OutputError (exit 2) when ``out`` is not empty (without ``force``), in use, or not writable.
    """
    names = sorted({r.scenario_name for r in comp.runs})
    scen = names[0] if len(names) == 1 else "mixed"
    return output_dir(
        out,
        f"report-{scen}-{utc_stamp()}",
        default_root(runs, comparison),
        force,
        "report",
        (*REPORT_FILES, *FIGURE_NAMES),
    )


# ---------------------------------------------------------------------------------------------
# the structural analysis


def analysis_of(scenario_json: dict[str, Any] | None) -> tuple[Analysis | None, str]:
    """:func:`auvctl.analysis.analyze` of a run's resolved scenario, or (None, why not)."""
    if not scenario_json:
        return None, "the run has no resolved scenario"
    from auvctl.analysis import analyze
    from auvctl.scenario import Scenario

    try:
        return analyze(Scenario.model_validate(scenario_json)), ""
    except ValueError as exc:  # pydantic's ValidationError, ModelError: a scenario of another version
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        return None, f"the run's scenario cannot be analysed ({type(exc).__name__}: {first})"


# ---------------------------------------------------------------------------------------------
# the report


def build_report(
    inputs: Sequence[Path],
    out: Path | None = None,
    force: bool = False,
    band: float = DEFAULT_BAND,
    html_too: bool = True,
) -> ReportResult:
    """Write the report of the runs ``inputs`` name (see the module docstring).

    ``band`` is the settling band of the metrics table (claims whose sentence states a band use it).
    Raises CompareError for bad input (nothing given, not a run or comparison directory, no
    run.mcap) and OutputError for an unusable report directory (exit 2).
    """
    runs, comparison = resolve_inputs(inputs)
    comp = load_recorded(runs, band=band)  # reads run.mcap; raises CompareError on bad input
    out_dir = prepare_out(out, comp, runs, comparison, force=force)
    try:
        return _write_report(comp, out_dir, html_too)
    finally:
        release(out_dir)


def _write_report(comp: Comparison, out_dir: Path, html_too: bool) -> ReportResult:
    scen = comp.scenario_name
    case = case_of(scen)
    specs = F.plan(case)
    series = [F.Series(r.label, r.controller, r.status, r.trajectory, r.actuated) for r in comp.runs]
    title = f"{scen}: " + ", ".join(f"{r.label} ({r.status})" for r in comp.runs)
    figs = F.draw_all(series, out_dir, specs, title=title)

    analysis, why_not = analysis_of(comp.runs[0].scenario)
    same = [r for r in comp.runs if r.scenario_name == scen]  # claims of the first run's scenario, for its runs only
    checks = check_claims(claims_for(scen), same, analysis, comp.band)
    generated = f"Generated {utc_iso()} by auvctl {software().get('auvctl', '?')}."
    doc = report_document(comp, checks, analysis, why_not, specs, generated)

    write_new(out_dir / "report.md", render_markdown(doc))  # never over a file, never through a link
    files = ["report.md"]
    if html_too:
        write_new(out_dir / "report.html", render_html(doc))
        files.append("report.html")
    data = {
        "kind": "auvctl.report",
        "created_utc": utc_iso(),
        "scenario": scen,
        "case": case,
        "band": comp.band,
        "paper_band": PAPER_BAND,
        "runs": [{k: v for k, v in r.summary().items() if k != "metrics"} for r in comp.runs],
        "table": table_data(comp),
        "claims": [c.to_json() for c in checks],
        "structural_facts": None if analysis is None else analysis.to_json(),
        "structural_facts_missing": why_not or None,
        "figures": {s.name: {"mirrors": s.mirrors, "caption": s.caption} for s in specs},
        "warnings": comp.warnings,
        "software": software(),
    }
    write_json_atomic(out_dir / "report.json", data)
    files.append("report.json")
    return ReportResult(out_dir, files + list(figs), figs, comp, checks, analysis)


__all__ = [
    "FIGURE_NAMES",
    "REPORT_FILES",
    "ReportResult",
    "analysis_of",
    "build_report",
    "default_root",
    "prepare_out",
    "resolve_inputs",
]

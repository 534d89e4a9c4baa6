"""The league's files (docs/league.md, "Outputs"): league.json, league.parquet, leaderboard.md,
leaderboard.html and one Pareto plot per scenario (``pareto-<scenario>.png``: tracking error against
effort, the energy proxy, each controller's mean with its bootstrap 95 % intervals).

league.json is the same for the same suite and seed apart from ``started_utc``, ``finished_utc``,
``timing`` and ``paths`` (clocks and places), which hold everything that is not.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

import numpy as np

from auvctl.app.league.protocol import FIGURES, UNITS
from auvctl.app.league.runner import League
from auvctl.app.league.stats import standings

LEAGUE_FILES = ("league.json", "league.parquet", "leaderboard.md", "leaderboard.html")
VOLATILE = ("started_utc", "finished_utc", "timing", "paths")  # what differs between two runs of one league


def _values(league: League) -> tuple[dict[str, dict[str, dict[str, np.ndarray]]], list[str]]:
    """Scenario -> controller -> figure -> per-eval-seed values, over the finished cells; the scenarios in order."""
    per: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    order: list[str] = []
    for cell in league.cells:
        name = cell.name or cell.scenario
        if name not in order:
            order.append(name)
        doc = league.finished.get(cell.key)
        if doc is None:
            continue
        rows = doc["eval"]
        per.setdefault(name, {})[cell.controller] = {
            f: np.array([math.nan if r.get(f) is None else float(r[f]) for r in rows]) for f in FIGURES
        }
    return per, order


def league_document(league: League, started: str, finished: str) -> dict[str, Any]:
    """The content of league.json (``started``, ``finished``: the call's ISO 8601 UTC times)."""
    from auvctl.app.manifest import software

    s = league.suite
    per, order = _values(league)
    table = standings(per, list(s.controllers), list(FIGURES), len(s.eval_seeds), league.seed)
    cells = []
    for cell in league.cells:
        doc = league.finished.get(cell.key)
        entry: dict[str, Any] = {"scenario": cell.name or cell.scenario, "controller": cell.controller}
        if not cell.entered:
            entry |= {"status": "cannot enter", "reason": cell.reason}
        elif doc is None:
            entry |= {"status": "not run" if not league.interrupted else "interrupted"}
        else:
            sc = table["scenarios"].get(entry["scenario"], {}).get("controllers", {}).get(cell.controller, {})
            entry |= {
                "status": doc["status"], "trials": doc["trials"], "axes": doc["axes"], "best": doc["best"],
                "figures": sc.get("figures"), "rank": sc.get("rank"), "rank_ci": sc.get("rank_ci"),
                "failed_eval_runs": sc.get("failed"), "dir": f"cells/{cell.key}",
            }  # fmt: skip
            if cell.note:
                entry["note"] = cell.note
        cells.append(entry)
    return {
        "kind": "league",
        "status": "interrupted" if league.interrupted else "ok",
        "suite": s.model_dump(mode="json"),
        "seed": league.seed,
        "train_seeds": list(s.train_seeds),
        "eval_seeds": list(s.eval_seeds),
        "units": UNITS,
        "cells": cells,
        "standings": {"scenarios": {k: table["scenarios"][k] for k in order if k in table["scenarios"]}}
        | {"overall": table["overall"]},
        "bootstrap": table["bootstrap"],
        "software": software(),
        "started_utc": started,
        "finished_utc": finished,
        "timing": league.timing | {"cells_resumed": league.resumed},
        "paths": {"out": str(league.out), "suite_file": str(league.suite_file)},
    }


def write_parquet(path: Path, league: League) -> int:
    """Write league.parquet: a row per controller x scenario x evaluation seed of the finished cells.

    Returns the rows written. The units are in the schema's metadata (``auvctl.units``, JSON) and in
    each figure's field metadata (``unit``).
    """
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    from auvctl.safeio import create_new

    rows = []
    paths = list(league.suite.vary)
    for cell in league.cells:
        doc = league.finished.get(cell.key)
        for r in (doc or {}).get("eval", []):
            row = {"controller": cell.controller, "scenario": cell.name, "eval_seed": int(r["seed"])}
            row |= {f"draw.{p}": r.get("draws", {}).get(p) for p in paths}
            row |= {"finished": bool(r["finished"]), "status": str(r["status"])}
            row |= {f: (None if r.get(f) is None or not math.isfinite(r[f]) else float(r[f])) for f in FIGURES}
            rows.append(row)
    fields = [pa.field("controller", pa.string()), pa.field("scenario", pa.string()), pa.field("eval_seed", pa.int64())]
    fields += [pa.field(f"draw.{p}", pa.float64()) for p in paths]
    fields += [pa.field("finished", pa.bool_()), pa.field("status", pa.string())]
    fields += [pa.field(f, pa.float64(), metadata={"unit": UNITS[f]}) for f in FIGURES]
    schema = pa.schema(fields, metadata={"auvctl.units": json.dumps(UNITS)})
    table = pa.Table.from_pylist(rows, schema=schema)
    with create_new(path) as fh:
        pq.write_table(table, fh)
    return len(rows)


def _fmt(x: Any) -> str:
    """A number to 4 significant digits ("-" for None)."""
    return "-" if x is None else (f"{x:.4g}" if isinstance(x, float) else str(x))


def _ci(c: list[Any] | None) -> str:
    """``[lo, hi]``."""
    return "-" if not c else f"[{_fmt(c[0])}, {_fmt(c[1])}]"


def tables(doc: dict[str, Any]) -> list[tuple[str, list[str], list[list[str]]]]:
    """The leaderboard's (title, header, rows) from league.json's content: per scenario (best first, then
    the cells not entered) with its paired differences, then overall.
    """
    out = []
    cannot = {(c["scenario"], c["controller"]): c["reason"] for c in doc["cells"] if c["status"] == "cannot enter"}
    untuned = {(c["scenario"], c["controller"]) for c in doc["cells"] if c.get("note")}
    names = list(dict.fromkeys(c["scenario"] for c in doc["cells"]))  # every scenario, entered or not
    for name in names:
        t = doc["standings"]["scenarios"].get(name, {"order": [], "controllers": {}, "pairs": []})
        head = ["rank", "controller", "rank 95% CI", "objective", "objective 95% CI", "rms error", "effort", "failed"]
        rows = []
        for c in t["order"]:
            e = t["controllers"][c]
            f = e["figures"]
            rows.append([
                _fmt(e["rank"]), c + (" (untuned)" if (name, c) in untuned else ""), _ci(e["rank_ci"]),
                _fmt(f["objective"]["mean"]), _ci(f["objective"]["ci"]),
                _fmt(f["rms_error"]["mean"]), _fmt(f["effort"]["mean"]), str(e["failed"]),
            ])  # fmt: skip
        for (sc, c), why in cannot.items():
            if sc == name:
                rows.append(["-", c, "-", "-", "-", "-", "-", f"cannot enter: {why}"])
        same = [f"{p['a']} ~ {p['b']}" for p in t["pairs"] if not p["distinguishable"]]
        title = f"{name}" + (f" (cannot be told apart: {', '.join(same)})" if same else "")
        out.append((title, head, rows))
        if t["pairs"]:  # a - b on the objective, paired over the seeds
            pairs = [
                [f"{p['a']} - {p['b']}", _fmt(p["mean_difference"]), _ci(p["ci"]),
                 "yes" if p["distinguishable"] else "no: cannot be told apart"]
                for p in t["pairs"]
            ]  # fmt: skip
            out.append(
                (f"{name}: paired differences of the objective", ["a - b", "mean", "95% CI", "told apart"], pairs)
            )
    ov = doc["standings"]["overall"]
    rows = [
        [str(i + 1), c, _fmt(ov["controllers"][c]["mean_rank"]), _ci(ov["controllers"][c]["ci"]),
         str(ov["controllers"][c]["scenarios_entered"])]
        for i, c in enumerate(ov["order"])
    ]  # fmt: skip
    out.append(("overall (mean rank over the scenarios; a cell not entered counts last)",
                ["place", "controller", "mean rank", "95% CI", "scenarios entered"], rows))  # fmt: skip
    return out


def pareto_plots(out: Path, doc: dict[str, Any]) -> dict[str, str]:
    """One PNG per scenario: each controller's mean rms error against its mean effort, with the
    bootstrap intervals as error bars, the non-dominated ones joined; scenario -> file name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from auvctl.safeio import save_figure

    files = {}
    for name, t in doc["standings"]["scenarios"].items():
        pts = []
        for c, e in t["controllers"].items():
            x, y = e["figures"]["rms_error"], e["figures"]["effort"]
            if x["mean"] is not None and y["mean"] is not None:
                pts.append((c, x, y))
        if not pts:
            continue
        fig, ax = plt.subplots(figsize=(5.5, 4.0))
        for c, x, y in pts:
            xerr = [[x["mean"] - (x["ci"][0] or x["mean"])], [(x["ci"][1] or x["mean"]) - x["mean"]]]
            yerr = [[y["mean"] - (y["ci"][0] or y["mean"])], [(y["ci"][1] or y["mean"]) - y["mean"]]]
            ax.errorbar(x["mean"], y["mean"], xerr=xerr, yerr=yerr, fmt="o", capsize=3, label=c)
        front = sorted(
            (p for p in pts if not any(q[1]["mean"] <= p[1]["mean"] and q[2]["mean"] <= p[2]["mean"] and q != p
                                       for q in pts)),
            key=lambda p: p[1]["mean"],
        )  # fmt: skip
        ax.plot([p[1]["mean"] for p in front], [p[2]["mean"] for p in front], "k--", lw=0.8, label="Pareto front")
        xs, ys = [p[1]["mean"] for p in pts], [p[2]["mean"] for p in pts]
        if min(xs) > 0 and max(xs) > 10 * min(xs):  # decades apart (an untuned baseline): log scales
            ax.set_xscale("log")
        if max(ys) > 0 and max(ys) > 10 * min(y for y in ys if y > 0):
            ax.set_yscale(
                "log" if min(ys) > 0 else "symlog",
                **({} if min(ys) > 0 else {"linthresh": min(y for y in ys if y > 0)}),
            )
        ax.set_xlabel("rms tracking error [m, rad]")
        ax.set_ylabel("effort: mean squared command [N^2]")
        ax.set_title(f"{name}: tracking against effort (eval seeds, 95 % CI)", fontsize="medium")
        ax.legend(fontsize="small")
        fname = f"pareto-{name}.png"
        save_figure(fig, out / fname, dpi=100)
        plt.close(fig)
        files[name] = fname
    return files


def _markdown(doc: dict[str, Any], plots: dict[str, str]) -> str:
    """leaderboard.md."""
    s = doc["suite"]
    lines = [
        f"# League `{s['name']}`: {doc['status']}",
        "",
        f"{len(s['controllers'])} controllers x {len(s['scenarios'])} scenarios, {s['trials']} tuning trials per "
        f"cell on train seeds {doc['train_seeds']}, judged on eval seeds {doc['eval_seeds']}; objective "
        f"`{s['objective']}`; vary {s['vary'] or 'nothing'}; league seed {doc['seed']}. Figures are means over the "
        "eval seeds with paired bootstrap 95 % intervals.",
        "",
    ]
    for title, head, rows in tables(doc):
        lines += [f"## {title}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        key = title.split(" (")[0]
        if key in plots:
            lines += ["", f"![{key}: tracking against effort]({plots[key]})"]
        lines.append("")
    return "\n".join(lines)


def _html(doc: dict[str, Any], plots: dict[str, str], out: Path) -> str:
    """leaderboard.html (the plots embedded as data URIs)."""
    e = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>League {e(doc['suite']['name'])}</title>",
        "<style>body{font-family:sans-serif;max-width:60em;margin:auto}table{border-collapse:collapse}"
        "td,th{border:1px solid #bbb;padding:2px 6px}</style></head><body>",
        f"<h1>League {e(doc['suite']['name'])}: {e(doc['status'])}</h1>",
        f"<p>train seeds {doc['train_seeds']}, eval seeds {doc['eval_seeds']}, objective "
        f"<code>{e(doc['suite']['objective'])}</code>, league seed {doc['seed']}.</p>",
    ]
    for title, head, rows in tables(doc):
        parts.append(f"<h2>{e(title)}</h2><table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>")
        parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows]
        parts.append("</table>")
        key = title.split(" (")[0]
        if key in plots:
            data = base64.b64encode((out / plots[key]).read_bytes()).decode()
            parts.append(f"<p><img alt='{e(key)}' src='data:image/png;base64,{data}'></p>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_all(league: League, started: str) -> dict[str, Any]:
    """Write every league file into ``league.out`` (replacing the league's own from an earlier call);
    returns league.json's content.
    """
    from auvctl.app.files import write_json_atomic
    from auvctl.app.manifest import utc_iso
    from auvctl.app.sweep.files import json_safe
    from auvctl.safeio import write_new

    out = league.out
    for name in (*LEAGUE_FILES, *(p.name for p in out.glob("pareto-*.png"))):
        (out / name).unlink(missing_ok=True)
    doc = json_safe(league_document(league, started, utc_iso()))
    rows = write_parquet(out / "league.parquet", league)
    plots = pareto_plots(out, doc)
    write_new(out / "leaderboard.md", _markdown(doc, plots))
    write_new(out / "leaderboard.html", _html(doc, plots, out))
    doc["files"] = [*LEAGUE_FILES, *plots.values()]
    doc["parquet_rows"] = rows
    write_json_atomic(out / "league.json", doc)
    return doc


__all__ = ["LEAGUE_FILES", "VOLATILE", "league_document", "tables", "write_all", "write_parquet"]

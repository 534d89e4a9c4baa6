"""``auvctl analyze``: what the model and the split allow, before any simulation."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from auvctl.cli.common import user_errors


def register(app: typer.Typer) -> None:
    app.command("analyze")(analyze)


def analyze(
    scenario: Annotated[str, typer.Argument(help="a scenario name (see `auvctl scenarios`) or a path to a .toml file")],
    set_: Annotated[
        list[str] | None, typer.Option("--set", "-s", help="override a field: dotted.path=value (repeatable)")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the report as JSON")] = False,
) -> None:
    """Structural report of SCENARIO: inertia, split, controller preconditions, controllability, invariants."""
    from auvctl.analysis import analyze as run_analysis
    from auvctl.model import ModelError
    from auvctl.scenario import ScenarioError, load

    with user_errors():
        loaded = load(scenario, set_ or [])
        try:
            report = run_analysis(loaded.scenario)
        except ModelError as exc:
            raise ScenarioError(str(exc), file=loaded.file) from None
    if as_json:
        typer.echo(json.dumps(report, indent=2))
        return
    print_report(report)


def _mat(A) -> str:
    import numpy as np

    return np.array2string(np.asarray(A, dtype=float), precision=4, suppress_small=True, max_line_width=200).replace(
        "\n", ""
    )


def print_report(report: dict, console=None) -> None:
    """The human form of :func:`auvctl.analysis.analyze`'s dict."""
    from rich.console import Console
    from rich.table import Table

    con = console or Console()
    sp, ine, lin = report["split"], report["inertia"], report["linearisation"]
    con.print(
        f"[bold]{report['scenario']}[/]: actuated {', '.join(sp['actuated'])}; "
        f"unactuated {', '.join(sp['unactuated']) or 'none'}"
    )
    yes = lambda b: "[green]yes[/]" if b else "[yellow]no[/]"  # noqa: E731
    con.print(
        f"  M (Eq. 3): symmetric {yes(ine['symmetric'])}"
        + ("" if ine["symmetric"] else f" (max |M - M^T| = {ine['asymmetry_max_abs']:.3g})")
        + f"; symmetric part positive definite {yes(ine['symmetric_part_positive_definite'])}"
        + f" (min eigenvalue {min(ine['symmetric_part_eigenvalues']):.3g}); cond(M) = {ine['condition_number']:.3g}"
    )
    lab = sp["labels"]
    con.print(
        f"  split (Eqs. 6-11): eta1 = ({', '.join(lab['eta1'])}), nu1 = ({', '.join(lab['nu1'])}); "
        f"eta2 = ({', '.join(lab['eta2'])}), nu2 = ({', '.join(lab['nu2'])}); "
        f"J12 = J21 = 0 for every psi: {yes(sp['J12_J21_zero_for_every_psi'])}"
    )
    table = Table(box=None, padding=(0, 2), show_header=True)
    table.add_column("block")
    table.add_column("rank", justify="right")
    table.add_column("value")
    for name in ("M21", "M22", "Mbar", "g1", "g2"):
        if sp[name] and sp[name][0]:
            table.add_row(name, str(sp["rank"].get(name, "")) if name in sp["rank"] else "", _mat(sp[name]))
    con.print(table)
    for name, c in report["controllers"].items():
        extra = ""
        if name == "hsmc" and c.get("rank_G") is not None:
            extra = f" (rank G = {c['rank_G']}, cond G = {c['cond_G']:.3g}"
            if c["G_singular_at_beta_over_lam"]:
                extra += "; G singular at beta/lam = " + ", ".join(f"{v:.4g}" for v in c["G_singular_at_beta_over_lam"])
            extra += ")"
        verdict = "[green]preconditions hold[/]" if c["ok"] else f"[red]refuses[/]: {c['message']}"
        con.print(f"  {name}: {verdict}{extra}")
    rank_style = "green" if lin["kalman_rank"] == lin["n"] else "yellow"
    con.print(
        f"  linearisation at rest: Kalman rank [{rank_style}]{lin['kalman_rank']} of {lin['n']}[/]"
        f" (analytic A, B; numerical Jacobian agrees to {lin['max_abs_diff_numerical_jacobian']:.1e})"
    )
    for d in lin["uncontrollable_directions"]:
        terms = " ".join(f"{'-' if v < 0 else '+'} {abs(v):.4g} {k}" for k, v in d.items()).lstrip("+ ")
        con.print(f"    invariant of the linearisation: {terms}")
    for inv in report["invariants"]:
        if inv.get("invariant"):
            con.print(f"  [bold]{inv['dof']}[/]: {inv['equation']}")
            con.print(
                f"    so I = {inv['quantity']} is conserved {inv['conserved']} (I(0) = {inv['initial_value']:.4g})"
            )
            if "implication" in inv:
                con.print(f"    [yellow]{inv['implication']['text']}[/]")
        else:
            con.print(f"  {inv['dof']}: no such invariant ({inv['why_not']})")
    for hh in report["held_heading"]:
        con.print(f"  [bold]{hh['dof']}[/]: [yellow]{hh['text']}[/]")

"""The paper's claims checked against measured runs: one typed record per claim and run.

:func:`check_claim` compares a :class:`~auvctl.report.paper.Claim` with the runs it is about and
returns :class:`ClaimCheck` records: the measured value, a :class:`Verdict`, the measurement
behind it, and, where the claim fails, the structural reason as the analysis's own record
(:class:`~auvctl.analysis.UnreachableAxis`), never a sentence searched for words.

A settling claim is measured at the band its sentence states (``Claim.band``: 5 % for case 2),
else at the report's band; :func:`check_claims` recomputes each run's metrics at that band from
its trajectory when they were computed at another.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Any

from auvctl.report.comparison import RunRecord, metrics_of
from auvctl.report.paper import Claim, ClaimKind
from auvctl.report.table import lookup

if TYPE_CHECKING:  # the records only: importing auvctl.analysis loads the model
    from auvctl.analysis import Analysis, UnreachableAxis

# A measured figure "agrees" with an approximate claim when within this fraction of the claimed value:
# our tolerance for the paper's "about" (not in the paper: chosen as loose enough for "about 18 s"
# to cover 14.4-21.6 s, tight enough that a factor of 2 is not "about").
AGREE_TOL = 0.20


class Verdict(StrEnum):
    """How a claim compares with a run (docs/report.md)."""

    AGREES = "agrees"  # within AGREE_TOL of the claimed value
    DOES_NOT_AGREE = "does_not_agree"  # measured, and further off
    DOES_NOT_HOLD = "does_not_hold"  # the axis never settles within the run's horizon
    NOT_MEASURABLE = "not_measurable"  # the figure is undefined for this run (e.g. no initial error)
    NOT_CHECKED = "not_checked"  # the run is too short, or the run the claim needs is missing
    NOT_COMPARABLE = "not_comparable"  # the run did not complete

    @property
    def words(self) -> str:
        """The verdict as the report prints it: ``does not hold``."""
        return self.value.replace("_", " ")

    @property
    def failed(self) -> bool:
        """The claim was measured (or found unmeasurable) and did not come out: worth a reason."""
        return self in (Verdict.DOES_NOT_AGREE, Verdict.DOES_NOT_HOLD, Verdict.NOT_MEASURABLE)


@dataclass(frozen=True)
class ClaimCheck:
    """One claim against one run (or against a pair of runs, for a ratio).

    Attributes
    ----------
    claim : Claim
        The paper's claim.
    about : str
        Whom it is about: a controller, ``the system``, or ``backstepping / hsmc``.
    run : str or None
        The run's label (None for a ratio, or when no run was there to check).
    band : float or None
        The settling band the figure was measured at (settling claims only).
    measured : float or None
        The measured counterpart of ``claim.value``, in ``claim.unit``.
    verdict : Verdict
    note : str
        What qualifies the verdict (``the run's horizon (4 s) is shorter than the claim``).
    detail : str
        The measurement behind the verdict (``final |ez| = 10 m against a band of 0.2 m``).
    reason : UnreachableAxis or None
        When the claim fails: the structural fact of :mod:`auvctl.analysis` that explains it.
    """

    claim: Claim
    about: str
    run: str | None
    band: float | None
    measured: float | None
    verdict: Verdict
    note: str = ""
    detail: str = ""
    reason: UnreachableAxis | None = None

    def verdict_text(self) -> str:
        """``agrees (within 20 %)``, ``not checked: no hsmc run``...."""
        if self.verdict is Verdict.AGREES:
            return f"agrees (within {100 * AGREE_TOL:g} %)"
        return self.verdict.words + (f": {self.note}" if self.note else "")

    def why(self) -> str:
        """The measurement behind the verdict, then the structural reason, in one line."""
        parts = [self.detail] if self.detail else []
        if self.reason is not None:
            parts.append(f"structural: {self.reason.text()}")
        return "; ".join(parts)

    def to_json(self) -> dict[str, Any]:
        """The JSON form (an entry of ``claims`` in report.json)."""
        return {
            "claim": self.claim.id,
            "about": self.about,
            "run": self.run,
            "paper": self.claim.value,
            "unit": self.claim.unit,
            "band": self.band,
            "measured": self.measured,
            "verdict": self.verdict.value,
            "verdict_text": self.verdict_text(),
            "why": self.why(),
            "structural": None if self.reason is None else self.reason.to_json(),
        }


def _fmt(v: float | None, unit: str = "") -> str:
    if v is None:
        return "-"
    s = f"{v:.4g}"
    return f"{s} {unit}".strip() if unit else s


def _agrees(measured: float, claimed: float) -> bool:
    return abs(measured - claimed) <= AGREE_TOL * abs(claimed)


def _band(r: RunRecord) -> float:
    return float((r.metrics or {}).get("band") or 0.0)


def _check_ratio(claim: Claim, runs: Sequence[RunRecord]) -> ClaimCheck:
    """A ratio claim: backstepping's figure over HSMC's, from the first run of each."""
    metric = claim.metric or ""
    bs = [r for r in runs if r.controller == "backstepping"]
    hs = [r for r in runs if r.controller == "hsmc"]
    check = ClaimCheck(claim, "backstepping / hsmc", None, None, None, Verdict.NOT_CHECKED)
    if not bs or not hs:
        return dataclasses.replace(check, note="needs a backstepping and an hsmc run")
    if not (bs[0].completed and hs[0].completed):
        note = f"a run did not complete (backstepping {bs[0].status}, hsmc {hs[0].status})"
        return dataclasses.replace(check, verdict=Verdict.NOT_COMPARABLE, note=note)
    a, b = lookup(bs[0].metrics, metric), lookup(hs[0].metrics, metric)
    if a is None or b is None or b == 0:
        detail = f"{metric}: backstepping {_fmt(a)}, hsmc {_fmt(b)}"
        return dataclasses.replace(check, verdict=Verdict.NOT_MEASURABLE, detail=detail)
    m = a / b
    verdict = Verdict.AGREES if _agrees(m, claim.value) else Verdict.DOES_NOT_AGREE
    detail = f"{metric}: backstepping {_fmt(a, 'm')}, hsmc {_fmt(b, 'm')}"
    return dataclasses.replace(check, measured=m, verdict=verdict, detail=detail)


def _check_run(claim: Claim, r: RunRecord) -> ClaimCheck:
    """A settling-time or overshoot claim against one run."""
    dm = ((r.metrics or {}).get("dofs") or {}).get(claim.dof) or {}
    settling = claim.kind is ClaimKind.SETTLING_TIME
    m = dm.get("settling_time" if settling else "overshoot")
    check = ClaimCheck(
        claim, claim.controller or "the system", r.label, _band(r) if settling else None, m, Verdict.NOT_CHECKED
    )
    t_end = r.metrics_t_end or 0.0
    if not r.completed:
        note = f"the run {r.status}" + (f" at t = {t_end:.4g} s" if r.metrics_t_end else "")
        return dataclasses.replace(check, verdict=Verdict.NOT_COMPARABLE, note=note, detail=r.message)
    if m is not None:
        return dataclasses.replace(check, verdict=Verdict.AGREES if _agrees(m, claim.value) else Verdict.DOES_NOT_AGREE)
    if not settling:
        detail = (
            f"{claim.dof} starts on its reference (e{claim.dof}(0) = {_fmt(dm.get('initial_error'), 'm')}), so an "
            "overshoot relative to the initial error is undefined (docs/metrics.md)"
        )
        return dataclasses.replace(check, verdict=Verdict.NOT_MEASURABLE, detail=detail)
    if t_end < claim.value * (1 + AGREE_TOL):
        return dataclasses.replace(check, note=f"the run's horizon ({t_end:.4g} s) is shorter than the claim")
    fin, band_abs = _fmt(dm.get("final_abs_error"), "m"), _fmt(dm.get("band_abs"), "m")
    detail = f"final |e{claim.dof}| = {fin} against a band of {band_abs}"
    e0 = dm.get("initial_error")
    floor = ((r.metrics or {}).get("abs_floor") or {}).get(claim.dof)
    if e0 is not None and floor is not None and abs(e0) * _band(r) < floor:
        start = f"{claim.dof} starts on its reference, so " if abs(e0) <= floor else ""
        detail += f" ({start}the band is the absolute floor of {_fmt(floor, 'm')})"
    note = f"{claim.dof} never settles within the {t_end:.4g} s horizon"
    return dataclasses.replace(check, verdict=Verdict.DOES_NOT_HOLD, note=note, detail=detail)


def check_claim(claim: Claim, runs: Sequence[RunRecord], analysis: Analysis | None = None) -> list[ClaimCheck]:
    """Check ``claim`` against the runs it is about, with each run's metrics as they are.

    Parameters
    ----------
    claim : Claim
        The paper's claim.
    runs : sequence of RunRecord
        Runs of the claim's scenario; a settling claim reads their metrics at the band they were
        computed at (:func:`check_claims` recomputes them at the claim's band first).
    analysis : Analysis, optional
        The scenario's structural analysis: a failed claim on an axis it lists as unreachable
        gets that record as its ``reason``.

    Returns
    -------
    list of ClaimCheck
        One per run the claim is about (every run for "the system"), or one for a ratio claim or
        when no such run is there.
    """
    if claim.kind is ClaimKind.RATIO:
        return [_check_ratio(claim, runs)]
    targets = [r for r in runs if claim.controller is None or r.controller == claim.controller]
    if not targets:
        return [
            ClaimCheck(
                claim,
                claim.controller or "the system",
                None,
                claim.band,
                None,
                Verdict.NOT_CHECKED,
                note=f"no {claim.controller} run",
            )
        ]
    out = []
    for r in targets:
        check = _check_run(claim, r)
        if check.verdict.failed and analysis is not None and claim.dof:
            check = dataclasses.replace(check, reason=analysis.reason_for(claim.dof))
        out.append(check)
    return out


def at_band(runs: Sequence[RunRecord], band: float) -> list[RunRecord]:
    """The runs with their metrics at ``band``, recomputed from the trajectory where needed.

    Parameters
    ----------
    runs : sequence of RunRecord
    band : float
        Relative settling band.

    Returns
    -------
    list of RunRecord
        Copies (the inputs are not changed); a run without a trajectory keeps its metrics.
    """
    out = []
    for r in runs:
        if r.trajectory is None or r.metrics is None or _band(r) == band:
            out.append(r)
        else:
            out.append(dataclasses.replace(r, metrics=metrics_of(r.trajectory, band, r.actuated)[0]))
    return out


def check_claims(
    claims: Sequence[Claim], runs: Sequence[RunRecord], analysis: Analysis | None, band: float
) -> list[ClaimCheck]:
    """Check every claim, each settling claim at its own band (``Claim.band``) or else at ``band``.

    Parameters
    ----------
    claims : sequence of Claim
    runs : sequence of RunRecord
        Runs of the claims' scenario.
    analysis : Analysis or None
        The scenario's structural analysis (for the reasons of failed claims).
    band : float
        The report's band, for claims whose sentence states none.

    Returns
    -------
    list of ClaimCheck
        In the order of ``claims``.
    """
    by_band: dict[float, list[RunRecord]] = {}
    out: list[ClaimCheck] = []
    for c in claims:
        b = c.band if c.band is not None else band
        if b not in by_band:
            by_band[b] = at_band(runs, b)
        out.extend(check_claim(c, by_band[b], analysis))
    return out


__all__ = ["AGREE_TOL", "ClaimCheck", "Verdict", "at_band", "check_claim", "check_claims"]

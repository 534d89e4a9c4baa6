"""What the paper claims for its two cases, as data, each with the sentence and figure it comes from.

Source: Vu, Bui, Dang, Dinh (2024), IJTDI 8(1), Section 4 (``/work/shared/seed`` text; the
reading note, section 4, lists these claims). The numbers are the paper's; which controller a
claim is about is taken literally from the sentence (``None``: "the system", i.e. not said).

Kinds of claim:

- ``settling_time`` of a position axis [s] ("grabs the x-axis position after about 18 seconds");
- ``overshoot`` of a position axis [%];
- ``ratio``: a figure of backstepping over the same figure of HSMC (``metric`` names it).

A claim is matched to a scenario by its base name: ``case1`` and ``case1-quv`` (the reading-B
variant) carry the claims of case 1, ``case2`` and ``case2-quv`` those of case 2.
"""

from __future__ import annotations

from dataclasses import dataclass

CASE1_SENTENCE = (
    "The Backstepping AUV controller grabs the x-axis position after about 18 seconds (Figure 5), "
    "the y-axis position for about 25 seconds (Figure 6), and the z-axis position for about 18 seconds "
    "(Figure 7)"
)
CASE2_SETTLING_SENTENCE = (
    "Specifically, in case 2, the system achieves tracking of position trajectories in the Ox, Oy, and Oz "
    "dimensions within 18s, 30s, and 16s, respectively."
)
CASE2_OVERSHOOT_SENTENCE = (
    "However, there remains an overshoot in the AUV system, as depicted in Figures 10 and 11, measuring "
    "3.25% and 3.67%, respectively."
)
BAND_SENTENCE = (
    "Nevertheless, the error of the diving AUV system nearly approaches zero, with a deviation of less than "
    "5% from the desired error band."
)
AVG_ERROR_SENTENCE = (
    "The graphs confirm the advantages of the HSMC controller, with the x-axis error being about 0.2 smaller "
    "than 0.1 (Figure 14) and the average BCS error being twice that of the HSMC (Figure 17)."
)
ERROR_3D_SENTENCE = "The asymptotic points around the origin of BCS is also twice that of HSMC (Figure 18)."

# The paper's settling band for case 2 ("a deviation of less than 5 %"): the report's default band.
PAPER_BAND = 0.05


@dataclass(frozen=True)
class Claim:
    id: str
    case: int  # 1 or 2
    kind: str  # "settling_time" | "overshoot" | "ratio"
    value: float
    unit: str  # "s", "%", "x"
    figure: str  # e.g. "Fig. 5"
    source: str  # the sentence, verbatim from the paper's text
    dof: str | None = None  # position axis for settling_time / overshoot
    controller: str | None = None  # whom the sentence is about; None: "the system" (not said)
    metric: str | None = None  # for "ratio": dotted key into the metrics dict
    approx: bool = True  # "about", "within"
    note: str = ""

    def describe(self) -> str:
        who = self.controller or "either controller"
        if self.kind == "settling_time":
            return f"{self.dof} settles in about {self.value:g} s ({who})"
        if self.kind == "overshoot":
            return f"{self.dof} overshoot {self.value:g} % ({who})"
        return f"backstepping / HSMC {self.metric} ~ {self.value:g}"


_AVG_NOTE = (
    "Figs. 14-18 follow the text of case 2 and the paper does not say which case they show; the claim is "
    "checked in both. 'Average error' is undefined in the paper: here the time mean of (|ex|+|ey|+|ez|)/3 "
    "(docs/metrics.md)."
)
_3D_NOTE = (
    "'Asymptotic points around the origin' is not defined; read here as the time mean of the 3D error "
    "norm (docs/metrics.md). Case as for Fig. 17."
)


def _ratio_claims(case: int) -> list[Claim]:
    return [
        Claim(
            f"case{case}.avg_error_ratio",
            case,
            "ratio",
            2.0,
            "x",
            "Fig. 17",
            AVG_ERROR_SENTENCE,
            metric="average_abs_error.mean",
            note=_AVG_NOTE,
        ),
        Claim(
            f"case{case}.error_3d_ratio",
            case,
            "ratio",
            2.0,
            "x",
            "Fig. 18",
            ERROR_3D_SENTENCE,
            metric="position_error_3d.mean",
            note=_3D_NOTE,
        ),
    ]


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "case1.x.settling", 1, "settling_time", 18.0, "s", "Fig. 5", CASE1_SENTENCE, dof="x", controller="backstepping"
    ),
    Claim(
        "case1.y.settling", 1, "settling_time", 25.0, "s", "Fig. 6", CASE1_SENTENCE, dof="y", controller="backstepping"
    ),
    Claim(
        "case1.z.settling", 1, "settling_time", 18.0, "s", "Fig. 7", CASE1_SENTENCE, dof="z", controller="backstepping"
    ),
    *_ratio_claims(1),
    Claim("case2.x.settling", 2, "settling_time", 18.0, "s", "Fig. 10", CASE2_SETTLING_SENTENCE, dof="x"),
    Claim("case2.y.settling", 2, "settling_time", 30.0, "s", "Fig. 11", CASE2_SETTLING_SENTENCE, dof="y"),
    Claim("case2.z.settling", 2, "settling_time", 16.0, "s", "Fig. 12", CASE2_SETTLING_SENTENCE, dof="z"),
    Claim("case2.x.overshoot", 2, "overshoot", 3.25, "%", "Fig. 10", CASE2_OVERSHOOT_SENTENCE, dof="x", approx=False),
    Claim("case2.y.overshoot", 2, "overshoot", 3.67, "%", "Fig. 11", CASE2_OVERSHOOT_SENTENCE, dof="y", approx=False),
    *_ratio_claims(2),
)

# Claims in the text that cannot be turned into a number (kept so that the report can say so).
UNQUANTIFIABLE: tuple[tuple[str, str], ...] = (
    ("Fig. 14", "'the x-axis error being about 0.2 smaller than 0.1': garbled in the text, no number to check"),
    ("Fig. 8", "'the maximum overshoot is minimal in the x- and y-directions' (case 1): no number given"),
)


def case_of(scenario_name: str | None) -> int | None:
    """1 for ``case1``/``case1-quv``, 2 for ``case2``/``case2-quv``, else None."""
    if not scenario_name:
        return None
    base = scenario_name.split("-")[0]
    return {"case1": 1, "case2": 2}.get(base)


def claims_for(scenario_name: str | None) -> list[Claim]:
    case = case_of(scenario_name)
    return [c for c in CLAIMS if c.case == case] if case else []

"""The settling band: the one default every report figure uses, and how a band is printed beside it.

``DEFAULT_BAND`` is :data:`auvctl.metrics.DEFAULT_BAND` (the metrics' own default): 2 % of the
initial error, MATLAB ``stepinfo``'s ``SettlingTimeThreshold`` and what
``auvctl run``, ``compare`` and ``sweep`` use, so a settling time means the same in every
command's output. The paper's "deviation of less than 5 %" (case 2) is
:data:`auvctl.report.paper.PAPER_BAND`, used only for the claims whose sentence states it.
"""

from __future__ import annotations

from auvctl.metrics.defaults import DEFAULT_BAND


def band_label(band: float) -> str:
    """``"2 % band"`` for ``band = 0.02``: printed beside every settling figure.

    Parameters
    ----------
    band : float
        Relative settling band, a fraction of the initial error.

    Returns
    -------
    str
    """
    return f"{100 * band:g} % band"


__all__ = ["DEFAULT_BAND", "band_label"]

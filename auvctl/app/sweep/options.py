"""What ``auvctl sweep`` is asked: :class:`SweepOptions`, each option declared once.

The Typer options of the command are built from these fields (:mod:`auvctl.app.options`);
:func:`parse_noise_seed` reads ``--noise-seed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from auvctl.app.options import FORCE, Opt, band_opt
from auvctl.metrics.defaults import DEFAULT_BAND
from auvctl.vocab import Distribution, ModelChoice, SweepMetrics


def parse_noise_seed(text: str) -> str | int:
    """``--noise-seed``'s value: ``scenario``, ``random`` or an integer (else ValueError)."""
    if text in ("scenario", "random"):
        return text
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"must be scenario, random or an integer, got {text!r}") from None


@dataclass(frozen=True)
class SweepOptions:
    """What to sweep and how (the options of ``auvctl sweep``; each field's help says what it means).

    ``chunk_size`` None lets :func:`~auvctl.app.executor.chunk_size` choose; ``root`` is where sweep
    directories go without ``out`` (default ``./logs``).
    """

    runs: Annotated[
        int,
        Opt("--runs", "-n", min=1,
            help="runs per grid point, each with its own draw of --vary (identical runs without --vary or random "
            "noise: a warning says so)"),
    ] = 100  # fmt: skip
    seed: Annotated[int, Opt("--seed", min=0, help="seed of the generator every draw comes from")] = 0
    vary: Annotated[
        tuple[str, ...],
        Opt("--vary", metavar="PATH=SPREAD",
            help="PATH=10% (relative) or PATH=0.5 (absolute), e.g. vehicle.m=10% (repeatable)"),
    ] = ()  # fmt: skip
    grid: Annotated[
        tuple[str, ...],
        Opt("--grid", metavar="PATH=V1,V2,...",
            help="PATH=v1,v2,... e.g. controllers.hsmc.k=1,2,5; several make a cartesian product (repeatable)"),
    ] = ()  # fmt: skip
    distribution: Annotated[
        Distribution,
        Opt("--distribution", help="uniform: within +-spread; normal: spread is one standard deviation"),
    ] = Distribution.UNIFORM
    noise_seed: Annotated[
        str | int,
        Opt("--noise-seed", metavar="scenario|random|S", parse=parse_noise_seed,
            help="scenario (keep noise.seed), random (one per draw) or an integer S (draw d gets S + d)"),
    ] = "scenario"  # fmt: skip
    metrics: Annotated[
        SweepMetrics,
        Opt("--metrics",
            help="full (auvctl.metrics.tracking_metrics per run) or light (final/max/RMS error only, less memory)"),
    ] = SweepMetrics.FULL  # fmt: skip
    band: Annotated[float, band_opt()] = DEFAULT_BAND
    model: Annotated[
        ModelChoice,
        Opt("--model",
            help="the vehicle the controller is built on when --vary draws vehicle.*: nominal (the scenario's; "
            "the drawn vehicle is the plant) or drawn (the controller knows each drawn vehicle)"),
    ] = ModelChoice.NOMINAL  # fmt: skip
    chunk_size: Annotated[
        int | None, Opt("--chunk-size", min=1, help="runs per batch and per Dask task (default: automatic)")
    ] = None
    threads: Annotated[int | None, Opt("--threads", min=1, help="threads of a local batch (default: all CPUs)")] = None
    workers: Annotated[
        int | None,
        Opt("--workers", min=1, metavar="N",
            help="start a local Dask cluster with N worker processes; it costs 1.5-3 s to start and gains nothing on "
            "one machine over the default (threads of one batch, no start-up): use it to test a --dask setup"),
    ] = None  # fmt: skip
    dask: Annotated[
        str | None,
        Opt("--dask", metavar="ADDRESS",
            help="address of a Dask scheduler, e.g. tcp://host:8786: pays when its workers have more cores than this "
            "machine (each chunk's results come back as rows, not trajectories)"),
    ] = None  # fmt: skip
    plot: Annotated[bool, Opt("--no-plot", negate=True, help="do not write hist.png")] = True
    out: Annotated[
        Path | None,
        Opt(
            "--out",
            "-o",
            metavar="DIR",
            help="sweep directory (default logs/sweep-<scenario>-<controller>-<UTC time>/)",
        ),
    ] = None
    force: Annotated[bool, FORCE] = False
    root: Path | None = None


__all__ = ["SweepOptions", "parse_noise_seed"]

"""A run's memory and disk, estimated before it starts, against the budget the user set.

A run streams its samples block by block to the sinks and to its metrics
(:class:`~auvctl.app.run_metrics.RunMetrics`), and keeps the time of every sample
(:data:`BYTES_KEPT`: what a full disk's files hold is counted on it) and the diagnostics the
controller's own figures read: memory grows little with the samples, the log
files in proportion. Before a run starts, :func:`estimate` computes both from the number of
samples, the logging options and the controller's diagnostics, and :func:`check` refuses (exit
2) a run that would exceed ``limits.max_memory_mb`` or ``limits.max_disk_mb``, with the numbers
and what to change.

The bytes per logged sample of each file were measured on case 1 (10,001 samples, HSMC) and are
upper bounds of what the sinks write (the JSON text of MCAP varies with the numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

# What every run keeps per sample: t (float64), doubled for margin. The tracking metrics take one
# block at a time. Measured: peak memory of `auvctl run case1 -c openloop --no-rerun --no-mcap` grows
# by 8.7-9.0 B per sample from 1,000,001 to 2,000,001 samples and 6.7-7.7 from 2,000,001 to 4,000,001
# (HSMC, PID alike; the 10,000,001-sample run peaks at 0.31 GB, 0.36 GB with both files at
# --log-every 10); tests/app/test_guarantees.py holds the estimate against the measured growth.
BYTES_KEPT = 16

# One block being computed: inputs (30 columns) and records (16 + diagnostics), float64; and the
# metrics' working rows of that block (auvctl/metrics/stream.py: the seven arrays' rows with the
# sample before, |e|, e^2, the held signals' and the step figures' temporaries), 64 columns with margin.
BLOCK_OVERHEAD_COLUMNS = 30 + 16 + 64

# Measured file sizes per logged sample (case 1, HSMC, every step logged), with margin.
BYTES_PER_SAMPLE = {"mcap": 700, "rrd": 1300}


@dataclass(frozen=True)
class Estimate:
    """What a run of ``samples`` (steps + 1) will hold in memory and write to disk [B]: ``memory``, the
    peak (what is kept of every sample, two blocks in flight with the metrics' working rows; the
    interpreter's 0.3 GB come on top), ``disk`` the log files' total, ``disk_by_file`` each file's."""

    samples: int
    memory: int
    disk: int
    disk_by_file: dict[str, int]


def estimate(
    samples: int, info_columns: int, block_size: int, files: dict[str, int], kept_columns: int | None = None
) -> Estimate:
    """Memory and disk of a run of ``samples`` samples, with ``info_columns`` of diagnostics, blocks of
    ``block_size``, the log ``files`` (``"mcap"``, ``"rrd"`` -> ``log_every``) and ``kept_columns``
    kept for every sample beyond ``t`` (the diagnostics the controller's figures read, or
    every array for a run that keeps all; default ``info_columns``)."""
    block = 8 * min(block_size, samples) * (BLOCK_OVERHEAD_COLUMNS + info_columns)
    kept = info_columns if kept_columns is None else kept_columns
    memory = samples * (BYTES_KEPT + 8 * kept) + 2 * block
    by_file = {name: -(-samples // every) * BYTES_PER_SAMPLE[name] for name, every in files.items()}
    return Estimate(samples, memory, sum(by_file.values()), by_file)


def _mb(n: int) -> str:
    return f"{n / 2**20:,.0f} MB" if n >= 2**20 else f"{n / 2**10:,.0f} kB"


def check(est: Estimate, max_memory_mb: float, max_disk_mb: float) -> list[str]:
    """The reasons ``est`` is over the scenario's ``limits.max_memory_mb``/``max_disk_mb`` [MiB]: one
    message per limit exceeded, with the estimate and what to change; empty when the run fits."""
    problems = []
    if est.memory > max_memory_mb * 2**20:
        problems.append(
            f"the run would hold about {_mb(est.memory)} in memory ({est.samples:,} samples), more than "
            f"limits.max_memory_mb = {max_memory_mb:g}: shorten the run, raise dt, or raise limits.max_memory_mb"
        )
    if est.disk > max_disk_mb * 2**20:
        files = ", ".join(f"{name} {_mb(n)}" for name, n in est.disk_by_file.items())
        problems.append(
            f"the log files would take about {_mb(est.disk)} ({files}), more than limits.max_disk_mb = "
            f"{max_disk_mb:g}: log every N-th step (--log-every N), drop a file (--no-rerun, --no-mcap), or raise "
            "limits.max_disk_mb"
        )
    return problems


__all__ = ["BYTES_KEPT", "BYTES_PER_SAMPLE", "Estimate", "check", "estimate"]

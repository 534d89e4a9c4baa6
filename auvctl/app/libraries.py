"""What the libraries auvctl uses say when they fail, as one paragraph for the user.

Two kinds of message come from a library rather than from auvctl:

- an exception raised inside numpy, pyarrow, pandas, SQLAlchemy, Optuna, CasADi, mcap, ... that
  auvctl did not turn into its own error: :func:`describe` makes it one paragraph naming the
  library (SQLAlchemy's ``[SQL: ...]``, ``[parameters: ...]`` and "Background on this error at"
  lines and numba's and CasADi's multi-line reports are cut to their first meaningful line);
- numpy's floating-point warnings (overflow, invalid value, division by zero, underflow),
  which numpy prints with a source line of auvctl's code: :class:`FloatingPointWarnings`
  collects them, once each, and says in one line what happened (numbers beyond float64's range
  became inf or NaN), leaving the run's own divergence check to say where it stopped.
"""

from __future__ import annotations

import re
import sys
import threading
import warnings
from typing import Any, TextIO

# the top-level module of an exception's class -> the library's name as users know it
LIBRARIES = {
    "numpy": "numpy",
    "scipy": "SciPy",
    "pandas": "pandas",
    "pyarrow": "pyarrow",
    "sqlalchemy": "SQLAlchemy",
    "optuna": "Optuna",
    "casadi": "CasADi",
    "mcap": "mcap",
    "rerun": "Rerun",
    "rerun_bindings": "Rerun",
    "numba": "numba",
    "matplotlib": "matplotlib",
    "dask": "Dask",
    "distributed": "Dask",
    "zstandard": "zstandard",
    "lz4": "lz4",
}
# lines of a library's message that are context, not the error (SQLAlchemy's statement and link)
_NOISE = re.compile(r"^\s*(\[SQL:|\[parameters:|\(?Background on this error at|During:|File )")
PARAGRAPH_CHARS = 600  # at most this long: the rest of a long report is in the traceback (AUVCTL_DEBUG=1)


def library_of(exc: BaseException) -> str | None:
    """The library an exception comes from (its class's, or a cause's or context's), as :data:`LIBRARIES`
    names it; None for auvctl's own and Python's.
    """
    seen: BaseException | None = exc
    for _ in range(10):
        if seen is None:
            break
        root = (type(seen).__module__ or "").split(".")[0]
        if root in LIBRARIES:
            return LIBRARIES[root]
        seen = seen.__cause__ or seen.__context__
    return None


def one_paragraph(text: str) -> str:
    """A library's (possibly multi-line) message as one line, at most :data:`PARAGRAPH_CHARS` characters.

    The lines that are not context (SQL statements, parameters, links, numba's "During:" and "File"
    lines) are stripped and joined with "; ", whitespace collapsed.
    """
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    kept = [ln for ln in lines if not _NOISE.match(ln)] or lines[:1]
    out = re.sub(r"\s+", " ", "; ".join(kept)).strip()
    return out if len(out) <= PARAGRAPH_CHARS else out[: PARAGRAPH_CHARS - 3] + "..."


def describe(exc: BaseException) -> str:
    """An exception as one line: ``"<library> failed: <Class>: <message>"`` for a library's exception,
    else ``"<Class>: <message>"``.
    """
    lib = library_of(exc)
    body = f"{type(exc).__name__}: {one_paragraph(str(exc))}" if str(exc) else type(exc).__name__
    return f"{lib} failed: {body}" if lib else body


# numpy's floating-point warnings: "overflow encountered in multiply", "invalid value encountered in ..."
_FP = re.compile(r"^(overflow|invalid value|divide by zero|underflow) encountered in (\S+)")
_KINDS = {
    "overflow": "overflow (a number beyond float64's range, about 1.8e308, became inf)",
    "invalid value": "an invalid operation (inf - inf, 0 * inf or the like gave NaN)",
    "divide by zero": "a division by zero (it gave inf)",
    "underflow": "an underflow (a number below float64's range became 0)",
}


class FloatingPointWarnings:
    """Context manager: numpy's floating-point RuntimeWarnings collected (from every thread) instead
    of printed with a source line; on exit, one line on ``stream`` (default stderr) says what happened.

    Other warnings are shown as before. ``seen`` maps each kind seen ("overflow", "invalid value",
    ...) to the numpy operations it came from.
    """

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream
        self.seen: dict[str, set[str]] = {}
        self._lock = threading.Lock()
        self._old: Any = None

    def _show(self, message: Any, category: type, filename: str, lineno: int, file: Any = None, line: Any = None):
        match = _FP.match(str(message)) if issubclass(category, RuntimeWarning) else None
        if match is None:
            self._old(message, category, filename, lineno, file, line)
            return
        with self._lock:
            self.seen.setdefault(match.group(1), set()).add(match.group(2))

    def summary(self) -> str:
        """The line for the user ("" when nothing was seen)."""
        if not self.seen:
            return ""
        kinds = "; ".join(f"{_KINDS[k]} in {', '.join(sorted(ops))}" for k, ops in self.seen.items())
        return (
            f"warning: floating-point {kinds}: some inputs or states were too large for float64 "
            "(the run's status and message say whether and where it stopped)"
        )

    def __enter__(self) -> FloatingPointWarnings:
        self._old = warnings.showwarning
        warnings.showwarning = self._show  # (the filters are the user's: what they let through comes here)
        return self

    def __exit__(self, *exc: object) -> None:
        warnings.showwarning = self._old
        line = self.summary()
        if line:
            print(line, file=self.stream or sys.stderr)


__all__ = ["LIBRARIES", "PARAGRAPH_CHARS", "FloatingPointWarnings", "describe", "library_of", "one_paragraph"]

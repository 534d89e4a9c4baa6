"""A command's options, declared once: each field of its options dataclass says how it is typed.

A field annotated ``Annotated[int, Opt("--runs", "-n", min=1, help=...)]`` is at once the
library's setting (its type and its default) and the command-line option (its flags, help,
metavar and bounds); :mod:`auvctl.cli.options` builds the command's parameters from the
dataclass, and the command hands the dataclass to the app layer as it is. A field of another
options dataclass is spread into flags with :class:`Nested`. Fields without an :class:`Opt` are
settings of the library only (``root``, ``keep``). Nothing here imports Typer: the bounds are
checked by the command line (Typer/click), the values by the code that uses them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, init=False)
class Opt:
    """How a field of an options dataclass is written on the command line.

    ``flags``: the option's names, the long one first; ``help``: what ``--help`` says (what the
    code does with it, units in brackets); ``min``/``max``: inclusive bounds the command line
    checks; ``negate``: a boolean defaulting to true, turned off by the flag (``--no-plot``);
    ``parse``: text -> value, a ``ValueError`` being a usage error (exit 2) naming the option;
    ``split``: a repeatable option's values are also split on it (``-c a,b`` is ``-c a -c b``).
    """

    flags: tuple[str, ...]
    help: str
    metavar: str | None
    min: float | None
    max: float | None
    negate: bool
    parse: Callable[[str], Any] | None
    split: str | None

    def __init__(
        self,
        *flags: str,
        help: str,
        metavar: str | None = None,
        min: float | None = None,
        max: float | None = None,
        negate: bool = False,
        parse: Callable[[str], Any] | None = None,
        split: str | None = None,
    ):
        for name, value in (("flags", flags), ("help", help), ("metavar", metavar), ("min", min), ("max", max),
                            ("negate", negate), ("parse", parse), ("split", split)):  # fmt: skip
            object.__setattr__(self, name, value)


@dataclass(frozen=True, init=False)
class Nested:
    """A field holding another options dataclass (e.g. :class:`~auvctl.sinks.SinkOptions`), whose
    fields are written as flags of their own (field name -> its Opt; those not named keep their defaults).
    """

    fields: dict[str, Opt]

    def __init__(self, **fields: Opt):
        object.__setattr__(self, "fields", fields)


def opt_of(metadata: tuple[Any, ...]) -> Opt | Nested | None:
    """The :class:`Opt` or :class:`Nested` among a field's ``Annotated`` metadata, if any."""
    return next((m for m in metadata if isinstance(m, (Opt, Nested))), None)


# Options several commands share, declared once.
FORCE = Opt("--force", help="replace auvctl's files in an existing --out directory")


def band_opt(extra: str = "") -> Opt:
    """The ``--band`` option (relative settling band), the same flags and bounds everywhere; ``extra`` ends its help."""
    return Opt("--band", min=0.0, max=1.0,
               help=f"settling band as a fraction of each axis's initial |error|, with a floor of 0.01 m or rad "
               f"(0.02 = 2 %{extra})")  # fmt: skip


__all__ = ["FORCE", "Nested", "Opt", "band_opt", "opt_of"]

"""How every command prints: the same in a terminal, in a pipe, with ``NO_COLOR`` and with ``--quiet``.

- In a terminal: colour, bold and boxed tables, wrapped to the terminal's width.
- Piped or redirected (a file, ``| less``, ``| grep``, a notebook's ``!auvctl``): no escape codes,
  no boxes, and no wrapping at 80 columns (a line is as long as its content; ``COLUMNS`` sets a
  width when one is wanted), so that the output greps and diffs line by line.
- ``NO_COLOR`` set to anything non-empty (https://no-color.org): no colour, in a terminal too
  (rich honours it; bold and dim remain, as the convention allows).
- ``--quiet``: a command prints only what a script needs (the path it wrote, or names); warnings
  and errors still go to stderr.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table

PIPE_WIDTH = 10_000  # [characters] "no wrapping" when not a terminal: wider than any line we print


def console(stderr: bool = False) -> Console:
    """A rich console on stdout (or stderr) that wraps only in a terminal.

    Parameters
    ----------
    stderr : bool
        Print to stderr instead of stdout (progress bars, and the table when stdout carries JSON).

    Returns
    -------
    rich.console.Console
        In a terminal: rich's defaults (colour unless ``NO_COLOR``, the terminal's width). Not a
        terminal: no colour or styles, and the width of ``COLUMNS`` if set, else :data:`PIPE_WIDTH`.
    """
    from rich.console import Console

    con = Console(stderr=stderr, highlight=False)
    if con.is_terminal:
        return con
    if os.environ.get("COLUMNS", "").isdigit():  # a width asked for: wrap to it
        return Console(stderr=stderr, highlight=False, width=int(os.environ["COLUMNS"]), no_color=True)
    return Console(stderr=stderr, highlight=False, width=PIPE_WIDTH, soft_wrap=True, no_color=True)


def table(con: Console, **kwargs: Any) -> Table:
    """A rich table with the command's layout in a terminal and no box lines in a pipe.

    Parameters
    ----------
    con : rich.console.Console
        The console the table will be printed on (from :func:`console`).
    **kwargs
        Passed to :class:`rich.table.Table` (``title``, ``box``, ``padding``, ...); ``box`` is
        replaced by none when ``con`` is not a terminal.

    Returns
    -------
    rich.table.Table
        The table, without its rows.
    """
    from rich.table import Table

    if not con.is_terminal:
        kwargs["box"] = None
    return Table(**kwargs)

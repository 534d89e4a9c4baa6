"""A report as a tree of typed blocks, apart from any output format.

:mod:`auvctl.report.contents` builds a :class:`Document`; :mod:`auvctl.report.render_md` and
:mod:`auvctl.report.render_html` turn it into CommonMark (with GitHub tables) and HTML. Text in
the tree is plain: each renderer escapes it for its format, so no block carries markup.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


@dataclass(frozen=True)
class Code:
    """An inline code span (a scenario name, a file, a command).

    Attributes
    ----------
    text : str
        The code, plain (the renderer escapes it and picks the delimiters).
    """

    text: str


Inline = str | Code


class Align(StrEnum):
    """How a table column's cells are aligned."""

    LEFT = "left"
    RIGHT = "right"


@dataclass(frozen=True)
class Heading:
    """A section title, ``level`` 1 (the document's) to 6.

    Attributes
    ----------
    level : int
        1 (the document's title) to 6: ``#`` ... ``######`` in Markdown, ``<h1>`` ... ``<h6>``.
    text : str
        The title, plain.
    """

    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text and code spans.

    Attributes
    ----------
    parts : tuple of (str or Code)
        The inlines, in order, joined without separators (see :func:`para`).
    """

    parts: tuple[Inline, ...]


@dataclass(frozen=True)
class Quote:
    """A sentence quoted verbatim (the paper's).

    Attributes
    ----------
    text : str
        The sentence, plain (a block quote in both formats).
    """

    text: str


@dataclass(frozen=True)
class BulletList:
    """An unordered list; each item a run of inlines.

    Attributes
    ----------
    items : tuple of tuple of (str or Code)
        One tuple of inlines per item, in order.
    """

    items: tuple[tuple[Inline, ...], ...]


@dataclass(frozen=True)
class Cell:
    """A table cell.

    Attributes
    ----------
    text : str
        What it shows.
    better : bool
        The better value of its row (rendered bold).
    dim : bool
        A value shown but not eligible to be better (a run that did not complete).
    """

    text: str
    better: bool = False
    dim: bool = False


@dataclass(frozen=True)
class Table:
    """A table with a header row.

    Attributes
    ----------
    head : tuple of str
        Column titles.
    rows : tuple of tuple of Cell
        Each as long as ``head``.
    align : tuple of Align
        Per column (default: all left).
    """

    head: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    align: tuple[Align, ...] = ()

    def __post_init__(self) -> None:
        if not self.align:
            object.__setattr__(self, "align", (Align.LEFT,) * len(self.head))
        if len(self.align) != len(self.head) or any(len(r) != len(self.head) for r in self.rows):
            raise ValueError("every row and the alignment must have one entry per column")


@dataclass(frozen=True)
class Figure:
    """An image file beside the document.

    Attributes
    ----------
    src : str
        The file name, relative to the document.
    alt : str
        The alternative text.
    width, height : int
        Its size in pixels.
    """

    src: str
    alt: str
    width: int
    height: int


Block = Heading | Paragraph | Quote | BulletList | Table | Figure


@dataclass(frozen=True)
class Document:
    """A title and its blocks, in order (the first block is usually the level-1 heading).

    Attributes
    ----------
    title : str
        The document's title (HTML's ``<title>``; not rendered as a block by itself).
    blocks : tuple of Block
        The content: headings, paragraphs, quotes, lists, tables and figures.
    """

    title: str
    blocks: tuple[Block, ...]


def para(*parts: Inline) -> Paragraph:
    """A paragraph of ``parts`` (strings and :class:`Code` spans).

    Parameters
    ----------
    *parts : str or Code
        The inlines, in order; strings are joined as given (put the spaces in them).

    Returns
    -------
    Paragraph
    """
    return Paragraph(tuple(parts))


def cells(*texts: object) -> tuple[Cell, ...]:
    """Plain cells from values (``None`` shows as an empty cell).

    Parameters
    ----------
    *texts : object
        The values, shown with ``str`` (None as ``""``).

    Returns
    -------
    tuple of Cell
        One cell per value, neither better nor dim.
    """
    return tuple(Cell("" if t is None else str(t)) for t in texts)


__all__ = [
    "Align",
    "Block",
    "BulletList",
    "Cell",
    "Code",
    "Document",
    "Figure",
    "Heading",
    "Inline",
    "Paragraph",
    "Quote",
    "Table",
    "cells",
    "para",
]

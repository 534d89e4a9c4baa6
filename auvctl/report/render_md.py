"""A :class:`~auvctl.report.document.Document` as CommonMark, with GitHub-flavoured tables.

Plain text is escaped so that it reads as written under any CommonMark renderer: the characters
that could open emphasis, code, links or HTML are backslash-escaped, ``_`` only where it could
delimit emphasis (not inside a word such as ``psi_d``), ``|`` inside table cells, and a leading
``#``, ``-``, ``+``, ``>`` or ``1.`` that would start another block. A better table cell is
``**bold**`` (CommonMark's strong emphasis). tests/report/test_report.py renders the output with
markdown-it-py and checks the tags that come out.
"""

from __future__ import annotations

import re

from auvctl.report.document import (
    Align,
    Block,
    BulletList,
    Cell,
    Code,
    Document,
    Figure,
    Heading,
    Inline,
    Paragraph,
    Quote,
    Table,
)

_ALWAYS = re.compile(r"([\\`*\[\]<>~])")
_UNDERSCORE = re.compile(r"(?<![0-9A-Za-z])_|_(?![0-9A-Za-z])")
_BLOCK_START = re.compile(r"^(?:([#>+-])|(\d+)([.)]))")


def escape(text: str, start: bool = True) -> str:
    """``text`` as literal CommonMark inline content.

    Parameters
    ----------
    text : str
        Plain text (newlines become spaces).
    start : bool
        The text starts a block: escape what would make it a heading, list or quote.

    Returns
    -------
    str
    """
    s = " ".join(text.split("\n"))
    s = _ALWAYS.sub(r"\\\1", s)
    s = _UNDERSCORE.sub(r"\\_", s)
    if start:  # leading spaces would make an indented code block; a marker, another block
        s = _BLOCK_START.sub(lambda m: f"\\{m[1]}" if m[1] else f"{m[2]}\\{m[3]}", s.lstrip(), count=1)
    return s


def code_span(text: str) -> str:
    """``text`` as a code span, fenced by more backticks than it contains in a row.

    Parameters
    ----------
    text : str
        The code, verbatim (backticks included; nothing is escaped inside a code span).

    Returns
    -------
    str
        ``text`` between fences of n + 1 backticks, n its longest run of backticks, padded with a
        space when it starts or ends with a backtick.
    """
    run = max((len(m) for m in re.findall(r"`+", text)), default=0)
    fence = "`" * (run + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def inlines(parts: tuple[Inline, ...]) -> str:
    """A run of text and code spans.

    Parameters
    ----------
    parts : tuple of (str or Code)
        The inlines; strings are escaped (:func:`escape`, the first as the start of a block),
        :class:`~auvctl.report.document.Code` parts become code spans (:func:`code_span`).

    Returns
    -------
    str
        The parts' Markdown, concatenated.
    """
    out = []
    for i, p in enumerate(parts):
        out.append(code_span(p.text) if isinstance(p, Code) else escape(p, start=i == 0))
    return "".join(out)


def _cell(c: Cell) -> str:
    s = escape(c.text, start=False).replace("|", "\\|")
    return f"**{s}**" if c.better and s else s


def _table(t: Table) -> str:
    rule = {Align.LEFT: "---", Align.RIGHT: "---:"}
    lines = [
        "| " + " | ".join(escape(h, start=False).replace("|", "\\|") for h in t.head) + " |",
        "|" + "|".join(rule[a] for a in t.align) + "|",
    ]
    lines.extend("| " + " | ".join(_cell(c) for c in row) + " |" for row in t.rows)
    return "\n".join(lines)


def block(b: Block) -> str:
    """One block as Markdown (without the blank line that separates blocks).

    Parameters
    ----------
    b : Block
        A heading, paragraph, quote, bullet list, table or figure.

    Returns
    -------
    str
        Its Markdown: an ATX heading, a paragraph, a ``>`` quote, ``-`` items, a GitHub table
        (better cells ``**bold**``), or an image ``![alt](src)``.

    Raises
    ------
    TypeError
        ``b`` is not one of the block types.
    """
    if isinstance(b, Heading):
        return "#" * b.level + " " + escape(b.text, start=False)
    if isinstance(b, Paragraph):
        return inlines(b.parts)
    if isinstance(b, Quote):
        return "> " + escape(b.text)
    if isinstance(b, BulletList):
        return "\n".join("- " + inlines(item) for item in b.items)
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Figure):
        return f"![{escape(b.alt, start=False)}]({b.src})"
    raise TypeError(f"not a block: {type(b).__name__}")


def render_markdown(doc: Document) -> str:
    """The document as Markdown: blocks separated by blank lines, ending with a newline.

    Parameters
    ----------
    doc : Document
        The report (:func:`~auvctl.report.contents.report_document`); its ``title`` is not
        rendered by itself (the first block is usually the level-1 heading).

    Returns
    -------
    str
    """
    return "\n\n".join(block(b) for b in doc.blocks) + "\n"


__all__ = ["block", "code_span", "escape", "inlines", "render_markdown"]
